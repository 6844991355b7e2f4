// Test helper: a glTF of one primitive compressed with Draco (KHR_draco_mesh_compression),
// encoded with Draco's own encoder (sequential, positions not quantized), from a mesh's positions
// and normals (float32).
#pragma once

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "gltf_test_util.h"
#include "mesh/mesh.h"

namespace lensmap::test {

// Writes DIR/NAME.gltf (and NAME.bin): one node, one Draco-compressed primitive with POSITION
// and NORMAL from `m` (its normals: one per vertex). False when Draco fails.
inline bool WriteDracoGltf(const mesh::TriangleMesh& m, const std::filesystem::path& dir,
                           const std::string& name) {
  const std::vector<glm::vec3> pos(m.positions.begin(), m.positions.end());
  const std::vector<glm::vec3> nrm(m.normals.begin(), m.normals.end());
  draco::TriangleSoupMeshBuilder mb;
  mb.Start(int(m.faces.size()));
  const int pa = mb.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int na = mb.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& c = m.faces[f];
    mb.SetAttributeValuesForFace(pa, draco::FaceIndex(std::uint32_t(f)), &pos[c[0]], &pos[c[1]],
                                 &pos[c[2]]);
    mb.SetAttributeValuesForFace(na, draco::FaceIndex(std::uint32_t(f)), &nrm[c[0]], &nrm[c[1]],
                                 &nrm[c[2]]);
  }
  std::unique_ptr<draco::Mesh> dm = mb.Finalize();
  if (!dm) return false;
  draco::Encoder enc;
  enc.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer out;
  if (!enc.EncodeMeshToBuffer(*dm, &out).ok()) return false;
  GltfDoc doc;
  const int view = doc.AddView(out.data(), out.size());
  const std::size_t n = dm->num_points();
  doc.j["accessors"] = {
      {{"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
      {{"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
      {{"componentType", 5125}, {"count", 3 * dm->num_faces()}, {"type", "SCALAR"}}};
  nlohmann::json prim = {{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}},
                         {"indices", 2},
                         {"extensions",
                          {{"KHR_draco_mesh_compression",
                            {{"bufferView", view},
                             {"attributes",
                              {{"POSITION", dm->attribute(pa)->unique_id()},
                               {"NORMAL", dm->attribute(na)->unique_id()}}}}}}}};
  doc.j["meshes"] = {{{"primitives", {prim}}}};
  doc.j["extensionsUsed"] = doc.j["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  doc.SetScene({doc.AddNode({{"mesh", 0}})});
  doc.WriteGltf(dir / (name + ".gltf"), name + ".bin");
  return true;
}

}  // namespace lensmap::test
