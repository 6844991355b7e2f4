#include "scenefile/scene_file.h"

#include <nlohmann/json.hpp>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "core/files.h"
#include "core/json_locate.h"
#include "core/json_read.h"
#include "envmap/layout.h"
#include "envmap/transform.h"
#include "fit/curvature.h"
#include "fit/lens_fit.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "mesh/normals.h"
#include "mesh/primitives.h"

namespace lensmap::scenefile {
namespace {

using nlohmann::json;

// Thrown inside the parser only; LoadScene turns it into an Error.
struct ParseFailure {
  std::vector<JsonStep> path;
  std::string message;
};

// A view of one JSON value with its path, for located messages.
class Node {
 public:
  Node(const json& j, std::vector<JsonStep> path) : j_(j), path_(std::move(path)) {}

  const json& raw() const { return j_; }
  const std::vector<JsonStep>& path() const { return path_; }
  [[noreturn]] void Fail(const std::string& message) const { throw ParseFailure{path_, message}; }

  Node Child(const std::string& key) const {
    if (!Has(key)) Fail("missing \"" + key + "\"");
    auto p = path_;
    p.emplace_back(key);
    return Node(j_.at(key), std::move(p));
  }
  Node Element(std::size_t i) const {
    auto p = path_;
    p.emplace_back(i);
    return Node(j_.at(i), std::move(p));
  }
  bool Has(const std::string& key) const { return j_.is_object() && j_.contains(key); }

  // An object whose keys are all in `allowed`.
  const Node& Object(std::initializer_list<const char*> allowed) const {
    if (!j_.is_object()) Fail("expected an object, got " + std::string(j_.type_name()));
    for (const auto& [key, value] : j_.items()) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string names;
        for (const char* a : allowed) names += std::string(names.empty() ? "" : ", ") + a;
        auto p = path_;
        p.emplace_back(key);
        throw ParseFailure{p, "unknown field \"" + key + "\" (expected one of: " + names + ")"};
      }
    }
    return *this;
  }

  double Number() const {
    if (!j_.is_number()) Fail("expected a number, got " + std::string(j_.type_name()));
    const double v = j_.get<double>();
    if (!std::isfinite(v)) Fail("expected a finite number");
    return v;
  }
  double Number(double lo, double hi, bool lo_open = false) const {
    const double v = Number();
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream s;
      s << "expected a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "], got "
        << v;
      Fail(s.str());
    }
    return v;
  }
  int Integer(long long lo, long long hi) const {
    if (!j_.is_number_integer() && !(j_.is_number() && std::floor(j_.get<double>()) == j_.get<double>()))
      Fail("expected a whole number, got " + j_.dump());
    const double v = j_.get<double>();
    if (v < double(lo) || v > double(hi))
      Fail("expected a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got " + j_.dump());
    return int(v);
  }
  std::string String() const {
    if (!j_.is_string()) Fail("expected a string, got " + std::string(j_.type_name()));
    return j_.get<std::string>();
  }
  bool Bool() const {
    if (!j_.is_boolean()) Fail("expected true or false");
    return j_.get<bool>();
  }
  std::vector<double> Numbers(std::size_t n) const {
    if (!j_.is_array() || j_.size() != n)
      Fail("expected an array of " + std::to_string(n) + " numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n; ++i) v.push_back(Element(i).Number());
    return v;
  }
  glm::dvec3 Vec3() const {
    const auto v = Numbers(3);
    return {v[0], v[1], v[2]};
  }
  // A file name, resolved against `base`. A NUL (\u0000) would cut the name short.
  std::filesystem::path File(const std::filesystem::path& base) const {
    const std::string name = String();
    if (name.find('\0') != std::string::npos)
      Fail("a file name must not hold a NUL character (\\u0000)");
    return base / name;
  }
  // The same, for a file that is read: it must exist and be a file (core/files.h).
  std::filesystem::path InputFile(const std::filesystem::path& base, const char* what) const {
    std::filesystem::path file = File(base);
    if (Status st = CheckInputFile(file, what); !st) Fail(st.error().message);
    return file;
  }

 private:
  const json& j_;
  std::vector<JsonStep> path_;
};

double Opt(const Node& n, const char* key, double def, double lo, double hi, bool lo_open = false) {
  return n.Has(key) ? n.Child(key).Number(lo, hi, lo_open) : def;
}
int OptInt(const Node& n, const char* key, int def, long long lo, long long hi) {
  return n.Has(key) ? n.Child(key).Integer(lo, hi) : def;
}
glm::vec3 OptColor(const Node& n, const char* key, glm::vec3 def) {
  if (!n.Has(key)) return def;
  const Node c = n.Child(key);
  const auto v = c.Numbers(3);
  for (double x : v)
    if (x < 0) c.Fail("colour components must be >= 0");
  return glm::vec3(float(v[0]), float(v[1]), float(v[2]));
}

