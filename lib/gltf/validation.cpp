// lensmap gltf — the located checks of the JSON tree: its values (Member, Number, Index, ...),
// the extensions, buffer views, images and what tinygltf requires of the rest, checked before
// tinygltf's model is built of the tree so that every message says where.
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "gltf/reader.h"

namespace lensmap::gltf::detail {
namespace {

constexpr const char* kAnimationPointer = "KHR_animation_pointer";

}  // namespace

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
                const char* what, bool required) {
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
                       bool required) {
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

// ---- The document -----------------------------------------------------------------------------

// -- extensionsRequired: every one read, else an error; extensionsUsed: a warning for each not
// read.
void Reader::CheckExtensions() {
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

// -- Buffer views: inside their buffers, strides in range, meshopt's source in range.
void Reader::CheckBufferViews() {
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
    if (length == 0) Fail(At(where, "byteLength"), "a bufferView's byteLength must be at least 1");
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
      Fail(At(where, "buffer"), "buffer " + std::to_string(buffer) +
                                    " is a fallback buffer with no data (EXT_meshopt_compression)");
    if (offset > lengths_[buffer] || length > lengths_[buffer] - offset)
      Fail(where, "byteOffset " + std::to_string(offset) + " + byteLength " +
                      std::to_string(length) + " exceeds buffer " + std::to_string(buffer) +
                      " length " + std::to_string(lengths_[buffer]));
  }
}

// -- Images: a data URI decoded here (tinygltf's model keeps it out: BuildModel), a buffer view
// in range, or a file beside the glTF (read when a material uses it).
void Reader::CheckImages() {
  const json& images = Array("images");
  if (images.is_null()) return;
  if (!images.is_array()) Fail({std::string("images")}, "expected an array");
  image_bytes_.resize(images.size());
  embedded_.assign(images.size(), false);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const Path where = Root("images", i);
    const json& img = images[i];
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
      embedded_[i] = true;
    }
  }
}

// -- What tinygltf requires of accessors, meshes and cameras, checked first so that the
// message says where.
void Reader::CheckStructure() {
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
           prims.is_null() ? "missing \"primitives\"" : "expected a non-empty array of primitives");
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
void Reader::CheckAnimation(const json& an, const Path& where) {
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
      Fail(At(cw, "sampler"), "sampler " + sampler.dump() + " does not exist (the animation has " +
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

void Reader::WarnAnimationPointer(const Path& where) {
  if (pointer_warned_) return;
  pointer_warned_ = true;
  Warn(where,
       "KHR_animation_pointer is not supported: what it animates (a camera's yfov, "
       "materials, lights) stays as the file gives it");
}

}  // namespace lensmap::gltf::detail
