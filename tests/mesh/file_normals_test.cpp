// Tests of lib/mesh file normals (TriangleMesh::file_normals, face-varying): OBJ vn and PLY
// nx ny nz reading (with located errors, the rule for files where only some faces have them
// and for zero normals), the shading normals taken from them where each vertex has one, the
// repairs keeping file_normal_faces in step, CheckMesh's invariants, write/read round trips,
// and the object transform (inverse transpose, lengths kept).
#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "builder/builder.h"
#include "bytes_util.h"
#include "mesh/measure.h"
#include "mesh/mesh_io.h"
#include "mesh/normals.h"
#include "mesh/primitives.h"
#include "test_util.h"

namespace lensmap::mesh {
namespace {

using lensmap::test::TempDir;

using Face = std::array<std::uint32_t, 3>;
using Faces = std::vector<Face>;
using Vecs = std::vector<glm::dvec3>;

TriangleMesh ParseOk(const std::string& text, MeshFormat format, MeshReport* report = nullptr,
                     const ReadLimits& limits = {}) {
  Expected<TriangleMesh> m = ParseMesh(text, format, "n", limits, report);
  EXPECT_TRUE(m.ok()) << m.error().message;
  return m.ok() ? *m : TriangleMesh{};
}

std::string ParseError(const std::string& text, MeshFormat format, const std::string& name) {
  Expected<TriangleMesh> m = ParseMesh(text, format, name);
  EXPECT_FALSE(m.ok()) << text << " was read without error";
  return m.ok() ? std::string() : m.error().message;
}

// The normals ComputeVertexNormals gives the mesh's positions and faces.
Vecs Computed(TriangleMesh m) {
  ComputeVertexNormals(m);
  return m.normals;
}

// --- OBJ -----------------------------------------------------------------------------------

// A flat-shaded unit cube as exporters write it: 8 positions, 6 normals, each quad's corners
// naming its face's normal (v//vn), so every vertex has three normals.
const char kFlatCubeObj[] =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 1 0 0\nvn 0 1 0\nvn -1 0 0\n"
    "f 1//1 4//1 3//1 2//1\n"
    "f 5//2 6//2 7//2 8//2\n"
    "f 1//3 2//3 6//3 5//3\n"
    "f 2//4 3//4 7//4 6//4\n"
    "f 3//5 4//5 8//5 7//5\n"
    "f 4//6 1//6 5//6 8//6\n";

TEST(MeshFileNormalsObj, FlatShadedCubeKeepsItsSixNormalsFaceVarying) {
  MeshReport report;
  const TriangleMesh m = ParseOk(kFlatCubeObj, MeshFormat::obj, &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  EXPECT_EQ(m.positions.size(), 8u);  // the normals split no vertex
  ASSERT_EQ(m.faces.size(), 12u);
  ASSERT_TRUE(m.has_file_normals());
  EXPECT_EQ(m.file_normals,
            (Vecs{{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}}));
  // Each quad fan-triangulated, its corners all naming its normal.
  for (std::size_t f = 0; f < 12; ++f) {
    const std::uint32_t n = static_cast<std::uint32_t>(f / 2);
    EXPECT_EQ(m.file_normal_faces[f], (Face{n, n, n})) << f;
  }
  EXPECT_EQ(m.faces[0], (Face{0, 3, 2}));
  EXPECT_EQ(m.faces[1], (Face{0, 2, 1}));
  // Three normals a vertex: the shading normals are computed, as without vn.
  EXPECT_EQ(m.normals, Computed(m));
  EXPECT_TRUE(CheckMesh(m).ok());
}

// An octahedron with one smooth normal per vertex, written twice as long as unit (2 p).
const char kOctahedronPositions[] = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n";
const char kOctahedronNormals[] = "vn 2 0 0\nvn -2 0 0\nvn 0 2 0\nvn 0 -2 0\nvn 0 0 2\nvn 0 0 -2\n";
const char kOctahedronFaces[] =
    "f 1//1 3//3 5//5\nf 3//3 2//2 5//5\nf 2//2 4//4 5//5\nf 4//4 1//1 5//5\n"
    "f 3//3 1//1 6//6\nf 2//2 3//3 6//6\nf 4//4 2//2 6//6\nf 1//1 4//4 6//6\n";

TEST(MeshFileNormalsObj, OneNormalAVertexBecomesTheShadingNormalNormalised) {
  MeshReport report;
  const TriangleMesh m =
      ParseOk(std::string(kOctahedronPositions) + kOctahedronNormals + kOctahedronFaces,
              MeshFormat::obj, &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  ASSERT_TRUE(m.has_file_normals());
  EXPECT_EQ(m.file_normal_faces, m.faces);
  // As written, not normalised (the fit judges the lengths).
  EXPECT_EQ(m.file_normals[0], glm::dvec3(2, 0, 0));
  ASSERT_EQ(m.normals.size(), 6u);
  for (std::size_t v = 0; v < 6; ++v) {
    EXPECT_EQ(m.normals[v], m.file_normals[v] / 2.0) << v;
  }
  // The computed normals of an octahedron are the same directions here: make them differ.
  const TriangleMesh tilted = ParseOk(std::string(kOctahedronPositions) +
                                          "vn 1 1 0\nvn -2 0 0\nvn 0 2 0\nvn 0 -2 0\nvn 0 0 2\n"
                                          "vn 0 0 -2\n" +
                                          kOctahedronFaces,
                                      MeshFormat::obj);
  EXPECT_NEAR(glm::length(tilted.normals[0] - glm::dvec3(std::sqrt(0.5), std::sqrt(0.5), 0)), 0,
              1e-15);
  EXPECT_NE(tilted.normals[0], Computed(tilted)[0]);
  // compute_normals = false: no shading normals, the file's still read.
  ReadLimits none;
  none.compute_normals = false;
  const TriangleMesh raw =
      ParseOk(std::string(kOctahedronPositions) + kOctahedronNormals + kOctahedronFaces,
              MeshFormat::obj, nullptr, none);
  EXPECT_TRUE(raw.normals.empty());
  EXPECT_EQ(raw.file_normals, m.file_normals);
}

TEST(MeshFileNormalsObj, CornerFormsRepeatedValuesNegativeAndForwardIndices) {
  // v/vt/vn, one vn line per corner with equal values (consistent by value), negative indices.
  MeshReport report;
  const TriangleMesh m = ParseOk(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n"
      "vn 0 0 1\nvn 0 0 1\nvn 0.6 0 0.8\nf 1/1/1 2/1/-1 3/1/2\n"
      "vn 0 0 1\nvn 0.6 0 0.8\nvn 0 0 1\nf 1/1/-3 3/1/-1 2/1/-2\n",
      MeshFormat::obj, &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {0, 2, 1}}));
  EXPECT_EQ(m.file_normal_faces, (Faces{{0, 2, 1}, {3, 5, 4}}));
  EXPECT_EQ(m.file_normals.size(), 6u);
  // A unit normal is kept bit for bit.
  EXPECT_EQ(m.normals, (Vecs{{0, 0, 1}, {0.6, 0, 0.8}, {0, 0, 1}}));
  // Forward: a face before the vn it names.
  const TriangleMesh fwd =
      ParseOk("f 1//2 2//1 3//1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 3\n", MeshFormat::obj,
              &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  EXPECT_EQ(fwd.file_normal_faces, (Faces{{1, 0, 0}}));
  EXPECT_EQ(fwd.normals, (Vecs{{0, 0, 1}, {0, 0, 1}, {0, 0, 1}}));
}

TEST(MeshFileNormalsObj, FacesWithoutNormalsAmongOthersDropThemAllWithOneWarning) {
  MeshReport report;
  const std::string tris = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nvn 0 0 9\n";
  TriangleMesh m =
      ParseOk(tris + "f 1//1 2//1 3//1\nf 1 3 4\nf 1//1 3//1 5//1\n", MeshFormat::obj, &report);
  EXPECT_FALSE(m.has_file_normals());
  EXPECT_TRUE(m.file_normals.empty());
  EXPECT_TRUE(m.file_normal_faces.empty());
  EXPECT_EQ(m.normals, Computed(m));
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0],
            "1 of 3 faces has no normals: the file's normals are ignored (normals computed)");
  // The first face without, then with.
  m = ParseOk(tris + "f 1 2 3 4\nf 1 3 5\nf 1//1 3//1 5//1\n", MeshFormat::obj, &report);
  EXPECT_FALSE(m.has_file_normals());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0],
            "2 of 3 faces have no normals: the file's normals are ignored (normals computed)");
  // vn that no face names.
  m = ParseOk("v 0 0 0\nv 1 0 0\nv 1 1 0\nvn 0 0 1\nvn 1 0 0\nf 1 2 3\n", MeshFormat::obj, &report);
  EXPECT_FALSE(m.has_file_normals());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0], "ignored 2 normals ('vn'): no face uses them");
}

