#include "nearfield/bake.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "core/phase_times.h"
#include "envmap/mapping.h"
#include "fit/cache.h"
#include "mesh/measure.h"
#include "nearfield/probe_cache.h"
#include "render/renderer.h"

namespace lensmap::nearfield {

using scene::NearFieldMode;
using scene::Object;
using scene::Scene;

namespace {

bool WantsProbe(const scene::Material& m) {
  return std::holds_alternative<scene::Glass>(m) || std::holds_alternative<scene::Mirror>(m);
}

glm::dvec3 BoundsCentre(const mesh::TriangleMesh& mesh) {
  const mesh::Bounds b = mesh::ComputeBounds(mesh);
  return b.empty() ? glm::dvec3(0) : b.centre();
}

// The diagonal of the whole scene's bounding box (1 when empty or degenerate).
double SceneDiagonal(const Scene& scene) {
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  for (const Object& o : scene.objects)
    for (const glm::dvec3& p : o.mesh.positions) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
  const double d = glm::length(hi - lo);
  return std::isfinite(d) && d > 0 ? d : 1.0;
}

// Glass nested in (or around, or through) glass: both glass, their bounding boxes meet. The
// renderer traces such objects as one series of lenses, so a probe of one leaves the other out
// too (the probe point sits inside both).
bool NestedGlass(const Object& a, const Object& b) {
  if (!std::holds_alternative<scene::Glass>(a.material) ||
      !std::holds_alternative<scene::Glass>(b.material))
    return false;
  const mesh::Bounds p = mesh::ComputeBounds(a.mesh), q = mesh::ComputeBounds(b.mesh);
  return !p.empty() && !q.empty() && !glm::any(glm::lessThan(p.hi, q.lo)) &&
         !glm::any(glm::lessThan(q.hi, p.lo));
}

// Whether object `o`'s probe would see anything: another object that is not glass nested with
// it.
bool HasSurroundings(const Scene& scene, std::size_t o) {
  for (std::size_t j = 0; j < scene.objects.size(); ++j)
    if (j != o && !NestedGlass(scene.objects[o], scene.objects[j])) return true;
  return false;
}

// Whether the box [lo, hi] lies wholly outside the 90-degree frustum of the face looking along
// `forward` from `center` (`right`, `up` its other axes): every corner beyond one of its four
// side planes by more than a relative 1e-6 (a margin far above the face camera's rounding), so
// that the rasterizer would clip every triangle within it away.
bool OutsideFace(const mesh::Bounds& b, const glm::dvec3& center, const glm::dvec3& forward,
                 const glm::dvec3& right, const glm::dvec3& up) {
  const glm::dvec3 normals[4] = {forward - right, forward + right, forward - up, forward + up};
  for (const glm::dvec3& n : normals) {
    bool outside = true;
    for (int c = 0; c < 8 && outside; ++c) {
      const glm::dvec3 q =
          glm::dvec3(c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z) -
          center;
      outside = glm::dot(q, n) < -1e-6 * glm::length(q) * glm::length(n);
    }
    if (outside) return true;
  }
  return false;
}

// The objects left out of the probe of `plan`: its own and glass nested with it.
std::vector<bool> LeftOut(const Scene& scene, const ProbePlan& plan) {
  std::vector<bool> hidden(scene.objects.size(), false);
  if (plan.object < hidden.size()) {
    hidden[plan.object] = true;
    for (std::size_t j = 0; j < scene.objects.size(); ++j)
      if (NestedGlass(scene.objects[plan.object], scene.objects[j])) hidden[j] = true;
  }
  return hidden;
}

// The probe faces' near plane: relative to the scene's size.
double ProbeNear(const Scene& scene) {
  return 1e-6 * SceneDiagonal(scene);
}

std::string FaceSizeError(int n) {
  return "near_field.face_size: " + std::to_string(n) + " is outside 1.." +
         std::to_string(scene::kMaxProbeFaceSize);
}

std::string LayersError(int n) {
  return "near_field.layers: " + std::to_string(n) + " is outside 1.." +
         std::to_string(scene::kMaxProbeLayers);
}

scene::SurfaceKind KindOf(const scene::Material& m) {
  if (std::holds_alternative<scene::Glass>(m)) return scene::SurfaceKind::glass;
  if (std::holds_alternative<scene::Mirror>(m)) return scene::SurfaceKind::mirror;
  return scene::SurfaceKind::diffuse;
}

}  // namespace

Expected<std::vector<ProbePlan>> PlanProbes(const Scene& scene, const NearFieldRequest& request) {
  std::vector<ProbePlan> plans;
  if (scene.objects.size() < 2) return plans;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& obj = scene.objects[o];
    if (!WantsProbe(obj.material) || !HasSurroundings(scene, o)) continue;
    const NearFieldMode mode = request.force.value_or(obj.near_field.mode);
    if (mode == NearFieldMode::off) continue;
    ProbePlan plan;
    plan.object = o;
    plan.face_size = request.face_size > 0            ? request.face_size
                     : obj.near_field.face_size > 0   ? obj.near_field.face_size
                     : request.defaults.face_size > 0 ? request.defaults.face_size
                                                      : scene::kDefaultProbeFaceSize;
    if (plan.face_size < 1 || plan.face_size > scene::kMaxProbeFaceSize)
      return Error{"object \"" + obj.name + "\": " + FaceSizeError(plan.face_size)};
    plan.layers = request.layers > 0            ? request.layers
                  : obj.near_field.layers > 0   ? obj.near_field.layers
                  : request.defaults.layers > 0 ? request.defaults.layers
                                                : scene::kDefaultProbeLayers;
    if (plan.layers < 1 || plan.layers > scene::kMaxProbeLayers)
      return Error{"object \"" + obj.name + "\": " + LayersError(plan.layers)};
    plan.center = obj.near_field.probe.value_or(BoundsCentre(obj.mesh));
    if (!std::isfinite(plan.center.x) || !std::isfinite(plan.center.y) ||
        !std::isfinite(plan.center.z))
      return Error{"object \"" + obj.name + "\": near_field.probe: the point is not finite"};
    plans.push_back(plan);
  }
  return plans;
}

