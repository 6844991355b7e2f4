#include "builder/builder.h"

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include <cmath>

#include "core/phase_times.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "mesh/normals.h"

namespace lensmap::builder {
namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

// Reads a texture image (TextureSource's rules); `*failed` receives the Part at fault.
Expected<std::shared_ptr<const scene::Texture>> LoadTexture(const TextureSource& t, Part* failed) {
  *failed = Part::texture;
  // The size first: the limit holds before the pixels are allocated.
  if (Status st = CheckImageSize(t.file.string(), "texture", scene::Texture::kMaxSide); !st)
    return st.error();
  const bool named = t.colorspace != "auto";
  io::ReadOptions ro;
  ro.decode_srgb = !named;
  PhaseTimer read("texture_read");
  auto img = io::ReadImage(t.file.string(), ro);
  if (!img) return img.error();
  read.Stop();
  if (named && t.colorspace != "linear" && t.colorspace != "scene_linear") {
    const PhaseTimer convert("texture_colour");
    if (Status s = io::ConvertColor(*img, t.colorspace, "linear"); !s) {
      *failed = Part::texture_colorspace;
      return s.error();
    }
  }
  const PhaseTimer mip("texture_mip");
  auto tex =
      scene::Texture::Make(img->width, img->height, img->channels, img->pixels, img->alpha_channel);
  if (!tex) return Error{t.file.string() + ": " + tex.error().message};
  return tex;
}

// The object's lens given in its own space, carried into world space.
Status LensToWorld(scene::ObjectLens& ol, const glm::dmat4& transform) {
  const glm::dmat3 l(transform);
  const double sx = glm::length(l[0]), sy = glm::length(l[1]), sz = glm::length(l[2]);
  if (std::abs(sx - sy) > 1e-9 * sx || std::abs(sx - sz) > 1e-9 * sx)
    return Error{"a lens given in the scene needs a uniform scale on its object"};
  ol.axis = glm::normalize(l * ol.axis);
  ol.vertex = glm::dvec3(transform * glm::dvec4(ol.vertex, 1));
  ol.rho1 /= sx;
  ol.rho2 /= sx;
  ol.d *= sx;
  return OkStatus();
}

}  // namespace

long long PrimitiveTriangles(const Primitive& primitive) {
  return std::visit(Overloaded{
                        [](const SphereSpec& s) { return 20ll << (2 * s.subdivisions); },
                        [](const UvSphereSpec& s) { return 2ll * s.segments * s.rings; },
                        [](const EllipsoidSpec& s) { return 20ll << (2 * s.subdivisions); },
                        [](const TorusSpec& s) { return 2ll * s.segments * s.rings; },
                        [](const BoxSpec&) { return 12ll; },
                        [](const PlateSpec&) { return 12ll; },
                        [](const mesh::LensShape& s) { return 4ll * s.segments * (s.rings + 1); },
                        [](const RevolutionSpec& s) {
                          return 2ll * s.segments * (long long)(s.profile.size() + 1);
                        },
                        [](const mesh::WineGlassShape& s) {
                          return 2ll * s.segments * (4ll * s.arc_points + 16);
                        },
                    },
                    primitive);
}

bool PrimitiveIsSolid(const Primitive& primitive) {
  if (const auto* r = std::get_if<RevolutionSpec>(&primitive))
    return r->profile.size() >= 2 && r->profile.front().x == 0 && r->profile.back().x == 0;
  return true;
}

Expected<mesh::TriangleMesh> BuildPrimitive(const Primitive& primitive, mesh::Curvatures* k) {
  return std::visit(
      Overloaded{
          [k](const SphereSpec& s) { return mesh::Sphere(s.radius, s.subdivisions, k); },
          [k](const UvSphereSpec& s) { return mesh::UvSphere(s.radius, s.segments, s.rings, k); },
          [k](const EllipsoidSpec& s) { return mesh::Ellipsoid(s.radii, s.subdivisions, k); },
          [k](const TorusSpec& s) { return mesh::Torus(s.major, s.minor, s.segments, s.rings, k); },
          [k](const BoxSpec& s) { return mesh::Box(s.size, k); },
          [k](const PlateSpec& s) { return mesh::Plate(s.width, s.height, s.thickness, k); },
          [k](const mesh::LensShape& s) { return mesh::SphericalLens(s, k); },
          [k](const RevolutionSpec& s) {
            return mesh::Revolution(s.profile, s.segments, s.crease_degrees, k);
          },
          [k](const mesh::WineGlassShape& s) { return mesh::WineGlass(s, k); },
      },
      primitive);
}

glm::dmat4 ComposeTransform(const glm::dvec3& translate, const glm::dmat3& rotate,
                            const glm::dvec3& scale) {
  glm::dmat4 m(1.0);
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) m[c][row] = rotate[c][row] * scale[c];
  m[3] = glm::dvec4(translate, 1);
  return m;
}