TEST(MeshFileNormalsObj, ErrorsNameFileLineAndProblemExactly) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";  // lines 1-4
  struct Case {
    std::string text, message;
  } cases[] = {
      {"vn 0 0\n", "'t.obj' line 1: a normal needs 3 coordinates, found 2"},
      {"\nvn 0 0 1 0\n", "'t.obj' line 2: a normal needs 3 coordinates, found 4"},
      {"vn\n", "'t.obj' line 1: a normal needs 3 coordinates, found 0"},
      {"vn 0 x 1\n", "'t.obj' line 1: normal coordinate 'x' is not a number"},
      {"vn 0 0 1e\n", "'t.obj' line 1: normal coordinate '1e' is not a number"},
      {"vn nan 0 1\n", "'t.obj' line 1: non-finite normal coordinate 'nan'"},
      {"vn 0 -1e999 1\n", "'t.obj' line 1: non-finite normal coordinate '-1e999'"},
      {tri + "f 1//0 2//1 3//1\n",
       "'t.obj' line 5: face normal index 0 is out of range (OBJ indices start at 1)"},
      {tri + "f 1//1 2//-2 3//1\n",
       "'t.obj' line 5: face normal index -2 is out of range (only 1 normals precede it)"},
      {tri + "f 1//1 2//1 3//2\nv 1 1 0\n",
       "'t.obj' line 5: face normal index 2 is out of range (the file has 1 normals)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n",
       "'t.obj' line 4: face normal index 1 is out of range (the file has 0 normals)"},
      {tri + "f 1//1 2//1 3//4294967296\n",
       "'t.obj' line 5: face normal index 4294967296 is out of range (beyond 32-bit indices)"},
      {tri + "f 1//y 2//1 3//1\n",
       "'t.obj' line 5: malformed face corner '1//y' (expected v, v/vt, v//vn or v/vt/vn)"},
      {tri + "f 1//1 2 3//1\n",
       "'t.obj' line 5: face corners '1//1' and '2' mix forms with and without a normal index"},
      {tri + "vt 0 0\nf 1/1 2/1/1 3/1\n",
       "'t.obj' line 6: face corners '1/1' and '2/1/1' mix forms with and without a normal "
       "index"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ParseError(c.text, MeshFormat::obj, "t.obj"), c.message) << c.text;
  }
}