FaceCamera ProbeFaceCamera(int face, int size, const glm::dvec3& center, double near) {
  const envmap::FaceFrame& f = envmap::FaceFrames()[face];
  auto vec = [](const std::array<int, 3>& a) { return glm::dvec3(a[0], a[1], a[2]); };
  const glm::dvec3 forward = vec(f.normal), u = vec(f.u_axis), v = vec(f.v_axis);
  FaceCamera fc;
  fc.camera.position = center;
  fc.camera.look_at = center + forward;
  fc.camera.up = -v;  // rows go along +v_axis, down the image
  fc.camera.vfov_deg = 90;
  fc.camera.width = fc.camera.height = size;
  fc.camera.near = near;
  // A right-handed camera's right is forward x up; the face's columns go along u_axis.
  fc.flip_columns = glm::dot(glm::cross(forward, fc.camera.up), u) < 0;
  return fc;
}

Expected<scene::DistanceProbe> BakeProbe(const Scene& scene, const ProbePlan& plan,
                                         const BakeSettings& settings) {
  if (plan.face_size < 1 || plan.face_size > scene::kMaxProbeFaceSize)
    return Error{FaceSizeError(plan.face_size)};
  if (plan.layers < 1 || plan.layers > scene::kMaxProbeLayers)
    return Error{LayersError(plan.layers)};
  const int n = plan.face_size;
  const bool layered = plan.layers > 1;
  PhaseTimer timer("probe_render");
  std::vector<envmap::CubeMap> maps;
  std::vector<std::vector<scene::ProbeSurface>> surfaces;
  render::RenderSettings rs;
  rs.spp = 1;  // the texel centre
  rs.tile = 32;
  rs.threads = settings.threads;
  rs.model = settings.model;
  rs.aov_depth = true;
  rs.aov_normal = rs.aov_id = layered;  // the surfaces
  rs.hidden = LeftOut(scene, plan);
  const double near = ProbeNear(scene);
  // (Only a mesh of finite positions is left out: its box holds all of it.)
  std::vector<std::optional<mesh::Bounds>> bounds(scene.objects.size());
  for (std::size_t j = 0; j < scene.objects.size(); ++j) {
    const Object& o = scene.objects[j];
    if (rs.hidden[j] || o.mesh.positions.empty()) continue;
    const scene::ObjectGeometry g =
        o.geometry ? scene::ObjectGeometry{o.geometry->bounds, o.geometry->finite, nullptr, 0, 0}
                   : scene::MakeObjectGeometry(o.mesh, false);
    if (g.finite) bounds[j] = g.bounds;
  }
  const std::vector<bool> hidden = rs.hidden;
  const std::size_t n2 = std::size_t(n) * n;
  // Per face, the view depths of the layer last rendered (the next one peels beyond them).
  std::vector<std::vector<float>> depths(6);
  for (int layer = 0; layer < plan.layers; ++layer) {
    envmap::CubeMap& map = maps.emplace_back(envmap::MakeCubeMap(n, 4));
    if (layered) surfaces.emplace_back(6 * n2);
    bool seen = false;
    for (int face = 0; face < 6; ++face) {
      const FaceCamera fc = ProbeFaceCamera(face, n, plan.center, near);
      rs.camera = fc.camera;
      // (An object wholly outside the face is left out of its render: the same pixels, without
      // its triangles' setup.)
      const envmap::FaceFrame& ff = envmap::FaceFrames()[face];
      auto vec = [](const std::array<int, 3>& a) { return glm::dvec3(a[0], a[1], a[2]); };
      for (std::size_t j = 0; j < scene.objects.size(); ++j)
        rs.hidden[j] =
            hidden[j] || (bounds[j] && OutsideFace(*bounds[j], plan.center, vec(ff.normal),
                                                   vec(ff.u_axis), vec(ff.v_axis)));
      if (layer > 0) rs.peel_depth = std::move(depths[face]);
      Expected<render::Frame> frame = render::Render(scene, rs);
      if (!frame) return frame.error();
      Expected<scene::CameraFrame> cam = scene::MakeCameraFrame(fc.camera);
      if (!cam) return cam.error();
      const int ch = frame->channels();  // R G B A Z (N.X N.Y N.Z id)
      if (layered) depths[face].resize(n2);
      for (int row = 0; row < n; ++row)
        for (int col = 0; col < n; ++col) {
          const std::size_t pixel = std::size_t(row) * n + col;
          const float* px = frame->pixels.data() + pixel * ch;
          const int texel_col = fc.flip_columns ? n - 1 - col : col;
          float* t = map.texel(face, texel_col, row);
          t[0] = px[0];
          t[1] = px[1];
          t[2] = px[2];
          // The view depth along the face's axis to the radial distance: the ray through the
          // texel centre has unit forward component.
          const double depth = px[4];
          const double radial = depth * glm::length(cam->RayDirection(col + 0.5, row + 0.5));
          const bool hit = px[3] > 0 && depth > 0 && std::isfinite(radial);
          t[3] = hit ? float(radial) : std::numeric_limits<float>::infinity();
          if (!layered) continue;
          depths[face][pixel] = hit ? px[4] : 0.0f;
          seen |= hit;
          const auto id = static_cast<std::size_t>(px[8]);
          if (hit && id >= 1 && id <= scene.objects.size()) {
            scene::ProbeSurface& s = surfaces.back()[face * n2 + std::size_t(row) * n + texel_col];
            s.normal = glm::vec3(px[5], px[6], px[7]);
            s.id = scene::ProbeSurface::Pack(std::uint32_t(id - 1),
                                             KindOf(scene.objects[id - 1].material));
          }
        }
    }
    rs.peel_depth.clear();
    if (layer > 0 && !seen) break;  // nothing beyond: no deeper layer sees anything either
  }
  timer.Stop();
  const PhaseTimer acceleration("probe_acceleration");
  envmap::CubeMap first = std::move(maps.front());
  maps.erase(maps.begin());
  return scene::MakeDistanceProbe(plan.center, std::move(first), std::move(maps),
                                  std::move(surfaces));
}

