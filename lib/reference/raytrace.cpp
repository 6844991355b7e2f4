#include "reference/raytrace.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

#include "core/clock.h"
#include "module/loader.h"
#include "optics/dispersion.h"
#include "optics/interface.h"
#include "reference/embree_module.h"
#include "render/medium_stack.h"
#include "render/pipeline.h"

namespace lensmap::reference {

using scene::CameraFrame;
using scene::Diffuse;
using scene::Emissive;
using scene::Glass;
using scene::Mirror;
using scene::Object;
using scene::Scene;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays continuing from a surface start this far off it (relative to the magnitude of the
// coordinates involved), on the side they travel: ~70 float ulps, above Embree's error.
constexpr double kRelativeOffset = 4e-6;
constexpr int kMaxDepthLimit = 1024;
constexpr int kStackSize = 16;

double MaxAbs(const glm::dvec3& v) {
  return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

// The glass objects the ray is inside, innermost last (render/medium_stack.h).
using MediumStack = render::MediumStack<kStackSize>;

// A ray's nearest hit, refined in double precision.
struct Hit {
  bool hit = false;
  std::int32_t object = -1;
  double t = 0;
  glm::dvec3 p{0};
  glm::dvec3 ng{0};        // unit geometric normal, from the winding ((b - a) x (c - a)); may be 0
  glm::dvec3 ns{0};        // unit smooth normal (= ng without normals); may be 0
  double offset = 0;       // self-intersection offset at p
  std::uint32_t face = 0;  // the object's mesh face
  double u = 0, v = 0;     // barycentrics of the face's corners 1 and 2 at p
};

// Per-tile counters, summed at the end of each tile.
struct Counters {
  long long rays = 0, tir = 0, depth_exceeded = 0, shading_fallbacks = 0, split_cutoffs = 0,
            glass_samples = 0;
};

// Along one path: its specular events so far and the glass objects it crossed (the first, and
// whether another followed): RaytraceStats::specular_events and glass_objects.
struct PathState {
  int events = 0;
  std::int32_t first_glass = -1;
  bool other_glass = false;
  int GlassObjects() const { return first_glass < 0 ? 0 : other_glass ? 2 : 1; }
  void Cross(std::int32_t object) {
    if (first_glass < 0) {
      first_glass = object;
    } else if (object != first_glass) {
      other_glass = true;
    }
  }
};

// What one sample's paths met: the most over them.
struct PathLog {
  int events = 0, glass_objects = 0;
  void Note(const PathState& p) {
    events = std::max(events, p.events);
    glass_objects = std::max(glass_objects, p.GlassObjects());
  }
};

// RaytraceStats's per-pixel records, for `npix` pixels, empty and zero.
void AssignPixelRecords(RaytraceStats& r, std::size_t npix) {
  r.exit_direction.assign(npix, glm::vec3(0));
  r.first_glass_hit.assign(npix, glm::vec3(0));
  r.first_glass_object.assign(npix, -1);
  r.specular_events.assign(npix, 0);
  r.glass_objects.assign(npix, 0);
}

// Pixel `pi`'s exit direction (the sum of its samples') and what its paths met.
void StorePixelRecord(RaytraceStats& r, std::size_t pi, const glm::dvec3& exit_sum,
                      const PathLog& log) {
  r.exit_direction[pi] = glm::vec3(render::UnitOrZero(exit_sum));
  r.specular_events[pi] = std::uint8_t(std::min(log.events, 255));
  r.glass_objects[pi] = std::uint8_t(log.glass_objects);
}

}  // namespace

struct Tracer::Impl {
  const Scene* scene = nullptr;
  std::unique_ptr<TriangleScene> bvh;                    // Embree's, from liblensmap_embree.so
  std::vector<std::vector<std::uint32_t>> face_of_prim;  // per object: Embree primID -> face
  // Per object: the index for channels R, G, B (optics::RgbIndices) and n_d; absorption.
  std::vector<std::array<double, 4>> index;
  std::vector<scene::Absorption> absorption;
  bool any_dispersion = false;
  long long triangles = 0, dropped = 0;
  double build_seconds = 0;

  bool Intersect(const glm::dvec3& o, const glm::dvec3& d, double tnear, Hit& h) const;
};

namespace {

// The Embree module, loaded on first use.
Expected<const EmbreeBuilder*> Embree() {
  static constexpr module::ModuleInfo kModule{
      "liblensmap_embree.so", "Embree, for the ray-traced reference", "lensmap_embree_module"};
  const Expected<void*> entry = module::LoadEntryPoint(kModule, "reference: ");
  if (!entry) return entry.error();
  const auto get = reinterpret_cast<const EmbreeBuilder* (*)(int)>(*entry);
  const EmbreeBuilder* builder = get(kEmbreeModuleVersion);
  if (!builder)
    return Error{"reference: the module " + std::string(kModule.file) +
                 " was built for another version of lensmap"};
  return builder;
}

}  // namespace

bool Tracer::Impl::Intersect(const glm::dvec3& o, const glm::dvec3& d, double tnear, Hit& h) const {
  h = Hit{};
  // Embree takes only rays whose float origin, direction and tnear lie within +-1.844e18
  // (its RayHit::valid(), asserted in its intersectors): a ray beyond that (a camera or mesh
  // far out in a scene's numbers) meets nothing.
  constexpr double kEmbreeLarge = 1.844e18;
  const auto valid = [&](double v) { return std::abs(v) < kEmbreeLarge; };
  if (!(valid(o.x) && valid(o.y) && valid(o.z) && valid(d.x) && valid(d.y) && valid(d.z) &&
        valid(tnear) && tnear >= 0))
    return false;
  MeshHit mh;
  if (!bvh->Intersect({float(o.x), float(o.y), float(o.z)}, {float(d.x), float(d.y), float(d.z)},
                      float(tnear), mh))
    return false;

  const Object& obj = scene->objects[mh.id];
  const auto& face = obj.mesh.faces[face_of_prim[mh.id][mh.prim]];
  const glm::dvec3 a = obj.mesh.positions[face[0]], b = obj.mesh.positions[face[1]],
                   c = obj.mesh.positions[face[2]];
  // Refine in double: the ray against the triangle's plane, then barycentrics in the plane.
  const glm::dvec3 e1 = b - a, e2 = c - a, n = glm::cross(e1, e2);
  const double nn = glm::dot(n, n), dn = glm::dot(d, n);
  double t = double(mh.t), u = double(mh.u), v = double(mh.v);
  if (nn > 0 && std::isfinite(nn) && std::abs(dn) > 1e-12 * std::sqrt(nn)) {
    const double tr = glm::dot(a - o, n) / dn;
    // Keep Embree's answer if the refinement disagrees (grazing rays).
    if (std::isfinite(tr) && std::abs(tr - t) <= 1e-3 * (std::abs(t) + MaxAbs(a) + 1e-30)) {
      const glm::dvec3 q = o + tr * d - a;
      const double ur = glm::dot(glm::cross(q, e2), n) / nn;
      const double vr = glm::dot(glm::cross(e1, q), n) / nn;
      if (std::isfinite(ur) && std::isfinite(vr)) {
        t = tr;
        u = ur;
        v = vr;
      }
    }
  }
  h.hit = true;
  h.object = std::int32_t(mh.id);
  h.face = face_of_prim[mh.id][mh.prim];
  h.u = u;
  h.v = v;
  h.t = t;
  h.p = a + u * e1 + v * e2;
  if (!(std::isfinite(h.p.x) && std::isfinite(h.p.y) && std::isfinite(h.p.z))) h.p = o + t * d;
  h.ng = render::UnitOrZero(n);
  h.ns = render::FaceNormal(obj.mesh, h.face, {1 - u - v, u, v});
  h.offset = kRelativeOffset * std::max({MaxAbs(h.p), MaxAbs(a), MaxAbs(b), MaxAbs(c)});
  return true;
}

namespace {

// The texture coordinates at a hit, with a zero footprint (the finest level: hits after a
// refraction or a reflection, whose ray differentials are not tracked).
scene::TexCoord TexCoordAt(const Object& obj, const Hit& h) {
  scene::TexCoord tc;
  if (obj.mesh.has_uvs()) tc.uv = render::FaceUv(obj.mesh, h.face, {1 - h.u - h.v, h.u, h.v});
  return tc;
}

// The texture coordinates where the ray (o, d) meets the plane of the hit's face; the hit's own
// when the ray is parallel to it.
glm::dvec2 PlaneTexCoord(const Object& obj, const Hit& h, const glm::dvec3& o,
                         const glm::dvec3& d) {
  const auto& face = obj.mesh.faces[h.face];
  const glm::dvec3 a = obj.mesh.positions[face[0]];
  const glm::dvec3 e1 = obj.mesh.positions[face[1]] - a, e2 = obj.mesh.positions[face[2]] - a;
  const glm::dvec3 n = glm::cross(e1, e2);
  const double nn = glm::dot(n, n), dn = glm::dot(d, n);
  const scene::TexCoord at = TexCoordAt(obj, h);
  if (!(nn > 0) || dn == 0) return at.uv;
  const glm::dvec3 q = o + (glm::dot(a - o, n) / dn) * d - a;
  const double u = glm::dot(glm::cross(q, e2), n) / nn, v = glm::dot(glm::cross(e1, q), n) / nn;
  const glm::dvec2 r = render::FaceUv(obj.mesh, h.face, {1 - u - v, u, v});
  return std::isfinite(r.x) && std::isfinite(r.y) ? r : at.uv;
}

// The shading normal as the rasterizer orients it: the smooth normal (the geometric one when
// zero, +z when both are), flipped when the triangle is seen from behind.
glm::dvec3 FacingNormal(const Hit& h, const glm::dvec3& view) {
  glm::dvec3 n = h.ns;
  if (glm::dot(n, n) == 0) return {0, 0, 1};
  if (glm::dot(h.ng, view) > 0) n = -n;
  return n;
}

class PathTracer {
 public:
  PathTracer(const Tracer::Impl& impl, const RaytraceOptions& opt, int channel, Counters& c)
      : impl_(impl), scene_(*impl.scene), opt_(opt), channel_(channel), counters_(c) {}

  // Radiance arriving back along the ray (o, d), d unit, from inside the media `stack`, after
  // `depth` interfaces. `known` is the ray's nearest hit when already computed (the camera
  // ray, which also enables the first-entry Fresnel). `exit_dir`, when given, receives the
  // direction of the last segment of the refracted path. `weight` is the path's weight in the
  // pixel (for split_min_weight). `log`, when given, receives what the path and its branches
  // met, `path` what it met before (o, d).
  glm::vec3 Radiance(glm::dvec3 o, glm::dvec3 d, MediumStack stack, int depth, const Hit* known,
                     glm::dvec3* exit_dir, float weight = 1, PathLog* log = nullptr,
                     PathState path = {}) const {
    glm::vec3 throughput(1), result(0);
    bool camera_hit = known != nullptr;
    glm::dvec3 glass_dir = d;  // the direction after the last glass interface
    Hit h;
    for (;;) {
      if (known) {
        h = *known;
        known = nullptr;
      } else {
        ++counters_.rays;
        impl_.Intersect(o, d, 0.0, h);
      }
      if (!stack.empty()) {
        // NOLINTNEXTLINE(bugprone-narrowing-conversions): clang-tidy 14 misreads kInf in ?:
        throughput *= impl_.absorption[stack.Top()].Transmittance(h.hit ? h.t : kInf);
      }
      if (!h.hit)
        return Finish(result, throughput, scene::EnvironmentRadiance(scene_, d), glass_dir,
                      exit_dir);
      const Object& obj = scene_.objects[h.object];
      const Glass* glass = std::get_if<Glass>(&obj.material);
      const Mirror* mirror = std::get_if<Mirror>(&obj.material);
      auto opaque = [&] {
        return render::ShadeOpaqueObject(scene_, obj, d, FacingNormal(h, d), TexCoordAt(obj, h));
      };
      if (!glass && !mirror) return Finish(result, throughput, opaque(), glass_dir, exit_dir);
      if (depth >= opt_.max_depth) {
        // Glass: the interface is not crossed. A mirror: shaded as the rasterizer shades it,
        // tint * env(reflected direction), the reflected ray not traced.
        ++counters_.depth_exceeded;
        return Finish(result, throughput, mirror ? opaque() : scene::EnvironmentRadiance(scene_, d),
                      glass_dir, exit_dir);
      }
      ++depth;

      // The geometric normal along the ray (pointing to the surface's far side).
      glm::dvec3 g = h.ng;
      if (glm::dot(g, g) == 0) g = d;
      const bool back = glm::dot(h.ng, d) > 0;  // seen from behind: the ray goes along ng
      if (!back) g = -g;
      const glm::dvec3 near_origin = h.p - h.offset * g;

      if (mirror) {
        ++path.events;
        if (log) log->Note(path);
        // Property 1, Eq. 3 about the normal facing the ray (either side reflects); the
        // geometric normal where the smooth one would send the ray through the surface.
        glm::dvec3 r = optics::Reflect(d, FacingNormal(h, d));
        if (!(glm::dot(r, g) < 0)) {
          ++counters_.shading_fallbacks;
          r = optics::Reflect(d, g);
        }
        throughput *= mirror->tint;
        d = r;  // unit up to rounding; not renormalised, so an escaping ray sees env(r) exactly
        o = near_origin;
        camera_hit = false;
        continue;
      }

      // Indices on both sides: leaving an object on the stack, or entering a new one.
      MediumStack next = stack;
      const bool leaving = stack.Contains(h.object);
      if (leaving) {
        next.Remove(h.object);
      } else {
        next.Push(h.object);
      }
      const double n1 = !stack.empty() ? Index(stack.Top()) : 1.0;
      const double n2 = !next.empty() ? Index(next.Top()) : 1.0;
      // Meeting an object from outside is an event; leaving it is not (the first interface of
      // a camera inside glass is).
      if (!leaving || camera_hit) {
        ++path.events;
        if (log) log->Note(path);
      }

      // The smooth normal oriented by the winding.
      glm::dvec3 on = back ? h.ns : -h.ns;
      if (!(glm::dot(on, d) > 0)) on = g;

      optics::Interaction<double> r = optics::Refract(d * n1, on, n1, n2);
      bool tir = r.status == optics::Status::total_internal_reflection;
      double side = tir ? -1 : 1;  // +1: the new direction crosses to the far side
      if (!(side * glm::dot(r.s, g) > 0) && on != g) {
        ++counters_.shading_fallbacks;
        on = g;
        r = optics::Refract(d * n1, on, n1, n2);
        tir = r.status == optics::Status::total_internal_reflection;
        side = tir ? -1 : 1;
      }
      if (tir) {
        ++counters_.tir;
        d = Normalized(r.s, d);
        glass_dir = d;
        o = near_origin;
        camera_hit = false;
        continue;
      }
      // Fresnel: at the first entry of the camera ray, or everywhere when splitting.
      if (glass->fresnel && (camera_hit || opt_.fresnel_split)) {
        const double f = optics::FresnelDielectric(glm::dot(on, d), n2 / n1);
        glm::dvec3 rd = Normalized(optics::Reflect(d, on), d);
        // (The geometric normal where the smooth one reflects through the surface, as for a
        // mirror: a traced reflection must leave on the near side.)
        if (!opt_.fresnel_split && !(glm::dot(rd, g) < 0)) {
          ++counters_.shading_fallbacks;
          rd = Normalized(optics::Reflect(d, g), d);
        }
        if (f > 0) {
          const glm::vec3 w = throughput * float(f);
          const float branch_weight = weight * std::max({w.r, w.g, w.b});
          if (!opt_.fresnel_split || branch_weight >= opt_.split_min_weight) {
            // Without splitting, the entry's reflection traced into the scene (as a mirror's
            // ray is), with no further splits: what the rasterizer's near-field probe
            // approximates. With splitting, a branch above the weight cut-off.
            result += w * Radiance(near_origin, rd, stack, depth, nullptr, nullptr, branch_weight,
                                   log, path);
          } else {
            ++counters_.split_cutoffs;
            result += w * scene::EnvironmentRadiance(scene_, rd);
          }
          throughput *= float(1 - f);
        }
      }
      d = Normalized(r.s, d);
      glass_dir = d;
      o = h.p + h.offset * g;
      if (!leaving || camera_hit) {
        path.Cross(h.object);
        if (log) log->Note(path);
      }
      stack = next;
      camera_hit = false;
    }
  }

 private:
  glm::vec3 Finish(const glm::vec3& result, const glm::vec3& throughput, const glm::vec3& end,
                   const glm::dvec3& d, glm::dvec3* exit_dir) const {
    if (exit_dir) *exit_dir = d;
    return result + throughput * end;
  }

  static glm::dvec3 Normalized(const glm::dvec3& v, const glm::dvec3& fallback) {
    const double l = glm::length(v);
    return l > 0 && std::isfinite(l) ? v / l : fallback;
  }

  double Index(std::int32_t object) const { return impl_.index[object][channel_]; }

  const Tracer::Impl& impl_;
  const Scene& scene_;
  const RaytraceOptions& opt_;
  int channel_;  // 0, 1, 2: R, G, B indices; 3: n_d
  Counters& counters_;
};

}  // namespace

// ---- Tracer -------------------------------------------------------------------------------------

Tracer::Tracer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Tracer::Tracer(Tracer&&) noexcept = default;
Tracer& Tracer::operator=(Tracer&&) noexcept = default;
Tracer::~Tracer() = default;

long long Tracer::triangles() const {
  return impl_->triangles;
}
long long Tracer::dropped_triangles() const {
  return impl_->dropped;
}
double Tracer::build_seconds() const {
  return impl_->build_seconds;
}

Expected<Tracer> Tracer::Create(const Scene& scene) {
  const auto t0 = std::chrono::steady_clock::now();
  if (Status st = render::CheckTriangles(scene); !st) return st.error();
  if (scene.objects.size() >= std::size_t(std::numeric_limits<std::uint32_t>::max()))
    return Error{"the scene has too many objects"};

  auto impl = std::make_unique<Impl>();
  impl->scene = &scene;
  const Expected<const EmbreeBuilder*> embree = Embree();
  if (!embree) return embree.error();
  std::vector<TriangleMesh> meshes;

  const std::size_t n_obj = scene.objects.size();
  impl->face_of_prim.resize(n_obj);
  impl->index.resize(n_obj);
  impl->absorption.resize(n_obj);
  for (std::size_t oi = 0; oi < n_obj; ++oi) {
    const Object& obj = scene.objects[oi];
    // Optical constants of glass objects.
    if (const auto* g = std::get_if<Glass>(&obj.material)) {
      const double nd = std::isfinite(g->ior) && g->ior > 0 ? double(g->ior) : 1.0;
      impl->index[oi] = {nd, nd, nd, nd};
      if (g->abbe > 0 && std::isfinite(g->abbe)) {
        const std::array<double, 3> rgb = optics::RgbIndices(nd, g->abbe);
        for (int k = 0; k < 3; ++k)
          impl->index[oi][k] = std::isfinite(rgb[k]) && rgb[k] > 0 ? rgb[k] : nd;
        impl->any_dispersion = true;
      }
      impl->absorption[oi] = scene::Absorption::Of(*g);
    } else {
      impl->index[oi] = {1, 1, 1, 1};
    }

    // Triangles: valid indices and single-precision-finite vertices only.
    const auto& m = obj.mesh;
    std::vector<std::array<float, 3>> verts(m.positions.size());
    std::vector<bool> finite(m.positions.size());
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const glm::vec3 p(m.positions[i]);
      finite[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
      verts[i] = finite[i] ? std::array<float, 3>{p.x, p.y, p.z} : std::array<float, 3>{0, 0, 0};
    }
    auto& map = impl->face_of_prim[oi];
    for (std::uint32_t f = 0; f < m.faces.size(); ++f) {
      const auto& face = m.faces[f];
      bool ok = true;
      for (int k = 0; k < 3; ++k) ok = ok && face[k] < m.positions.size() && finite[face[k]];
      if (ok) {
        map.push_back(f);
      } else {
        ++impl->dropped;
      }
    }
    if (map.empty()) continue;
    TriangleMesh& mesh = meshes.emplace_back();
    mesh.id = std::uint32_t(oi);
    mesh.vertices = std::move(verts);
    mesh.triangles.resize(map.size());
    for (std::size_t i = 0; i < map.size(); ++i)
      for (int k = 0; k < 3; ++k) mesh.triangles[i][k] = m.faces[map[i]][k];
    impl->triangles += (long long)map.size();
  }
  Expected<std::unique_ptr<TriangleScene>> bvh = (*embree)->Build(meshes);
  if (!bvh) return bvh.error();
  impl->bvh = std::move(*bvh);
  impl->build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return Tracer(std::move(impl));
}

Expected<render::Frame> Tracer::Render(const render::RenderSettings& settings,
                                       const RaytraceOptions& options, render::RenderStats* stats,
                                       RaytraceStats* trace_stats) const {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  const Scene& scene = *impl_->scene;
  const Expected<render::View> checked = render::CheckSettings(scene, settings);
  if (!checked) return checked.error();
  for (std::size_t o = 0; o < scene.objects.size(); ++o)
    if (settings.Hidden(o))
      return Error{"object \"" + scene.objects[o].name +
                   "\": the reference renders every object (hidden objects are the rasterizer's)"};
  if (options.max_depth < 1 || options.max_depth > kMaxDepthLimit)
    return Error{"max_depth: must lie in 1.." + std::to_string(kMaxDepthLimit)};
  if (!(options.split_min_weight >= 0)) return Error{"split_min_weight: must be >= 0"};
  const CameraFrame& cam = checked->camera;
  const render::Region& region = checked->region;

  // The rasterizer's channels; the lens channels stay zero (no lens here).
  render::Frame frame = render::MakeFrame(*checked, settings);
  const std::size_t npix = std::size_t(region.width()) * region.height();
  RaytraceStats records;  // into trace_stats, when given
  if (trace_stats) AssignPixelRecords(records, npix);

  const bool dispersive = options.dispersion && impl_->any_dispersion;
  const render::TileGrid grid(region, settings.tile);
  std::atomic<long long> rays{0}, tir{0}, depth_exceeded{0}, fallbacks{0}, cutoffs{0},
      glass_samples{0};
  const int spp = settings.spp;
  const double spacing = render::SampleSpacing(spp);  // as the rasterizer's footprints

  const int threads = render::RunTiles(settings, grid, nullptr, [&](int, const render::Region& b) {
    Counters counters;
    const PathTracer paths[4] = {{*impl_, options, 0, counters},
                                 {*impl_, options, 1, counters},
                                 {*impl_, options, 2, counters},
                                 {*impl_, options, 3, counters}};
    for (int py = b.y0; py < b.y1; ++py)
      for (int px = b.x0; px < b.x1; ++px) {
        render::PixelAccumulator pixel;
        glm::dvec3 exit_sum(0);
        const std::size_t pi = render::PixelIndex(region, px, py);
        double nearest_glass = std::numeric_limits<double>::infinity();  // to the centre, px^2
        PathLog pixel_log;  // the most over the pixel's samples
        for (int s = 0; s < spp; ++s) {
          const render::CameraSample cs = render::SampleAt(px, py, s, spp);
          const glm::dvec3 view = render::ViewRay(cam, cs.x, cs.y);
          // Surfaces nearer than `near` along the view axis are clipped by the rasterizer.
          const double tnear = cam.near / glm::dot(view, cam.forward);
          Hit h;
          ++counters.rays;
          if (!impl_->Intersect(cam.position, view, tnear, h)) {
            pixel.AddBackground(scene, view);
            continue;
          }
          const Object& obj = scene.objects[h.object];
          const bool glass = std::holds_alternative<Glass>(obj.material);
          const bool mirror = std::holds_alternative<Mirror>(obj.material);
          scene::TexCoord tc;
          if (!glass || settings.aov_uv) tc = TexCoordAt(obj, h);
          // The uv AOV: every sample on a mesh with texture coordinates, glass too.
          if (settings.aov_uv && obj.mesh.has_uvs()) pixel.AddUv(tc.uv);
          // Glass and mirrors are traced from the camera (per channel with dispersion).
          auto trace = [&](const MediumStack& start, glm::dvec3* exit) {
            PathLog* log = trace_stats ? &pixel_log : nullptr;
            if (!dispersive)
              return paths[3].Radiance(cam.position, view, start, 0, &h, exit, 1, log);
            glm::vec3 rgb;
            for (int k = 0; k < 3; ++k)
              rgb[k] = paths[k].Radiance(cam.position, view, start, 0, &h, k == 1 ? exit : nullptr,
                                         1, log)[k];
            return rgb;
          };
          glm::vec3 c;
          if (glass) {
            ++counters.glass_samples;
            glm::dvec3 exit(0);
            // A glass surface seen from behind first: the camera is inside that object.
            MediumStack start;
            if (glm::dot(h.ng, view) > 0) start.Push(h.object);
            c = trace(start, &exit);
            exit_sum += exit;
            const double d2 =
                (cs.x - px - 0.5) * (cs.x - px - 0.5) + (cs.y - py - 0.5) * (cs.y - py - 0.5);
            if (trace_stats && d2 < nearest_glass) {
              nearest_glass = d2;
              records.first_glass_hit[pi] = glm::vec3(h.p);
              records.first_glass_object[pi] = int(h.object);
            }
          } else if (mirror) {
            c = trace({}, nullptr);
          } else {
            // The footprint from ray differentials: the rays through the sample moved by a
            // small step along x and y, met with the face's plane, scaled to the sample
            // spacing as the rasterizer's exact derivatives are.
            if (scene::TextureOf(obj.material) && obj.mesh.has_uvs()) {
              constexpr double kStep = 1.0 / 1024;
              const double scale = spacing / kStep;
              tc.duv_dx =
                  (PlaneTexCoord(obj, h, cam.position, cam.RayDirection(cs.x + kStep, cs.y)) -
                   tc.uv) *
                  scale;
              tc.duv_dy =
                  (PlaneTexCoord(obj, h, cam.position, cam.RayDirection(cs.x, cs.y + kStep)) -
                   tc.uv) *
                  scale;
            }
            c = render::ShadeOpaqueObject(scene, obj, view, FacingNormal(h, view), tc);
          }
          pixel.AddSurface({c, glm::vec3(FacingNormal(h, view)),
                            float(glm::dot(h.p - cam.position, cam.forward)), h.object});
        }
        pixel.Store(settings, frame, px, py);
        if (trace_stats) StorePixelRecord(records, pi, exit_sum, pixel_log);
      }
    rays += counters.rays;
    tir += counters.tir;
    depth_exceeded += counters.depth_exceeded;
    fallbacks += counters.shading_fallbacks;
    cutoffs += counters.split_cutoffs;
    glass_samples += counters.glass_samples;
  });

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) {
    *stats = {};
    stats->seconds = seconds;
    stats->cpu_seconds = ProcessCpuSeconds() - cpu0;
    stats->triangles = impl_->triangles;
    stats->threads = threads;
    stats->tiles = grid.count();
    stats->glass_samples = glass_samples;
  }
  if (trace_stats) {
    records.seconds = seconds;
    records.build_seconds = impl_->build_seconds;
    records.rays = rays;
    records.tir = tir;
    records.depth_exceeded = depth_exceeded;
    records.shading_fallbacks = fallbacks;
    records.split_cutoffs = cutoffs;
    records.glass_samples = glass_samples;
    *trace_stats = std::move(records);
  }
  return frame;
}

Expected<render::Frame> RenderRaytrace(const Scene& scene, const render::RenderSettings& settings,
                                       const RaytraceOptions& options, render::RenderStats* stats,
                                       RaytraceStats* trace_stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  Expected<Tracer> tracer = Tracer::Create(scene);
  if (!tracer) return tracer.error();
  Expected<render::Frame> frame = tracer->Render(settings, options, stats, trace_stats);
  if (frame && stats) {
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->cpu_seconds = ProcessCpuSeconds() - cpu0;
  }
  return frame;
}

}  // namespace lensmap::reference
