#include "nearfield/bake_file.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>
#include <system_error>

#include "core/files.h"
#include "core/json_locate.h"
#include "core/json_read.h"
#include "core/text.h"
#include "envmap/layout.h"
#include "io/image.h"
#include "io/output.h"

namespace lensmap::nearfield {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr envmap::Layout kLayout = envmap::Layout::hstrip;
constexpr float kFarZ = std::numeric_limits<float>::max();  // +inf in a file
const std::vector<std::string> kChannels = {"R", "G", "B", "Z"};

// The channels of a probe file holding `channels` (PackProbeTexels's): R, G, B, Z for a map;
// 8 a layer, layer 0's R, G, B, Z, N.X, N.Y, N.Z, id, then L1.R ... L1.id and so on.
std::vector<std::string> ChannelNames(int channels) {
  if (channels == 4) return kChannels;
  std::vector<std::string> names;
  for (int j = 0; j < channels / 8; ++j) {
    const std::string prefix = j == 0 ? "" : "L" + std::to_string(j) + ".";
    for (const char* c : {"R", "G", "B", "Z", "N.X", "N.Y", "N.Z", "id"})
      names.push_back(prefix + c);
  }
  return names;
}

std::string Quoted(const fs::path& p) {
  return Quote(p.string());
}

std::string Point(const glm::dvec3& p) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return s.str();
}

// Texels a probe file holds exactly: finite R, G, B; Z > 0, +inf allowed, NaN and the largest
// float (which stands for +inf in the file) not. Error naming `what`, the face and the texel.
Status CheckTexels(const envmap::CubeMap& map, const std::string& what) {
  const int stride = map.channels == 4 ? 4 : 8;
  for (int f = 0; f < 6; ++f)
    for (int row = 0; row < map.size; ++row)
      for (int col = 0; col < map.size; ++col)
        for (int c = 0; c < map.channels; c += stride) {
          const float* t = map.texel(f, col, row) + c;
          std::string bad;
          if (stride == 8 && !(std::isfinite(t[4]) && std::isfinite(t[5]) && std::isfinite(t[6]) &&
                               std::isfinite(t[7])))
            bad = "a surface's normal or id is not finite";
          if (!std::isfinite(t[0]) || !std::isfinite(t[1]) || !std::isfinite(t[2]))
            bad = "R, G, B are not finite";
          else if (std::isnan(t[3]))
            bad = "Z is NaN";
          else if (!(t[3] > 0))
            bad = "Z is " + std::to_string(t[3]) + ", not above 0";
          else if (t[3] == kFarZ)
            bad = "Z is the largest float, which a file uses for +inf";
          if (!bad.empty())
            return Error{what + ": face " + std::string(envmap::FaceName(f)) + " texel (" +
                         std::to_string(col) + ", " + std::to_string(row) + ")" +
                         (c > 0 ? " layer " + std::to_string(c / 8) : std::string()) + ": " + bad +
                         " (a probe's Z is a distance above 0, or +inf for the environment)"};
        }
  return OkStatus();
}

}  // namespace

std::string HashHex(std::uint64_t hash) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash));
  return buf;
}

std::string ProbeFileName(std::size_t index, const std::string& object) {
  std::string name;
  for (char c : object) {
    if (name.size() == 64) break;
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    name += ok ? c : '_';
  }
  return "probe-" + std::to_string(index) + "-" + name + ".exr";
}

BakeEntry MakeBakeEntry(const scene::Scene& scene, const ProbePlan& plan, scene::RenderModel model,
                        const scene::DistanceProbe& probe) {
  BakeEntry e;
  e.plan = plan;
  e.object = plan.object < scene.objects.size() ? scene.objects[plan.object].name : "";
  if (ProbeSeesModel(scene, plan)) e.model = model;
  e.hash = ProbeHash(scene, plan, model);
  e.texels = TexelHash(scene::PackProbeTexels(probe));
  e.file = ProbeFileName(plan.object, e.object);
  return e;
}