TEST(MeshFileNormalsObj, ZeroNormalsKeepTheComputedNormalWithAWarning) {
  MeshReport report;
  const TriangleMesh m = ParseOk(
      std::string(kOctahedronPositions) +
          "vn 0 0 0\nvn -2 0 0\nvn 0 2 0\nvn 0 -2 0\nvn 0 0 2\nvn 0 0 1e-300\n" + kOctahedronFaces,
      MeshFormat::obj, &report);
  ASSERT_TRUE(m.has_file_normals());
  EXPECT_EQ(m.file_normals[0], glm::dvec3(0.0));  // kept as written for the fit
  const Vecs computed = Computed(m);
  EXPECT_EQ(m.normals[0], computed[0]);
  EXPECT_EQ(m.normals[5], computed[5]);  // too short to divide by its length
  EXPECT_EQ(m.normals[1], glm::dvec3(-1, 0, 0));
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0], "2 vertices have a zero file normal (given the computed normal)");
  EXPECT_EQ(report.normal_fallbacks, 0u);
}

TEST(MeshFileNormalsObj, DegenerateFacesAreRemovedWithTheirNormalCorners) {
  MeshReport report;
  const TriangleMesh m = ParseOk(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nvn 0 0 1\nvn 0 0 2\nvn 0 0 3\nvn 0 0 4\n"
      "f 1//1 2//2 3//3\nf 1//4 2//4 4//4\nf 1//1 1//2 3//3\nf 2//2 4//4 3//3\n",
      MeshFormat::obj, &report);
  EXPECT_EQ(report.degenerate_faces, 2u);
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.file_normal_faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  // What is left has one normal a vertex: the shading normals come from the file.
  EXPECT_EQ(m.normals, (Vecs{{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}}));
  EXPECT_TRUE(CheckMesh(m).ok());
}