// A rotation [x, y, z, degrees].
glm::dmat3 Rotation(const Node& n) {
  const auto v = n.Numbers(4);
  auto m = envmap::RotationMatrix({v[0], v[1], v[2]}, v[3]);
  if (!m) n.Fail("the rotation axis must not be zero");
  return *m;
}

// ---- Meshes -----------------------------------------------------------------------------------

struct MeshSpec {
  std::function<Expected<mesh::TriangleMesh>()> build;
  long long triangles = 0;  // estimate, for the limit; 0 for files (checked by the reader)
  std::filesystem::path file;
  std::vector<JsonStep> path;
};

MeshSpec ParseMesh(const Node& n, const std::filesystem::path& base) {
  n.Object({"sphere", "uv_sphere", "ellipsoid", "torus", "box", "plate", "lens", "revolution",
            "wine_glass", "file"});
  if (n.raw().size() != 1)
    n.Fail("expected exactly one mesh kind (sphere, uv_sphere, ellipsoid, torus, box, plate, "
           "lens, revolution, wine_glass or file)");
  const std::string kind = n.raw().begin().key();
  const Node p = n.Child(kind);
  MeshSpec s;
  s.path = p.path();
  if (kind == "file") {
    const Node& f = p.raw().is_string() ? p : p.Object({"path"}).Child("path");
    s.file = f.InputFile(base, "mesh file");
    const auto file = s.file;
    s.build = [file]() { return mesh::ReadMesh(file); };
    return s;
  }
  if (kind == "sphere") {
    p.Object({"radius", "subdivisions"});
    const double r = Opt(p, "radius", 1, 0, 1e12, true);
    const int sub = OptInt(p, "subdivisions", 5, 0, 10);
    s.triangles = 20ll << (2 * sub);
    s.build = [=] { return mesh::Sphere(r, sub); };
  } else if (kind == "uv_sphere") {
    p.Object({"radius", "segments", "rings"});
    const double r = Opt(p, "radius", 1, 0, 1e12, true);
    const int seg = OptInt(p, "segments", 64, 3, 100000), rings = OptInt(p, "rings", 32, 2, 100000);
    s.triangles = 2ll * seg * rings;
    s.build = [=] { return mesh::UvSphere(r, seg, rings); };
  } else if (kind == "ellipsoid") {
    p.Object({"radii", "subdivisions"});
    const glm::dvec3 radii = p.Has("radii") ? p.Child("radii").Vec3() : glm::dvec3(1);
    const int sub = OptInt(p, "subdivisions", 5, 0, 10);
    s.triangles = 20ll << (2 * sub);
    s.build = [=] { return mesh::Ellipsoid(radii, sub); };
  } else if (kind == "torus") {
    p.Object({"major", "minor", "segments", "rings"});
    const double major = Opt(p, "major", 1, 0, 1e12, true), minor = Opt(p, "minor", 0.3, 0, 1e12, true);
    const int seg = OptInt(p, "segments", 96, 3, 100000), rings = OptInt(p, "rings", 48, 3, 100000);
    s.triangles = 2ll * seg * rings;
    s.build = [=] { return mesh::Torus(major, minor, seg, rings); };
  } else if (kind == "box") {
    p.Object({"size"});
    const glm::dvec3 size = p.Has("size") ? p.Child("size").Vec3() : glm::dvec3(1);
    s.triangles = 12;
    s.build = [=] { return mesh::Box(size); };
  } else if (kind == "plate") {
    p.Object({"width", "height", "thickness"});
    const double w = Opt(p, "width", 1, 0, 1e12, true), h = Opt(p, "height", 1, 0, 1e12, true),
                 t = Opt(p, "thickness", 0.1, 0, 1e12, true);
    s.triangles = 12;
    s.build = [=] { return mesh::Plate(w, h, t); };
  } else if (kind == "lens") {
    p.Object({"rho1", "rho2", "thickness", "diameter", "segments", "rings"});
    mesh::LensShape shape;
    shape.rho1 = Opt(p, "rho1", 0.5, -1e12, 1e12);
    shape.rho2 = Opt(p, "rho2", -0.5, -1e12, 1e12);
    shape.thickness = Opt(p, "thickness", 0.5, 0, 1e12, true);
    shape.diameter = Opt(p, "diameter", 1.5, 0, 1e12, true);
    shape.segments = OptInt(p, "segments", 96, 3, 100000);
    shape.rings = OptInt(p, "rings", 24, 1, 100000);
    if (auto e = mesh::LensEdgeThickness(shape); !e) p.Fail(e.error().message);
    s.triangles = 4ll * shape.segments * (shape.rings + 1);
    s.build = [=] { return mesh::SphericalLens(shape); };
  } else if (kind == "revolution") {
    p.Object({"profile", "segments", "crease_degrees"});
    if (!p.Has("profile")) p.Fail("missing \"profile\": an array of [r, z] points");
    const Node prof = p.Child("profile");
    if (!prof.raw().is_array()) prof.Fail("expected an array of [r, z] points");
    std::vector<glm::dvec2> pts;
    for (std::size_t i = 0; i < prof.raw().size(); ++i) {
      const auto v = prof.Element(i).Numbers(2);
      pts.emplace_back(v[0], v[1]);
    }
    const int seg = OptInt(p, "segments", 96, 3, 100000);
    const double crease = Opt(p, "crease_degrees", 30, 0, 180);
    if (auto m = mesh::Revolution(pts, 3, crease); !m) p.Fail(m.error().message);
    s.triangles = 2ll * seg * (long long)(pts.size() + 1);
    s.build = [=] { return mesh::Revolution(pts, seg, crease); };
  } else {  // wine_glass
    p.Object({"bowl_radius", "wall", "lip_degrees", "stem_radius", "stem_height", "foot_radius",
              "foot_thickness", "segments", "arc_points"});
    mesh::WineGlassShape g;
    g.bowl_radius = Opt(p, "bowl_radius", g.bowl_radius, 0, 1e12, true);
    g.wall = Opt(p, "wall", g.wall, 0, 1e12, true);
    g.lip_degrees = Opt(p, "lip_degrees", g.lip_degrees, 0, 80);
    g.stem_radius = Opt(p, "stem_radius", g.stem_radius, 0, 1e12, true);
    g.stem_height = Opt(p, "stem_height", g.stem_height, 0, 1e12, true);
    g.foot_radius = Opt(p, "foot_radius", g.foot_radius, 0, 1e12, true);
    g.foot_thickness = Opt(p, "foot_thickness", g.foot_thickness, 0, 1e12, true);
    g.segments = OptInt(p, "segments", g.segments, 3, 100000);
    g.arc_points = OptInt(p, "arc_points", g.arc_points, 2, 100000);
    if (auto prof = mesh::WineGlassProfile(g); !prof) p.Fail(prof.error().message);
    s.triangles = 2ll * g.segments * (4ll * g.arc_points + 16);
    s.build = [=] { return mesh::WineGlass(g); };
  }
  return s;
}