void TransformMesh(mesh::TriangleMesh& m, const glm::dmat4& t) {
  const glm::dmat3 l(t);
  const glm::dmat3 nm = glm::transpose(glm::inverse(l));
  for (auto& p : m.positions) p = glm::dvec3(t * glm::dvec4(p, 1));
  for (auto& n : m.normals) {
    n = nm * n;
    const double len = glm::length(n);
    if (len > 0) n /= len;
  }
  // The file's normals keep their lengths, so a non-unit one stays detectably non-unit.
  for (auto& n : m.file_normals) {
    const double given = glm::length(n);
    const glm::dvec3 mapped = nm * n;
    const double len = glm::length(mapped);
    if (len > 0) n = mapped * (given / len);
  }
  if (glm::determinant(l) < 0) {
    for (auto& f : m.faces) std::swap(f[1], f[2]);
    for (auto& f : m.uv_faces) std::swap(f[1], f[2]);
    for (auto& f : m.file_normal_faces) std::swap(f[1], f[2]);
  }
}

bool TransformCurvature(mesh::Curvatures& curvature, const glm::dmat4& t) {
  const glm::dmat3 l(t);
  // L^T L = s^2 I, to rounding.
  const glm::dmat3 gram = glm::transpose(l) * l;
  const double s2 = (gram[0][0] + gram[1][1] + gram[2][2]) / 3;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::abs(gram[c][r] - (c == r ? s2 : 0.0)) > 1e-9 * s2) return false;
  const double s = std::sqrt(s2);
  const glm::dmat3 q = l / s;
  for (mesh::PrincipalCurvature& k : curvature) {
    k.k1 /= s;
    k.k2 /= s;
    k.d1 = glm::normalize(q * k.d1);
  }
  return true;
}

Status CheckImageSize(const std::string& file, const char* noun, int max_side) {
  auto size = io::ProbeImage(file);
  if (!size) return size.error();
  const bool side_ok = max_side <= 0 || (size->width <= max_side && size->height <= max_side);
  if (side_ok && (long long)size->width * size->height <= kMaxImageTexels) return OkStatus();
  std::string msg = file + ": the " + noun + " is " + std::to_string(size->width) + "x" +
                    std::to_string(size->height) + ", over the limit of " +
                    std::to_string(kMaxImageTexels) + " texels";
  if (max_side > 0) msg += " (" + std::to_string(max_side) + " a side)";
  return Error{msg};
}

Status SceneBuilder::SetCamera(const scene::Camera& camera) {
  if (auto f = scene::MakeCameraFrame(camera); !f) return f.error();
  scene_.camera = camera;
  return OkStatus();
}

Status SceneBuilder::SetEnvironment(const EnvironmentSource& e, Part* failed) {
  Part scratch;
  Part& part = failed ? *failed : scratch;
  part = Part::environment;
  // The size first (the first face of a six-file cube): the limit holds before the pixels are
  // allocated.
  const std::string image = e.image.string();
  const std::string first = envmap::HasFacePattern(image) ? envmap::FacePath(image, 0) : image;
  PhaseTimer read("environment_read");
  if (Status st = CheckImageSize(first, "image"); !st) return st;
  // (A layout that cannot be detected is given in the scene's "layout" or render's option.)
  auto env = envmap::ReadEnvironment(image, e.layout, {}, "--environment-layout");
  if (!env) return env.error();
  read.Stop();
  for (int f = 0; f < 6; ++f)
    if (f == 0 || first != image) inputs_.push_back(envmap::FacePath(image, f));
  std::variant<envmap::LatLongMap, envmap::CubeMap> map;
  if (envmap::IsCubeLayout(env->layout))
    map = std::move(env->cube);
  else
    map = std::move(env->latlong);
  if (e.colorspace != "scene_linear" && e.colorspace != "linear") {
    const PhaseTimer timer("environment_colour");
    // Convert every stored texel from the named colour space to scene-linear.
    auto convert = [&](std::vector<float>& px, int channels) -> Status {
      io::Image img;
      img.width = int(px.size() / channels);
      img.height = 1;
      img.channels = channels;
      img.pixels = std::move(px);
      img.channel_names = env->info.channel_names;
      img.alpha_channel = env->info.alpha_channel;
      Status s = io::ConvertColor(img, e.colorspace, "linear");
      px = std::move(img.pixels);
      return s;
    };
    Status s = OkStatus();
    if (auto* ll = std::get_if<envmap::LatLongMap>(&map)) {
      s = convert(ll->pixels, ll->channels);
    } else {
      auto& cube = std::get<envmap::CubeMap>(map);
      for (auto& f : cube.faces)
        if (s) s = convert(f, cube.channels);
    }
    if (!s) {
      part = Part::environment_colorspace;
      return s;
    }
  }
  const PhaseTimer irradiance("environment_irradiance");
  auto made = scene::MakeEnvironment(std::move(map), e.rotation, e.intensity, e.convention);
  if (!made) return made.error();
  scene_.environment = *made;
  return OkStatus();
}