// --- PLY -----------------------------------------------------------------------------------

TEST(MeshFileNormalsPly, VertexNormalsOfAnyTypeAreOnePerVertex) {
  // ASCII, float normals of length 2, after the uv.
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nproperty float u\nproperty float v\nproperty float nx\n"
      "property float ny\nproperty float nz\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  MeshReport report;
  const TriangleMesh m = ParseOk(header +
                                     "0 0 0 0 0 0 0 2\n1 0 0 1 0 0 0 2\n1 1 0 1 1 0 2 0\n"
                                     "0 1 0 0 1 0 0 2\n4 0 1 2 3\n",
                                 MeshFormat::ply, &report);
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
  EXPECT_EQ(m.file_normals, (Vecs{{0, 0, 2}, {0, 0, 2}, {0, 2, 0}, {0, 0, 2}}));
  EXPECT_EQ(m.file_normal_faces, m.faces);
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(m.normals, (Vecs{{0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {0, 0, 1}}));
  EXPECT_TRUE(m.has_uvs());

  // Binary big-endian, char normals before the positions, a short face skipped.
  test::Bytes b;
  b.big = true;
  b.data =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty char nx\n"
      "property char ny\nproperty short nz\nproperty double x\nproperty double y\n"
      "property double z\nelement face 2\nproperty list uchar uint vertex_indices\n"
      "end_header\n";
  const double xyz[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (const auto& p : xyz) {
    b.Put(std::int8_t(0)).Put(std::int8_t(-1)).Put(std::int16_t(300));
    for (double c : p) b.Put(c);
  }
  b.Put(std::uint8_t(3)).Put(std::uint32_t(0)).Put(std::uint32_t(1)).Put(std::uint32_t(2));
  b.Put(std::uint8_t(2)).Put(std::uint32_t(0)).Put(std::uint32_t(1));
  const TriangleMesh bin = ParseOk(b.data, MeshFormat::ply, &report);
  EXPECT_EQ(bin.file_normals, (Vecs(3, glm::dvec3(0, -1, 300))));
  EXPECT_EQ(bin.file_normal_faces, (Faces{{0, 1, 2}}));
  EXPECT_NEAR(glm::length(bin.normals[0] - glm::normalize(glm::dvec3(0, -1, 300))), 0, 1e-15);
}

TEST(MeshFileNormalsPly, PartialNormalsAreIgnoredNonFiniteOnesAreErrorsOffAndStlHaveNone) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nproperty double nx\nproperty double ny\n";
  const std::string faces = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  // nx ny without nz: no normals.
  const TriangleMesh m =
      ParseOk(head + faces + "0 0 0 1 0\n1 0 0 1 0\n0 1 0 1 0\n3 0 1 2\n", MeshFormat::ply);
  EXPECT_FALSE(m.has_file_normals());
  EXPECT_TRUE(m.file_normals.empty());
  EXPECT_EQ(ParseError(head + "property double nz\n" + faces +
                           "0 0 0 0 0 1\n1 0 0 0 nan 1\n0 1 0 0 0 1\n3 0 1 2\n",
                       MeshFormat::ply, "t.ply"),
            "'t.ply' line 14: non-finite normal coordinate ny in vertex 1 of 3");
  // OFF and STL: none (NOFF's and the facets' normals are ignored).
  const TriangleMesh off =
      ParseOk("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", MeshFormat::off);
  EXPECT_FALSE(off.has_file_normals());
  EXPECT_TRUE(off.file_normals.empty());
  const TriangleMesh stl = ParseOk(
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
      "endloop\nendfacet\nendsolid t\n",
      MeshFormat::stl);
  EXPECT_FALSE(stl.has_file_normals());
  EXPECT_TRUE(stl.file_normals.empty());
}

// --- Repairs, checks and writing -----------------------------------------------------------

// Two triangles and a degenerate one between them, with face-varying file normals.
TriangleMesh TwoTriangles() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 0}};
  m.faces = {{0, 1, 2}, {0, 4, 1}, {1, 3, 2}};
  m.file_normals = {{0, 0, 1}, {0, 0, 2}, {0, 0, 3}, {0, 0, 4}};
  m.file_normal_faces = {{0, 1, 2}, {3, 3, 3}, {1, 0, 3}};
  return m;
}