// ---- Objects ----------------------------------------------------------------------------------

// A texture image a material names; loaded once per (file, colour space).
struct TextureSpec {
  std::filesystem::path file;
  std::string colorspace = "auto";
  std::vector<JsonStep> path;             // of the "texture" value
  std::vector<JsonStep> colorspace_path;  // of its "colorspace", when given
};

struct ObjectSpec {
  std::string name;
  MeshSpec mesh;
  glm::dmat4 transform{1.0};
  scene::Material material;
  std::vector<JsonStep> material_path;
  std::optional<TextureSpec> texture;
};

glm::dmat4 ParseTransform(const Node& n) {
  n.Object({"translate", "rotate", "scale"});
  glm::dvec3 t(0), s(1);
  glm::dmat3 r(1.0);
  if (n.Has("translate")) t = n.Child("translate").Vec3();
  if (n.Has("rotate")) r = Rotation(n.Child("rotate"));
  if (n.Has("scale")) {
    const Node sc = n.Child("scale");
    s = sc.raw().is_number() ? glm::dvec3(sc.Number()) : sc.Vec3();
    if (s.x == 0 || s.y == 0 || s.z == 0) sc.Fail("scale factors must not be zero");
  }
  glm::dmat4 m(1.0);
  // translate * rotate * scale
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) m[c][row] = r[c][row] * s[c];
  m[3] = glm::dvec4(t, 1);
  return m;
}

scene::RenderModel ParseModel(const Node& n) {
  auto m = scene::ParseModelName(n.String());
  if (!m) n.Fail(m.error().message);
  return *m;
}

