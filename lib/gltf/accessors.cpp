// lensmap gltf — accessors: the bytes of buffer views (an EXT_meshopt_compression view decoded
// once), an accessor's elements as doubles, a primitive's indices.
#include <tiny_gltf.h>

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "gltf/reader.h"

namespace lensmap::gltf::detail {
namespace {

// What one compressed buffer view may decode to, and an accessor of zeros hold.
constexpr std::uint64_t kMaxDecodedBytes = std::uint64_t(1) << 30;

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

}  // namespace

Reader::Bytes Reader::ViewBytes(std::size_t v) {
  const json& vj = Array("bufferViews")[v];
  const tinygltf::BufferView& view = model_->bufferViews[v];
  const json& mo = Member(Member(vj, "extensions"), "EXT_meshopt_compression");
  if (!mo.is_object()) {
    const auto& data = model_->buffers[std::size_t(view.buffer)].data;
    return {data.data() + view.byteOffset, view.byteLength, view.byteStride};
  }
  auto it = meshopt_.find(v);
  if (it == meshopt_.end()) it = meshopt_.emplace(v, DecodeMeshopt(v, mo)).first;
  return {it->second.data(), it->second.size(), view.byteStride};
}

std::vector<unsigned char> Reader::DecodeMeshopt(std::size_t v, const json& mo) {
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
  if (count > kMaxDecodedBytes / stride || count * stride > model_->bufferViews[v].byteLength)
    Fail(where, "count " + std::to_string(count) + " x byteStride " + std::to_string(stride) +
                    " exceeds the bufferView's byteLength " +
                    std::to_string(model_->bufferViews[v].byteLength));
  const auto source = std::size_t(Member(mo, "buffer").get<long long>());
  const std::size_t offset = Unsigned(mo, "byteOffset", 0, where);
  const std::size_t length = Unsigned(mo, "byteLength", 0, where);
  const unsigned char* src = model_->buffers[source].data.data() + offset;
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
std::vector<double> Reader::ReadAccessor(std::size_t a, const Path& where, int type, bool integers,
                                         bool normalized_only, std::size_t* count_out) {
  const std::string name = "accessor " + std::to_string(a);
  if (a >= model_->accessors.size())
    Fail(where,
         name + " does not exist (the file has " + std::to_string(model_->accessors.size()) + ")");
  const tinygltf::Accessor& acc = model_->accessors[a];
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
  if (v >= model_->bufferViews.size())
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
    Fail(where,
         m + " exceeds bufferView " + std::to_string(v) + " length " + std::to_string(bytes.size));
  }
  out.resize(count * std::size_t(n));
  for (std::size_t i = 0; i < count; ++i) {
    const unsigned char* p = bytes.data + acc.byteOffset + i * stride;
    for (int c = 0; c < n; ++c) {
      const unsigned char* q = p + std::ptrdiff_t(c) * comp_size;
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

std::vector<std::uint32_t> Reader::ReadIndices(std::size_t a, const Path& where,
                                               std::size_t vertices) {
  const std::string name = "accessor " + std::to_string(a);
  if (a >= model_->accessors.size())
    Fail(where,
         name + " does not exist (the file has " + std::to_string(model_->accessors.size()) + ")");
  const tinygltf::Accessor& acc = model_->accessors[a];
  const int comp = acc.componentType;
  if (acc.type != TINYGLTF_TYPE_SCALAR)
    Fail(where, name + " is " + TypeName(acc.type) + ", expected SCALAR");
  if (comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      comp != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    Fail(where, name + " has componentType " + std::to_string(comp) +
                    " (indices are unsigned bytes, shorts or ints)");
  if (acc.sparse.isSparse) Fail(where, name + " is sparse: sparse accessors are not supported");
  if (acc.bufferView < 0 || std::size_t(acc.bufferView) >= model_->bufferViews.size())
    Fail(where, name + " has no bufferView");
  const std::size_t v = std::size_t(acc.bufferView);
  const Bytes bytes = ViewBytes(v);
  const std::uint64_t size = std::uint64_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(comp)));
  if (bytes.stride != 0 && bytes.stride != size)
    Fail(where, name + ": bufferView " + std::to_string(v) + " has byteStride " +
                    std::to_string(bytes.stride) + " (an index view is tightly packed)");
  const std::size_t count = acc.count;
  if (acc.byteOffset > bytes.size || count > bytes.size / size ||
      size * count > bytes.size - acc.byteOffset) {
    std::string m = name + " count " + std::to_string(count) + " x stride " + std::to_string(size);
    if (acc.byteOffset) m += " from byteOffset " + std::to_string(acc.byteOffset);
    Fail(where,
         m + " exceeds bufferView " + std::to_string(v) + " length " + std::to_string(bytes.size));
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

}  // namespace lensmap::gltf::detail