TEST(MeshFileNormalsMeasure, RemoveDegenerateFacesAndWeldKeepTheCornersInStep) {
  TriangleMesh m = TwoTriangles();
  EXPECT_EQ(RemoveDegenerateFaces(m), 1u);
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.file_normal_faces, (Faces{{0, 1, 2}, {1, 0, 3}}));
  EXPECT_EQ(m.file_normals.size(), 4u);

  const TriangleMesh w = WeldByPosition(TwoTriangles());
  EXPECT_EQ(w.positions.size(), 4u);
  EXPECT_EQ(w.faces, (Faces{{0, 1, 2}, {0, 0, 1}, {1, 3, 2}}));
  EXPECT_EQ(w.file_normals, TwoTriangles().file_normals);
  EXPECT_EQ(w.file_normal_faces, TwoTriangles().file_normal_faces);
  // A face out of range is dropped with its normal triple.
  TriangleMesh bad = TwoTriangles();
  bad.faces[1][2] = 9;
  EXPECT_EQ(WeldByPosition(bad).file_normal_faces, (Faces{{0, 1, 2}, {1, 0, 3}}));
}

TEST(MeshFileNormalsMeasure, CheckMeshChecksTheFileNormals) {
  EXPECT_TRUE(CheckMesh(TwoTriangles()).ok());
  TriangleMesh m = TwoTriangles();
  m.file_normal_faces.pop_back();
  EXPECT_EQ(CheckMesh(m).error().message, "mesh: 2 file normal faces for 3 faces");
  m = TwoTriangles();
  m.file_normal_faces.clear();
  EXPECT_EQ(CheckMesh(m).error().message, "mesh: 4 file normals but no normal faces");
  m = TwoTriangles();
  m.file_normal_faces[2][1] = 4;
  EXPECT_EQ(CheckMesh(m).error().message,
            "mesh: face 2 uses file normal 4, out of range (4 file normals)");
  m = TwoTriangles();
  m.file_normals[3].y = std::nan("");
  EXPECT_EQ(CheckMesh(m).error().message, "mesh: file normal 3 is not finite");
  m = TwoTriangles();
  m.file_normals[3] = glm::dvec3(0);  // zero ones are the fit's to judge
  EXPECT_TRUE(CheckMesh(m).ok());
}