Expected<BakeReport> BakeProbes(Scene& scene, const NearFieldRequest& request,
                                const BakeSettings& settings) {
  const auto t0 = std::chrono::steady_clock::now();
  BakeReport report;
  Expected<std::vector<ProbePlan>> plans = PlanProbes(scene, request);
  if (!plans) return plans.error();
  report.probes = *plans;
  // Every probe is baked from the scene without probes (one level deep), then attached.
  std::vector<std::shared_ptr<const scene::DistanceProbe>> baked;
  for (const ProbePlan& plan : report.probes) {
    const std::string what = "object \"" + scene.objects[plan.object].name + "\": ";
    std::optional<scene::DistanceProbe> probe;
    std::uint64_t hash = 0;
    if (!settings.cache_dir.empty()) {
      PhaseTimer timer("probe_cache");
      hash = ProbeHash(scene, plan, settings.model);
      Expected<std::optional<envmap::CubeMap>> cached =
          LoadCachedProbe(settings.cache_dir, hash, plan);
      timer.Stop();
      if (!cached) {
        report.warnings.push_back(what + cached.error().message + ": baked again");
      } else if (*cached) {
        const PhaseTimer acceleration("probe_acceleration");
        probe = scene::UnpackProbeTexels(plan.center, **cached);
        ++report.cached;
      }
    }
    if (!probe) {
      Expected<scene::DistanceProbe> p = BakeProbe(scene, plan, settings);
      if (!p) return Error{what + "its near-field probe: " + p.error().message};
      probe = std::move(*p);
      if (!settings.cache_dir.empty()) {
        const PhaseTimer timer("probe_cache");
        if (Status st =
                StoreCachedProbe(settings.cache_dir, hash, plan, scene::PackProbeTexels(*probe));
            !st)
          report.warnings.push_back(what + "probe cache not written: " + st.error().message);
      }
    }
    baked.push_back(std::make_shared<const scene::DistanceProbe>(std::move(*probe)));
  }
  for (std::size_t i = 0; i < baked.size(); ++i)
    scene.objects[report.probes[i].object].probe = baked[i];
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

// ---- The hash ---------------------------------------------------------------------------------

namespace {

// FNV-1a, 64 bits, over the little-endian bytes of each value; a block of 64 bytes or more
// (a mesh's or a map's array) through fit::HashBytes first (8 bytes a step), its hash then
// taken as a value.
class Hasher {
 public:
  void Bytes(const void* data, std::size_t n) {
    if (n >= 64) {
      const std::uint64_t block =
          fit::HashBytes(std::string_view(static_cast<const char*>(data), n));
      Value(block);
      return;
    }
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 0x100000001b3ull;
    }
  }
  template <class T>
  void Value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Bytes(&v, sizeof v);
  }
  template <class T>
  void Array(const std::vector<T>& v) {
    Value(std::uint64_t(v.size()));
    if (!v.empty()) Bytes(v.data(), v.size() * sizeof(T));
  }
  void String(const std::string& s) {
    Value(std::uint64_t(s.size()));
    Bytes(s.data(), s.size());
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

void HashTexture(Hasher& h, const scene::MaterialTexture& t) {
  h.Value(bool(t));
  if (!t) return;
  const scene::Texture& tex = *t.texture;
  h.Value(tex.width());
  h.Value(tex.height());
  for (int y = 0; y < tex.height(); ++y)  // (a row's texels lie together)
    h.Bytes(&tex.Texel(0, 0, y), sizeof(glm::vec3) * std::size_t(tex.width()));
  const scene::TextureSampler& s = t.sampler;
  h.Value(s.wrap_u);
  h.Value(s.wrap_v);
  h.Value(s.filter);
  h.Value(s.max_anisotropy);
  h.Value(s.scale);
  h.Value(s.offset);
}

void HashMaterial(Hasher& h, const scene::Material& m) {
  h.Value(std::uint64_t(m.index()));
  if (const auto* d = std::get_if<scene::Diffuse>(&m)) {
    h.Value(d->color);
    HashTexture(h, d->texture);
  } else if (const auto* mi = std::get_if<scene::Mirror>(&m)) {
    h.Value(mi->tint);
  } else if (const auto* e = std::get_if<scene::Emissive>(&m)) {
    h.Value(e->color);
    h.Value(e->strength);
    HashTexture(h, e->texture);
  } else if (const auto* g = std::get_if<scene::Glass>(&m)) {
    h.Value(g->ior);
    h.Value(g->abbe);
    h.Value(g->attenuation_color);
    h.Value(g->attenuation_distance);
    h.Value(g->fresnel);
    h.Value(g->lens);
    const scene::ObjectLens& l = g->object_lens;
    h.Value(l.rho1);
    h.Value(l.rho2);
    h.Value(l.d);
    h.Value(l.axis);
    h.Value(l.vertex);
    h.Value(g->model.has_value());
    if (g->model) h.Value(*g->model);
  }
}

void HashEnvironment(Hasher& h, const scene::Environment* env) {
  h.Value(env != nullptr);
  if (!env) return;
  h.Value(std::uint64_t(env->map.index()));
  if (const auto* ll = std::get_if<envmap::LatLongMap>(&env->map)) {
    h.Value(ll->width);
    h.Value(ll->height);
    h.Value(ll->channels);
    h.Array(ll->pixels);
  } else if (const auto* cube = std::get_if<envmap::CubeMap>(&env->map)) {
    h.Value(cube->size);
    h.Value(cube->channels);
    for (const auto& f : cube->faces) h.Array(f);
  }
  h.Value(env->convention);
  h.Value(env->rotation);
  h.Value(env->intensity);
}

}  // namespace

bool ProbeSeesModel(const Scene& scene, const ProbePlan& plan) {
  const std::vector<bool> left_out = LeftOut(scene, plan);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const auto* g = std::get_if<scene::Glass>(&scene.objects[o].material);
    if (!left_out[o] && g && !g->model) return true;
  }
  return false;
}

