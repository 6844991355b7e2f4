#include "gltf/gltf.h"

#include <fstream>  // (tiny_gltf.h uses it without including it when TINYGLTF_NO_FS is set)

// tinygltf: the implementation here and nowhere else; no file system access of its own (every
// buffer is served by the reader below, checked first), no stb image loader or writer (images
// go through io/), external images left to the reader.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_FS
#include <tiny_gltf.h>

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "core/files.h"
#include "core/json_read.h"
#include "core/sequence.h"
#include "io/image.h"
#include "scene/material.h"
#include "scene/texture.h"

namespace lensmap::gltf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Path = std::vector<JsonStep>;

// A glTF file (its JSON with embedded data, or a GLB) larger than this is refused unread.
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t(1) << 30;
// All buffers together, and what one compressed buffer view may decode to.
constexpr std::uint64_t kMaxBufferBytes = std::uint64_t(2) << 30;
constexpr std::uint64_t kMaxDecodedBytes = std::uint64_t(1) << 30;
constexpr int kMaxNodeDepth = 1024;
constexpr long long kMaxNodeInstances = 1'000'000;

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;
constexpr const char* kAnimationPointer = "KHR_animation_pointer";
// The names the reader serves buffers under (tinygltf asks its file callbacks for them).
constexpr const char* kBufferScheme = "lensmap-buffer:";

// Extensions read (README: "glTF scenes").
const std::set<std::string> kSupported = {"KHR_materials_transmission",
                                          "KHR_materials_volume",
                                          "KHR_materials_ior",
                                          "KHR_materials_dispersion",
                                          "KHR_materials_emissive_strength",
                                          "KHR_draco_mesh_compression",
                                          "EXT_meshopt_compression",
                                          "KHR_mesh_quantization",
                                          "KHR_texture_transform"};

// Thrown inside the reader only; ReadAsset turns it into an Error.
struct Failure {
  Path path;
  std::string message;
};
[[noreturn]] void Fail(Path path, std::string message) {
  throw Failure{std::move(path), std::move(message)};
}

Path At(Path p, const char* key) {
  p.emplace_back(std::string(key));
  return p;
}
Path At(Path p, const std::string& key) {
  p.emplace_back(key);
  return p;
}
Path At(Path p, std::size_t i) {
  p.emplace_back(i);
  return p;
}
Path Root(const char* key, std::size_t i) {
  return At(At(Path{}, key), i);
}

std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// ---- JSON values with located checks ----------------------------------------------------------