// A material's "texture": a file name, or {"image", "colorspace", "wrap", "filter",
// "max_anisotropy", "scale", "offset"}.
TextureSpec ParseTexture(const Node& n, const std::filesystem::path& base,
                         scene::TextureSampler& sampler) {
  TextureSpec t;
  t.path = n.path();
  const Node* image = &n;
  std::optional<Node> image_node;
  if (!n.raw().is_string()) {
    if (!n.raw().is_object())
      n.Fail("expected an image file name or an object {\"image\": ...}, got " +
             std::string(n.raw().type_name()));
    n.Object({"image", "colorspace", "wrap", "filter", "max_anisotropy", "scale", "offset"});
    if (!n.Has("image")) n.Fail("missing \"image\"");
    image_node.emplace(n.Child("image"));
    image = &*image_node;
    if (n.Has("colorspace")) {
      const Node cs = n.Child("colorspace");
      t.colorspace = cs.String();
      t.colorspace_path = cs.path();
    }
    if (n.Has("wrap")) {
      const Node w = n.Child("wrap");
      auto parse = [](const Node& e) {
        auto m = scene::ParseTextureWrap(e.String());
        if (!m) e.Fail(m.error().message);
        return *m;
      };
      if (w.raw().is_array()) {
        if (w.raw().size() != 2) w.Fail("expected a wrap mode or an array of two (u, v)");
        sampler.wrap_u = parse(w.Element(0));
        sampler.wrap_v = parse(w.Element(1));
      } else {
        sampler.wrap_u = sampler.wrap_v = parse(w);
      }
    }
    if (n.Has("filter")) {
      const Node f = n.Child("filter");
      auto m = scene::ParseTextureFilter(f.String());
      if (!m) f.Fail(m.error().message);
      sampler.filter = *m;
    }
    sampler.max_anisotropy = OptInt(n, "max_anisotropy", sampler.max_anisotropy, 1, 64);
    if (n.Has("scale")) {
      const Node sc = n.Child("scale");
      const auto v = sc.Numbers(2);
      if (v[0] == 0 || v[1] == 0) sc.Fail("scale factors must not be zero");
      sampler.scale = {v[0], v[1]};
    }
    if (n.Has("offset")) {
      const auto v = n.Child("offset").Numbers(2);
      sampler.offset = {v[0], v[1]};
    }
  }
  t.file = image->InputFile(base, "texture image");
  return t;
}

scene::Material ParseMaterial(const Node& n, const std::filesystem::path& base,
                               std::optional<TextureSpec>& texture) {
  n.Object({"diffuse", "mirror", "emissive", "glass"});
  if (n.raw().size() != 1)
    n.Fail("expected exactly one material kind (diffuse, mirror, emissive, glass)");
  const std::string kind = n.raw().begin().key();
  const Node p = n.Child(kind);
  if (kind == "diffuse") {
    p.Object({"color", "texture"});
    scene::Diffuse d;
    d.color = OptColor(p, "color", glm::vec3(0.8f));
    if (p.Has("texture")) texture = ParseTexture(p.Child("texture"), base, d.texture.sampler);
    return d;
  }
  if (kind == "mirror") {
    p.Object({"tint"});
    scene::Mirror m;
    m.tint = OptColor(p, "tint", glm::vec3(1.0f));
    return m;
  }
  if (kind == "emissive") {
    p.Object({"color", "strength", "texture"});
    scene::Emissive e;
    e.color = OptColor(p, "color", glm::vec3(1.0f));
    e.strength = float(Opt(p, "strength", 1, 0, 1e30));
    if (p.Has("texture")) texture = ParseTexture(p.Child("texture"), base, e.texture.sampler);
    return e;
  }
  // Glass: names and meanings of glTF KHR_materials_ior, _volume and _dispersion.
  p.Object({"ior", "abbe", "attenuation_color", "attenuation_distance", "fresnel", "lens",
            "model"});
  scene::Glass g;
  g.ior = float(Opt(p, "ior", 1.5, 0, 100, true));
  g.abbe = float(Opt(p, "abbe", 0, 0, 1e6));
  g.attenuation_color = OptColor(p, "attenuation_color", glm::vec3(1.0f));
  for (int c = 0; c < 3; ++c)
    if (g.attenuation_color[c] > 1 || g.attenuation_color[c] <= 0)
      p.Child("attenuation_color").Fail("components must lie in (0, 1]");
  g.attenuation_distance = float(Opt(p, "attenuation_distance", 0, 0, 1e30, true));
  if (p.Has("fresnel")) g.fresnel = p.Child("fresnel").Bool();
  if (p.Has("model")) g.model = ParseModel(p.Child("model"));
  if (p.Has("lens")) {
    const Node l = p.Child("lens");
    if (l.raw().is_string()) {
      const std::string src = l.String();
      if (src == "local") g.lens = scene::LensSource::local;
      else if (src == "fit") g.lens = scene::LensSource::fit;
      else l.Fail("expected \"local\", \"fit\" or an object {rho1, rho2, d, axis, vertex}");
    } else {
      l.Object({"rho1", "rho2", "d", "axis", "vertex"});
      for (const char* key : {"rho1", "rho2", "d", "axis", "vertex"})
        if (!l.Has(key)) l.Fail(std::string("missing \"") + key + "\"");
      g.lens = scene::LensSource::user;
      g.object_lens.rho1 = l.Child("rho1").Number();
      g.object_lens.rho2 = l.Child("rho2").Number();
      g.object_lens.d = l.Child("d").Number(0, 1e30);
      g.object_lens.axis = l.Child("axis").Vec3();
      if (glm::length(g.object_lens.axis) == 0) l.Child("axis").Fail("must not be zero");
      g.object_lens.vertex = l.Child("vertex").Vec3();
    }
  }
  return g;
}