std::string ManifestJson(const BakeManifest& m) {
  nlohmann::ordered_json overrides = nlohmann::ordered_json::object();
  if (m.face_size) overrides["face_size"] = *m.face_size;
  if (m.layers) overrides["layers"] = *m.layers;
  if (m.model) overrides["model"] = scene::ModelName(*m.model);
  nlohmann::ordered_json probes = nlohmann::ordered_json::array();
  for (const BakeEntry& e : m.probes) {
    nlohmann::ordered_json p = {{"object", e.object},
                                {"index", e.plan.object},
                                {"probe", {e.plan.center.x, e.plan.center.y, e.plan.center.z}},
                                {"face_size", e.plan.face_size}};
    if (e.plan.layers > 1) p["layers"] = e.plan.layers;
    if (e.model) p["model"] = scene::ModelName(*e.model);
    p["hash"] = HashHex(e.hash);
    p["texels"] = HashHex(e.texels);
    p["file"] = e.file;
    probes.push_back(std::move(p));
  }
  const nlohmann::ordered_json j = {{"format", kBakeFormat},  {"version", kBakeVersion},
                                    {"scene", m.scene},       {"layout", envmap::ToString(kLayout)},
                                    {"overrides", overrides}, {"probes", probes}};
  return j.dump(2) + "\n";
}

Status WriteBake(const fs::path& dir, const BakeManifest& manifest,
                 std::span<const scene::DistanceProbe> probes) {
  if (probes.size() != manifest.probes.size())
    return Error{"cannot write the bake " + Quoted(dir) + ": " +
                 std::to_string(manifest.probes.size()) + " manifest entries for " +
                 std::to_string(probes.size()) + " probes"};
  std::vector<io::Image> images(probes.size());  // AddImage keeps references: sized first
  io::OutputTransaction files;
  io::WriteOptions wo;
  wo.pixel_type = io::PixelType::float32;
  wo.compression = "zip";
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const BakeEntry& e = manifest.probes[i];
    const envmap::CubeMap map = scene::PackProbeTexels(probes[i]);
    const std::string what = "cannot write " + Quoted(dir / e.file);
    if (map.channels > 8 * e.plan.layers || map.size != e.plan.face_size)
      return Error{what + ": the probe of \"" + e.object + "\" is not a 4-channel cube of face " +
                   "size " + std::to_string(e.plan.face_size)};
    if (Status st = CheckTexels(map, what); !st) return st;
    Expected<io::Image> packed = envmap::PackCube(map, kLayout);
    if (!packed) return Error{what + ": " + packed.error().message};
    io::Image& img = images[i] = std::move(*packed);
    const std::size_t stride = map.channels == 4 ? 4 : 8;
    for (std::size_t k = 3; k < img.pixels.size(); k += stride)
      if (std::isinf(img.pixels[k])) img.pixels[k] = kFarZ;
    img.channel_names = ChannelNames(map.channels);
    img.alpha_channel = -1;
    img.source_type = io::PixelType::float32;
    img.SetMeta("lensmap:layout", envmap::ToString(kLayout));
    img.SetMeta("lensmap:probe_object", e.object);
    io::AddImage(files, (dir / e.file).string(), img, wo);
  }
  files.AddBytes(dir / kManifestName, ManifestJson(manifest));
  return files.Commit();
}

// ---- Reading ----------------------------------------------------------------------------------

namespace {

// Thrown inside the manifest's reader only; ReadManifest turns it into a located Error.
struct ManifestFailure {
  std::vector<JsonStep> where;
  std::string what;
};

std::string Located(const fs::path& file, std::string_view text, const std::vector<JsonStep>& where,
                    const std::string& what) {
  std::ostringstream s;
  s << file.string();
  if (const auto pos = LocateJsonValue(text, where)) s << ':' << pos->line << ':' << pos->column;
  if (!where.empty()) s << ": " << JsonPathString(where);
  s << ": " << what;
  return s.str();
}

// A value of the manifest and its JSON path, read by kind; a wrong one throws ManifestFailure.
class Field {
 public:
  Field(const json& j, std::vector<JsonStep> where) : j_(j), where_(std::move(where)) {}
  [[noreturn]] void Fail(const std::string& what) const { throw ManifestFailure{where_, what}; }
  const json& raw() const { return j_; }
  const std::vector<JsonStep>& where() const { return where_; }