std::uint64_t ProbeHash(const Scene& scene, const ProbePlan& plan, scene::RenderModel model) {
  Hasher h;
  h.String("lensmap probe 2");
  h.Value(std::uint64_t(plan.object));
  h.Value(plan.center);
  h.Value(plan.face_size);
  if (plan.layers > 1) h.Value(plan.layers);
  if (ProbeSeesModel(scene, plan)) h.Value(model);
  h.Value(ProbeNear(scene));
  const std::vector<bool> left_out = LeftOut(scene, plan);
  h.Value(scene.ambient);
  HashEnvironment(h, scene.environment.get());
  h.Value(std::uint64_t(scene.objects.size()));
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& obj = scene.objects[o];
    h.String(obj.name);
    h.Value(bool(left_out[o]));
    if (left_out[o]) continue;  // left out of the probe: only its name and place
    h.Value(obj.solid);
    HashMaterial(h, obj.material);
    h.Array(obj.mesh.positions);
    h.Array(obj.mesh.normals);
    h.Array(obj.mesh.faces);
    h.Array(obj.mesh.uvs);
    h.Array(obj.mesh.uv_faces);
    h.Array(obj.curvature);
    h.Array(obj.principal);
  }
  return h.value();
}

std::uint64_t TexelHash(const envmap::CubeMap& map) {
  Hasher h;
  h.String("lensmap texels 1");
  h.Value(map.size);
  h.Value(map.channels);
  for (const auto& f : map.faces) h.Array(f);
  return h.value();
}

}  // namespace lensmap::nearfield
