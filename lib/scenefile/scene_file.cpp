#include "scenefile/scene_file.h"

#include <nlohmann/json.hpp>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "builder/builder.h"
#include "builder/prepare.h"
#include "core/files.h"
#include "core/json_locate.h"
#include "core/json_read.h"
#include "core/sequence.h"
#include "envmap/layout.h"
#include "envmap/transform.h"
#include "gltf/gltf.h"
#include "scene/camera_path.h"
#include "scenefile/objects.h"

namespace lensmap::scenefile {
namespace {

using detail::Node;
using detail::ObjectSpec;
using detail::Opt;
using detail::OptColor;
using detail::OptInt;
using detail::ParseFailure;
using detail::Rotation;
using nlohmann::json;

// ---- The whole file ---------------------------------------------------------------------------

struct EnvSpec {
  builder::EnvironmentSource source;
  std::vector<JsonStep> path;
};

// One entry of the `gltf` block: a glTF asset placed in the scene (its objects, materials and
// node transforms; its cameras are not used).
struct GltfSpec {
  std::filesystem::path file;
  glm::dmat4 transform{1.0};
  int scene = -1;
  std::string name;  // the prefix of its objects' names ("NAME/node")
  std::vector<JsonStep> path;
};

struct Parsed {
  std::vector<GltfSpec> gltf;
  scene::Camera camera;
  scene::CameraPath camera_path;
  std::optional<EnvSpec> environment;
  glm::vec3 ambient{1.0f};
  std::vector<ObjectSpec> objects;
  RenderBlock render;
  CompareBlock compare;
  long long triangles = 0;
  std::string camera_defaults;  // the camera's fields left out, with the values taken
};

// The camera's fields `c` leaves out and their defaults, e.g. "position [0, 0, 4], 640x480".
std::string CameraDefaults(const Node& c, const scene::Camera& cam) {
  std::ostringstream s;
  const auto vec = [&](const char* key, const glm::dvec3& v) {
    if (c.Has(key)) return;
    s << (s.tellp() > 0 ? ", " : "") << key << " [" << v.x << ", " << v.y << ", " << v.z << "]";
  };
  vec("position", cam.position);
  vec("look_at", cam.look_at);
  vec("up", cam.up);
  if (!c.Has("vfov_deg")) s << (s.tellp() > 0 ? ", " : "") << "vfov_deg " << cam.vfov_deg;
  if (!c.Has("width") || !c.Has("height"))
    s << (s.tellp() > 0 ? ", " : "") << "size " << cam.width << "x" << cam.height;
  return s.str();
}

// The camera's `path` (and `interpolation`): keys in increasing frame order, each a valid
// camera with the fields it leaves out taken from `base`.
scene::CameraPath ParseCameraPath(const Node& c, const scene::Camera& base) {
  scene::CameraPath path;
  if (c.Has("interpolation")) {
    const Node in = c.Child("interpolation");
    const std::string name = in.String();
    if (name == "linear")
      path.interpolation = scene::PathInterpolation::linear;
    else if (name == "catmull-rom")
      path.interpolation = scene::PathInterpolation::catmull_rom;
    else
      in.Fail("expected \"linear\" or \"catmull-rom\", got \"" + name + "\"");
    if (!c.Has("path")) in.Fail("an interpolation needs a \"path\" of keys");
  }
  if (!c.Has("path")) return path;
  const Node keys = c.Child("path");
  if (!keys.raw().is_array() || keys.raw().empty())
    keys.Fail("expected a non-empty array of keys {\"frame\": N, \"position\": [..], ...}");
  for (std::size_t i = 0; i < keys.raw().size(); ++i) {
    const Node k = keys.Element(i);
    k.Object({"frame", "position", "look_at", "up", "vfov_deg"});
    scene::CameraKey key{0, base.position, base.look_at, base.up, base.vfov_deg};
    const Node frame = k.Child("frame");
    key.frame = frame.Integer(0, kMaxFrame);
    if (!path.keys.empty() && key.frame <= path.keys.back().frame)
      frame.Fail("frames must increase from key to key: " + std::to_string(long(key.frame)) +
                 " follows " + std::to_string(long(path.keys.back().frame)));
    if (k.Has("position")) key.position = k.Child("position").Vec3();
    if (k.Has("look_at")) key.look_at = k.Child("look_at").Vec3();
    if (k.Has("up")) key.up = k.Child("up").Vec3();
    key.vfov_deg = Opt(k, "vfov_deg", key.vfov_deg, 0, 180, true);
    if (key.vfov_deg >= 180) k.Child("vfov_deg").Fail("expected a number in (0, 180)");
    path.keys.push_back(key);
    if (auto f = scene::MakeCameraFrame(scene::CameraAt(path, base, key.frame)); !f)
      k.Fail(f.error().message);
  }
  return path;
}

// The `gltf` block: [{"file", "transform", "scene", "name"}].
std::vector<GltfSpec> ParseGltfBlock(const Node& n, const std::filesystem::path& base) {
  if (!n.raw().is_array()) n.Fail("expected an array of {\"file\": \"x.glb\", ...}");
  std::vector<GltfSpec> out;
  for (std::size_t i = 0; i < n.raw().size(); ++i) {
    const Node e = n.Element(i);
    e.Object({"file", "transform", "scene", "name"});
    GltfSpec spec;
    spec.path = e.path();
    const Node file = e.Child("file");
    spec.file = file.InputFile(base, "glTF file");
    if (!gltf::IsGltfPath(spec.file)) file.Fail("expected a .gltf or .glb file");
    if (e.Has("transform")) spec.transform = ParseTransform(e.Child("transform"));
    spec.scene = OptInt(e, "scene", -1, 0, 1 << 30);
    spec.name = e.Has("name") ? e.Child("name").String() : spec.file.stem().string();
    out.push_back(std::move(spec));
  }
  return out;
}

// The `compare` block; object names resolve against `objects`.
CompareBlock ParseCompare(const Node& n, const std::vector<ObjectSpec>& objects) {
  CompareBlock out;
  n.Object({"parts"});
  if (!n.Has("parts")) return out;
  const Node parts = n.Child("parts");
  if (!parts.raw().is_array()) parts.Fail("expected an array of parts");
  std::set<std::string> names;
  for (std::size_t i = 0; i < parts.raw().size(); ++i) {
    const Node p = parts.Element(i);
    p.Object({"name", "box", "objects"});
    ComparePart part;
    const Node name = p.Child("name");
    part.name = name.String();
    if (part.name.empty()) name.Fail("a part's name must not be empty");
    for (const char c : part.name)
      if (!(c >= 'a' && c <= 'z') && !(c >= 'A' && c <= 'Z') && !(c >= '0' && c <= '9') &&
          c != '_' && c != '-')
        name.Fail("a part's name holds letters, digits, '_' and '-' only, got \"" + part.name +
                  "\"");
    if (!names.insert(part.name).second) name.Fail("duplicate part name \"" + part.name + "\"");
    const Node box = p.Child("box");
    box.Object({"min", "max"});
    part.min = box.Child("min").Vec3();
    part.max = box.Child("max").Vec3();
    for (int k = 0; k < 3; ++k)
      if (part.min[k] > part.max[k]) {
        std::ostringstream s;
        s << "min."
          << "xyz"[k] << " " << part.min[k] << " exceeds max."
          << "xyz"[k] << " " << part.max[k];
        box.Child("max").Element(std::size_t(k)).Fail(s.str());
      }
    if (p.Has("objects")) {
      const Node list = p.Child("objects");
      if (!list.raw().is_array() || list.raw().empty())
        list.Fail("expected an array of object names (leave it out for every glass object)");
      for (std::size_t k = 0; k < list.raw().size(); ++k) {
        const Node e = list.Element(k);
        const std::string object = e.String();
        std::size_t o = 0;
        while (o < objects.size() && objects[o].object.name != object) ++o;
        if (o == objects.size()) e.Fail("unknown object \"" + object + "\"");
        if (!std::holds_alternative<scene::Glass>(objects[o].object.material))
          e.Fail("object \"" + object + "\" is not glass");
        part.objects.push_back(o);
      }
    }
    out.parts.push_back(std::move(part));
  }
  return out;
}

Parsed ParseRoot(const json& root, const std::filesystem::path& base, const SceneLimits& limits) {
  Parsed out;
  const Node n(root, {});
  n.Object({"camera", "environment", "ambient", "objects", "gltf", "render", "compare", "$schema",
            "comment"});
  if (!n.Has("camera")) n.Fail("missing \"camera\"");
  {
    const Node c = n.Child("camera");
    c.Object({"position", "look_at", "up", "vfov_deg", "width", "height", "near", "path",
              "interpolation"});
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
    out.camera_path = ParseCameraPath(c, cam);
    out.camera_defaults = CameraDefaults(c, cam);
  }
  if (n.Has("environment")) {
    const Node e = n.Child("environment");
    e.Object({"image", "layout", "rotate", "intensity", "colorspace", "convention"});
    EnvSpec spec;
    spec.path = e.path();
    builder::EnvironmentSource& env = spec.source;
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
    out.environment = spec;
  }
  if (n.Has("ambient")) out.ambient = OptColor(n, "ambient", out.ambient);
  if (n.Has("objects")) {
    const Node objs = n.Child("objects");
    if (!objs.raw().is_array()) objs.Fail("expected an array of objects");
    std::set<std::string> names;
    for (std::size_t i = 0; i < objs.raw().size(); ++i) {
      const Node o = objs.Element(i);
      o.Object({"name", "mesh", "transform", "material", "near_field"});
      ObjectSpec spec;
      spec.path = o.path();
      builder::ObjectSource& obj = spec.object;
      obj.name = o.Has("name") ? o.Child("name").String() : "object" + std::to_string(i);
      if (!names.insert(obj.name).second)
        o.Child("name").Fail("duplicate object name \"" + obj.name + "\"");
      if (!o.Has("mesh")) o.Fail("missing \"mesh\"");
      spec.mesh = ParseMesh(o.Child("mesh"), base);
      obj.mesh = spec.mesh.source;
      if (o.Has("transform")) obj.transform = ParseTransform(o.Child("transform"));
      if (!o.Has("material")) o.Fail("missing \"material\"");
      obj.material = ParseMaterial(o.Child("material"), base, spec.texture);
      if (spec.texture) obj.texture = spec.texture->source;
      if (o.Has("near_field")) obj.near_field = ParseNearField(o.Child("near_field"), true);
      spec.material_path = o.Child("material").path();
      out.triangles += spec.mesh.triangles;
      if (out.triangles > limits.max_triangles)
        o.Child("mesh").Fail("the scene would have more than " +
                             std::to_string(limits.max_triangles) + " triangles");
      out.objects.push_back(std::move(spec));
    }
  }
  if (n.Has("gltf")) out.gltf = ParseGltfBlock(n.Child("gltf"), base);
  if (n.Has("render")) {
    const Node r = n.Child("render");
    r.Object({"spp", "tile", "output", "preview", "aov", "pixel_type", "model", "near_field",
              "bake", "layers"});
    if (r.Has("near_field")) out.render.near_field = ParseNearField(r.Child("near_field"), false);
    if (r.Has("model")) out.render.model = ParseModel(r.Child("model"));
    out.render.spp = OptInt(r, "spp", out.render.spp, 1, limits.max_spp);
    out.render.tile = OptInt(r, "tile", out.render.tile, 1, 4096);
    out.render.layers = OptInt(r, "layers", 0, 2, render::kMaxLayers);
    if (r.Has("output")) out.render.output = r.Child("output").File(base).string();
    if (r.Has("preview")) out.render.preview = r.Child("preview").File(base).string();
    if (r.Has("bake")) out.render.bake = r.Child("bake").File(base).string();
    if (r.Has("aov")) {
      const Node a = r.Child("aov");
      if (!a.raw().is_array())
        a.Fail("expected an array of AOV names (depth, normal, id, uv, lens)");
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
  if (n.Has("compare")) out.compare = ParseCompare(n.Child("compare"), out.objects);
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

// Whether `o` says anything about the environment.
bool HasEnvironmentOptions(const GltfOptions& o) {
  return !o.environment.empty() || !o.environment_rotate.empty() || o.environment_intensity >= 0 ||
         !o.environment_layout.empty();
}

// The first environment option of `o` that is not the image, for messages.
std::string EnvironmentOptionName(const GltfOptions& o) {
  if (!o.environment_rotate.empty()) return "--environment-rotate";
  if (o.environment_intensity >= 0) return "--environment-intensity";
  return "--environment-layout";
}

// The command line's environment options over `env` (the scene's, or the defaults): a new
// image (its layout detected unless --environment-layout), the rotation, the intensity.
Status ApplyEnvironmentOptions(const GltfOptions& o, builder::EnvironmentSource& env) {
  if (!o.environment.empty()) {
    const bool faces = envmap::HasFacePattern(o.environment);
    if (Status st = CheckInputFile(faces ? envmap::FacePath(o.environment, 0) : o.environment,
                                   faces ? "environment face image" : "environment image");
        !st)
      return Error{"--environment " + o.environment + ": " + st.error().message};
    env.image = o.environment;
    env.layout.reset();
  }
  if (!o.environment_layout.empty() && o.environment_layout != "auto") {
    auto layout = envmap::ParseLayout(o.environment_layout);
    if (!layout) return Error{"--environment-layout: " + layout.error().message};
    env.layout = *layout;
  }
  if (!o.environment_rotate.empty()) {
    const std::vector<double>& r = o.environment_rotate;
    auto m = r.size() == 4 ? envmap::RotationMatrix({r[0], r[1], r[2]}, r[3])
                           : Expected<glm::dmat3>(Error{"expected AXIS,DEGREES"});
    if (!m) return Error{"--environment-rotate: " + m.error().message};
    env.rotation = *m;
  }
  if (o.environment_intensity >= 0) env.intensity = float(o.environment_intensity);
  return OkStatus();
}

// Sets the environment `env` into `b`; an error is about the option when the image is the
// command line's ("--environment FILE: what").
Status SetEnvironmentOf(builder::SceneBuilder& b, const builder::EnvironmentSource& env,
                        const GltfOptions* o, builder::Part* part) {
  Status st = b.SetEnvironment(env, part);
  if (!st && o && !o->environment.empty())
    return Error{"--environment " + o->environment + ": " + st.error().message};
  return st;
}

// LoadScene with the command line's environment options (`options`, or none).
Expected<SceneFile> LoadSceneWith(const std::filesystem::path& path, const SceneLimits& limits,
                                  const GltfOptions* options);

}  // namespace

Status ValidateScene(const std::filesystem::path& path, const SceneLimits& limits) {
  auto p = ReadAndParse(path, limits, nullptr);
  if (!p) return p.error();
  return OkStatus();
}

Expected<SceneFile> LoadScene(const std::filesystem::path& path, const SceneLimits& limits) {
  return LoadSceneWith(path, limits, nullptr);
}

namespace {

Expected<SceneFile> LoadSceneWith(const std::filesystem::path& path, const SceneLimits& limits,
                                  const GltfOptions* options) {
  std::string text;
  auto parsed_or = ReadAndParse(path, limits, &text);
  if (!parsed_or) return parsed_or.error();
  const Parsed& parsed = *parsed_or;
  auto located = [&](const std::vector<JsonStep>& where, const Error& e) {
    return Error{Located(path, text, where, e.message)};
  };
  builder::SceneBuilder b({limits.max_triangles});
  if (Status st = b.SetCamera(parsed.camera); !st) return located({"camera"}, st.error());
  b.SetAmbient(parsed.ambient);
  if (options && !HasEnvironmentOptions(*options)) options = nullptr;
  if (options && !parsed.environment && options->environment.empty())
    return Error{path.string() + ": " + EnvironmentOptionName(*options) +
                 ": the scene has no environment (give --environment FILE)"};
  if (parsed.environment || options) {
    builder::EnvironmentSource env =
        parsed.environment ? parsed.environment->source : builder::EnvironmentSource{};
    if (options)
      if (Status st = ApplyEnvironmentOptions(*options, env); !st) return st.error();
    builder::Part part;
    if (Status st = SetEnvironmentOf(b, env, options, &part); !st) {
      if (options && !options->environment.empty()) return st.error();
      auto where = parsed.environment->path;
      if (part == builder::Part::environment_colorspace)
        where.emplace_back(std::string("colorspace"));
      return located(where, st.error());
    }
  }
  for (const ObjectSpec& spec : parsed.objects) {
    builder::Part part;
    if (auto added = b.AddObject(spec.object, &part); !added)
      return located(spec.PathOf(part), added.error());
  }
  SceneFile file;
  for (const GltfSpec& g : parsed.gltf) {
    auto where = g.path;
    where.emplace_back(std::string("file"));
    auto asset = gltf::ReadAsset(g.file, {g.scene, limits.max_triangles - b.triangles()});
    if (!asset) return located(where, asset.error());
    file.places.resize(b.scene().objects.size());
    for (gltf::Object& o : asset->objects) {
      o.source.name = g.name + "/" + o.source.name;
      o.source.transform = g.transform * o.source.transform;
      if (auto added = b.AddObject(o.source); !added)
        return located(where, Error{o.place + ": " + added.error().message});
      file.places.push_back(o.place);
    }
    file.warnings.insert(file.warnings.end(), asset->warnings.begin(), asset->warnings.end());
    file.inputs.insert(file.inputs.end(), asset->inputs.begin(), asset->inputs.end());
  }
  file.path = path;
  file.inputs.push_back(path);
  file.render = parsed.render;
  file.compare = parsed.compare;
  file.camera_path = parsed.camera_path;
  file.triangles = b.triangles();
  file.inputs.insert(file.inputs.end(), b.inputs().begin(), b.inputs().end());
  for (const builder::Warning& w : b.warnings())
    file.warnings.push_back(
        w.object < parsed.objects.size()
            ? Located(path, text, parsed.objects[w.object].PathOf(w.part), w.message)
            : file.places[w.object] + ": " + w.message);
  file.scene = b.Take();
  file.text = std::move(text);
  if (file.scene.objects.empty() && !file.scene.environment)
    file.warnings.push_back(path.string() +
                            ": nothing to see: no objects and no environment, the image is black" +
                            (parsed.camera_defaults.empty()
                                 ? std::string()
                                 : " (the camera's defaults: " + parsed.camera_defaults + ")"));
  return file;
}

}  // namespace

Status PrepareScene(SceneFile& file, std::span<const scene::RenderModel> models,
                    const builder::PrepareOptions& options, builder::PrepareStats* stats) {
  std::size_t failed = 0;
  Status st = builder::Prepare(file.scene, models, &failed, options, stats);
  if (st) return st;
  if (failed < file.places.size() && !file.places[failed].empty())
    return Error{file.places[failed] + ": " + st.error().message};
  const std::vector<JsonStep> where = {std::string("objects"), failed, std::string("material")};
  return Error{Located(file.path, file.text, where, st.error().message)};
}

namespace {

Expected<SceneFile> LoadGltfScene(const std::filesystem::path& path, const GltfOptions& options,
                                  const SceneLimits& limits) {
  auto asset = gltf::ReadAsset(path, {options.scene, limits.max_triangles});
  if (!asset) return asset.error();
  builder::SceneBuilder b({limits.max_triangles});
  auto camera = gltf::ChooseCamera(*asset, options.camera);
  if (!camera) return camera.error();
  auto animation = gltf::CameraAnimation(*asset, options.camera,
                                         options.fps > 0 ? options.fps : gltf::kDefaultFps);
  if (!animation) return animation.error();
  camera->width = std::min(camera->width, limits.max_image_side);
  camera->height = std::min(camera->height, limits.max_image_side);
  if (Status st = b.SetCamera(*camera); !st)
    return Error{path.string() + ": the camera: " + st.error().message};
  SceneFile file;
  file.path = path;
  file.camera_path = std::move(*animation);
  if (!options.environment.empty()) {
    builder::EnvironmentSource env;
    if (Status st = ApplyEnvironmentOptions(options, env); !st) return st.error();
    if (Status st = SetEnvironmentOf(b, env, &options, nullptr); !st) return st.error();
  } else if (HasEnvironmentOptions(options)) {
    return Error{path.string() + ": " + EnvironmentOptionName(options) +
                 ": glTF has no environment (give --environment FILE)"};
  } else {
    file.warnings.push_back(path.string() +
                            ": no environment (glTF has none): a black background, diffuse "
                            "surfaces lit by the ambient term 1; give --environment FILE");
  }
  for (const gltf::Object& o : asset->objects) {
    if (auto added = b.AddObject(o.source); !added)
      return Error{o.place + ": " + added.error().message};
    file.places.push_back(o.place);
  }
  file.warnings.insert(file.warnings.end(), asset->warnings.begin(), asset->warnings.end());
  file.inputs = asset->inputs;
  file.inputs.insert(file.inputs.end(), b.inputs().begin(), b.inputs().end());
  file.triangles = b.triangles();
  file.scene = b.Take();
  return file;
}

}  // namespace

Expected<SceneFile> LoadAnyScene(const std::filesystem::path& path, const GltfOptions& options,
                                 const SceneLimits& limits) {
  if (gltf::IsGltfPath(path)) return LoadGltfScene(path, options, limits);
  if (options.scene >= 0 || !options.camera.empty())
    return Error{path.string() + ": --gltf-scene and --camera are for glTF scenes (.gltf, .glb)"};
  if (options.fps > 0)
    return Error{path.string() +
                 ": --fps is for glTF animations (a scene file's camera path is keyed by frame)"};
  return LoadSceneWith(path, limits, &options);
}

}  // namespace lensmap::scenefile