  // An object holding exactly `keys`, and any of `optional`.
  void Keys(std::initializer_list<const char*> keys,
            std::initializer_list<const char*> optional = {}) const {
    if (!j_.is_object()) Fail("expected an object, got " + std::string(j_.type_name()));
    for (const char* k : keys)
      if (!j_.contains(k)) Fail(std::string("missing \"") + k + "\"");
    for (const auto& item : j_.items()) {
      bool known = false;
      for (const char* k : keys) known = known || item.key() == k;
      for (const char* k : optional) known = known || item.key() == k;
      if (!known) Key(item.key()).Fail("unknown field");
    }
  }
  Field Key(const std::string& k) const { return Step(k, j_.at(k)); }
  Field At(std::size_t i) const { return Step(i, j_.at(i)); }
  std::string String() const {
    if (!j_.is_string()) Fail("expected a string, got " + std::string(j_.type_name()));
    return j_.get<std::string>();
  }
  long long Whole(long long lo, long long hi) const {
    if (!j_.is_number_integer() ||
        (j_.is_number_unsigned() && j_.get<std::uint64_t>() > std::uint64_t(hi)))
      Fail("expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
           ", got " + j_.dump());
    const long long v = j_.get<long long>();
    if (v < lo || v > hi)
      Fail("expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
           ", got " + j_.dump());
    return v;
  }
  std::uint64_t Hash() const {
    const std::string s = String();
    std::uint64_t v = 0;
    bool ok = s.size() == 16;
    for (char c : s) {
      const int d = c >= '0' && c <= '9'   ? c - '0'
                    : c >= 'a' && c <= 'f' ? c - 'a' + 10
                    : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                           : -1;
      ok = ok && d >= 0;
      v = v << 4 | std::uint64_t(d < 0 ? 0 : d);
    }
    if (!ok) Fail("expected 16 hexadecimal digits, got \"" + s + "\"");
    return v;
  }
  scene::RenderModel Model() const {
    Expected<scene::RenderModel> m = scene::ParseModelName(String());
    if (!m) Fail(m.error().message);
    if (*m == scene::RenderModel::raytrace) Fail("raytrace does not bake probes");
    return *m;
  }
  glm::dvec3 Vec3() const {
    if (!j_.is_array() || j_.size() != 3) Fail("expected an array of 3 numbers");
    glm::dvec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
      if (!j_[i].is_number())
        At(i).Fail("expected a number, got " + std::string(j_[i].type_name()));
      v[int(i)] = j_[i].get<double>();
      if (!std::isfinite(v[int(i)])) At(i).Fail("expected a finite number");
    }
    return v;
  }

 private:
  Field Step(JsonStep step, const json& value) const {
    std::vector<JsonStep> where = where_;
    where.push_back(std::move(step));
    return Field(value, std::move(where));
  }

  const json& j_;
  std::vector<JsonStep> where_;
};