// ---- The whole file ---------------------------------------------------------------------------

struct EnvSpec {
  std::filesystem::path image;
  std::optional<envmap::Layout> layout;
  glm::dmat3 rotation{1.0};
  float intensity = 1;
  std::string colorspace = "scene_linear";
  envmap::LatLongConvention convention = envmap::LatLongConvention::exr;
  std::vector<JsonStep> path;
};

struct Parsed {
  scene::Camera camera;
  std::optional<EnvSpec> environment;
  glm::vec3 ambient{1.0f};
  std::vector<ObjectSpec> objects;
  RenderBlock render;
  long long triangles = 0;
};

Parsed ParseRoot(const json& root, const std::filesystem::path& base, const SceneLimits& limits) {
  Parsed out;
  const Node n(root, {});
  n.Object({"camera", "environment", "ambient", "objects", "render", "$schema", "comment"});
  if (!n.Has("camera")) n.Fail("missing \"camera\"");
  {
    const Node c = n.Child("camera");
    c.Object({"position", "look_at", "up", "vfov_deg", "width", "height", "near"});
    scene::Camera& cam = out.camera;
    if (c.Has("position")) cam.position = c.Child("position").Vec3();
    if (c.Has("look_at")) cam.look_at = c.Child("look_at").Vec3();
    if (c.Has("up")) cam.up = c.Child("up").Vec3();
    cam.vfov_deg = Opt(c, "vfov_deg", cam.vfov_deg, 0, 180, true);
    if (cam.vfov_deg >= 180) c.Child("vfov_deg").Fail("expected a number in (0, 180)");
    cam.width = OptInt(c, "width", cam.width, 1, limits.max_image_side);
    cam.height = OptInt(c, "height", cam.height, 1, limits.max_image_side);
    cam.near = Opt(c, "near", cam.near, 0, 1e12, true);
    if (auto f = scene::MakeCameraFrame(cam); !f) c.Fail(f.error().message);
  }
  if (n.Has("environment")) {
    const Node e = n.Child("environment");
    e.Object({"image", "layout", "rotate", "intensity", "colorspace", "convention"});
    EnvSpec env;
    env.path = e.path();
    if (!e.Has("image")) e.Fail("missing \"image\"");
    const Node img = e.Child("image");
    env.image = img.File(base);
    const bool faces = envmap::HasFacePattern(env.image.string());
    const std::string first = faces ? envmap::FacePath(env.image.string(), 0) : env.image.string();
    if (Status st = CheckInputFile(first, faces ? "environment face image" : "environment image");
        !st)
      img.Fail(st.error().message);
    if (e.Has("layout")) {
      const Node l = e.Child("layout");
      const std::string name = l.String();
      if (name != "auto") {
        auto layout = envmap::ParseLayout(name);
        if (!layout) l.Fail(layout.error().message);
        env.layout = *layout;
      }
    }
    if (e.Has("rotate")) env.rotation = Rotation(e.Child("rotate"));
    env.intensity = float(Opt(e, "intensity", 1, 0, 1e30));
    if (e.Has("colorspace")) env.colorspace = e.Child("colorspace").String();
    if (e.Has("convention")) {
      const Node cv = e.Child("convention");
      auto conv = envmap::ParseLatLongConvention(cv.String());
      if (!conv) cv.Fail(conv.error().message);
      env.convention = *conv;
    }
    out.environment = env;
  }
  if (n.Has("ambient")) out.ambient = OptColor(n, "ambient", out.ambient);
  if (n.Has("objects")) {
    const Node objs = n.Child("objects");
    if (!objs.raw().is_array()) objs.Fail("expected an array of objects");
    std::set<std::string> names;
    for (std::size_t i = 0; i < objs.raw().size(); ++i) {
      const Node o = objs.Element(i);
      o.Object({"name", "mesh", "transform", "material"});
      ObjectSpec spec;
      spec.name = o.Has("name") ? o.Child("name").String() : "object" + std::to_string(i);
      if (!names.insert(spec.name).second) o.Child("name").Fail("duplicate object name \"" + spec.name + "\"");
      if (!o.Has("mesh")) o.Fail("missing \"mesh\"");
      spec.mesh = ParseMesh(o.Child("mesh"), base);
      if (o.Has("transform")) spec.transform = ParseTransform(o.Child("transform"));
      if (!o.Has("material")) o.Fail("missing \"material\"");
      spec.material = ParseMaterial(o.Child("material"), base, spec.texture);
      spec.material_path = o.Child("material").path();
      out.triangles += spec.mesh.triangles;
      if (out.triangles > limits.max_triangles)
        o.Child("mesh").Fail("the scene would have more than " +
                             std::to_string(limits.max_triangles) + " triangles");
      out.objects.push_back(std::move(spec));
    }
  }
  if (n.Has("render")) {
    const Node r = n.Child("render");
    r.Object({"spp", "tile", "output", "preview", "aov", "pixel_type", "model"});
    if (r.Has("model")) out.render.model = ParseModel(r.Child("model"));
    out.render.spp = OptInt(r, "spp", out.render.spp, 1, limits.max_spp);
    out.render.tile = OptInt(r, "tile", out.render.tile, 1, 4096);
    if (r.Has("output")) out.render.output = r.Child("output").File(base).string();
    if (r.Has("preview")) out.render.preview = r.Child("preview").File(base).string();
    if (r.Has("aov")) {
      const Node a = r.Child("aov");
      if (!a.raw().is_array()) a.Fail("expected an array of AOV names (depth, normal, id, uv, lens)");
      for (std::size_t i = 0; i < a.raw().size(); ++i) {
        const Node e = a.Element(i);
        const std::string name = e.String();
        if (std::find(kAovNames.begin(), kAovNames.end(), name) == kAovNames.end())
          e.Fail("unknown AOV \"" + name + "\" (expected depth, normal, id, uv or lens)");
        out.render.aovs.push_back(name);
      }
    }
    if (r.Has("pixel_type")) {
      const Node pt = r.Child("pixel_type");
      out.render.pixel_type = pt.String();
      if (out.render.pixel_type != "half" && out.render.pixel_type != "float")
        pt.Fail("expected \"half\" or \"float\"");
    }
  }
  const long long pixels = (long long)out.camera.width * out.camera.height;
  if (pixels * out.render.spp > render::kMaxSamples)
    n.Fail("width x height x spp exceeds " + std::to_string(render::kMaxSamples) + " samples");
  return out;
}

