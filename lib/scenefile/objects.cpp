// lensmap scenefile — the parts of a scene file's object: meshes (procedural or files),
// transforms, materials and their textures, near-field settings.
#include "scenefile/objects.h"

#include <glm/geometric.hpp>

#include <string>
#include <utility>
#include <variant>

#include "mesh/primitives.h"

namespace lensmap::scenefile::detail {

MeshSpec ParseMesh(const Node& n, const std::filesystem::path& base) {
  n.Object({"sphere", "uv_sphere", "ellipsoid", "torus", "box", "plate", "lens", "revolution",
            "wine_glass", "file"});
  if (n.raw().size() != 1)
    n.Fail(
        "expected exactly one mesh kind (sphere, uv_sphere, ellipsoid, torus, box, plate, "
        "lens, revolution, wine_glass or file)");
  const std::string kind = n.raw().begin().key();
  const Node p = n.Child(kind);
  MeshSpec s;
  s.path = p.path();
  if (kind == "file") {
    const Node& f = p.raw().is_string() ? p : p.Object({"path"}).Child("path");
    const std::filesystem::path file = f.InputFile(base, "mesh file");
    s.source = builder::MeshFile{file};
    return s;
  }
  builder::Primitive prim;
  if (kind == "sphere") {
    p.Object({"radius", "subdivisions"});
    builder::SphereSpec sp;
    sp.radius = Opt(p, "radius", sp.radius, 0, 1e12, true);
    sp.subdivisions = OptInt(p, "subdivisions", sp.subdivisions, 0, 10);
    prim = sp;
  } else if (kind == "uv_sphere") {
    p.Object({"radius", "segments", "rings"});
    builder::UvSphereSpec sp;
    sp.radius = Opt(p, "radius", sp.radius, 0, 1e12, true);
    sp.segments = OptInt(p, "segments", sp.segments, 3, 100000);
    sp.rings = OptInt(p, "rings", sp.rings, 2, 100000);
    prim = sp;
  } else if (kind == "ellipsoid") {
    p.Object({"radii", "subdivisions"});
    builder::EllipsoidSpec e;
    if (p.Has("radii")) e.radii = p.Child("radii").Vec3();
    e.subdivisions = OptInt(p, "subdivisions", e.subdivisions, 0, 10);
    prim = e;
  } else if (kind == "torus") {
    p.Object({"major", "minor", "segments", "rings"});
    builder::TorusSpec t;
    t.major = Opt(p, "major", t.major, 0, 1e12, true);
    t.minor = Opt(p, "minor", t.minor, 0, 1e12, true);
    t.segments = OptInt(p, "segments", t.segments, 3, 100000);
    t.rings = OptInt(p, "rings", t.rings, 3, 100000);
    prim = t;
  } else if (kind == "box") {
    p.Object({"size"});
    builder::BoxSpec b;
    if (p.Has("size")) b.size = p.Child("size").Vec3();
    prim = b;
  } else if (kind == "plate") {
    p.Object({"width", "height", "thickness"});
    builder::PlateSpec pl;
    pl.width = Opt(p, "width", pl.width, 0, 1e12, true);
    pl.height = Opt(p, "height", pl.height, 0, 1e12, true);
    pl.thickness = Opt(p, "thickness", pl.thickness, 0, 1e12, true);
    prim = pl;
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
    prim = shape;
  } else if (kind == "revolution") {
    p.Object({"profile", "segments", "crease_degrees"});
    if (!p.Has("profile")) p.Fail("missing \"profile\": an array of [r, z] points");
    const Node prof = p.Child("profile");
    if (!prof.raw().is_array()) prof.Fail("expected an array of [r, z] points");
    builder::RevolutionSpec r;
    for (std::size_t i = 0; i < prof.raw().size(); ++i) {
      const auto v = prof.Element(i).Numbers(2);
      r.profile.emplace_back(v[0], v[1]);
    }
    r.segments = OptInt(p, "segments", r.segments, 3, 100000);
    r.crease_degrees = Opt(p, "crease_degrees", r.crease_degrees, 0, 180);
    if (auto m = mesh::Revolution(r.profile, 3, r.crease_degrees); !m) p.Fail(m.error().message);
    prim = r;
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
    prim = g;
  }
  s.triangles = builder::PrimitiveTriangles(prim);
  s.source = std::move(prim);
  return s;
}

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
  return builder::ComposeTransform(t, r, s);
}

scene::RenderModel ParseModel(const Node& n) {
  auto m = scene::ParseModelName(n.String());
  if (!m) n.Fail(m.error().message);
  return *m;
}

namespace {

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
      t.source.colorspace = cs.String();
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
  t.source.file = image->InputFile(base, "texture image");
  return t;
}

}  // namespace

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
  p.Object(
      {"ior", "abbe", "attenuation_color", "attenuation_distance", "fresnel", "lens", "model"});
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
      if (src == "local")
        g.lens = scene::LensSource::local;
      else if (src == "fit")
        g.lens = scene::LensSource::fit;
      else
        l.Fail("expected \"local\", \"fit\" or an object {rho1, rho2, d, axis, vertex}");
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

scene::NearFieldSpec ParseNearField(const Node& n, bool object) {
  scene::NearFieldSpec spec;
  if (n.raw().is_string()) {
    const std::string mode = n.String();
    if (mode == "auto")
      spec.mode = scene::NearFieldMode::automatic;
    else if (mode == "off")
      spec.mode = scene::NearFieldMode::off;
    else
      n.Fail("expected \"auto\", \"off\" or an object {face_size, layers" +
             std::string(object ? ", probe}" : "}"));
    return spec;
  }
  if (object)
    n.Object({"face_size", "layers", "probe"});
  else
    n.Object({"face_size", "layers"});
  spec.face_size = OptInt(n, "face_size", 0, 1, scene::kMaxProbeFaceSize);
  spec.layers = OptInt(n, "layers", 0, 1, scene::kMaxProbeLayers);
  if (n.Has("probe")) spec.probe = n.Child("probe").Vec3();
  return spec;
}

}  // namespace lensmap::scenefile::detail
