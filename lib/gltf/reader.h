// lensmap gltf — the reader of one glTF asset (ReadAsset), shared by lib/gltf/*.cpp; internal.
//
// One document: the JSON text parsed once (core/json_read: duplicate keys refused), every check
// and message reading that tree and locating itself in the text; tinygltf's model is built from
// the checked tree (gltf.cpp), never from text, and read for the accessors, meshes, nodes,
// cameras and images. tinygltf, Draco and meshoptimizer are included by the .cpp files that
// need them, never here (tinygltf::Model is only declared). The parts, each in its file:
//   gltf.cpp        the steps, tinygltf's model of the tree, located messages, ReadAsset
//   container.cpp   the file (a GLB's chunks or the JSON text), data URIs, the buffers read
//   validation.cpp  the located checks of the tree before the model is built of it
//   accessors.cpp   buffer views' bytes (EXT_meshopt_compression decoded), accessors, indices
//   primitives.cpp  primitives to meshes (KHR_draco_mesh_compression decoded)
//   materials.cpp   materials, their textures and images
//   nodes.cpp       the scene's nodes: transforms, instances, animation channels, bounds
//   cameras.cpp     camera nodes and their animation, ChooseCamera, CameraAnimation
#pragma once

#include <glm/mat4x4.hpp>
#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "gltf/gltf.h"
#include "scene/material.h"
#include "scene/texture.h"

namespace tinygltf {
class Model;
}

namespace lensmap::gltf::detail {

namespace fs = std::filesystem;
using nlohmann::json;
using Path = std::vector<JsonStep>;

// Extensions read (docs/gltf.md).
inline const std::set<std::string> kSupported = {"KHR_materials_transmission",
                                                 "KHR_materials_volume",
                                                 "KHR_materials_ior",
                                                 "KHR_materials_dispersion",
                                                 "KHR_materials_emissive_strength",
                                                 "KHR_draco_mesh_compression",
                                                 "EXT_meshopt_compression",
                                                 "KHR_mesh_quantization",
                                                 "KHR_texture_transform"};

// ---- Located failures -------------------------------------------------------------------------

// Thrown inside the reader only; ReadAsset turns it into an Error.
struct Failure {
  Path path;
  std::string message;
};
[[noreturn]] inline void Fail(Path path, std::string message) {
  throw Failure{std::move(path), std::move(message)};
}

inline Path At(Path p, const char* key) {
  p.emplace_back(std::string(key));
  return p;
}
inline Path At(Path p, const std::string& key) {
  p.emplace_back(key);
  return p;
}
inline Path At(Path p, std::size_t i) {
  p.emplace_back(i);
  return p;
}
inline Path Root(const char* key, std::size_t i) {
  return At(At(Path{}, key), i);
}

// ---- JSON values with located checks (validation.cpp) -----------------------------------------

// o[key], a null value when o is no object or has no such key.
const json& Member(const json& o, const char* key);
// o[key] in [lo, hi], `def` when it is absent.
double Number(const json& o, const char* key, double def, const Path& where, double lo, double hi);
// o[key], an index into `count` things called `what`; -1 when absent and not required.
long long Index(const json& o, const char* key, const Path& where, std::size_t count,
                const char* what, bool required = true);
// o[key], a whole number >= 0; `def` when absent and not required.
std::uint64_t Unsigned(const json& o, const char* key, std::uint64_t def, const Path& where,
                       bool required = false);
// o[key], an array of def.size() numbers in [lo, hi]; `def` when absent.
std::vector<double> Numbers(const json& o, const char* key, std::vector<double> def,
                            const Path& where, double lo, double hi);

// ---- URIs (container.cpp) ---------------------------------------------------------------------

bool IsDataUri(const std::string& uri);
// "data:[MIME][;base64],PAYLOAD", base64 only: the bytes and the MIME type, or why not.
std::vector<unsigned char> DecodeDataUri(const std::string& uri, std::string& mime,
                                         const Path& where);
// A relative URI reference to a file beside the glTF: percent-decoded.
std::string DecodeUriPath(const std::string& uri, const Path& where);

// ---- The reader -------------------------------------------------------------------------------

struct MappedMaterial {
  scene::Material material;
  int texture = -1;  // the baseColor or emissive texture's index
  json texture_info;
  Path texture_path;
};

class Reader {
 public:
  Reader(const fs::path& path, const ReadOptions& options);
  ~Reader();

  Asset Run();

  // "FILE[:LINE:COL]: PATH: message", the line and column of a .gltf's JSON text.
  std::string Locate(const Path& where, const std::string& message) const;