std::string Located(const std::filesystem::path& path, const std::string& text,
                    const std::vector<JsonStep>& where, const std::string& message) {
  // (ostringstream: GCC 12 warns falsely on chained std::string + here, PR 105329.)
  std::ostringstream s;
  s << path.string();
  if (const auto pos = LocateJsonValue(text, where)) s << ':' << pos->line << ':' << pos->column;
  s << ": " << JsonPathString(where) << ": " << message;
  return s.str();
}

Expected<Parsed> ReadAndParse(const std::filesystem::path& path, const SceneLimits& limits,
                              std::string* text_out) {
  std::string text;
  Expected<json> root = ReadJsonFile(path, "scene file", &text);
  if (!root) return root.error();
  try {
    Parsed parsed = ParseRoot(*root, path.parent_path(), limits);
    if (text_out) *text_out = std::move(text);
    return parsed;
  } catch (const ParseFailure& f) {
    return Error{Located(path, text, f.path, f.message)};
  }
}

// Applies the object's transform to a mesh: positions by M, normals by the inverse transpose,
// and the winding reversed for a mirroring transform so that faces stay outward.
void TransformMesh(mesh::TriangleMesh& m, const glm::dmat4& t) {
  const glm::dmat3 l(t);
  const glm::dmat3 nm = glm::transpose(glm::inverse(l));
  for (auto& p : m.positions) p = glm::dvec3(t * glm::dvec4(p, 1));
  for (auto& n : m.normals) {
    n = nm * n;
    const double len = glm::length(n);
    if (len > 0) n /= len;
  }
  if (glm::determinant(l) < 0) {
    for (auto& f : m.faces) std::swap(f[1], f[2]);
    for (auto& f : m.uv_faces) std::swap(f[1], f[2]);
  }
}

// Texels in one texture or environment image: 2^28 (16384^2), 3 GiB as float RGB with a
// texture's pyramid.
constexpr long long kMaxImageTexels = 1ll << 28;

// The image's size from its header alone, against kMaxImageTexels and, when given, a limit per
// side: "FILE: the NOUN is WxH, over the limit of N texels[ (S a side)]".
Status CheckImageSize(const std::string& file, const char* noun, int max_side = 0) {
  auto size = io::ProbeImage(file);
  if (!size) return size.error();
  const bool side_ok = max_side <= 0 || (size->width <= max_side && size->height <= max_side);
  if (side_ok && (long long)size->width * size->height <= kMaxImageTexels) return ok_status();
  std::string msg = file + ": the " + noun + " is " + std::to_string(size->width) + "x" +
                    std::to_string(size->height) + ", over the limit of " +
                    std::to_string(kMaxImageTexels) + " texels";
  if (max_side > 0) msg += " (" + std::to_string(max_side) + " a side)";
  return Error{msg};
}