BakeManifest ParseManifest(const json& root) {
  const Field r(root, {});
  r.Keys({"format", "version", "scene", "layout", "overrides", "probes"});
  if (r.Key("format").String() != kBakeFormat)
    r.Key("format").Fail("expected \"" + std::string(kBakeFormat) +
                         "\": this is not a manifest of lensmap bake");
  const auto version = r.Key("version").Whole(0, 1 << 30);
  if (version != kBakeVersion && version != 1)
    r.Key("version").Fail("version " + r.Key("version").raw().dump() + " is not supported " +
                          "(this lensmap reads version " + std::to_string(kBakeVersion) +
                          "): bake again");
  if (r.Key("layout").String() != envmap::ToString(kLayout))
    r.Key("layout").Fail("expected \"" + std::string(envmap::ToString(kLayout)) + "\"");
  BakeManifest m;
  m.scene = r.Key("scene").String();
  const Field ov = r.Key("overrides");
  if (!ov.raw().is_object())
    ov.Fail("expected an object, got " + std::string(ov.raw().type_name()));
  for (const auto& item : ov.raw().items()) {
    const Field f = ov.Key(item.key());
    if (item.key() == "face_size")
      m.face_size = int(f.Whole(1, scene::kMaxProbeFaceSize));
    else if (item.key() == "layers" && version > 1)
      m.layers = int(f.Whole(1, scene::kMaxProbeLayers));
    else if (item.key() == "model")
      m.model = f.Model();
    else
      f.Fail(version > 1 ? "unknown field (expected face_size, layers or model)"
                         : "unknown field (expected face_size or model)");
  }
  const Field ps = r.Key("probes");
  if (!ps.raw().is_array()) ps.Fail("expected an array, got " + std::string(ps.raw().type_name()));
  std::set<std::string> objects, files;
  for (std::size_t i = 0; i < ps.raw().size(); ++i) {
    const Field p = ps.At(i);
    if (version > 1)
      p.Keys({"object", "index", "probe", "face_size", "hash", "texels", "file"},
             {"model", "layers"});
    else
      p.Keys({"object", "index", "probe", "face_size", "hash", "texels", "file"}, {"model"});
    BakeEntry e;
    e.object = p.Key("object").String();
    if (!objects.insert(e.object).second)
      p.Key("object").Fail("a second probe for object \"" + e.object + "\"");
    e.plan.object = std::size_t(p.Key("index").Whole(0, std::numeric_limits<int>::max()));
    e.plan.center = p.Key("probe").Vec3();
    e.plan.face_size = int(p.Key("face_size").Whole(1, scene::kMaxProbeFaceSize));
    if (m.face_size && e.plan.face_size != *m.face_size)
      p.Key("face_size").Fail("not the bake's --face-size " + std::to_string(*m.face_size));
    e.plan.layers =
        p.raw().contains("layers") ? int(p.Key("layers").Whole(2, scene::kMaxProbeLayers)) : 1;
    if (m.layers && e.plan.layers != *m.layers)
      p.Key("layers").Fail("not the bake's --near-field-layers " + std::to_string(*m.layers));
    if (p.raw().contains("model")) e.model = p.Key("model").Model();
    if (m.model && e.model && *e.model != *m.model)
      p.Key("model").Fail("not the bake's --model " + std::string(scene::ModelName(*m.model)));
    e.hash = p.Key("hash").Hash();
    e.texels = p.Key("texels").Hash();
    e.file = p.Key("file").String();
    if (e.file.empty() || e.file == "." || e.file == ".." || e.file.size() > 255 ||
        e.file.find_first_of(std::string("/\\\0", 3)) != std::string::npos)
      p.Key("file").Fail("expected a file name in the bake's folder (no folder, no NUL)");
    if (!files.insert(e.file).second) p.Key("file").Fail("a second probe in the same file");
    m.probes.push_back(std::move(e));
  }
  return m;
}

std::string NameList(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < 8; ++i)
    s += (i ? ", \"" : "\"") + names[i] + "\"";
  if (names.size() > 8) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return names.empty() ? "none" : s;
}

