// lensmap gltf — ReadAsset's steps, and tinygltf's model built from the checked JSON tree.
#include "gltf/gltf.h"

// (Before tinygltf's implementation, which includes nlohmann/json.hpp with hidden visibility.)
#include "gltf/reader.h"

#include <fstream>  // (tiny_gltf.h uses it without including it when TINYGLTF_NO_FS is set)

// tinygltf: the implementation here and nowhere else, configured for lensmap_gltf as a whole
// (lib/CMakeLists.txt: no file system access, no stb image loader or writer, no external
// images). Its per-object parsers build the model from the reader's tree.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <sstream>

namespace lensmap::gltf {
namespace detail {
namespace {

// Keeps an embedded image's bytes for io/ (data URIs and buffer views, checked before).
bool KeepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// KHR_lights_punctual's lights, parsed as LoadFromString parses them (and not rendered).
bool ParseLights(const json& extensions, tinygltf::Model& model, std::string& err) {
  if (!extensions.is_object()) return true;
  for (const auto& [key, value] : extensions.items()) {
    if (key != "KHR_lights_punctual" || !value.is_object() || !value.contains("lights")) continue;
    const json& lights = value.at("lights");
    if (!lights.is_array()) continue;
    for (const json& light : lights)
      if (!tinygltf::ParseLight(&model.lights.emplace_back(), &err, light, false)) return false;
  }
  return true;
}

}  // namespace

Reader::Reader(const fs::path& path, const ReadOptions& options)
    : path_(path), options_(options), model_(std::make_unique<tinygltf::Model>()) {
  asset_.path = path;
}

Reader::~Reader() = default;

Asset Reader::Run() {
  ReadFile();
  CheckExtensions();
  LoadBuffers();
  CheckBufferViews();
  CheckImages();
  CheckStructure();
  BuildModel();
  ReadAnimations();
  Traverse();
  Bounds();
  return std::move(asset_);
}

std::string Reader::Locate(const Path& where, const std::string& message) const {
  std::ostringstream s;
  s << path_.string();
  if (!binary_)
    if (const auto pos = LocateJsonValue(text_, where)) s << ':' << pos->line << ':' << pos->column;
  if (!where.empty()) s << ": " << JsonPathString(where);
  s << ": " << message;
  return s.str();
}

void Reader::Warn(const Path& where, const std::string& message) {
  const std::string w = Locate(where, message);
  if (warned_.insert(w).second) asset_.warnings.push_back(w);
}

// -- tinygltf's model of the checked tree: each object parsed by tinygltf's own parser of it, in
// the order of TinyGLTF::LoadFromString, with one error text, so that what tinygltf refuses
// after the checks (a sparse accessor without its indices, a skin without joints, a material's
// emissiveFactor of 2 numbers, ...) is refused as before and says the same. The buffers are
// handed over as read; an image's data URI is decoded already (image_bytes_), so tinygltf sees
// it as the external image "embedded". Parsed without a use here, and refusing nothing:
// buffers, scenes, textures and samplers.
void Reader::BuildModel() {
  tinygltf::Model& model = *model_;
  std::string err, warn;
  constexpr bool kKeepJson = false;  // (tinygltf's store_original_json_for_extras_and_extensions)
  auto each = [&](const char* key, auto&& parse) {
    const json& list = Array(key);
    if (!list.is_array()) return true;
    for (std::size_t i = 0; i < list.size(); ++i)
      if (!parse(list[i], i)) return false;
    return true;
  };
  model.buffers.resize(buffers_.size());
  for (std::size_t i = 0; i < buffers_.size(); ++i) model.buffers[i].data.swap(buffers_[i]);
  buffers_.clear();
  tinygltf::LoadImageDataFunction keep = &KeepImageBytes;
  const bool ok =
      each("bufferViews",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseBufferView(&model.bufferViews.emplace_back(), &err, o,
                                              kKeepJson);
           }) &&
      each("accessors",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseAccessor(&model.accessors.emplace_back(), &err, o, kKeepJson);
           }) &&
      each("meshes",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseMesh(&model.meshes.emplace_back(), &model, &err, o, kKeepJson);
           }) &&
      each("nodes",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseNode(&model.nodes.emplace_back(), &err, o, kKeepJson);
           }) &&
      each("materials",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseMaterial(&model.materials.emplace_back(), &err, o, kKeepJson);
           }) &&
      each("images",
           [&](const json& o, std::size_t i) {
             json embedded;
             if (embedded_[i]) {
               embedded = json::object();
               for (const auto& [key, value] : o.items())
                 if (key != "uri") embedded[key] = value;
               embedded["uri"] = "embedded";
             }
             tinygltf::Image& image = model.images.emplace_back();
             if (!tinygltf::ParseImage(&image, int(i), &err, &warn, embedded_[i] ? embedded : o,
                                       kKeepJson, "", nullptr, &keep, nullptr))
               return false;
             // A buffer view's bytes (CheckImages and CheckBufferViews checked the range).
             if (image.bufferView != -1) {
               const tinygltf::BufferView& view = model.bufferViews[std::size_t(image.bufferView)];
               const auto& data = model.buffers[std::size_t(view.buffer)].data;
               KeepImageBytes(&image, int(i), &err, &warn, 0, 0, &data[view.byteOffset],
                              int(view.byteLength), nullptr);
             }
             return true;
           }) &&
      each("animations",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseAnimation(&model.animations.emplace_back(), &err, o, kKeepJson);
           }) &&
      each("skins",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseSkin(&model.skins.emplace_back(), &err, o, kKeepJson);
           }) &&
      each("cameras",
           [&](const json& o, std::size_t) {
             return tinygltf::ParseCamera(&model.cameras.emplace_back(), &err, o, kKeepJson);
           }) &&
      ParseLights(Member(root_, "extensions"), model, err);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    for (char& c : err)
      if (c == '\n') c = ';';
    throw Error{path_.string() + ": " + (err.empty() ? "not a valid glTF asset" : err)};
  }
}

}  // namespace detail

bool IsGltfPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".gltf" || ext == ".glb";
}

Expected<Asset> ReadAsset(const std::filesystem::path& path, const ReadOptions& options) {
  detail::Reader reader(path, options);
  try {
    return reader.Run();
  } catch (const detail::Failure& f) {
    return Error{reader.Locate(f.path, f.message)};
  } catch (const Error& e) {
    return e;
  }
}

}  // namespace lensmap::gltf
