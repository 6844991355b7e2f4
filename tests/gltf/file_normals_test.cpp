// Tests of the glTF importer's file normals (TriangleMesh::file_normals): NORMAL kept as given
// (plain and Draco), none where glTF's flat normals stand in for a missing NORMAL, and the
// node's non-uniform scale applied to them by the scene builder (inverse transpose, lengths
// kept), as to OBJ normals read from a file.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <string>
#include <vector>

#include "builder/builder.h"
#include "gltf/gltf.h"
#include "gltf_draco_util.h"
#include "gltf_test_util.h"
#include "test_util.h"

namespace lensmap::gltf {
namespace {

using nlohmann::json;
using test::GltfDoc;
using test::TempDir;

const mesh::TriangleMesh& MeshOf(const Object& o) {
  return *std::get<builder::MeshData>(o.source.mesh).mesh;
}

// A tetrahedron with normals of length 2 along its vertices, all exact in floats.
mesh::TriangleMesh Tetrahedron() {
  mesh::TriangleMesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  for (const glm::dvec3& p : m.positions) m.normals.push_back(p);  // length sqrt 3
  return m;
}

TEST(GltfFileNormals, NormalIsKeptAsGivenAndFlatNormalsAreNotFileNormals) {
  TempDir dir;
  GltfDoc doc;
  const mesh::TriangleMesh tet = Tetrahedron();
  const int with = doc.AddMesh(tet);
  const int without = doc.AddMesh(tet, -1, false);
  doc.SetScene({doc.AddNode({{"mesh", with}}), doc.AddNode({{"mesh", without}})});
  doc.WriteGlb(dir / "t.glb");
  auto a = ReadAsset(dir / "t.glb");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->objects.size(), 2u);
  const mesh::TriangleMesh& m = MeshOf(a->objects[0]);
  ASSERT_TRUE(m.has_file_normals());
  EXPECT_EQ(m.file_normals, tet.normals);  // not normalised
  EXPECT_EQ(m.file_normal_faces, m.faces);
  for (std::size_t v = 0; v < 4; ++v) {
    EXPECT_NEAR(glm::length(m.normals[v] - glm::normalize(tet.normals[v])), 0, 1e-7) << v;
  }
  // No NORMAL: flat normals for shading, no file normals.
  const mesh::TriangleMesh& flat = MeshOf(a->objects[1]);
  EXPECT_EQ(flat.normals.size(), flat.positions.size());
  EXPECT_FALSE(flat.has_file_normals());
  EXPECT_TRUE(flat.file_normals.empty());
}

TEST(GltfFileNormals, DracoNormalsAreFileNormals) {
  TempDir dir;
  ASSERT_TRUE(test::WriteDracoGltf(Tetrahedron(), dir.path(), "draco"));
  auto d = ReadAsset(dir / "draco.gltf");
  ASSERT_TRUE(d) << d.error().message;
  const mesh::TriangleMesh& m = MeshOf(d->objects[0]);
  ASSERT_TRUE(m.has_file_normals());
  EXPECT_EQ(m.file_normal_faces, m.faces);
  ASSERT_EQ(m.file_normals.size(), m.positions.size());
  // Each point's normal is the one given at its position (sqrt 3 long, along it).
  for (std::size_t v = 0; v < m.positions.size(); ++v) {
    EXPECT_EQ(m.file_normals[v], m.positions[v]) << v;
  }
}

TEST(GltfFileNormals, TheNodesNonUniformScaleMapsThemByTheInverseTranspose) {
  TempDir dir;
  GltfDoc doc;
  doc.SetScene({doc.AddNode({{"mesh", doc.AddMesh(Tetrahedron())}, {"scale", {2, 1, 0.5}}})});
  doc.WriteGlb(dir / "s.glb");
  auto a = ReadAsset(dir / "s.glb");
  ASSERT_TRUE(a) << a.error().message;
  builder::SceneBuilder b;
  ASSERT_TRUE(b.AddObject(a->objects[0].source));
  const mesh::TriangleMesh& m = b.scene().objects[0].mesh;
  ASSERT_TRUE(m.has_file_normals());
  const mesh::TriangleMesh& given = MeshOf(a->objects[0]);
  for (std::size_t v = 0; v < 4; ++v) {
    const glm::dvec3 n = given.file_normals[v];
    const glm::dvec3 want = glm::normalize(n / glm::dvec3(2, 1, 0.5)) * glm::length(n);
    EXPECT_NEAR(glm::length(m.file_normals[v] - want), 0, 1e-14) << v;
    EXPECT_NEAR(glm::length(m.file_normals[v]), std::sqrt(3.0), 1e-14) << v;
    // The shading normals turn the same way, unit.
    EXPECT_NEAR(glm::length(m.normals[v] - glm::normalize(want)), 0, 1e-7) << v;
  }
}

}  // namespace
}  // namespace lensmap::gltf