TEST(MeshFileNormalsIo, WrittenNormalsReadBackAsTheFileNormals) {
  TempDir dir;
  // The flat cube: OBJ keeps the face-varying normals exactly.
  const TriangleMesh cube = ParseOk(kFlatCubeObj, MeshFormat::obj);
  ASSERT_TRUE(WriteMesh(dir / "cube.obj", cube).ok());
  Expected<TriangleMesh> back = ReadMesh(dir / "cube.obj");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->positions, cube.positions);
  EXPECT_EQ(back->faces, cube.faces);
  EXPECT_EQ(back->file_normals, cube.file_normals);
  EXPECT_EQ(back->file_normal_faces, cube.file_normal_faces);
  EXPECT_EQ(back->normals, cube.normals);
  // PLY holds normals per vertex: the cube's shading normals are written.
  ASSERT_TRUE(WriteMesh(dir / "cube.ply", cube).ok());
  back = ReadMesh(dir / "cube.ply");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->file_normals, cube.normals);
  EXPECT_EQ(back->file_normal_faces, cube.faces);

  // Per-vertex file normals (non-unit) round-trip through OBJ and both PLY encodings.
  const TriangleMesh oct = ParseOk(
      std::string(kOctahedronPositions) + kOctahedronNormals + kOctahedronFaces, MeshFormat::obj);
  const struct {
    const char* name;
    WriteOptions options;
  } cases[] = {{"o.obj", {}}, {"o.ply", {}}, {"b.ply", {true, true}}};
  for (const auto& c : cases) {
    ASSERT_TRUE(WriteMesh(dir / c.name, oct, c.options).ok()) << c.name;
    back = ReadMesh(dir / c.name);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->file_normals, oct.file_normals) << c.name;
    EXPECT_EQ(back->file_normal_faces, oct.file_normal_faces) << c.name;
    EXPECT_EQ(back->normals, oct.normals) << c.name;
  }
  // Without file normals, the shading normals are written and read back bit for bit.
  Expected<TriangleMesh> torus = Torus(2.0, 0.7, 24, 12);
  ASSERT_TRUE(torus.ok());
  for (const char* name : {"t.obj", "t.ply"}) {
    ASSERT_TRUE(WriteMesh(dir / name, *torus).ok()) << name;
    back = ReadMesh(dir / name);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->file_normals, torus->normals) << name;
    EXPECT_EQ(back->normals, torus->normals) << name;
  }
  // normals = false writes none.
  ASSERT_TRUE(WriteMesh(dir / "p.obj", oct, {false, false}).ok());
  back = ReadMesh(dir / "p.obj");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_FALSE(back->has_file_normals());
}

// --- Object transforms ---------------------------------------------------------------------

TEST(MeshFileNormalsTransform, InverseTransposeKeepsEachLength) {
  TriangleMesh m = TwoTriangles();
  m.file_normals = {{1, 1, 0}, {0, 0, 3}, {0, 0, 0}, {2, 0, 2}};
  ComputeVertexNormals(m);
  // Non-uniform scale (2, 1, 1) and a translation: normals by diag(1/2, 1, 1), renormalised to
  // their own lengths; the zero one stays zero.
  glm::dmat4 t(1.0);
  t[0][0] = 2;
  t[3] = glm::dvec4(5, 6, 7, 1);
  TriangleMesh s = m;
  builder::TransformMesh(s, t);
  ASSERT_EQ(s.file_normals.size(), 4u);
  const glm::dvec3 expected0 = glm::normalize(glm::dvec3(0.5, 1, 0)) * std::sqrt(2.0);
  EXPECT_NEAR(glm::length(s.file_normals[0] - expected0), 0, 1e-15);
  EXPECT_NEAR(glm::length(s.file_normals[0]), std::sqrt(2.0), 1e-15);
  EXPECT_EQ(s.file_normals[1], glm::dvec3(0, 0, 3));
  EXPECT_EQ(s.file_normals[2], glm::dvec3(0));
  const glm::dvec3 expected3 = glm::normalize(glm::dvec3(1, 0, 2)) * std::sqrt(8.0);
  EXPECT_NEAR(glm::length(s.file_normals[3] - expected3), 0, 1e-14);
  EXPECT_EQ(s.file_normal_faces, m.file_normal_faces);
  // A mirror (det < 0): the normal corners swap with the faces', the normals flip in x.
  glm::dmat4 mirror(1.0);
  mirror[0][0] = -1;
  TriangleMesh r = m;
  builder::TransformMesh(r, mirror);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    EXPECT_EQ(r.faces[f], (Face{m.faces[f][0], m.faces[f][2], m.faces[f][1]}));
    EXPECT_EQ(r.file_normal_faces[f], (Face{m.file_normal_faces[f][0], m.file_normal_faces[f][2],
                                            m.file_normal_faces[f][1]}));
  }
  EXPECT_EQ(r.file_normals[0], glm::dvec3(-1, 1, 0));
  EXPECT_EQ(r.file_normals[3], glm::dvec3(-2, 0, 2));
}

}  // namespace
}  // namespace lensmap::mesh