// The probe in file `path` of `entry`: every check ReadBake lists for the file.
Expected<scene::DistanceProbe> ReadProbeFile(const fs::path& path, const BakeEntry& entry) {
  const std::string object = "object \"" + entry.object + "\": ";
  const std::string what = object + "probe file " + Quoted(path);
  if (Status st = CheckInputFile(path, "probe file of object \"" + entry.object + "\""); !st)
    return st.error();
  const int n = entry.plan.face_size;
  const bool layered = entry.plan.layers > 1;
  const std::string expected =
      "expected " + std::to_string(6 * n) + " x " + std::to_string(n) + " pixels with " +
      (layered ? "8 channels a layer (R, G, B, Z, N.X, N.Y, N.Z, id; then L1.R ...), up to " +
                     std::to_string(entry.plan.layers) + " layers"
               : std::string("4 channels R, G, B, Z")) +
      " (hstrip, face size " + std::to_string(n) + " as the manifest says)";
  Expected<io::ImageSize> size = io::ProbeImage(path.string());
  if (!size) return Error{object + size.error().message};
  const int channels = size->channels;
  const bool channels_ok =
      layered ? channels % 8 == 0 && channels >= 8 && channels <= 8 * entry.plan.layers
              : channels == 4;
  if (size->width != 6 * n || size->height != n || !channels_ok)
    return Error{what + ": " + std::to_string(size->width) + " x " + std::to_string(size->height) +
                 " pixels with " + std::to_string(size->channels) + " channels; " + expected};
  Expected<io::Image> image = io::ReadImage(path.string());
  if (!image) return Error{object + image.error().message};
  if (image->source_type != io::PixelType::float32)
    return Error{what + ": stored as " + std::string(io::PixelTypeName(image->source_type)) +
                 "; a probe is stored as 32-bit float"};
  const std::vector<std::string> names = ChannelNames(channels);
  std::vector<int> index(names.size(), -1);
  for (std::size_t c = 0; c < names.size(); ++c) {
    for (int k = 0; k < image->channels; ++k)
      if (k < int(image->channel_names.size()) && image->channel_names[k] == names[c]) index[c] = k;
    if (index[c] < 0) return Error{what + ": no channel " + names[c] + "; " + expected};
  }
  Expected<envmap::CubeMap> cube = envmap::UnpackCube(*image, kLayout, Quoted(path));
  if (!cube) return Error{object + cube.error().message};
  envmap::CubeMap packed = envmap::MakeCubeMap(n, channels);
  const int stride = channels == 4 ? 4 : 8;
  for (int f = 0; f < 6; ++f)
    for (std::size_t t = 0; t < std::size_t(n) * n; ++t) {
      const float* src = cube->faces[f].data() + t * cube->channels;
      float* dst = packed.faces[f].data() + t * channels;
      for (int c = 0; c < channels; ++c) dst[c] = src[index[c]];
      for (int c = 3; c < channels; c += stride)
        if (dst[c] >= kFarZ) dst[c] = std::numeric_limits<float>::infinity();
    }
  if (Status st = CheckTexels(packed, what); !st) return st.error();
  if (TexelHash(packed) != entry.texels)
    return Error{what + ": its texels are not those the bake wrote (texels " +
                 HashHex(TexelHash(packed)) + ", the manifest says " + HashHex(entry.texels) +
                 "): the file was changed or damaged after the bake; bake again"};
  // (With the lookup's acceleration data, as a baked probe has.)
  return scene::UnpackProbeTexels(entry.plan.center, packed);
}

}  // namespace