const json& Member(const json& o, const char* key) {
  static const json kNull;
  return o.is_object() && o.contains(key) ? o.at(key) : kNull;
}
double Number(const json& o, const char* key, double def, const Path& where, double lo, double hi) {
  const json& v = Member(o, key);
  if (v.is_null()) return def;
  if (!v.is_number()) Fail(At(where, key), "expected a number, got " + std::string(v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) {
    std::ostringstream s;
    s << "expected a number in [" << lo << ", " << hi << "], got " << v.dump();
    Fail(At(where, key), s.str());
  }
  return x;
}
long long Index(const json& o, const char* key, const Path& where, std::size_t count,
                const char* what, bool required = true) {
  const json& v = Member(o, key);
  if (v.is_null()) {
    if (required) Fail(where, std::string("missing \"") + key + "\"");
    return -1;
  }
  if (!v.is_number_integer() || v.get<long long>() < 0)
    Fail(At(where, key), "expected an index, got " + v.dump());
  const long long i = v.get<long long>();
  if (std::uint64_t(i) >= count)
    Fail(At(where, key), std::string(what) + " " + std::to_string(i) +
                             " does not exist (the file has " + std::to_string(count) + ")");
  return i;
}
std::uint64_t Unsigned(const json& o, const char* key, std::uint64_t def, const Path& where,
                       bool required = false) {
  const json& v = Member(o, key);
  if (v.is_null()) {
    if (required) Fail(where, std::string("missing \"") + key + "\"");
    return def;
  }
  if (!v.is_number_integer() || v.get<long long>() < 0)
    Fail(At(where, key), "expected a whole number in [0, 2^63), got " + v.dump());
  return v.get<std::uint64_t>();
}
std::vector<double> Numbers(const json& o, const char* key, std::vector<double> def,
                            const Path& where, double lo, double hi) {
  const json& v = Member(o, key);
  if (v.is_null()) return def;
  if (!v.is_array() || v.size() != def.size())
    Fail(At(where, key), "expected an array of " + std::to_string(def.size()) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const json& e = v[i];
    if (!e.is_number() || !std::isfinite(e.get<double>()) || e.get<double>() < lo ||
        e.get<double>() > hi) {
      std::ostringstream s;
      s << "expected a number in [" << lo << ", " << hi << "], got " << e.dump();
      Fail(At(At(where, key), i), s.str());
    }
    out.push_back(e.get<double>());
  }
  return out;
}

// ---- Data URIs --------------------------------------------------------------------------------

int Base64Value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

bool IsDataUri(const std::string& uri) {
  return uri.rfind("data:", 0) == 0;
}

// "data:[MIME][;base64],PAYLOAD", base64 only: the bytes and the MIME type, or why not.
std::vector<unsigned char> DecodeDataUri(const std::string& uri, std::string& mime,
                                         const Path& where) {
  const std::size_t comma = uri.find(',');
  if (comma == std::string::npos) Fail(where, "bad data URI: no ',' before the data");
  const std::string head = uri.substr(5, comma - 5);
  const std::string kTag = ";base64";
  if (head.size() < kTag.size() || head.compare(head.size() - kTag.size(), kTag.size(), kTag) != 0)
    Fail(where, "bad data URI: only base64 data URIs are read (\"data:MIME;base64,...\")");
  mime = head.substr(0, head.size() - kTag.size());
  std::size_t end = uri.size();
  int padding = 0;
  while (end > comma + 1 && uri[end - 1] == '=' && padding < 2) --end, ++padding;
  const std::size_t n = end - comma - 1;
  if ((n + padding) % 4 != 0 && padding > 0)
    Fail(where, "bad data URI: the base64 data is " + std::to_string(n + padding) +
                    " characters, not a multiple of 4");
  if (n % 4 == 1) Fail(where, "bad data URI: the base64 data ends in a lone character");
  std::vector<unsigned char> out;
  out.reserve(n / 4 * 3 + 2);
  std::uint32_t acc = 0;
  int bits = 0;
  for (std::size_t i = comma + 1; i < end; ++i) {
    const int v = Base64Value(static_cast<unsigned char>(uri[i]));
    if (v < 0)
      Fail(where, "bad data URI: character " + std::to_string(i - comma - 1) +
                      " of the base64 data is not base64 ('" + std::string(1, uri[i]) + "')");
    acc = (acc << 6) | std::uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

// A relative URI reference to a file beside the glTF: percent-decoded.
std::string DecodeUriPath(const std::string& uri, const Path& where) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%') {
      if (i + 2 >= uri.size() || !std::isxdigit(static_cast<unsigned char>(uri[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(uri[i + 2])))
        Fail(where, "bad URI: '%' not followed by two hex digits");
      out.push_back(char(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  if (out.find('\0') != std::string::npos) Fail(where, "bad URI: it holds a NUL character");
  if (out.find("://") != std::string::npos)
    Fail(where, "only files beside the glTF are read, not " + uri);
  return out;
}

// ---- tinygltf's callbacks ---------------------------------------------------------------------

struct Served {
  std::vector<std::vector<unsigned char>>* buffers = nullptr;
};

bool ServedIndex(const std::string& name, std::size_t& index) {
  const std::size_t at = name.find(kBufferScheme);
  if (at == std::string::npos) return false;
  index = std::stoul(name.substr(at + std::strlen(kBufferScheme)));
  return true;
}
bool FileExists(const std::string& name, void* user) {
  std::size_t i;
  return ServedIndex(name, i) && i < static_cast<Served*>(user)->buffers->size();
}
std::string ExpandFilePath(const std::string& name, void*) {
  return name;
}
bool ReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& name,
                   void* user) {
  std::size_t i;
  auto& buffers = *static_cast<Served*>(user)->buffers;
  if (!ServedIndex(name, i) || i >= buffers.size()) {
    if (err) *err = "no such buffer";
    return false;
  }
  out->swap(buffers[i]);
  return true;
}
bool WriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&,
                    void*) {
  if (err) *err = "not written";
  return false;
}
// Keeps an embedded image's bytes for io/ (data URIs and buffer views, checked before).
bool KeepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// ---- The reader -------------------------------------------------------------------------------

struct MappedMaterial {
  scene::Material material;
  int texture = -1;  // the baseColor or emissive texture's index
  json texture_info;
  Path texture_path;
};

const char* TypeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    case TINYGLTF_TYPE_MAT2:
      return "MAT2";
    case TINYGLTF_TYPE_MAT3:
      return "MAT3";
    case TINYGLTF_TYPE_MAT4:
      return "MAT4";
  }
  return "an unknown type";
}

class Reader {
 public:
  Reader(const fs::path& path, const ReadOptions& options) : path_(path), options_(options) {
    asset_.path = path;
  }

  Asset Run() {
    ReadFile();
    CheckExtensions();
    LoadBuffers();
    CheckBufferViews();
    CheckImages();
    CheckStructure();
    Parse();
    ReadAnimations();
    Traverse();
    Bounds();
    return std::move(asset_);
  }

  std::string Locate(const Path& where, const std::string& message) const {
    std::ostringstream s;
    s << path_.string();
    if (!binary_)
      if (const auto pos = LocateJsonValue(text_, where))
        s << ':' << pos->line << ':' << pos->column;
    if (!where.empty()) s << ": " << JsonPathString(where);
    s << ": " << message;
    return s.str();
  }

 private:
  void Warn(const Path& where, const std::string& message) {
    const std::string w = Locate(where, message);
    if (warned_.insert(w).second) asset_.warnings.push_back(w);
  }
  const json& Array(const char* key) const { return Member(root_, key); }
  std::size_t Count(const char* key) const {
    const json& a = Array(key);
    return a.is_array() ? a.size() : 0;
  }

  // -- The file: a GLB's chunks, or the JSON text.
  void ReadFile() {
    auto bytes = ReadInputFile(path_, "glTF file", kMaxFileBytes);
    if (!bytes) throw bytes.error();
    asset_.inputs.push_back(path_);
    const std::string& b = *bytes;
    std::string ext = path_.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    binary_ = ext == ".glb" || (b.size() >= 4 && U32(b, 0) == kGlbMagic);
    if (!binary_) {
      text_ = std::move(*bytes);
    } else {
      ReadGlb(b);
    }
    auto parsed = ParseJson(text_, binary_ ? path_.string() + " (JSON chunk)" : path_.string());
    if (!parsed) throw parsed.error();
    root_ = std::move(*parsed);
    if (!root_.is_object()) Fail({}, "expected a JSON object (a glTF asset)");
    const json& version = Member(Member(root_, "asset"), "version");
    if (!version.is_string())
      Fail({std::string("asset")}, "missing \"version\" (a glTF 2.0 asset)");
    if (version.get<std::string>().rfind("2.", 0) != 0)
      Fail(At(Path{std::string("asset")}, "version"),
           "glTF " + version.get<std::string>() + " is not read (glTF 2.0 only)");
  }

  void ReadGlb(const std::string& b) {
    auto at = [&](std::size_t byte, const std::string& m) {
      throw Error{path_.string() + ": byte " + std::to_string(byte) + ": " + m};
    };
    if (b.size() < 12)
      at(0,
         "truncated GLB: " + std::to_string(b.size()) + " bytes, shorter than the 12-byte header");
    if (U32(b, 0) != kGlbMagic) at(0, "not a GLB file (it does not start with \"glTF\")");
    if (U32(b, 4) != 2) at(4, "GLB version " + std::to_string(U32(b, 4)) + " (expected 2)");
    const std::uint64_t length = U32(b, 8);
    if (length > b.size())
      at(8, "truncated GLB: the header says " + std::to_string(length) + " bytes, the file holds " +
                std::to_string(b.size()));
    std::uint64_t offset = 12;
    for (int chunk = 0; offset < length; ++chunk) {
      if (offset + 8 > length)
        at(offset, "truncated GLB: chunk " + std::to_string(chunk) +
                       "'s 8-byte header runs past the end at byte " + std::to_string(length));
      const std::uint64_t size = U32(b, offset);
      const std::uint32_t type = U32(b, offset + 4);
      const char* name = type == kChunkJson ? "JSON" : type == kChunkBin ? "BIN" : "unknown";
      if (offset + 8 + size > length)
        at(offset, "truncated GLB: chunk " + std::to_string(chunk) + " (" + name + ") holds " +
                       std::to_string(size) + " bytes, past the end at byte " +
                       std::to_string(length));
      if (chunk == 0 && type != kChunkJson) at(offset, "the first GLB chunk is not JSON");
      if (chunk == 0) text_ = b.substr(offset + 8, size);
      if (chunk == 1 && type == kChunkBin) {
        bin_.assign(b.begin() + std::ptrdiff_t(offset + 8),
                    b.begin() + std::ptrdiff_t(offset + 8 + size));
        has_bin_ = true;
      }
      offset += 8 + size;
    }
    if (text_.empty() && offset == 12) at(12, "truncated GLB: no JSON chunk");
  }

  // -- extensionsRequired: every one read, else an error; extensionsUsed: a warning for each not
  // read.
  void CheckExtensions() {
    for (const char* key : {"extensionsRequired", "extensionsUsed"}) {
      const json& list = Array(key);
      if (list.is_null()) continue;
      if (!list.is_array()) Fail({std::string(key)}, "expected an array of extension names");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const Path where = Root(key, i);
        if (!list[i].is_string()) Fail(where, "expected an extension name");
        const std::string name = list[i].get<std::string>();
        if (kSupported.count(name)) continue;
        if (std::string(key) == "extensionsRequired")
          Fail(where,
               "extension \"" + name + "\" is required by the asset and not supported by lensmap");
        if (name == kAnimationPointer) {
          WarnAnimationPointer(where);
          continue;
        }
        Warn(where, "extension \"" + name + "\" is not supported: ignored");
      }
    }
  }

  // -- Buffers: checked and read here (data URIs, files beside the glTF, the GLB's BIN chunk),
  // then served to tinygltf by index.
  void LoadBuffers() {
    const json& buffers = Array("buffers");
    if (buffers.is_null()) return;
    if (!buffers.is_array()) Fail({std::string("buffers")}, "expected an array");
    std::uint64_t total = 0;
    buffers_.resize(buffers.size());
    fallback_.assign(buffers.size(), false);
    lengths_.assign(buffers.size(), 0);
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      const Path where = Root("buffers", i);
      const json& b = buffers[i];
      if (!b.is_object()) Fail(where, "expected an object");
      const std::uint64_t length = Unsigned(b, "byteLength", 0, where, true);
      if (length == 0) Fail(At(where, "byteLength"), "a buffer's byteLength must be at least 1");
      total += length;
      if (total > kMaxBufferBytes)
        Fail(At(where, "byteLength"),
             "the buffers add up to more than " + std::to_string(kMaxBufferBytes) + " bytes");
      lengths_[i] = length;
      const json& uri = Member(b, "uri");
      const bool fallback = Member(Member(Member(b, "extensions"), "EXT_meshopt_compression"),
                                   "fallback") == json(true);
      if (uri.is_null()) {
        if (fallback) {  // never read: the views on it are decompressed from another buffer
          fallback_[i] = true;
          buffers_[i].assign(1, 0);
          continue;
        }
        if (!binary_ || i != 0)
          Fail(where, "missing \"uri\" (only a GLB's first buffer, its BIN chunk, has none)");
        if (!has_bin_) Fail(where, "the GLB has no BIN chunk for buffer 0");
        if (length > bin_.size())
          Fail(At(where, "byteLength"), "byteLength " + std::to_string(length) +
                                            " exceeds the GLB's BIN chunk of " +
                                            std::to_string(bin_.size()) + " bytes");
        buffers_[i].assign(bin_.begin(), bin_.begin() + std::ptrdiff_t(length));
        continue;
      }
      if (!uri.is_string()) Fail(At(where, "uri"), "expected a string");
      const std::string u = uri.get<std::string>();
      if (IsDataUri(u)) {
        std::string mime;
        buffers_[i] = DecodeDataUri(u, mime, At(where, "uri"));
        if (buffers_[i].size() != length)
          Fail(At(where, "uri"), "the data URI holds " + std::to_string(buffers_[i].size()) +
                                     " bytes, byteLength says " + std::to_string(length));
      } else {
        const fs::path file = path_.parent_path() / DecodeUriPath(u, At(where, "uri"));
        if (Status st = CheckInputFile(file, "buffer file"); !st)
          Fail(At(where, "uri"), st.error().message);
        std::error_code ec;
        const std::uintmax_t size = fs::file_size(file, ec);
        if (ec || size != length)
          Fail(At(where, "byteLength"), "byteLength " + std::to_string(length) + ", but '" +
                                            file.string() + "' holds " + std::to_string(size) +
                                            " bytes");
        auto data = ReadInputFile(file, "buffer file", length);
        if (!data) Fail(At(where, "uri"), data.error().message);
        buffers_[i].assign(data->begin(), data->end());
        asset_.inputs.push_back(file);
      }
    }
    bin_.clear();
  }

  // -- Buffer views: inside their buffers, strides in range, meshopt's source in range.
  void CheckBufferViews() {
    const json& views = Array("bufferViews");
    if (views.is_null()) return;
    if (!views.is_array()) Fail({std::string("bufferViews")}, "expected an array");
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Path where = Root("bufferViews", i);
      const json& v = views[i];
      if (!v.is_object()) Fail(where, "expected an object");
      const auto buffer = std::size_t(Index(v, "buffer", where, buffers_.size(), "buffer"));
      const std::uint64_t offset = Unsigned(v, "byteOffset", 0, where);
      const std::uint64_t length = Unsigned(v, "byteLength", 0, where, true);
      if (length == 0)
        Fail(At(where, "byteLength"), "a bufferView's byteLength must be at least 1");
      const std::uint64_t stride = Unsigned(v, "byteStride", 0, where);
      if (!Member(v, "byteStride").is_null() && (stride < 4 || stride > 252 || stride % 4 != 0))
        Fail(At(where, "byteStride"),
             "byteStride " + std::to_string(stride) + " (expected a multiple of 4 in [4, 252])");
      const json& mo = Member(Member(v, "extensions"), "EXT_meshopt_compression");
      if (mo.is_object()) {
        const Path mw = At(At(where, "extensions"), "EXT_meshopt_compression");
        const auto source = std::size_t(Index(mo, "buffer", mw, buffers_.size(), "buffer"));
        if (fallback_[source])
          Fail(At(mw, "buffer"),
               "buffer " + std::to_string(source) + " is a fallback buffer with no data");
        const std::uint64_t mo_offset = Unsigned(mo, "byteOffset", 0, mw);
        const std::uint64_t mo_length = Unsigned(mo, "byteLength", 0, mw, true);
        if (mo_offset > lengths_[source] || mo_length > lengths_[source] - mo_offset)
          Fail(mw, "byteOffset " + std::to_string(mo_offset) + " + byteLength " +
                       std::to_string(mo_length) + " exceeds buffer " + std::to_string(source) +
                       " length " + std::to_string(lengths_[source]));
        continue;  // the view's own range is the decompressed data's, on a fallback buffer
      }
      if (fallback_[buffer])
        Fail(At(where, "buffer"),
             "buffer " + std::to_string(buffer) +
                 " is a fallback buffer with no data (EXT_meshopt_compression)");
      if (offset > lengths_[buffer] || length > lengths_[buffer] - offset)
        Fail(where, "byteOffset " + std::to_string(offset) + " + byteLength " +
                        std::to_string(length) + " exceeds buffer " + std::to_string(buffer) +
                        " length " + std::to_string(lengths_[buffer]));
    }
  }

  // -- Images: a data URI decoded here (and served as a buffer view would be), a buffer view in
  // range, or a file beside the glTF (read when a material uses it).
  void CheckImages() {
    const json& images = Array("images");
    if (images.is_null()) return;
    if (!images.is_array()) Fail({std::string("images")}, "expected an array");
    image_bytes_.resize(images.size());
    for (std::size_t i = 0; i < images.size(); ++i) {
      const Path where = Root("images", i);
      json& img = images_json_(i);
      if (!img.is_object()) Fail(where, "expected an object");
      const json& uri = Member(img, "uri");
      if (Member(img, "bufferView").is_null() == uri.is_null())
        Fail(where, "expected exactly one of \"uri\" and \"bufferView\"");
      if (!Member(img, "bufferView").is_null()) {
        const auto view = Index(img, "bufferView", where, Count("bufferViews"), "bufferView");
        if (Member(Member(Member(Array("bufferViews")[std::size_t(view)], "extensions"),
                          "EXT_meshopt_compression"),
                   "buffer")
                .is_number())
          Fail(At(where, "bufferView"),
               "an image in a compressed (EXT_meshopt_compression) bufferView");
        continue;
      }
      if (!uri.is_string()) Fail(At(where, "uri"), "expected a string");
      const std::string u = uri.get<std::string>();
      if (IsDataUri(u)) {
        std::string mime;
        image_bytes_[i] = DecodeDataUri(u, mime, At(where, "uri"));
        if (Member(img, "mimeType").is_null()) img["mimeType"] = mime;
        img["uri"] = "embedded";  // kept out of tinygltf, read from image_bytes_
      }
    }
  }
  json& images_json_(std::size_t i) { return root_["images"][i]; }

  // -- What tinygltf requires of accessors, meshes and cameras, checked first so that the
  // message says where.
  void CheckStructure() {
    auto each = [&](const char* key, auto&& check) {
      const json& a = Array(key);
      if (a.is_null()) return;
      if (!a.is_array()) Fail({std::string(key)}, "expected an array");
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (!a[i].is_object()) Fail(Root(key, i), "expected an object");
        check(a[i], Root(key, i));
      }
    };
    for (const char* key : {"materials", "nodes", "scenes", "textures", "samplers", "skins"})
      each(key, [](const json&, const Path&) {});
    each("animations", [&](const json& an, const Path& where) { CheckAnimation(an, where); });
    each("accessors", [&](const json& a, const Path& where) {
      const auto c = Unsigned(a, "componentType", 0, where, true);
      if (c != 5120 && c != 5121 && c != 5122 && c != 5123 && c != 5125 && c != 5126)
        Fail(At(where, "componentType"), "componentType " + std::to_string(c) +
                                             " (expected 5120, 5121, 5122, 5123, 5125 or 5126)");
      if (Unsigned(a, "count", 0, where, true) == 0)
        Fail(At(where, "count"), "count must be at least 1");
      const json& type = Member(a, "type");
      static const std::set<std::string> kTypes = {"SCALAR", "VEC2", "VEC3", "VEC4",
                                                   "MAT2",   "MAT3", "MAT4"};
      if (!type.is_string() || !kTypes.count(type.get<std::string>()))
        Fail(type.is_null() ? where : At(where, "type"),
             type.is_null() ? "missing \"type\""
                            : "expected SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3 or MAT4");
      if (!Member(a, "bufferView").is_null())
        Index(a, "bufferView", where, Count("bufferViews"), "bufferView");
      Unsigned(a, "byteOffset", 0, where);
    });
    each("meshes", [&](const json& m, const Path& where) {
      const json& prims = Member(m, "primitives");
      if (!prims.is_array() || prims.empty())
        Fail(prims.is_null() ? where : At(where, "primitives"),
             prims.is_null() ? "missing \"primitives\""
                             : "expected a non-empty array of primitives");
      for (std::size_t p = 0; p < prims.size(); ++p) {
        const Path pw = At(At(where, "primitives"), p);
        const json& attributes = Member(prims[p], "attributes");
        if (!attributes.is_object()) Fail(pw, "missing \"attributes\"");
        for (const auto& [name, index] : attributes.items())
          if (!index.is_number_integer() || index.get<long long>() < 0)
            Fail(At(At(pw, "attributes"), name), "expected an accessor index");
      }
    });
    each("cameras", [&](const json& c, const Path& where) {
      const json& type = Member(c, "type");
      if (type != json("perspective") && type != json("orthographic"))
        Fail(type.is_null() ? where : At(where, "type"),
             type.is_null() ? "missing \"type\"" : "expected \"perspective\" or \"orthographic\"");
      const std::string kind = type.get<std::string>();
      const Path kw = At(where, kind);
      const json& k = Member(c, kind.c_str());
      if (!k.is_object()) Fail(where, "missing \"" + kind + "\"");
      for (const char* key : kind == "perspective"
                                 ? std::vector<const char*>{"yfov", "znear"}
                                 : std::vector<const char*>{"xmag", "ymag", "zfar", "znear"}) {
        if (Member(k, key).is_null()) Fail(kw, std::string("missing \"") + key + "\"");
        Number(k, key, 0, kw, -1e30, 1e30);
      }
      if (kind == "perspective") {
        if (Number(k, "yfov", 0, kw, 0, 1e30) <= 0) Fail(At(kw, "yfov"), "expected a number > 0");
        if (Number(k, "znear", 0, kw, 0, 1e30) <= 0) Fail(At(kw, "znear"), "expected a number > 0");
      }
    });
  }

  // An animation's samplers and channels: indices in range, known paths, a target once.
  void CheckAnimation(const json& an, const Path& where) {
    const json& samplers = Member(an, "samplers");
    const json& channels = Member(an, "channels");
    for (const char* key : {"samplers", "channels"}) {
      const json& list = Member(an, key);
      if (list.is_null()) Fail(where, std::string("missing \"") + key + "\"");
      if (!list.is_array() || list.empty()) Fail(At(where, key), "expected a non-empty array");
    }
    for (std::size_t s = 0; s < samplers.size(); ++s) {
      const Path sw = At(At(where, "samplers"), s);
      const json& sj = samplers[s];
      if (!sj.is_object()) Fail(sw, "expected an object");
      Index(sj, "input", sw, Count("accessors"), "accessor");
      Index(sj, "output", sw, Count("accessors"), "accessor");
      const json& in = Member(sj, "interpolation");
      if (!in.is_null() && in != "LINEAR" && in != "STEP" && in != "CUBICSPLINE")
        Fail(At(sw, "interpolation"),
             "expected \"LINEAR\", \"STEP\" or \"CUBICSPLINE\", got " + in.dump());
    }
    std::set<std::pair<long long, std::string>> targets;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const Path cw = At(At(where, "channels"), c);
      const json& cj = channels[c];
      if (!cj.is_object()) Fail(cw, "expected an object");
      const json& sampler = Member(cj, "sampler");
      if (sampler.is_null()) Fail(cw, "missing \"sampler\"");
      if (!sampler.is_number_integer() || sampler.get<long long>() < 0 ||
          sampler.get<std::uint64_t>() >= samplers.size())
        Fail(At(cw, "sampler"), "sampler " + sampler.dump() +
                                    " does not exist (the animation has " +
                                    std::to_string(samplers.size()) + ")");
      const Path tw = At(cw, "target");
      const json& target = Member(cj, "target");
      if (!target.is_object())
        Fail(target.is_null() ? cw : tw,
             target.is_null() ? "missing \"target\"" : "expected an object");
      const json& path = Member(target, "path");
      static const std::set<std::string> kPaths = {"translation", "rotation", "scale", "weights",
                                                   "pointer"};
      if (!path.is_string() || !kPaths.count(path.get<std::string>()))
        Fail(path.is_null() ? tw : At(tw, "path"),
             path.is_null()
                 ? "missing \"path\""
                 : "expected \"translation\", \"rotation\", \"scale\" or \"weights\", got " +
                       path.dump());
      if (path == "pointer") continue;
      const long long node = Index(target, "node", tw, Count("nodes"), "node", false);
      if (node >= 0 && !targets.insert({node, path.get<std::string>()}).second)
        Fail(tw, "node " + std::to_string(node) + "'s " + path.get<std::string>() +
                     " is the target of an earlier channel of the animation too (glTF allows one)");
    }
  }

  void WarnAnimationPointer(const Path& where) {
    if (pointer_warned_) return;
    pointer_warned_ = true;
    Warn(where,
         "KHR_animation_pointer is not supported: what it animates (a camera's yfov, "
         "materials, lights) stays as the file gives it");
  }

  // -- Animations: every channel of a node's translation, rotation or scale read and checked
  // (each sampler once), the targets kept for the traversal; morph target weights and other
  // properties are not rendered.
  void ReadAnimations() {
    const json& animations = Array("animations");
    targets_.resize(animations.size());
    for (std::size_t a = 0; a < animations.size(); ++a) {
      const json& channels = animations[a].at("channels");
      std::map<std::pair<std::size_t, bool>, int> read;  // (sampler, rotation): its index
      for (std::size_t c = 0; c < channels.size(); ++c) {
        const Path tw = At(At(At(Root("animations", a), "channels"), c), "target");
        const json& target = channels[c].at("target");
        const std::string path = target.at("path").get<std::string>();
        if (path == "pointer") {
          WarnAnimationPointer(tw);
          continue;
        }
        if (!target.contains("node")) continue;  // (glTF: such a channel is ignored)
        const auto node = target.at("node").get<std::size_t>();
        animated_.insert(node);
        if (path == "weights") continue;
        if (Member(Array("nodes")[node], "matrix").is_array())
          Fail(At(tw, "node"), "node " + std::to_string(node) +
                                   " has a \"matrix\": an animated node has translation, rotation "
                                   "and scale instead (glTF)");
        const bool rotation = path == "rotation";
        const auto s = channels[c].at("sampler").get<std::size_t>();
        auto it = read.find({s, rotation});
        if (it == read.end()) {
          asset_.samplers.push_back(ReadSampler(a, s, rotation));
          it = read.emplace(std::pair{s, rotation}, int(asset_.samplers.size()) - 1).first;
        }
        auto& slots = targets_[a].emplace(node, std::array<int, 3>{-1, -1, -1}).first->second;
        slots[path == "translation" ? 0 : rotation ? 1 : 2] = it->second;
      }
    }
  }

  Sampler ReadSampler(std::size_t a, std::size_t s, bool rotation) {
    const Path where = At(At(Root("animations", a), "samplers"), s);
    const json& sj = Array("animations")[a]["samplers"][s];
    Sampler out;
    out.rotation = rotation;
    const json& in = Member(sj, "interpolation");
    out.interpolation = in == "STEP"          ? Interpolation::step
                        : in == "CUBICSPLINE" ? Interpolation::cubic_spline
                                              : Interpolation::linear;
    const auto input = std::size_t(sj.at("input").get<long long>());
    const auto output = std::size_t(sj.at("output").get<long long>());
    std::size_t n = 0, m = 0;
    out.times = ReadAccessor(input, At(where, "input"), TINYGLTF_TYPE_SCALAR, false, false, &n);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = out.times[i];
      if ((i == 0 && t >= 0) || (i > 0 && t > out.times[i - 1])) continue;
      std::ostringstream e;
      e << "accessor " << input << " element " << i << ": time " << t;
      if (i == 0)
        e << " (times are seconds, >= 0)";
      else
        e << " does not follow " << out.times[i - 1] << " (the times must increase strictly)";
      Fail(At(where, "input"), e.str());
    }
    const int type = rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
    const std::vector<double> v =
        ReadAccessor(output, At(where, "output"), type, rotation, true, &m);
    const bool cubic = out.interpolation == Interpolation::cubic_spline;
    if (m != n * (cubic ? 3 : 1))
      Fail(At(where, "output"),
           "accessor " + std::to_string(output) + " has " + std::to_string(m) +
               " elements, expected " + std::to_string(n * (cubic ? 3 : 1)) + " (" +
               (cubic ? "CUBICSPLINE: an in-tangent, a value and an out-tangent" : "one") +
               " for each of input accessor " + std::to_string(input) + "'s " + std::to_string(n) +
               " times)");
    for (std::size_t k = 0; k < m; ++k) {
      const double* e = v.data() + k * (rotation ? 4 : 3);
      out.values.emplace_back(e[0], e[1], e[2], rotation ? e[3] : 0.0);
      if (rotation && (!cubic || k % 3 == 1) && glm::length(out.values.back()) < 1e-6)
        Fail(At(where, "output"), "accessor " + std::to_string(output) + " element " +
                                      std::to_string(k) + ": the quaternion is zero");
    }
    return out;
  }

  // -- tinygltf: the structure, with buffers served from buffers_.
  void Parse() {
    json doc = root_;
    for (std::size_t i = 0; i < buffers_.size(); ++i) {
      doc["buffers"][i]["uri"] = kBufferScheme + std::to_string(i);
      doc["buffers"][i]["byteLength"] = buffers_[i].size();
    }
    // Indices are read from the JSON here (tinygltf refuses a Draco primitive's indices
    // accessor, which has no bufferView, and an index out of range without saying where).
    if (doc.contains("meshes") && doc["meshes"].is_array())
      for (json& m : doc["meshes"])
        if (m.is_object() && m.contains("primitives") && m["primitives"].is_array())
          for (json& p : m["primitives"])
            if (p.is_object()) p.erase("indices");
    const std::string text = doc.dump();
    Served served{&buffers_};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({&FileExists, &ExpandFilePath, &ReadWholeFile, &WriteWholeFile, &served});
    loader.SetImageLoader(&KeepImageBytes, nullptr);
    std::string err, warn;
    if (!loader.LoadASCIIFromString(&model_, &err, &warn, text.data(),
                                    static_cast<unsigned int>(text.size()), "")) {
      while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
      for (char& c : err)
        if (c == '\n') c = ';';
      throw Error{path_.string() + ": " + (err.empty() ? "not a valid glTF asset" : err)};
    }
    buffers_.clear();
  }

  // -- Buffer views' bytes (a compressed view decoded once).
  struct Bytes {
    const unsigned char* data = nullptr;
    std::size_t size = 0;
    std::size_t stride = 0;  // the view's byteStride (0: tightly packed)
  };
  Bytes ViewBytes(std::size_t v) {
    const json& vj = Array("bufferViews")[v];
    const tinygltf::BufferView& view = model_.bufferViews[v];
    const json& mo = Member(Member(vj, "extensions"), "EXT_meshopt_compression");
    if (!mo.is_object()) {
      const auto& data = model_.buffers[std::size_t(view.buffer)].data;
      return {data.data() + view.byteOffset, view.byteLength, view.byteStride};
    }
    auto it = meshopt_.find(v);
    if (it == meshopt_.end()) it = meshopt_.emplace(v, DecodeMeshopt(v, mo)).first;
    return {it->second.data(), it->second.size(), view.byteStride};
  }

  std::vector<unsigned char> DecodeMeshopt(std::size_t v, const json& mo) {
    const Path where = At(At(Root("bufferViews", v), "extensions"), "EXT_meshopt_compression");
    const std::uint64_t count = Unsigned(mo, "count", 0, where, true);
    const std::uint64_t stride = Unsigned(mo, "byteStride", 0, where, true);
    const json& mode_j = Member(mo, "mode");
    const std::string mode = mode_j.is_string() ? mode_j.get<std::string>() : "";
    const json& filter_j = Member(mo, "filter");
    const std::string filter = filter_j.is_string() ? filter_j.get<std::string>() : "NONE";
    if (mode != "ATTRIBUTES" && mode != "TRIANGLES" && mode != "INDICES")
      Fail(At(where, "mode"), "expected \"ATTRIBUTES\", \"TRIANGLES\" or \"INDICES\"");
    if (mode == "ATTRIBUTES" ? (stride == 0 || stride % 4 != 0 || stride > 256)
                             : (stride != 2 && stride != 4))
      Fail(At(where, "byteStride"),
           "byteStride " + std::to_string(stride) + " is not valid for mode " + mode);
    if (mode == "TRIANGLES" && count % 3 != 0)
      Fail(At(where, "count"),
           "TRIANGLES count " + std::to_string(count) + " is not a multiple of 3");
    if (count > kMaxDecodedBytes / stride || count * stride > model_.bufferViews[v].byteLength)
      Fail(where, "count " + std::to_string(count) + " x byteStride " + std::to_string(stride) +
                      " exceeds the bufferView's byteLength " +
                      std::to_string(model_.bufferViews[v].byteLength));
    const auto source = std::size_t(Member(mo, "buffer").get<long long>());
    const std::size_t offset = Unsigned(mo, "byteOffset", 0, where);
    const std::size_t length = Unsigned(mo, "byteLength", 0, where);
    const unsigned char* src = model_.buffers[source].data.data() + offset;
    std::vector<unsigned char> out(count * stride);
    int rc = 0;
    if (mode == "ATTRIBUTES")
      rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src, length);
    else if (mode == "TRIANGLES")
      rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src, length);
    else
      rc = meshopt_decodeIndexSequence(out.data(), count, stride, src, length);
    if (rc != 0)
      Fail(where, "the compressed data is not valid (meshoptimizer " + mode +
                      " decoding: " + std::to_string(rc) + ")");
    if (filter == "OCTAHEDRAL" && mode == "ATTRIBUTES" && (stride == 4 || stride == 8))
      meshopt_decodeFilterOct(out.data(), count, stride);
    else if (filter == "QUATERNION" && mode == "ATTRIBUTES" && stride == 8)
      meshopt_decodeFilterQuat(out.data(), count, stride);
    else if (filter == "EXPONENTIAL" && mode == "ATTRIBUTES")
      meshopt_decodeFilterExp(out.data(), count, stride);
    else if (filter != "NONE")
      Fail(At(where, "filter"), "filter \"" + filter + "\" is not valid for mode " + mode +
                                    " and byteStride " + std::to_string(stride));
    return out;
  }

  // -- Accessors: `components` numbers per element, as doubles (normalized integers mapped to
  // [-1, 1] or [0, 1], others as they are: KHR_mesh_quantization).
  std::vector<double> ReadAccessor(std::size_t a, const Path& where, int type, bool integers,
                                   bool normalized_only, std::size_t* count_out) {
    const std::string name = "accessor " + std::to_string(a);
    if (a >= model_.accessors.size())
      Fail(where,
           name + " does not exist (the file has " + std::to_string(model_.accessors.size()) + ")");
    const tinygltf::Accessor& acc = model_.accessors[a];
    if (acc.type != type)
      Fail(where, name + " is " + TypeName(acc.type) + ", expected " + TypeName(type));
    const int comp = acc.componentType;
    const int comp_size = tinygltf::GetComponentSizeInBytes(std::uint32_t(comp));
    const bool is_float = comp == TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (comp_size <= 0 || comp == TINYGLTF_COMPONENT_TYPE_DOUBLE || (!is_float && !integers) ||
        (!is_float && normalized_only && !acc.normalized) ||
        (comp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      Fail(where, name + " has componentType " + std::to_string(comp) +
                      (acc.normalized ? " (normalized)" : "") + ", not valid here");
    if (acc.sparse.isSparse) Fail(where, name + " is sparse: sparse accessors are not supported");
    const int n = tinygltf::GetNumComponentsInType(std::uint32_t(type));
    const std::size_t count = acc.count;
    *count_out = count;
    std::vector<double> out;
    if (count == 0) return out;
    const std::uint64_t elem = std::uint64_t(comp_size) * std::uint64_t(n);
    if (acc.bufferView < 0) {  // all zeros
      if (count > kMaxDecodedBytes / elem)
        Fail(where, name + " count " + std::to_string(count) + " is too large");
      out.assign(count * std::size_t(n), 0.0);
      return out;
    }
    const std::size_t v = std::size_t(acc.bufferView);
    if (v >= model_.bufferViews.size())
      Fail(where, name + ": bufferView " + std::to_string(v) + " does not exist");
    const Bytes bytes = ViewBytes(v);
    const std::uint64_t stride = bytes.stride ? bytes.stride : elem;
    if (stride < elem || stride % std::uint64_t(comp_size) != 0)
      Fail(where, name + ": bufferView " + std::to_string(v) + " byteStride " +
                      std::to_string(stride) + " is smaller than, or misaligned with, its " +
                      std::to_string(elem) + "-byte elements");
    // (Each term bounded first: no sum can wrap.)
    if (acc.byteOffset > bytes.size || count > bytes.size / stride + 1 ||
        stride * (count - 1) + elem > bytes.size - acc.byteOffset) {
      std::string m =
          name + " count " + std::to_string(count) + " x stride " + std::to_string(stride);
      if (acc.byteOffset) m += " from byteOffset " + std::to_string(acc.byteOffset);
      Fail(where, m + " exceeds bufferView " + std::to_string(v) + " length " +
                      std::to_string(bytes.size));
    }
    out.resize(count * std::size_t(n));
    for (std::size_t i = 0; i < count; ++i) {
      const unsigned char* p = bytes.data + acc.byteOffset + i * stride;
      for (int c = 0; c < n; ++c) {
        const unsigned char* q = p + c * comp_size;
        double x = 0;
        switch (comp) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, q, 4);
            x = f;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_BYTE: {
            std::int8_t t;
            std::memcpy(&t, q, 1);
            x = acc.normalized ? std::max(t / 127.0, -1.0) : t;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            x = acc.normalized ? *q / 255.0 : *q;
            break;
          case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t t;
            std::memcpy(&t, q, 2);
            x = acc.normalized ? std::max(t / 32767.0, -1.0) : t;
            break;
          }
          default: {  // UNSIGNED_SHORT
            std::uint16_t t;
            std::memcpy(&t, q, 2);
            x = acc.normalized ? t / 65535.0 : t;
          }
        }
        if (!std::isfinite(x))
          Fail(where, name + " element " + std::to_string(i) + ": a non-finite value");
        out[i * std::size_t(n) + std::size_t(c)] = x;
      }
    }
    return out;
  }

  std::vector<std::uint32_t> ReadIndices(std::size_t a, const Path& where, std::size_t vertices) {
    const std::string name = "accessor " + std::to_string(a);
    if (a >= model_.accessors.size())
      Fail(where,
           name + " does not exist (the file has " + std::to_string(model_.accessors.size()) + ")");
    const tinygltf::Accessor& acc = model_.accessors[a];
    const int comp = acc.componentType;
    if (acc.type != TINYGLTF_TYPE_SCALAR)
      Fail(where, name + " is " + TypeName(acc.type) + ", expected SCALAR");
    if (comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      Fail(where, name + " has componentType " + std::to_string(comp) +
                      " (indices are unsigned bytes, shorts or ints)");
    if (acc.sparse.isSparse) Fail(where, name + " is sparse: sparse accessors are not supported");
    if (acc.bufferView < 0 || std::size_t(acc.bufferView) >= model_.bufferViews.size())
      Fail(where, name + " has no bufferView");
    const std::size_t v = std::size_t(acc.bufferView);
    const Bytes bytes = ViewBytes(v);
    const std::uint64_t size =
        std::uint64_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(comp)));
    if (bytes.stride != 0 && bytes.stride != size)
      Fail(where, name + ": bufferView " + std::to_string(v) + " has byteStride " +
                      std::to_string(bytes.stride) + " (an index view is tightly packed)");
    const std::size_t count = acc.count;
    if (acc.byteOffset > bytes.size || count > bytes.size / size ||
        size * count > bytes.size - acc.byteOffset) {
      std::string m =
          name + " count " + std::to_string(count) + " x stride " + std::to_string(size);
      if (acc.byteOffset) m += " from byteOffset " + std::to_string(acc.byteOffset);
      Fail(where, m + " exceeds bufferView " + std::to_string(v) + " length " +
                      std::to_string(bytes.size));
    }
    std::vector<std::uint32_t> out(count);
    for (std::size_t i = 0; i < count; ++i) {
      const unsigned char* q = bytes.data + acc.byteOffset + i * size;
      std::uint32_t x = 0;
      if (size == 1)
        x = *q;
      else if (size == 2) {
        std::uint16_t t;
        std::memcpy(&t, q, 2);
        x = t;
      } else {
        std::memcpy(&x, q, 4);
      }
      if (x >= vertices)
        Fail(where, "index " + std::to_string(x) + " at element " + std::to_string(i) + " of " +
                        name + " is out of range (the primitive has " + std::to_string(vertices) +
                        " vertices)");
      out[i] = x;
    }
    return out;
  }

  // -- Primitives to meshes (in the mesh's space), once each.
  std::shared_ptr<const mesh::TriangleMesh> MeshOf(std::size_t m, std::size_t p) {
    const auto key = std::make_pair(m, p);
    if (auto it = meshes_.find(key); it != meshes_.end()) return it->second;
    auto built = BuildPrimitive(m, p);
    meshes_[key] = built;
    return built;
  }

  std::shared_ptr<const mesh::TriangleMesh> BuildPrimitive(std::size_t m, std::size_t p) {
    const Path where = At(At(Root("meshes", m), "primitives"), p);
    const tinygltf::Primitive& prim = model_.meshes[m].primitives[p];
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES) {
      static const char* kModes[] = {"POINTS",    "LINES",          "LINE_LOOP",   "LINE_STRIP",
                                     "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"};
      Warn(At(where, "mode"), "mode " + std::to_string(mode) + " (" +
                                  (mode >= 0 && mode <= 6 ? kModes[mode] : "unknown") +
                                  ") is not rendered: the primitive is skipped");
      return nullptr;
    }
    std::vector<double> pos, nrm, uv;
    std::vector<std::uint32_t> idx;
    bool has_indices = false;
    const json& pj = Array("meshes")[m]["primitives"][p];
    const json& draco = Member(Member(pj, "extensions"), "KHR_draco_mesh_compression");
    if (draco.is_object()) {
      DecodeDraco(draco, At(At(where, "extensions"), "KHR_draco_mesh_compression"), pos, nrm, uv,
                  idx);
      has_indices = true;
    } else {
      auto attribute = [&](const char* name, int type, bool integers, bool normalized_only,
                           std::vector<double>& out) -> std::size_t {
        auto it = prim.attributes.find(name);
        if (it == prim.attributes.end()) return 0;
        std::size_t count = 0;
        out = ReadAccessor(std::size_t(it->second), At(At(where, "attributes"), name), type,
                           integers, normalized_only, &count);
        return count;
      };
      if (!prim.attributes.count("POSITION")) Fail(At(where, "attributes"), "missing \"POSITION\"");
      const std::size_t n = attribute("POSITION", TINYGLTF_TYPE_VEC3, true, false, pos);
      for (auto [name, out] : {std::pair{"NORMAL", &nrm}, std::pair{"TEXCOORD_0", &uv}}) {
        const std::size_t k =
            attribute(name, std::string(name) == "NORMAL" ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_VEC2,
                      true, std::string(name) == "NORMAL", *out);
        if (k != 0 && k != n)
          Fail(At(At(where, "attributes"), name),
               "count " + std::to_string(k) + " differs from POSITION's " + std::to_string(n));
      }
      const json& indices = Member(pj, "indices");
      if (!indices.is_null()) {
        if (!indices.is_number_integer() || indices.get<long long>() < 0)
          Fail(At(where, "indices"), "expected an accessor index");
        has_indices = true;
        idx = ReadIndices(indices.get<std::size_t>(), At(where, "indices"), n);
      }
    }
    const std::size_t n = pos.size() / 3;
    if (!has_indices) {
      idx.resize(n);
      for (std::size_t i = 0; i < n; ++i) idx[i] = std::uint32_t(i);
    }
    if (idx.size() % 3 != 0)
      Fail(has_indices ? At(where, "indices") : At(At(where, "attributes"), "POSITION"),
           std::to_string(idx.size()) + " " + (has_indices ? "indices" : "vertices") +
               " do not make whole triangles (not a multiple of 3)");
    auto mesh = std::make_shared<mesh::TriangleMesh>();
    mesh::TriangleMesh& tm = *mesh;
    const std::size_t faces = idx.size() / 3;
    if ((long long)faces > options_.max_triangles)
      Fail(where, "more than " + std::to_string(options_.max_triangles) + " triangles");
    if (!nrm.empty()) {
      tm.positions.resize(n);
      tm.normals.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        tm.positions[i] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
        glm::dvec3 nv(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
        const double len = glm::length(nv);
        tm.normals[i] = len > 0 ? nv / len : glm::dvec3(0, 0, 1);
      }
      tm.faces.resize(faces);
      for (std::size_t f = 0; f < faces; ++f)
        tm.faces[f] = {idx[3 * f], idx[3 * f + 1], idx[3 * f + 2]};
      if (!uv.empty()) {
        tm.uvs.resize(n);
        for (std::size_t i = 0; i < n; ++i) tm.uvs[i] = {uv[2 * i], 1.0 - uv[2 * i + 1]};
        tm.uv_faces = tm.faces;
      }
    } else {
      // Flat normals (glTF: a primitive without normals is flat shaded): three vertices a face.
      flat_.insert({m, p});
      tm.positions.resize(3 * faces);
      tm.normals.resize(3 * faces);
      tm.faces.resize(faces);
      for (std::size_t f = 0; f < faces; ++f) {
        glm::dvec3 c[3];
        for (int k = 0; k < 3; ++k) {
          const std::size_t i = idx[3 * f + std::size_t(k)];
          c[k] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
          tm.positions[3 * f + std::size_t(k)] = c[k];
        }
        glm::dvec3 nv = glm::cross(c[1] - c[0], c[2] - c[0]);
        const double len = glm::length(nv);
        nv = len > 0 ? nv / len : glm::dvec3(0, 0, 1);
        for (int k = 0; k < 3; ++k) tm.normals[3 * f + std::size_t(k)] = nv;
        tm.faces[f] = {std::uint32_t(3 * f), std::uint32_t(3 * f + 1), std::uint32_t(3 * f + 2)};
      }
      if (!uv.empty()) {
        tm.uvs.resize(3 * faces);
        for (std::size_t c = 0; c < 3 * faces; ++c)
          tm.uvs[c] = {uv[2 * idx[c]], 1.0 - uv[2 * idx[c] + 1]};
        tm.uv_faces = tm.faces;
      }
    }
    return mesh;
  }

  void DecodeDraco(const json& ext, const Path& where, std::vector<double>& pos,
                   std::vector<double>& nrm, std::vector<double>& uv,
                   std::vector<std::uint32_t>& idx) {
    const auto v =
        std::size_t(Index(ext, "bufferView", where, model_.bufferViews.size(), "bufferView"));
    const Bytes bytes = ViewBytes(v);
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data), bytes.size);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
      Fail(At(where, "bufferView"), "the Draco data in bufferView " + std::to_string(v) +
                                        " does not decode: " + decoded.status().error_msg_string());
    std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
    const json& attributes = Member(ext, "attributes");
    if (!attributes.is_object() || !attributes.contains("POSITION"))
      Fail(At(where, "attributes"), "missing \"POSITION\"");
    const std::size_t points = dm->num_points();
    auto read = [&](const char* name, int n, std::vector<double>& out) {
      if (!attributes.contains(name)) return;
      const Path aw = At(At(where, "attributes"), name);
      const json& id = attributes.at(name);
      if (!id.is_number_integer()) Fail(aw, "expected a Draco attribute id");
      const draco::PointAttribute* att = dm->GetAttributeByUniqueId(id.get<std::uint32_t>());
      if (!att) Fail(aw, "the Draco data has no attribute " + id.dump());
      if (att->num_components() < n)
        Fail(aw, "the Draco attribute has " + std::to_string(int(att->num_components())) +
                     " components, expected " + std::to_string(n));
      out.resize(points * std::size_t(n));
      float value[4] = {0, 0, 0, 0};
      for (std::size_t i = 0; i < points; ++i) {
        if (!att->ConvertValue<float>(att->mapped_index(draco::PointIndex(std::uint32_t(i))),
                                      std::int8_t(n), value))
          Fail(aw, "the Draco attribute does not convert to floats");
        for (int c = 0; c < n; ++c) {
          if (!std::isfinite(value[c]))
            Fail(aw, "a non-finite value at point " + std::to_string(i));
          out[i * std::size_t(n) + std::size_t(c)] = value[c];
        }
      }
    };
    read("POSITION", 3, pos);
    read("NORMAL", 3, nrm);
    read("TEXCOORD_0", 2, uv);
    idx.resize(std::size_t(dm->num_faces()) * 3);
    for (std::uint32_t f = 0; f < dm->num_faces(); ++f) {
      const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t i = face[std::size_t(k)].value();
        if (i >= points) Fail(where, "a Draco face index is out of range");
        idx[3 * f + std::uint32_t(k)] = i;
      }
    }
  }

  // -- Materials (README's table), once each; -1 is glTF's default material.
  const MappedMaterial& MaterialOf(int index) {
    if (auto it = materials_.find(index); it != materials_.end()) return it->second;
    MappedMaterial mm = index < 0 ? MappedMaterial{scene::Diffuse{glm::vec3(1.0f), {}}, -1, {}, {}}
                                  : MapMaterial(std::size_t(index));
    return materials_.emplace(index, std::move(mm)).first->second;
  }

  MappedMaterial MapMaterial(std::size_t i) {
    const Path where = Root("materials", i);
    const json& m = Array("materials")[i];
    if (!m.is_object()) Fail(where, "expected an object");
    const Path pbr_path = At(where, "pbrMetallicRoughness");
    const json& pbr = Member(m, "pbrMetallicRoughness");
    const auto base = Numbers(pbr, "baseColorFactor", {1, 1, 1, 1}, pbr_path, 0, 1);
    const double metallic = Number(pbr, "metallicFactor", 1, pbr_path, 0, 1);
    const double roughness = Number(pbr, "roughnessFactor", 1, pbr_path, 0, 1);
    const auto emissive = Numbers(m, "emissiveFactor", {0, 0, 0}, where, 0, 1);
    const Path ext_path = At(where, "extensions");
    const json& ext = Member(m, "extensions");
    auto ext_of = [&](const char* name) -> const json& { return Member(ext, name); };
    auto ext_at = [&](const char* name) { return At(ext_path, name); };
    const double transmission = Number(ext_of("KHR_materials_transmission"), "transmissionFactor",
                                       0, ext_at("KHR_materials_transmission"), 0, 1);
    const double strength = Number(ext_of("KHR_materials_emissive_strength"), "emissiveStrength", 1,
                                   ext_at("KHR_materials_emissive_strength"), 0, 1e30);
    const glm::vec3 base_rgb{float(base[0]), float(base[1]), float(base[2])};
    const glm::vec3 emission{float(emissive[0]), float(emissive[1]), float(emissive[2])};
    const bool emits = strength > 0 && (emissive[0] > 0 || emissive[1] > 0 || emissive[2] > 0);
    MappedMaterial out;
    auto texture = [&](const json& info, const Path& info_path) {
      out.texture = int(Index(info, "index", info_path, Count("textures"), "texture"));
      out.texture_info = info;
      out.texture_path = info_path;
    };
    for (const char* unused : {"normalTexture", "occlusionTexture"})
      if (!Member(m, unused).is_null()) Warn(At(where, unused), "not rendered: ignored");
    if (!Member(pbr, "metallicRoughnessTexture").is_null())
      Warn(At(pbr_path, "metallicRoughnessTexture"), "not rendered: the factors are used");
    if (Member(m, "alphaMode").is_string() && Member(m, "alphaMode") != "OPAQUE")
      Warn(At(where, "alphaMode"), "not rendered: the surface is opaque");
    if (ext.is_object())
      for (const auto& [name, value] : ext.items())
        if (!kSupported.count(name)) Warn(At(ext_path, name), "not rendered: ignored");
    if (transmission > 0) {
      scene::Glass g;
      const Path vol_path = ext_at("KHR_materials_volume");
      const json& vol = ext_of("KHR_materials_volume");
      g.ior = float(
          Number(ext_of("KHR_materials_ior"), "ior", 1.5, ext_at("KHR_materials_ior"), 1, 100));
      const double thickness = Number(vol, "thicknessFactor", 0, vol_path, 0, 1e30);
      const double dispersion = Number(ext_of("KHR_materials_dispersion"), "dispersion", 0,
                                       ext_at("KHR_materials_dispersion"), 0, 1e6);
      if (thickness > 0) {
        // A volume: refraction through the object, the lattice of lenses.
        g.lens = scene::LensSource::local;
        const auto color = Numbers(vol, "attenuationColor", {1, 1, 1}, vol_path, 0, 1);
        g.attenuation_color = glm::vec3(float(color[0]), float(color[1]), float(color[2]));
        const double distance = Number(vol, "attenuationDistance", 0, vol_path, 0, 1e30);
        if (!Member(vol, "attenuationDistance").is_null() && distance <= 0)
          Fail(At(vol_path, "attenuationDistance"), "expected a number > 0");
        g.attenuation_distance = float(distance);
        // KHR_materials_dispersion: dispersion = 20 / V_d.
        if (dispersion > 0) g.abbe = float(20.0 / dispersion);
        if (!Member(vol, "thicknessTexture").is_null())
          Warn(At(vol_path, "thicknessTexture"), "not rendered: the volume is the mesh's");
      } else {
        // Thin-walled transmission: light passes the surface without bending.
        g.model = scene::RenderModel::none;
        if (dispersion > 0)
          Warn(ext_at("KHR_materials_dispersion"),
               "thin-walled glass (no KHR_materials_volume thickness) does not disperse");
      }
      if (transmission < 1)
        Warn(At(ext_at("KHR_materials_transmission"), "transmissionFactor"),
             "rendered as 1 (glass transmits all it does not reflect)");
      if (!Member(ext_of("KHR_materials_transmission"), "transmissionTexture").is_null())
        Warn(At(ext_at("KHR_materials_transmission"), "transmissionTexture"),
             "not rendered: ignored");
      if (roughness > 0)
        Warn(At(pbr_path, "roughnessFactor"), "rough transmission is rendered as smooth glass");
      if (base[0] < 1 || base[1] < 1 || base[2] < 1 || !Member(pbr, "baseColorTexture").is_null())
        Warn(At(pbr_path, "baseColorFactor"),
             "glass is not tinted by baseColor (KHR_materials_volume's attenuationColor is)");
      if (emits) Warn(At(where, "emissiveFactor"), "glass does not emit: ignored");
      out.material = g;
      return out;
    }
    if (metallic == 1 && roughness == 0) {
      out.material = scene::Mirror{base_rgb};
      if (!Member(pbr, "baseColorTexture").is_null())
        Warn(At(pbr_path, "baseColorTexture"), "a mirror is tinted by baseColorFactor only");
      if (emits) Warn(At(where, "emissiveFactor"), "a mirror does not emit: ignored");
      return out;
    }
    if (emits) {
      scene::Emissive e;
      e.color = emission;
      e.strength = float(strength);
      if (!Member(m, "emissiveTexture").is_null())
        texture(Member(m, "emissiveTexture"), At(where, "emissiveTexture"));
      out.material = e;
      return out;
    }
    if (metallic > 0) {
      std::ostringstream w;
      w << "metallic " << metallic << ", roughness " << roughness
        << ": rendered as diffuse baseColor (only metallic 1, roughness 0 is a mirror)";
      Warn(At(pbr_path, "metallicFactor"), w.str());
    }
    scene::Diffuse d;
    d.color = base_rgb;
    if (!Member(pbr, "baseColorTexture").is_null())
      texture(Member(pbr, "baseColorTexture"), At(pbr_path, "baseColorTexture"));
    out.material = d;
    return out;
  }

  // The texture a material reads, with its sampler and KHR_texture_transform.
  scene::MaterialTexture TextureOf(const MappedMaterial& mm) {
    scene::MaterialTexture mt;
    const json& info = mm.texture_info;
    const Path& where = mm.texture_path;
    const std::size_t t = std::size_t(mm.texture);
    const Path tpath = Root("textures", t);
    const json& tj = Array("textures")[t];
    if (Unsigned(info, "texCoord", 0, where) != 0)
      Warn(At(where, "texCoord"), "only TEXCOORD_0 is read: it is used instead");
    const json& tt = Member(Member(info, "extensions"), "KHR_texture_transform");
    const Path tt_path = At(At(where, "extensions"), "KHR_texture_transform");
    if (!tj.contains("source"))
      Fail(tpath, "no \"source\" image (an image format lensmap reads: PNG, JPEG, ...)");
    const auto image = std::size_t(Index(tj, "source", tpath, Count("images"), "image"));
    mt.texture = ImageOf(image);
    if (tj.contains("sampler")) {
      const auto s = std::size_t(Index(tj, "sampler", tpath, Count("samplers"), "sampler"));
      const json& sj = Array("samplers")[s];
      auto wrap = [&](const char* key) {
        const auto mode = Unsigned(sj, key, 10497, Root("samplers", s));
        if (mode == 33071) return scene::TextureWrap::clamp;
        if (mode == 33648) return scene::TextureWrap::mirror;
        if (mode != 10497) Fail(At(Root("samplers", s), key), "expected 10497, 33071 or 33648");
        return scene::TextureWrap::repeat;
      };
      mt.sampler.wrap_u = wrap("wrapS");
      mt.sampler.wrap_v = wrap("wrapT");
      if (Member(sj, "magFilter") == json(9728)) mt.sampler.filter = scene::TextureFilter::nearest;
    }
    if (tt.is_object()) {
      // glTF's uv has v down; lensmap's v up (v = 1 - t): uv' = uv * s + o becomes
      // v' = v * s_t + (1 - s_t - o_t).
      const auto offset = Numbers(tt, "offset", {0, 0}, tt_path, -1e30, 1e30);
      const auto scale = Numbers(tt, "scale", {1, 1}, tt_path, -1e30, 1e30);
      if (scale[0] == 0 || scale[1] == 0)
        Fail(At(tt_path, "scale"), "scale factors must not be zero");
      if (Number(tt, "rotation", 0, tt_path, -1e30, 1e30) != 0)
        Warn(At(tt_path, "rotation"), "not rendered: the texture is not rotated");
      if (!Member(tt, "texCoord").is_null() && Member(tt, "texCoord") != json(0))
        Warn(At(tt_path, "texCoord"), "only TEXCOORD_0 is read: it is used instead");
      mt.sampler.scale = {scale[0], scale[1]};
      mt.sampler.offset = {offset[0], 1 - scale[1] - offset[1]};
    }
    return mt;
  }

  std::shared_ptr<const scene::Texture> ImageOf(std::size_t i) {
    if (auto it = images_.find(i); it != images_.end()) return it->second;
    const Path where = Root("images", i);
    const tinygltf::Image& img = model_.images[i];
    const std::string name = path_.string() + ": " + JsonPathString(where);
    Expected<io::Image> read = Error{""};
    const std::vector<unsigned char>& own = image_bytes_[i];
    const std::vector<unsigned char>& bytes = own.empty() ? img.image : own;
    if (!bytes.empty()) {
      std::string ext;
      if (img.mimeType == "image/png" ||
          (bytes.size() > 4 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N'))
        ext = ".png";
      else if (img.mimeType == "image/jpeg" ||
               (bytes.size() > 2 && bytes[0] == 0xFF && bytes[1] == 0xD8))
        ext = ".jpg";
      else
        Fail(where, "unsupported image type \"" + img.mimeType + "\" (PNG or JPEG)");
      read = io::ReadImageMemory(name, ext, bytes.data(), bytes.size(), scene::Texture::kMaxSide,
                                 builder::kMaxImageTexels);
    } else {
      const fs::path file = path_.parent_path() / DecodeUriPath(img.uri, At(where, "uri"));
      if (Status st = CheckInputFile(file, "image file"); !st)
        Fail(At(where, "uri"), st.error().message);
      if (Status st = builder::CheckImageSize(file.string(), "texture", scene::Texture::kMaxSide);
          !st)
        Fail(At(where, "uri"), st.error().message);
      read = io::ReadImage(file.string());
      asset_.inputs.push_back(file);
    }
    if (!read) Fail(where, read.error().message);
    auto tex = scene::Texture::Make(read->width, read->height, read->channels, read->pixels,
                                    read->alpha_channel);
    if (!tex) Fail(where, tex.error().message);
    images_[i] = *tex;
    return *tex;
  }

  // -- The scene's nodes, depth first.
  NodeTransform LocalTransform(std::size_t i) {
    NodeTransform nt;
    nt.node = i;
    const Path where = Root("nodes", i);
    const json& n = Array("nodes")[i];
    const bool has_matrix = n.contains("matrix");
    if (has_matrix && (n.contains("translation") || n.contains("rotation") || n.contains("scale")))
      Fail(where, "both \"matrix\" and translation/rotation/scale (glTF allows one or the other)");
    if (has_matrix) {
      std::vector<double> id(16, 0.0);
      id[0] = id[5] = id[10] = id[15] = 1;
      const auto v = Numbers(n, "matrix", id, where, -1e300, 1e300);
      glm::dmat4 m;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = v[std::size_t(4 * c + r)];
      if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
        Fail(At(where, "matrix"), "not an affine transform (its last row must be 0, 0, 0, 1)");
      nt.local = m;
      return nt;
    }
    const auto t = Numbers(n, "translation", {0, 0, 0}, where, -1e300, 1e300);
    const auto r = Numbers(n, "rotation", {0, 0, 0, 1}, where, -1e300, 1e300);
    const auto s = Numbers(n, "scale", {1, 1, 1}, where, -1e300, 1e300);
    nt.translation = {t[0], t[1], t[2]};
    nt.rotation = {r[0], r[1], r[2], r[3]};
    nt.scale = {s[0], s[1], s[2]};
    if (glm::length(nt.rotation) < 1e-6) Fail(At(where, "rotation"), "the quaternion is zero");
    nt.local = TrsMatrix(nt.translation, nt.rotation, nt.scale);
    return nt;
  }

  // `moving`: an ancestor is animated.
  void Visit(std::size_t node, const glm::dmat4& parent, const Path& from,
             std::vector<std::size_t>& stack, bool moving) {
    const std::size_t count = Count("nodes");
    if (node >= count)
      Fail(from, "node " + std::to_string(node) + " does not exist (the file has " +
                     std::to_string(count) + " nodes)");
    if (std::find(stack.begin(), stack.end(), node) != stack.end())
      Fail(from, "node " + std::to_string(node) + " is an ancestor of node " +
                     std::to_string(stack.back()) + ": a cycle in the node graph");
    if (int(stack.size()) >= kMaxNodeDepth)
      Fail(from, "the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth) + " levels");
    if (++instances_ > kMaxNodeInstances)
      Fail(from, "the scene instances more than " + std::to_string(kMaxNodeInstances) + " nodes");
    const Path where = Root("nodes", node);
    const json& nj = Array("nodes")[node];
    if (!nj.is_object()) Fail(where, "expected an object");
    const NodeTransform local = LocalTransform(node);
    const glm::dmat4 world = parent * local.local;
    moving = moving || animated_.count(node);
    const tinygltf::Node& n = model_.nodes[node];
    const std::string node_name = n.name.empty() ? JsonPathString(where) : n.name;
    if (nj.contains("mesh")) {
      const auto m = std::size_t(Index(nj, "mesh", where, model_.meshes.size(), "mesh"));
      const auto& prims = model_.meshes[m].primitives;
      for (std::size_t p = 0; p < prims.size(); ++p) {
        auto mesh = MeshOf(m, p);
        if (!mesh) continue;
        const Path prim_path = At(At(Root("meshes", m), "primitives"), p);
        Object obj;
        std::string name = node_name + (prims.size() > 1 ? "/" + std::to_string(p) : "");
        for (int k = 2; !names_.insert(name).second; ++k)
          name = node_name + (prims.size() > 1 ? "/" + std::to_string(p) : "") + "#" +
                 std::to_string(k);
        obj.source.name = name;
        obj.source.transform = world;
        const int mat = prims[p].material;
        if (mat >= 0 && std::size_t(mat) >= model_.materials.size())
          Fail(At(prim_path, "material"), "material " + std::to_string(mat) + " does not exist");
        const MappedMaterial& mm = MaterialOf(mat);
        obj.source.material = mm.material;
        if (flat_.count({m, p}) && std::holds_alternative<scene::Glass>(mm.material))
          Warn(At(prim_path, "attributes"),
               "no NORMAL: flat normals (glTF's rule), so the glass is faceted and its lenses "
               "come from single triangles; export the mesh with normals for smooth glass");
        if (mm.texture >= 0) {
          if (!mesh->has_uvs()) {
            Warn(prim_path,
                 "the material's texture needs TEXCOORD_0, which the primitive lacks: "
                 "the texture is not used");
          } else {
            scene::MaterialTexture mt = TextureOf(mm);
            if (auto* d = std::get_if<scene::Diffuse>(&obj.source.material)) d->texture = mt;
            if (auto* e = std::get_if<scene::Emissive>(&obj.source.material)) e->texture = mt;
          }
        }
        obj.source.mesh = builder::MeshData{mesh};
        obj.place = Locate(where, "");
        obj.place.resize(obj.place.size() - 2);  // (without the ": " of an empty message)
        obj.place += " (" + JsonPathString(prim_path) + ")";
        asset_.triangles += (long long)mesh->faces.size();
        if (asset_.triangles > options_.max_triangles)
          Fail(prim_path, "the scene would have more than " +
                              std::to_string(options_.max_triangles) + " triangles");
        if (moving) moving_.push_back(name);
        asset_.objects.push_back(std::move(obj));
      }
    }
    if (nj.contains("camera")) {
      const auto c = std::size_t(Index(nj, "camera", where, model_.cameras.size(), "camera"));
      const tinygltf::Camera& cam = model_.cameras[c];
      if (cam.type != "perspective") {
        Warn(Root("cameras", c), "a " + cam.type + " camera is not supported: skipped");
      } else {
        const Path persp = At(Root("cameras", c), "perspective");
        const json& pj = Member(Array("cameras")[c], "perspective");
        CameraNode cn;
        cn.name = !n.name.empty() ? n.name : cam.name;
        cn.camera = c;
        cn.node = where;
        cn.world = world;
        cn.yfov = Number(pj, "yfov", 0.8, persp, 1e-6, 3.14159);
        cn.aspect = Number(pj, "aspectRatio", 0, persp, 0, 1e6);
        cn.znear = Number(pj, "znear", 1e-3, persp, 0, 1e30);
        cn.camera_name = cam.name;
        cn.chain = chain_;
        cn.chain.push_back(local);
        AnimateCamera(cn);
        asset_.cameras.push_back(cn);
      }
    }
    if (nj.contains("children")) {
      const json& ch = nj.at("children");
      if (!ch.is_array()) Fail(At(where, "children"), "expected an array of node indices");
      stack.push_back(node);
      chain_.push_back(local);
      for (std::size_t k = 0; k < ch.size(); ++k) {
        const Path cp = At(At(where, "children"), k);
        if (!ch[k].is_number_integer() || ch[k].get<long long>() < 0)
          Fail(cp, "expected a node index");
        Visit(ch[k].get<std::size_t>(), world, cp, stack, moving);
      }
      chain_.pop_back();
      stack.pop_back();
    }
  }

  // The first animation that moves one of the camera's nodes drives them; any other that moves
  // one is not rendered (a warning).
  void AnimateCamera(CameraNode& cn) {
    for (std::size_t a = 0; a < targets_.size(); ++a) {
      bool moves = false;
      for (NodeTransform& nt : cn.chain) {
        const auto it = targets_[a].find(nt.node);
        if (it == targets_[a].end()) continue;
        moves = true;
        if (cn.animation < 0) nt.samplers = it->second;
      }
      if (!moves) continue;
      if (cn.animation < 0)
        cn.animation = int(a);
      else
        Warn(Root("animations", a),
             "moves the camera \"" + cn.name + "\" too: not rendered (" +
                 JsonPathString(Root("animations", std::size_t(cn.animation))) +
                 ", the first, is)");
    }
  }

  // A cycle anywhere in the node graph (in the scene or not) is an error at the child index
  // that closes it.
  void CheckNodeGraph() {
    const std::size_t count = model_.nodes.size();
    std::vector<int> state(count, 0);                       // 0 unseen, 1 on the path, 2 done
    std::vector<std::pair<std::size_t, std::size_t>> path;  // (node, next child)
    for (std::size_t start = 0; start < count; ++start) {
      if (state[start]) continue;
      path.push_back({start, 0});
      state[start] = 1;
      while (!path.empty()) {
        auto& [node, next] = path.back();
        const std::vector<int>& children = model_.nodes[node].children;
        if (next == children.size()) {
          state[node] = 2;
          path.pop_back();
          continue;
        }
        const Path where = At(At(Root("nodes", node), "children"), next);
        const int child = children[next++];
        if (child < 0 || std::size_t(child) >= count)
          Fail(where, "node " + std::to_string(child) + " does not exist (the file has " +
                          std::to_string(count) + " nodes)");
        if (state[std::size_t(child)] == 1)
          Fail(where, "node " + std::to_string(child) + " is an ancestor of node " +
                          std::to_string(node) + ": a cycle in the node graph");
        if (state[std::size_t(child)] == 0) {
          state[std::size_t(child)] = 1;
          path.push_back({std::size_t(child), 0});
        }
      }
    }
  }

  void Traverse() {
    CheckNodeGraph();
    const std::size_t scenes = Count("scenes");
    std::vector<std::size_t> roots;
    std::vector<Path> root_paths;
    long long chosen = options_.scene;
    if (chosen >= 0 && std::size_t(chosen) >= scenes)
      throw Error{path_.string() + ": --gltf-scene " + std::to_string(chosen) + ": the file has " +
                  std::to_string(scenes) + " scenes"};
    if (chosen < 0 && root_.contains("scene")) chosen = Index(root_, "scene", {}, scenes, "scene");
    if (chosen < 0 && scenes > 0) chosen = 0;
    if (chosen >= 0) {
      const Path sp = Root("scenes", std::size_t(chosen));
      const json& nodes = Member(Array("scenes")[std::size_t(chosen)], "nodes");
      if (!nodes.is_null() && !nodes.is_array()) Fail(At(sp, "nodes"), "expected an array");
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        if (!nodes[k].is_number_integer() || nodes[k].get<long long>() < 0)
          Fail(At(At(sp, "nodes"), k), "expected a node index");
        roots.push_back(nodes[k].get<std::size_t>());
        root_paths.push_back(At(At(sp, "nodes"), k));
      }
    } else {  // no scenes: every node that is no node's child
      std::vector<bool> child(Count("nodes"), false);
      for (const tinygltf::Node& n : model_.nodes)
        for (int c : n.children)
          if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
      for (std::size_t i = 0; i < child.size(); ++i)
        if (!child[i]) {
          roots.push_back(i);
          root_paths.push_back(Root("nodes", i));
        }
    }
    if (Count("skins") > 0)
      Warn({std::string("skins")}, "not rendered: the nodes' own transforms are");
    std::vector<std::size_t> stack;
    for (std::size_t k = 0; k < roots.size(); ++k)
      Visit(roots[k], glm::dmat4(1.0), root_paths[k], stack, false);
    if (!moving_.empty()) {
      std::string names;
      for (std::size_t k = 0; k < moving_.size() && k < 3; ++k)
        names += (k ? ", " : "") + moving_[k];
      if (moving_.size() > 3) names += ", ...";
      const bool one = moving_.size() == 1;
      Warn({std::string("animations")},
           "object animation is not rendered: " + std::to_string(moving_.size()) +
               (one ? " moving object (" : " moving objects (") + names +
               (one ? ") is drawn where its node's own transform puts it"
                    : ") are drawn where their nodes' own transforms put them") +
               " (a camera's animation is rendered: render --frames)");
    }
    asset_.camera_count = model_.cameras.size();
  }

  void Bounds() {
    bool any = false;
    for (const Object& o : asset_.objects) {
      const auto& mesh = *std::get<builder::MeshData>(o.source.mesh).mesh;
      for (const glm::dvec3& p : mesh.positions) {
        const glm::dvec3 w(o.source.transform * glm::dvec4(p, 1));
        asset_.min = any ? glm::min(asset_.min, w) : w;
        asset_.max = any ? glm::max(asset_.max, w) : w;
        any = true;
      }
    }
  }

  fs::path path_;
  ReadOptions options_;
  Asset asset_;
  std::string text_;
  bool binary_ = false;
  std::vector<unsigned char> bin_;
  bool has_bin_ = false;
  json root_;
  tinygltf::Model model_;
  std::vector<std::vector<unsigned char>> buffers_;
  std::vector<bool> fallback_;
  std::vector<std::uint64_t> lengths_;
  std::vector<std::vector<unsigned char>> image_bytes_;
  std::map<std::size_t, std::vector<unsigned char>> meshopt_;
  std::map<std::pair<std::size_t, std::size_t>, std::shared_ptr<const mesh::TriangleMesh>> meshes_;
  std::map<int, MappedMaterial> materials_;
  std::map<std::size_t, std::shared_ptr<const scene::Texture>> images_;
  std::set<std::string> warned_, names_;
  std::set<std::pair<std::size_t, std::size_t>> flat_;  // primitives given flat normals
  long long instances_ = 0;
  // Per animation, the nodes whose translation, rotation, scale it animates: their samplers.
  std::vector<std::map<std::size_t, std::array<int, 3>>> targets_;
  std::set<std::size_t> animated_;    // every node a channel targets
  std::vector<NodeTransform> chain_;  // the ancestors of the node visited
  std::vector<std::string> moving_;   // the objects under an animated node
  bool pointer_warned_ = false;
};

}  // namespace