// Reads a texture image: 8- and 16-bit files are sRGB-decoded and float files taken as
// scene-linear ("auto", io::ReadImage's rule) unless a colour space is named, in which case
// the stored values are converted from it to scene-linear through OCIO.
// `*where` receives the JSON place at fault: the texture, or its "colorspace".
Expected<std::shared_ptr<const scene::Texture>> LoadTexture(const TextureSpec& t,
                                                             const std::vector<JsonStep>** where) {
  *where = &t.path;
  // The size first: the limit holds before the pixels are allocated.
  if (Status st = CheckImageSize(t.file.string(), "texture", scene::Texture::kMaxSide); !st)
    return st.error();
  const bool named = t.colorspace != "auto";
  io::ReadOptions ro;
  ro.decode_srgb = !named;
  auto img = io::ReadImage(t.file.string(), ro);
  if (!img) return img.error();
  if (named && t.colorspace != "linear" && t.colorspace != "scene_linear") {
    if (Status s = io::ConvertColor(*img, t.colorspace, "linear"); !s) {
      *where = &t.colorspace_path;
      return s.error();
    }
  }
  auto tex = scene::Texture::Make(img->width, img->height, img->channels, img->pixels,
                                   img->alpha_channel);
  if (!tex) return Error{t.file.string() + ": " + tex.error().message};
  return tex;
}

// Everything a glass object needs before rendering: the per-vertex mean curvature for the
// lattice of lenses (fitted on the world-space mesh, so any transform is accounted for), the
// per-object lens in world space, and for the mirror model the environment mirrored once
// about that lens's axis (Procedure 11).
Status PrepareGlass(scene::Glass& g, scene::Object& obj, const ObjectSpec& spec,
                    const SceneFile& file, scene::RenderModel render_model) {
  const scene::RenderModel model = g.model.value_or(render_model);
  const bool needs_lens = model != scene::RenderModel::none &&
                          model != scene::RenderModel::raytrace;
  const std::string what = "object \"" + obj.name + "\"";
  if (g.lens == scene::LensSource::local && needs_lens) {
    auto field = fit::ComputeCurvature(obj.mesh, {}, what);
    if (!field) return field.error();
    obj.curvature.resize(field->vertices.size());
    for (std::size_t i = 0; i < field->vertices.size(); ++i)
      obj.curvature[i] = float(field->vertices[i].H);
  }
  if (g.lens == scene::LensSource::fit && needs_lens) {
    // One lens for the object (as `lensmap fit`): the axis is the object's thinnest
    // principal axis through its centroid, oriented along the light, from the camera.
    auto field = fit::ComputeCurvature(obj.mesh, {}, what);
    if (!field) return field.error();
    const fit::PrincipalFrame pf = fit::SurfacePrincipalFrame(obj.mesh);
    fit::LensFitSettings fs;
    fs.axis = pf.axes[0];
    if (glm::dot(*fs.axis, pf.centroid - file.scene.camera.position) < 0) fs.axis = -*fs.axis;
    fs.nu = g.ior;
    auto lens = fit::FitLens(obj.mesh, *field, fs, what);
    if (!lens) return lens.error();
    const fit::LensElement& e = lens->front();
    g.object_lens = {e.rho1, e.rho2, e.d, lens->axis, e.vertex1};
  }
  if (g.lens == scene::LensSource::user) {
    // The lens is given in the object's space: carry it into world space.
    const glm::dmat3 l(spec.transform);
    const double sx = glm::length(l[0]), sy = glm::length(l[1]), sz = glm::length(l[2]);
    if (std::abs(sx - sy) > 1e-9 * sx || std::abs(sx - sz) > 1e-9 * sx)
      return Error{"a lens given in the scene needs a uniform scale on its object"};
    scene::ObjectLens& ol = g.object_lens;
    ol.axis = glm::normalize(l * ol.axis);
    ol.vertex = glm::dvec3(spec.transform * glm::dvec4(ol.vertex, 1));
    ol.rho1 /= sx;
    ol.rho2 /= sx;
    ol.d *= sx;
  }
  if (g.lens != scene::LensSource::local && model == scene::RenderModel::mirror &&
      file.scene.environment) {
    auto mirrored = scene::MakeMirroredEnvironment(*file.scene.environment, g.object_lens.axis);
    if (!mirrored) return mirrored.error();
    obj.mirrored_environment = *mirrored;
  }
  return ok_status();
}

}  // namespace

Status ValidateScene(const std::filesystem::path& path, const SceneLimits& limits) {
  auto p = ReadAndParse(path, limits, nullptr);
  if (!p) return p.error();
  return ok_status();
}