Expected<BakeRead> ReadBake(const fs::path& dir, const scene::Scene& scene,
                            const std::vector<ProbePlan>& plans, scene::RenderModel model) {
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st))
    return Error{"bake folder not found: " + Quoted(dir) +
                 " (no such folder; lensmap bake SCENE -o FOLDER writes one)"};
  if (!fs::is_directory(st))
    return Error{"bake " + Quoted(dir) + " is not a folder (lensmap bake writes a folder)"};
  const fs::path manifest_path = dir / kManifestName;
  std::string text;
  Expected<json> root = ReadJsonFile(manifest_path, "bake manifest", &text);
  if (!root) return root.error();
  BakeRead read;
  read.files.push_back(manifest_path);
  try {
    read.manifest = ParseManifest(*root);
  } catch (const ManifestFailure& f) {
    return Error{Located(manifest_path, text, f.where, f.what)};
  }
  const BakeManifest& m = read.manifest;
  auto at = [&](std::size_t i, const char* key, const std::string& what) {
    std::vector<JsonStep> where = {std::string("probes"), i};
    if (key) where.emplace_back(std::string(key));
    return Error{Located(manifest_path, text, where, what)};
  };
  const std::string again = "; bake again (lensmap bake)";
  // A bake of another scene: none of its objects is one of this scene's.
  std::vector<std::string> baked_names, scene_names;
  bool any_known = false;
  for (const BakeEntry& e : m.probes) {
    baked_names.push_back(e.object);
    for (const scene::Object& o : scene.objects) any_known = any_known || o.name == e.object;
  }
  for (const ProbePlan& p : plans) scene_names.push_back(scene.objects[p.object].name);
  if (!plans.empty() && !m.probes.empty() && !any_known)
    return Error{manifest_path.string() + ": a bake of another scene (\"" + m.scene +
                 "\"): its probes are for objects " + NameList(baked_names) +
                 ", none of which is in this scene, whose probes are for " + NameList(scene_names)};
  for (const ProbePlan& plan : plans) {
    const std::string& name = scene.objects[plan.object].name;
    const std::string obj = "object \"" + name + "\": ";
    std::size_t i = 0;
    while (i < m.probes.size() && m.probes[i].object != name) ++i;
    if (i == m.probes.size())
      return Error{manifest_path.string() + ": stale bake: " + obj +
                   "no probe in the bake, which has probes for " + NameList(baked_names) +
                   " (the scene changed since the bake, or it was baked with --near-field off)" +
                   again};
    const BakeEntry& e = m.probes[i];
    const std::string stale = "stale bake: " + obj;
    if (e.plan.object != plan.object)
      return at(i, "index",
                stale + "it is object " + std::to_string(plan.object) + " in the scene, " +
                    std::to_string(e.plan.object) + " in the bake (the objects changed)" + again);
    if (e.plan.center != plan.center)
      return at(i, "probe",
                stale + "its probe point is " + Point(plan.center) + " in the scene, " +
                    Point(e.plan.center) + " in the bake (the object or its probe moved)" + again);
    if (!m.face_size && e.plan.face_size != plan.face_size)
      return at(i, "face_size",
                stale + "its face size is " + std::to_string(plan.face_size) + " in the scene, " +
                    std::to_string(e.plan.face_size) + " in the bake" + again);
    if (!m.layers && e.plan.layers != plan.layers)
      return at(i, nullptr,
                stale + "its layers are " + std::to_string(plan.layers) + " in the scene, " +
                    std::to_string(e.plan.layers) + " in the bake" + again);
    if (!m.model && e.model && *e.model != model)
      return at(i, "model",
                obj + "glass in its probe was shaded with " +
                    std::string(scene::ModelName(*e.model)) + " (the scene's model then), this " +
                    "render's model is " + std::string(scene::ModelName(model)) +
                    "; bake again with --model " + std::string(scene::ModelName(model)));
    ProbePlan baked = plan;
    baked.face_size = e.plan.face_size;
    baked.layers = e.plan.layers;
    const std::uint64_t now = ProbeHash(scene, baked, e.model.value_or(model));
    if (now != e.hash)
      return at(i, "hash",
                stale +
                    "the scene or its inputs (meshes, materials, textures, the environment) "
                    "changed since the bake (hash " +
                    HashHex(e.hash) + ", now " + HashHex(now) + ")" +
                    (m.model ? " (or the render lacks the bake's --model " +
                                   std::string(scene::ModelName(*m.model)) +
                                   ", which overrides the objects' own models)"
                             : "") +
                    again);
    Expected<scene::DistanceProbe> probe = ReadProbeFile(dir / e.file, e);
    if (!probe) return probe.error();
    read.files.push_back(dir / e.file);
    read.probes.push_back(baked);
    read.maps.push_back(std::make_shared<const scene::DistanceProbe>(std::move(*probe)));
  }
  read.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return read;
}

void AttachProbes(scene::Scene& scene, const BakeRead& read) {
  for (std::size_t i = 0; i < read.probes.size(); ++i)
    scene.objects[read.probes[i].object].probe = read.maps[i];
}

}  // namespace lensmap::nearfield
