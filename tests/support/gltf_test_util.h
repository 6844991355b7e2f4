// lensmap tests — writing small glTF 2.0 assets (.gltf + .bin, data URIs, .glb) for the tests.
#pragma once

#include <nlohmann/json.hpp>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "mesh/mesh.h"
#include "test_util.h"

namespace lensmap::test {

// One glTF document and its one binary buffer, built up by the Add* calls.
struct GltfDoc {
  nlohmann::json j = {{"asset", {{"version", "2.0"}, {"generator", "lensmap tests"}}}};
  std::string bin;

  // Appends bytes (4-aligned) as a new buffer view of buffer 0; its index.
  int AddView(const void* data, std::size_t bytes, int stride = 0) {
    while (bin.size() % 4) bin.push_back('\0');
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (stride) v["byteStride"] = stride;
    bin.append(static_cast<const char*>(data), bytes);
    j["bufferViews"].push_back(v);
    return int(j["bufferViews"].size()) - 1;
  }
  int AddAccessor(int view, int component, std::size_t count, const char* type) {
    j["accessors"].push_back(
        {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return int(j["accessors"].size()) - 1;
  }
  int AddVec3(const std::vector<glm::vec3>& v) {
    return AddAccessor(AddView(v.data(), v.size() * 12), 5126, v.size(), "VEC3");
  }
  int AddVec2(const std::vector<glm::vec2>& v) {
    return AddAccessor(AddView(v.data(), v.size() * 8), 5126, v.size(), "VEC2");
  }
  // Floats as an accessor of `type` ("SCALAR", "VEC3", "VEC4"); its index.
  int AddFloats(const std::vector<float>& v, const char* type) {
    const std::size_t n = std::string(type) == "SCALAR" ? 1 : std::size_t(type[3] - '0');
    return AddAccessor(AddView(v.data(), v.size() * 4), 5126, v.size() / n, type);
  }
  // A channel of animation `animation` (appended when it is the next one) animating `path` of
  // `node` over `times` (seconds) with `values` (CUBICSPLINE: in-tangent, value, out-tangent a
  // key), by a sampler of its own.
  void AddChannel(std::size_t animation, int node, const std::string& path,
                  const std::vector<float>& times, const std::vector<float>& values,
                  const std::string& interpolation = "LINEAR") {
    if (j["animations"].size() <= animation)
      j["animations"].push_back(
          {{"channels", nlohmann::json::array()}, {"samplers", nlohmann::json::array()}});
    nlohmann::json& a = j["animations"][animation];
    a["samplers"].push_back({{"input", AddFloats(times, "SCALAR")},
                             {"output", AddFloats(values, path == "rotation" ? "VEC4" : "VEC3")},
                             {"interpolation", interpolation}});
    a["channels"].push_back(
        {{"sampler", a["samplers"].size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  }
  int AddIndices(const std::vector<std::uint32_t>& v) {
    return AddAccessor(AddView(v.data(), v.size() * 4), 5125, v.size(), "SCALAR");
  }
  // A mesh of one primitive from a lensmap mesh (positions and normals as floats, indexed;
  // uvs when it has one per vertex, glTF's t = 1 - v); the mesh's index.
  int AddMesh(const mesh::TriangleMesh& m, int material = -1, bool normals = true) {
    std::vector<glm::vec3> p(m.positions.begin(), m.positions.end());
    nlohmann::json attributes = {{"POSITION", AddVec3(p)}};
    if (normals) {
      std::vector<glm::vec3> n(m.normals.begin(), m.normals.end());
      attributes["NORMAL"] = AddVec3(n);
    }
    if (m.has_uvs() && m.uv_faces == m.faces && m.uvs.size() == m.positions.size()) {
      std::vector<glm::vec2> uv;
      for (const glm::dvec2& t : m.uvs) uv.emplace_back(float(t.x), float(1.0 - t.y));
      attributes["TEXCOORD_0"] = AddVec2(uv);
    }
    std::vector<std::uint32_t> idx;
    for (const auto& f : m.faces) idx.insert(idx.end(), f.begin(), f.end());
    nlohmann::json prim = {{"attributes", attributes}, {"indices", AddIndices(idx)}};
    if (material >= 0) prim["material"] = material;
    j["meshes"].push_back({{"primitives", {prim}}});
    return int(j["meshes"].size()) - 1;
  }
  // A 2 x 2 quad at z = 0 facing +Z, emissive (1, 0.5, 0.25); the mesh's index.
  int AddEmissiveQuad() {
    mesh::TriangleMesh m;
    m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    m.normals.assign(4, glm::dvec3(0, 0, 1));
    m.faces = {{0, 1, 2}, {0, 2, 3}};
    return AddMesh(m, AddMaterial({{"emissiveFactor", {1, 0.5, 0.25}}}));
  }
  int AddNode(nlohmann::json node) {
    j["nodes"].push_back(std::move(node));
    return int(j["nodes"].size()) - 1;
  }
  int AddMaterial(nlohmann::json material) {
    j["materials"].push_back(std::move(material));
    return int(j["materials"].size()) - 1;
  }
  // One scene of the given root nodes, the default.
  void SetScene(const std::vector<int>& roots) {
    j["scenes"] = {{{"nodes", roots}}};
    j["scene"] = 0;
  }

  // .gltf with the buffer in `bin_name` beside it (or, when empty, as a base64 data URI).
  void WriteGltf(const std::filesystem::path& path, const std::string& bin_name) const {
    nlohmann::json out = j;
    out["buffers"] = {{{"byteLength", bin.size()}}};
    if (!bin_name.empty()) {
      out["buffers"][0]["uri"] = bin_name;
      WriteFile(path.parent_path() / bin_name, bin);
    } else {
      out["buffers"][0]["uri"] = "data:application/octet-stream;base64," + Base64(bin);
    }
    WriteFile(path, out.dump(1));
  }
  // .glb: the JSON chunk and the buffer as its BIN chunk.
  std::string Glb() const {
    nlohmann::json out = j;
    out["buffers"] = {{{"byteLength", bin.size()}}};
    std::string json = out.dump();
    while (json.size() % 4) json.push_back(' ');
    std::string b = bin;
    while (b.size() % 4) b.push_back('\0');
    std::string glb;
    auto u32 = [&glb](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
    u32(0x46546C67);
    u32(2);
    u32(std::uint32_t(12 + 8 + json.size() + 8 + b.size()));
    u32(std::uint32_t(json.size()));
    u32(0x4E4F534A);
    glb += json;
    u32(std::uint32_t(b.size()));
    u32(0x004E4942);
    glb += b;
    return glb;
  }
  void WriteGlb(const std::filesystem::path& path) const { WriteFile(path, Glb()); }

  static std::string Base64(const std::string& s) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < s.size(); i += 3) {
      const std::uint32_t v = std::uint32_t(std::uint8_t(s[i])) << 16 |
                              std::uint32_t(std::uint8_t(s[i + 1])) << 8 | std::uint8_t(s[i + 2]);
      for (int k2 = 18; k2 >= 0; k2 -= 6) out.push_back(k[(v >> k2) & 63]);
    }
    if (i + 1 == s.size()) {
      const std::uint32_t v = std::uint32_t(std::uint8_t(s[i])) << 16;
      out += {k[(v >> 18) & 63], k[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == s.size()) {
      const std::uint32_t v =
          std::uint32_t(std::uint8_t(s[i])) << 16 | std::uint32_t(std::uint8_t(s[i + 1])) << 8;
      out += {k[(v >> 18) & 63], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
    }
    return out;
  }
};

}  // namespace lensmap::test