Expected<std::size_t> SceneBuilder::AddObject(const ObjectSource& source, Part* failed) {
  Part scratch;
  Part& part = failed ? *failed : scratch;
  part = Part::mesh;
  const std::size_t index = scene_.objects.size();
  PhaseTimer meshes("meshes");
  mesh::TriangleMesh m;
  // Glass with lens = local takes a primitive's curvature in closed form (Prepare).
  const auto* glass = std::get_if<scene::Glass>(&source.material);
  const bool local = glass && glass->lens == scene::LensSource::local;
  mesh::Curvatures analytic;
  bool solid = false;  // known only for primitives
  if (const auto* file = std::get_if<MeshFile>(&source.mesh)) {
    // A file named by several objects is read once.
    std::error_code ec;  // (a path that cannot be resolved is its own key)
    const std::filesystem::path canonical = std::filesystem::weakly_canonical(file->path, ec);
    const std::string key = (ec ? file->path : canonical).string();
    auto it = mesh_files_.find(key);
    if (it == mesh_files_.end()) {
      mesh::MeshReport report;
      auto read = mesh::ReadMesh(file->path, {}, &report);
      if (!read) return read.error();
      for (const std::string& w : report.warnings) warnings_.push_back({index, Part::mesh, w});
      it = mesh_files_.emplace(key, std::move(*read)).first;
      inputs_.push_back(file->path);
    }
    m = it->second;
  } else if (const auto* data = std::get_if<MeshData>(&source.mesh)) {
    if (!data->mesh) return Error{"the object has no mesh"};
    m = *data->mesh;
  } else {
    auto built = BuildPrimitive(std::get<Primitive>(source.mesh), local ? &analytic : nullptr);
    if (!built) return built.error();
    m = std::move(*built);
    solid = PrimitiveIsSolid(std::get<Primitive>(source.mesh));
  }
  if (m.normals.size() != m.positions.size()) mesh::ComputeVertexNormals(m);
  if (triangles_ + (long long)m.faces.size() > limits_.max_triangles)
    return Error{"the scene has more than " + std::to_string(limits_.max_triangles) + " triangles"};
  part = Part::transform;
  const double det = glm::determinant(glm::dmat3(source.transform));
  if (!std::isfinite(det) || det == 0) return Error{"the transform is singular or not finite"};
  TransformMesh(m, source.transform);
  if (analytic.size() != m.positions.size() || !TransformCurvature(analytic, source.transform))
    analytic.clear();

  scene::Object obj = scene::MakeObject(source.name, std::move(m), source.material);
  obj.analytic_principal.reserve(analytic.size());
  for (const mesh::PrincipalCurvature& k : analytic)
    obj.analytic_principal.push_back({float(k.k1), float(k.k2), glm::vec3(k.d1)});
  obj.near_field = source.near_field;
  obj.solid = solid;
  meshes.Stop();
  if (source.texture) {
    part = Part::texture;
    const TextureSource& t = *source.texture;
    if (!obj.mesh.has_uvs())
      return Error{
          "the object's mesh has no texture coordinates (a file without them: add "
          "UVs, or drop the texture)"};
    // Loaded once per file and colour space.
    std::error_code ec;
    const std::filesystem::path canonical = std::filesystem::weakly_canonical(t.file, ec);
    const auto key = std::make_pair((ec ? t.file : canonical).string(), t.colorspace);
    auto it = textures_.find(key);
    if (it == textures_.end()) {
      auto tex = LoadTexture(t, &part);
      if (!tex) return tex.error();
      it = textures_.emplace(key, *tex).first;
      inputs_.push_back(t.file);
    }
    if (auto* d = std::get_if<scene::Diffuse>(&obj.material)) d->texture.texture = it->second;
    if (auto* e = std::get_if<scene::Emissive>(&obj.material)) e->texture.texture = it->second;
  }
  if (auto* g = std::get_if<scene::Glass>(&obj.material); g && g->lens == scene::LensSource::user) {
    part = Part::material;
    if (Status st = LensToWorld(g->object_lens, source.transform); !st) return st.error();
  }
  triangles_ += (long long)obj.mesh.faces.size();
  scene_.objects.push_back(std::move(obj));
  return index;
}

scene::Scene SceneBuilder::Take() {
  scene::Scene s = std::move(scene_);
  scene_ = {};
  triangles_ = 0;
  warnings_.clear();
  return s;
}

}  // namespace lensmap::builder