Expected<SceneFile> LoadScene(const std::filesystem::path& path, const SceneLimits& limits) {
  std::string text;
  auto parsed_or = ReadAndParse(path, limits, &text);
  if (!parsed_or) return parsed_or.error();
  Parsed& parsed = *parsed_or;
  SceneFile file;
  file.path = path;
  file.inputs.push_back(path);
  file.render = parsed.render;
  file.scene.camera = parsed.camera;
  file.scene.ambient = parsed.ambient;

  if (parsed.environment) {
    const EnvSpec& e = *parsed.environment;
    // The size first (the first face of a six-file cube): the limit holds before the pixels
    // are allocated.
    const std::string first = envmap::HasFacePattern(e.image.string())
                                  ? envmap::FacePath(e.image.string(), 0)
                                  : e.image.string();
    if (Status st = CheckImageSize(first, "image"); !st)
      return Error{Located(path, text, e.path, st.error().message)};
    auto env = envmap::ReadEnvironment(e.image.string(), e.layout);
    if (!env) return Error{Located(path, text, e.path, env.error().message)};
    for (int f = 0; f < 6; ++f)
      if (f == 0 || first != e.image.string())
        file.inputs.push_back(envmap::FacePath(e.image.string(), f));
    std::variant<envmap::LatLongMap, envmap::CubeMap> map;
    if (envmap::IsCubeLayout(env->layout)) map = std::move(env->cube);
    else map = std::move(env->latlong);
    if (e.colorspace != "scene_linear" && e.colorspace != "linear") {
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
      Status s = ok_status();
      if (auto* ll = std::get_if<envmap::LatLongMap>(&map)) {
        s = convert(ll->pixels, ll->channels);
      } else {
        auto& cube = std::get<envmap::CubeMap>(map);
        for (auto& f : cube.faces)
          if (s) s = convert(f, cube.channels);
      }
      if (!s) {
        auto where = e.path;
        where.emplace_back(std::string("colorspace"));
        return Error{Located(path, text, where, s.error().message)};
      }
    }
    auto made = scene::MakeEnvironment(std::move(map), e.rotation, e.intensity, e.convention);
    if (!made) return Error{Located(path, text, e.path, made.error().message)};
    file.scene.environment = *made;
  }

  // Build meshes (a file named by several objects is read once) and textures (likewise, per
  // file and colour space).
  std::map<std::string, mesh::TriangleMesh> files;
  std::map<std::pair<std::string, std::string>, std::shared_ptr<const scene::Texture>> textures;
  for (ObjectSpec& spec : parsed.objects) {
    mesh::TriangleMesh m;
    if (!spec.mesh.file.empty()) {
      auto it = files.find(spec.mesh.file.string());
      if (it == files.end()) {
        auto read = spec.mesh.build();
        if (!read) return Error{Located(path, text, spec.mesh.path, read.error().message)};
        it = files.emplace(spec.mesh.file.string(), std::move(*read)).first;
        file.inputs.push_back(spec.mesh.file);
      }
      m = it->second;
    } else {
      auto built = spec.mesh.build();
      if (!built) return Error{Located(path, text, spec.mesh.path, built.error().message)};
      m = std::move(*built);
    }
    if (m.normals.size() != m.positions.size()) mesh::ComputeVertexNormals(m);
    TransformMesh(m, spec.transform);
    file.triangles += (long long)m.faces.size();
    if (file.triangles > limits.max_triangles)
      return Error{Located(path, text, spec.mesh.path,
                           "the scene has more than " + std::to_string(limits.max_triangles) +
                               " triangles")};
    scene::Object obj;
    obj.name = spec.name;
    obj.mesh = std::move(m);
    obj.material = spec.material;
    if (spec.texture) {
      const TextureSpec& t = *spec.texture;
      if (!obj.mesh.has_uvs())
        return Error{Located(path, text, t.path,
                             "the object's mesh has no texture coordinates (a file without "
                             "them: add UVs, or drop the texture)")};
      std::error_code ec;
      const std::filesystem::path canonical = std::filesystem::weakly_canonical(t.file, ec);
      const auto key = std::make_pair((ec ? t.file : canonical).string(), t.colorspace);
      auto it = textures.find(key);
      if (it == textures.end()) {
        const std::vector<JsonStep>* where = nullptr;
        auto tex = LoadTexture(t, &where);
        if (!tex) return Error{Located(path, text, *where, tex.error().message)};
        it = textures.emplace(key, *tex).first;
        file.inputs.push_back(t.file);
      }
      if (auto* d = std::get_if<scene::Diffuse>(&obj.material)) d->texture.texture = it->second;
      if (auto* e = std::get_if<scene::Emissive>(&obj.material)) e->texture.texture = it->second;
    }
    if (auto* g = std::get_if<scene::Glass>(&obj.material)) {
      if (Status st = PrepareGlass(*g, obj, spec, file, parsed.render.model); !st)
        return Error{Located(path, text, spec.material_path, st.error().message)};
    }
    file.scene.objects.push_back(std::move(obj));
  }
  return file;
}

}  // namespace lensmap::scenefile
