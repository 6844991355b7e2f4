// lensmap gltf — primitives to triangle meshes in the mesh's space, once each: the attributes
// read through accessors or decoded from KHR_draco_mesh_compression, flat normals where glTF
// gives none.
#include <tiny_gltf.h>

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "gltf/reader.h"

namespace lensmap::gltf::detail {
namespace {

// The triangle mesh of a primitive's positions, normals (normalised for shading and kept as
// given in file_normals, per vertex; none: flat normals, glTF's rule for a primitive without
// them, three vertices a face, and no file normals), uvs (glTF's v down made lensmap's v up)
// and indices (a multiple of 3).
std::shared_ptr<mesh::TriangleMesh> AssembleMesh(const std::vector<double>& pos,
                                                 const std::vector<double>& nrm,
                                                 const std::vector<double>& uv,
                                                 const std::vector<std::uint32_t>& idx) {
  auto mesh = std::make_shared<mesh::TriangleMesh>();
  mesh::TriangleMesh& tm = *mesh;
  const std::size_t n = pos.size() / 3;
  const std::size_t faces = idx.size() / 3;
  if (!nrm.empty()) {
    tm.positions.resize(n);
    tm.normals.resize(n);
    tm.file_normals.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      tm.positions[i] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
      glm::dvec3 nv(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
      tm.file_normals[i] = nv;
      const double len = glm::length(nv);
      tm.normals[i] = len > 0 ? nv / len : glm::dvec3(0, 0, 1);
    }
    tm.faces.resize(faces);
    for (std::size_t f = 0; f < faces; ++f)
      tm.faces[f] = {idx[3 * f], idx[3 * f + 1], idx[3 * f + 2]};
    tm.file_normal_faces = tm.faces;
    if (!uv.empty()) {
      tm.uvs.resize(n);
      for (std::size_t i = 0; i < n; ++i) tm.uvs[i] = {uv[2 * i], 1.0 - uv[2 * i + 1]};
      tm.uv_faces = tm.faces;
    }
    return mesh;
  }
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
      tm.uvs[c] = {uv[2 * std::size_t(idx[c])], 1.0 - uv[2 * std::size_t(idx[c]) + 1]};
    tm.uv_faces = tm.faces;
  }
  return mesh;
}

}  // namespace

// -- Primitives to meshes (in the mesh's space), once each.
std::shared_ptr<const mesh::TriangleMesh> Reader::MeshOf(std::size_t m, std::size_t p) {
  const auto key = std::make_pair(m, p);
  if (auto it = meshes_.find(key); it != meshes_.end()) return it->second;
  auto built = BuildPrimitive(m, p);
  meshes_[key] = built;
  return built;
}

std::shared_ptr<const mesh::TriangleMesh> Reader::BuildPrimitive(std::size_t m, std::size_t p) {
  const Path where = At(At(Root("meshes", m), "primitives"), p);
  const tinygltf::Primitive& prim = model_->meshes[m].primitives[p];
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
      out = ReadAccessor(std::size_t(it->second), At(At(where, "attributes"), name), type, integers,
                         normalized_only, &count);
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
  const std::size_t faces = idx.size() / 3;
  if ((long long)faces > options_.max_triangles)
    Fail(where, "more than " + std::to_string(options_.max_triangles) + " triangles");
  if (nrm.empty()) flat_.insert({m, p});
  return AssembleMesh(pos, nrm, uv, idx);
}

void Reader::DecodeDraco(const json& ext, const Path& where, std::vector<double>& pos,
                         std::vector<double>& nrm, std::vector<double>& uv,
                         std::vector<std::uint32_t>& idx) {
  const auto v =
      std::size_t(Index(ext, "bufferView", where, model_->bufferViews.size(), "bufferView"));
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
        if (!std::isfinite(value[c])) Fail(aw, "a non-finite value at point " + std::to_string(i));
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

}  // namespace lensmap::gltf::detail