bool IsGltfPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".gltf" || ext == ".glb";
}

Expected<Asset> ReadAsset(const std::filesystem::path& path, const ReadOptions& options) {
  Reader reader(path, options);
  try {
    return reader.Run();
  } catch (const Failure& f) {
    return Error{reader.Locate(f.path, f.message)};
  } catch (const Error& e) {
    return e;
  }
}

namespace {

// The camera node `select` names (ChooseCamera); nullptr: none (the framing camera).
Expected<const CameraNode*> FindCamera(const Asset& asset, const std::string& select) {
  if (select.empty()) return asset.cameras.empty() ? nullptr : &asset.cameras[0];
  const bool number =
      std::all_of(select.begin(), select.end(), [](unsigned char c) { return std::isdigit(c); });
  for (const CameraNode& c : asset.cameras)
    if (number ? std::to_string(c.camera) == select : c.name == select || c.camera_name == select)
      return &c;
  std::string names;
  for (const CameraNode& c : asset.cameras)
    names += (names.empty() ? "" : ", ") + std::to_string(c.camera) + " \"" + c.name + "\"";
  return Error{asset.path.string() + ": --camera " + select + ": no camera " +
               (number ? "index" : "named") + " " + select + " in the scene (" +
               std::to_string(asset.camera_count) + " in the file" +
               (names.empty() ? "" : "; instanced: " + names) + ")"};
}

// The camera of a camera node whose world matrix is `world`; the error is located at the node.
Expected<scene::Camera> CameraOf(const CameraNode& node, const glm::dmat4& world) {
  scene::Camera cam;
  const glm::dmat3 l(world);
  cam.position = glm::dvec3(world[3]);
  const glm::dvec3 forward = l * glm::dvec3(0, 0, -1);
  if (!(glm::length(forward) > 0))
    return Error{JsonPathString(node.node) + ": the camera's transform is singular"};
  cam.look_at = cam.position + glm::normalize(forward);
  cam.up = l * glm::dvec3(0, 1, 0);
  cam.vfov_deg = glm::degrees(node.yfov);
  cam.height = 480;
  cam.width = node.aspect > 0
                  ? std::clamp(int(std::lround(480 * node.aspect)), 1, scene::kMaxImageSide)
                  : 640;
  if (node.znear > 0) cam.near = node.znear;
  return cam;
}

}  // namespace