 private:
  // gltf.cpp: the document.
  void Warn(const Path& where, const std::string& message);
  const json& Array(const char* key) const { return Member(root_, key); }
  std::size_t Count(const char* key) const {
    const json& a = Array(key);
    return a.is_array() ? a.size() : 0;
  }
  void BuildModel();

  // container.cpp
  void ReadFile();
  void ReadGlb(const std::string& b);
  void LoadBuffers();

  // validation.cpp
  void CheckExtensions();
  void CheckBufferViews();
  void CheckImages();
  void CheckStructure();
  void CheckAnimation(const json& an, const Path& where);
  void WarnAnimationPointer(const Path& where);

  // accessors.cpp
  struct Bytes {
    const unsigned char* data = nullptr;
    std::size_t size = 0;
    std::size_t stride = 0;  // the view's byteStride (0: tightly packed)
  };
  Bytes ViewBytes(std::size_t v);
  std::vector<unsigned char> DecodeMeshopt(std::size_t v, const json& mo);
  std::vector<double> ReadAccessor(std::size_t a, const Path& where, int type, bool integers,
                                   bool normalized_only, std::size_t* count_out);
  std::vector<std::uint32_t> ReadIndices(std::size_t a, const Path& where, std::size_t vertices);

  // primitives.cpp
  std::shared_ptr<const mesh::TriangleMesh> MeshOf(std::size_t m, std::size_t p);
  std::shared_ptr<const mesh::TriangleMesh> BuildPrimitive(std::size_t m, std::size_t p);
  void DecodeDraco(const json& ext, const Path& where, std::vector<double>& pos,
                   std::vector<double>& nrm, std::vector<double>& uv,
                   std::vector<std::uint32_t>& idx);

  // materials.cpp
  const MappedMaterial& MaterialOf(int index);
  MappedMaterial MapMaterial(std::size_t i);
  scene::Glass MapGlass(const json& m, const Path& where, double transmission, double roughness,
                        const std::vector<double>& base, bool emits);
  scene::MaterialTexture TextureOf(const MappedMaterial& mm);
  std::shared_ptr<const scene::Texture> ImageOf(std::size_t i);

  // nodes.cpp
  void ReadAnimations();
  Sampler ReadSampler(std::size_t a, std::size_t s, bool rotation);
  void CheckNodeGraph();
  void Traverse();
  void Visit(std::size_t node, const glm::dmat4& parent, const Path& from,
             std::vector<std::size_t>& stack, bool moving);
  NodeTransform LocalTransform(std::size_t i);
  void InstanceMesh(std::size_t node, std::size_t m, const glm::dmat4& world, bool moving);
  void Bounds();

  // cameras.cpp
  void InstanceCamera(std::size_t node, std::size_t c, const NodeTransform& local,
                      const glm::dmat4& world);
  void AnimateCamera(CameraNode& cn);

  // The file and its document.
  fs::path path_;
  ReadOptions options_;
  Asset asset_;
  std::string text_;  // the JSON text (a GLB's JSON chunk)
  bool binary_ = false;
  std::vector<unsigned char> bin_;
  bool has_bin_ = false;
  json root_;
  std::unique_ptr<tinygltf::Model> model_;
  std::set<std::string> warned_;

  // The buffers as read (handed to the model), and the images' data URIs decoded.
  std::vector<std::vector<unsigned char>> buffers_;
  std::vector<bool> fallback_;  // EXT_meshopt_compression's fallback buffers, never read
  std::vector<std::uint64_t> lengths_;
  std::vector<std::vector<unsigned char>> image_bytes_;
  std::vector<bool> embedded_;  // the images given by a data URI

  // What has been decoded, once each.
  std::map<std::size_t, std::vector<unsigned char>> meshopt_;
  std::map<std::pair<std::size_t, std::size_t>, std::shared_ptr<const mesh::TriangleMesh>> meshes_;
  std::set<std::pair<std::size_t, std::size_t>> flat_;  // primitives given flat normals
  std::map<int, MappedMaterial> materials_;
  std::map<std::size_t, std::shared_ptr<const scene::Texture>> images_;

  // The traversal.
  std::set<std::string> names_;
  long long instances_ = 0;
  // Per animation, the nodes whose translation, rotation, scale it animates: their samplers.
  std::vector<std::map<std::size_t, std::array<int, 3>>> targets_;
  std::set<std::size_t> animated_;    // every node a channel targets
  std::vector<NodeTransform> chain_;  // the ancestors of the node visited
  std::vector<std::string> moving_;   // the objects under an animated node
  bool pointer_warned_ = false;
};

}  // namespace lensmap::gltf::detail