Expected<scene::Camera> ChooseCamera(const Asset& asset, const std::string& select) {
  auto chosen = FindCamera(asset, select);
  if (!chosen) return chosen.error();
  if (*chosen) {
    auto cam = CameraOf(**chosen, (*chosen)->world);
    if (!cam) return Error{asset.path.string() + ": " + cam.error().message};
    return cam;
  }
  // The framing camera.
  scene::Camera cam;
  const glm::dvec3 center = 0.5 * (asset.min + asset.max);
  double radius = 0.5 * glm::length(asset.max - asset.min);
  if (!(radius > 0)) radius = 1;
  const double half = glm::radians(20.0);
  const double distance = radius / std::sin(half);
  cam.vfov_deg = 40;
  cam.look_at = center;
  cam.position = center + distance * glm::dvec3(0, std::sin(half), std::cos(half));
  cam.up = {0, 1, 0};
  cam.near = 1e-3 * distance;
  return cam;
}

Expected<scene::CameraPath> CameraAnimation(const Asset& asset, const std::string& select,
                                            double fps) {
  auto chosen = FindCamera(asset, select);
  if (!chosen) return chosen.error();
  scene::CameraPath path;
  if (!*chosen || (*chosen)->animation < 0) return path;
  const CameraNode& node = **chosen;
  const std::string where =
      asset.path.string() + ": animations[" + std::to_string(node.animation) + "]: ";
  double first = 0, last = 0;
  bool any = false;
  for (const NodeTransform& nt : node.chain)
    for (const int k : nt.samplers) {
      if (k < 0) continue;
      const std::vector<double>& t = asset.samplers[std::size_t(k)].times;
      first = any ? std::min(first, t.front()) : t.front();
      last = any ? std::max(last, t.back()) : t.back();
      any = true;
    }
  const double from = std::floor(first * fps), to = std::ceil(last * fps);
  std::ostringstream span;
  span << "the camera's animation runs from " << first << " to " << last << " s: at " << fps
       << " frames a second, frames " << from << " to " << to;
  if (!(to <= double(kMaxFrame)))
    return Error{where + span.str() + ", past frame " + std::to_string(kMaxFrame)};
  if (to - from + 1 > double(kMaxAnimationFrames))
    return Error{where + span.str() + ", more than " + std::to_string(kMaxAnimationFrames) +
                 " (a lower --fps samples fewer)"};
  for (double frame = from; frame <= to; ++frame) {
    const double time = frame / fps;
    glm::dmat4 world(1.0);
    for (const NodeTransform& nt : node.chain) world = world * LocalAt(nt, asset.samplers, time);
    auto cam = CameraOf(node, world);
    if (cam)
      if (auto f = scene::MakeCameraFrame(*cam); !f) cam = f.error();
    if (!cam) {
      std::ostringstream at;
      at << "frame " << frame << " (" << time << " s): ";
      return Error{where + at.str() + cam.error().message};
    }
    path.keys.push_back({frame, cam->position, cam->look_at, cam->up, cam->vfov_deg});
  }
  return path;
}

}  // namespace lensmap::gltf
