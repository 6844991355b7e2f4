// Tests of lib/mesh texture coordinates: OBJ vt and PLY u v / texcoord reading (with located
// errors and the warnings for partial or unused uvs), bit-identical write/read round trips, the
// repairs keeping uv_faces in step, CheckMesh's uv invariants, and every primitive's documented
// mapping: in range, seams handled, unmirrored seen from outside.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "bytes_util.h"
#include "mesh/measure.h"
#include "mesh/mesh_io.h"
#include "mesh/primitives.h"
#include "test_util.h"

namespace lensmap::mesh {
namespace {

using lensmap::test::ReadFile;
using lensmap::test::TempDir;

using Face = std::array<std::uint32_t, 3>;
using Faces = std::vector<Face>;
using Uvs = std::vector<glm::dvec2>;

constexpr double kPi = std::numbers::pi;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Parses `text` as `format` named `name`; fails the test on error.
TriangleMesh ParseOk(const std::string& text, MeshFormat format, MeshReport* report = nullptr,
                     const std::string& name = "uv") {
  Expected<TriangleMesh> m = ParseMesh(text, format, name, {}, report);
  EXPECT_TRUE(m.ok()) << m.error().message;
  return m.ok() ? *m : TriangleMesh{};
}

// Parses `text`, expects an error; returns its message.
std::string ParseError(const std::string& text, MeshFormat format, const std::string& name) {
  Expected<TriangleMesh> m = ParseMesh(text, format, name);
  EXPECT_FALSE(m.ok()) << text << " was read without error";
  return m.ok() ? std::string() : m.error().message;
}

// The uv at corner k of face f.
glm::dvec2 CornerUv(const TriangleMesh& m, std::size_t f, int k) {
  return m.uvs[m.uv_faces[f][k]];
}

// Twice the signed area of face f's uv triangle: > 0 when counter-clockwise in uv.
double UvArea2(const TriangleMesh& m, std::size_t f) {
  const glm::dvec2 a = CornerUv(m, f, 0), b = CornerUv(m, f, 1), c = CornerUv(m, f, 2);
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Longitude phi / 2 pi in [0, 1) of a point, as primitives.h defines it.
double Longitude(const glm::dvec3& p) {
  double phi = std::atan2(p.y, p.x);
  if (phi < 0.0) phi += 2.0 * kPi;
  return phi / (2.0 * kPi);
}

using test::Bytes;

// --- OBJ -----------------------------------------------------------------------------------

// A unit square as a quad plus a triangle on top, with a UV seam: vertex 3 (0, 1) has two uvs.
const char kSquareObj[] =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\n"
    "vt 0 0\nvt 1 0 0.5\nvt 1 1\nvt 0 1\n"
    "vt 0.25\n"  // v defaults to 0
    "vt 0.75 0.5\n"
    "vn 0 0 1\n"
    "f 1/1 2/2 3/3 4/4\n"
    "f 4/5/1 3/3/1 5/6/1\n";

TEST(MeshUvObj, QuadsAndTrianglesGetTheirUvTriples) {
  MeshReport report;
  const TriangleMesh m = ParseOk(kSquareObj, MeshFormat::obj, &report);
  EXPECT_EQ(m.positions.size(), 5u);  // welded by v index: the seam at vertex 3 splits nothing
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {0, 2, 3}, {3, 2, 4}}));
  EXPECT_EQ(m.uvs, (Uvs{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.25, 0}, {0.75, 0.5}}));
  EXPECT_EQ(m.uv_faces, (Faces{{0, 1, 2}, {0, 2, 3}, {4, 2, 5}}));
  EXPECT_TRUE(m.has_uvs());
  EXPECT_TRUE(CheckMesh(m).ok());
  // Only the triangle names a vn: none are kept (file_normals_test.cpp).
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0],
            "1 of 2 faces has no normals: the file's normals are ignored (normals computed)");
}

TEST(MeshUvObj, NegativeAndForwardTextureIndices) {
  // Negative: relative to the vt read so far (here 3, then 4).
  const TriangleMesh neg = ParseOk(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf -3/-3 -2/-2 -1/-1\n"
      "vt 0.5 0.5\nf 1/-1 2/-3 3/-4\n",
      MeshFormat::obj);
  EXPECT_EQ(neg.uv_faces, (Faces{{0, 1, 2}, {3, 1, 0}}));
  // Forward: a face before the vt (and v) it names.
  MeshReport report;
  const TriangleMesh fwd =
      ParseOk("f 1/3 2/2 3/1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n", MeshFormat::obj,
              &report);
  EXPECT_EQ(fwd.faces, (Faces{{0, 1, 2}}));
  EXPECT_EQ(fwd.uv_faces, (Faces{{2, 1, 0}}));
  EXPECT_EQ(fwd.uvs, (Uvs{{0, 0}, {1, 0}, {0, 1}}));
  EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
}

TEST(MeshUvObj, ErrorsNameFileLineAndProblemExactly) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n";  // lines 1-4
  struct Case {
    std::string text, message;
  } cases[] = {
      {"vt\n", "'t.obj' line 1: a texture coordinate needs at least 1 value (u), found 0"},
      {"\nvt 0 x\n", "'t.obj' line 2: texture coordinate 'x' is not a number"},
      {"vt 0.5q\n", "'t.obj' line 1: texture coordinate '0.5q' is not a number"},
      {"vt nan 0\n", "'t.obj' line 1: non-finite texture coordinate 'nan'"},
      {"vt 0 -1e999\n", "'t.obj' line 1: non-finite texture coordinate '-1e999'"},
      {tri + "f 1/0 2/1 3/1\n",
       "'t.obj' line 5: face texture coordinate index 0 is out of range (OBJ indices start at 1)"},
      {tri + "f 1/1 2/-2 3/1\n",
       "'t.obj' line 5: face texture coordinate index -2 is out of range (only 1 texture "
       "coordinates precede it)"},
      {tri + "f 1/1 2/1 3/2\nv 1 1 0\n",
       "'t.obj' line 5: face texture coordinate index 2 is out of range (the file has 1 texture "
       "coordinates)"},
      {tri + "f 1/1 2/1 3/4294967296\n",
       "'t.obj' line 5: face texture coordinate index 4294967296 is out of range (beyond 32-bit "
       "indices)"},
      {tri + "f 1/1 2 3/1\n",
       "'t.obj' line 5: face corners '1/1' and '2' mix forms with and without a texture "
       "coordinate index"},
      {tri + "f 1//1 2/1/1 3//1\n",
       "'t.obj' line 5: face corners '1//1' and '2/1/1' mix forms with and without a texture "
       "coordinate index"},
      {tri + "f 1/x 2/1 3/1\n",
       "'t.obj' line 5: malformed face corner '1/x' (expected v, v/vt, v//vn or v/vt/vn)"},
      {tri + "f 1/1/1/1 2/1 3/1\n",
       "'t.obj' line 5: malformed face corner '1/1/1/1' (expected v, v/vt, v//vn or v/vt/vn)"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ParseError(c.text, MeshFormat::obj, "t.obj"), c.message) << c.text;
  }
}

TEST(MeshUvObj, FacesWithoutUvsAmongOthersGetOneZeroUvAndOneWarning) {
  MeshReport report;
  // A plain face before the first face with vt, a quad with vt, a plain face after it.
  const TriangleMesh m = ParseOk(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nvt 0.5 0.5\nvt 1 0\nvt 1 1\n"
      "vn 0 0 1\nf 2 5 6\nf 1/1 2/2 3/3 4/3\nf 2//1 6//1 3//1\n",
      MeshFormat::obj, &report);
  EXPECT_EQ(m.faces, (Faces{{1, 4, 5}, {0, 1, 2}, {0, 2, 3}, {1, 5, 2}}));
  EXPECT_EQ(m.uvs, (Uvs{{0.5, 0.5}, {1, 0}, {1, 1}, {0, 0}}));
  EXPECT_EQ(m.uv_faces, (Faces{{3, 3, 3}, {0, 1, 2}, {0, 2, 2}, {3, 3, 3}}));
  EXPECT_TRUE(CheckMesh(m).ok());
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_EQ(report.warnings[0], "2 of 3 faces have no texture coordinates (given the uv (0, 0))");
  EXPECT_EQ(report.warnings[1],
            "2 of 3 faces have no normals: the file's normals are ignored (normals computed)");
  // One face of two.
  ParseOk("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 3 2\n", MeshFormat::obj, &report);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0], "1 of 2 faces has no texture coordinates (given the uv (0, 0))");
}

TEST(MeshUvObj, VtThatNoFaceUsesAreDroppedWithAWarning) {
  MeshReport report;
  const TriangleMesh m =
      ParseOk("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nf 1 2 3\n", MeshFormat::obj, &report);
  EXPECT_FALSE(m.has_uvs());
  EXPECT_TRUE(m.uvs.empty());
  EXPECT_TRUE(m.uv_faces.empty());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0], "ignored 2 texture coordinates ('vt'): no face uses them");
  // No vt at all: no uvs, no warning.
  ParseOk("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj, &report);
  EXPECT_TRUE(report.warnings.empty());
}

TEST(MeshUvObj, DegenerateFacesAreRemovedWithTheirUvs) {
  MeshReport report;
  const TriangleMesh m = ParseOk(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 9 9\n"
      "f 1/1 2/2 3/3\nf 1/4 2/4 4/4\nf 1/1 1/2 3/3\nf 2/2 4/4 3/3\n",
      MeshFormat::obj, &report);
  EXPECT_EQ(report.degenerate_faces, 2u);
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.uv_faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.uvs.size(), 4u);  // uvs are not touched
}

// --- PLY -----------------------------------------------------------------------------------

// A unit square as one quad: 4 vertices, positions and uvs of each.
const std::vector<glm::dvec3> kSquare = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
const Uvs kSquareUvs = {{0.125, 0.25}, {0.875, 0.25}, {0.875, 0.75}, {0.125, 0.75}};

TEST(MeshUvPly, PerVertexPairsByEveryNameAsciiAndBinary) {
  const char* const names[][2] = {
      {"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
  for (const auto& n : names) {
    SCOPED_TRACE(n[0]);
    std::string text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n";
    text += std::string("property double ") + n[1] + "\nproperty float y\nproperty float z\n";
    text += std::string("property float ") + n[0] + "\n";
    text += "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < 4; ++i) {
      text += std::to_string(kSquare[i].x) + " " + std::to_string(kSquareUvs[i].y) + " " +
              std::to_string(kSquare[i].y) + " 0 " + std::to_string(kSquareUvs[i].x) + "\n";
    }
    text += "4 0 1 2 3\n";
    const TriangleMesh m = ParseOk(text, MeshFormat::ply);
    EXPECT_EQ(m.uvs, kSquareUvs);
    EXPECT_EQ(m.uv_faces, m.faces);
    EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {0, 2, 3}}));
  }
  // Binary, both byte orders, assorted types: ushort u (integral values) and double v.
  for (bool big : {false, true}) {
    Bytes b;
    b.big = big;
    b.data = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
             " 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
             "property ushort u\nproperty double v\nelement face 1\n"
             "property list uchar uint vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < 4; ++i) {
      b.Put(kSquare[i].x).Put(kSquare[i].y).Put(kSquare[i].z);
      b.Put(static_cast<std::uint16_t>(i * 100)).Put(kSquareUvs[i].y);
    }
    b.Put(std::uint8_t{4});
    for (std::uint32_t i : {0u, 1u, 2u, 3u}) b.Put(i);
    const TriangleMesh m = ParseOk(b.data, MeshFormat::ply);
    EXPECT_EQ(m.uvs, (Uvs{{0, 0.25}, {100, 0.25}, {200, 0.75}, {300, 0.75}}));
    EXPECT_EQ(m.uv_faces, m.faces);
  }
  // Only one of a pair: no uvs.
  const TriangleMesh lone = ParseOk(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty float u\nelement face 1\nproperty list uchar int "
      "vertex_indices\nend_header\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n",
      MeshFormat::ply);
  EXPECT_FALSE(lone.has_uvs());
  EXPECT_TRUE(lone.uvs.empty());
}

TEST(MeshUvPly, FaceTexcoordListsAsciiAndBinary) {
  // Ascii, with the texcoord list before the indices and per-vertex u v that it overrides.
  const std::string ascii =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nproperty float u\nproperty float v\nelement face 2\n"
      "property list uchar float texcoord\nproperty list uchar int vertex_indices\n"
      "end_header\n0 0 0 9 9\n1 0 0 9 9\n1 1 0 9 9\n0 1 0 9 9\n"
      "8 0.125 0.25 0.875 0.25 0.875 0.75 0.125 0.75 4 0 1 2 3\n"
      "6 0 0 1 0 1 1 3 0 1 2\n";
  const TriangleMesh a = ParseOk(ascii, MeshFormat::ply);
  EXPECT_EQ(a.faces, (Faces{{0, 1, 2}, {0, 2, 3}, {0, 1, 2}}));
  EXPECT_EQ(
      a.uvs,
      (Uvs{{0.125, 0.25}, {0.875, 0.25}, {0.875, 0.75}, {0.125, 0.75}, {0, 0}, {1, 0}, {1, 1}}));
  EXPECT_EQ(a.uv_faces, (Faces{{0, 1, 2}, {0, 2, 3}, {4, 5, 6}}));
  // Binary, both byte orders, double items after the indices, an extra face property.
  for (bool big : {false, true}) {
    Bytes b;
    b.big = big;
    b.data = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
             " 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 1\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
             "property list int double texcoord\nend_header\n";
    for (const glm::dvec3& p : kSquare) {
      b.Put(static_cast<float>(p.x)).Put(static_cast<float>(p.y)).Put(static_cast<float>(p.z));
    }
    b.Put(std::uint8_t{4});
    for (std::int32_t i : {0, 1, 2, 3}) b.Put(i);
    b.Put(std::uint8_t{7}).Put(std::int32_t{8});
    for (const glm::dvec2& t : kSquareUvs) b.Put(t.x).Put(t.y);
    const TriangleMesh m = ParseOk(b.data, MeshFormat::ply);
    EXPECT_EQ(m.uvs, kSquareUvs);
    EXPECT_EQ(m.uv_faces, (Faces{{0, 1, 2}, {0, 2, 3}}));
  }
}

TEST(MeshUvPly, ErrorsAreLocated) {
  const std::string v = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string f = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string tc = "property list uchar float texcoord\n";
  const std::string uv = "property float u\nproperty float v\n";
  struct Case {
    std::string text, message;
  } cases[] = {
      {"ply\nformat ascii 1.0\n" + v + f + tc +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 4 0 0 1 0\n",
       "'t.ply' line 14: the list 'texcoord' has 4 values for 3 corners (expected u v per corner) "
       "in face 0 of 1"},
      {"ply\nformat ascii 1.0\n" + v + f + tc +
           "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 6 0 0 1 nan 0 1\n",
       "'t.ply' line 14: non-finite texture coordinate in 'texcoord' in face 0 of 1"},
      {"ply\nformat ascii 1.0\n" + v + uv + f +
           "end_header\n0 0 0 0 0\n1 0 0 inf 0\n0 1 0 0 1\n3 0 1 2\n",
       "'t.ply' line 13: non-finite texture coordinate u in vertex 1 of 3"},
      {"ply\nformat ascii 1.0\n" + v + uv + f +
           "end_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 x\n3 0 1 2\n",
       "'t.ply' line 14: property 'v' 'x' is not a number in vertex 2 of 3"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ParseError(c.text, MeshFormat::ply, "t.ply"), c.message) << c.text;
  }
  // Binary: the byte offset of the bad value (the list count for a bad length).
  Bytes b;
  b.data = "ply\nformat binary_little_endian 1.0\n" + v + f + tc + "end_header\n";
  for (const glm::dvec3& p : kSquare) {
    if (p.x + p.y < 2) {
      b.Put(static_cast<float>(p.x)).Put(static_cast<float>(p.y)).Put(static_cast<float>(p.z));
    }
  }
  b.Put(std::uint8_t{3}).Put(std::int32_t{0}).Put(std::int32_t{1}).Put(std::int32_t{2});
  const std::size_t list = b.data.size();
  std::string bad_length = b.data, bad_value = b.data;
  Bytes tail;
  tail.Put(std::uint8_t{2}).Put(0.0f).Put(0.0f);
  bad_length += tail.data;
  EXPECT_EQ(
      ParseError(bad_length, MeshFormat::ply, "b.ply"),
      "'b.ply' byte " + std::to_string(list) +
          ": the list 'texcoord' has 2 values for 3 corners (expected u v per corner) in face "
          "0 of 1");
  tail.data.clear();
  tail.Put(std::uint8_t{6}).Put(0.0f).Put(0.0f).Put(1.0f).Put(0.0f);
  tail.Put(std::numeric_limits<float>::infinity()).Put(1.0f);
  bad_value += tail.data;
  EXPECT_EQ(ParseError(bad_value, MeshFormat::ply, "b.ply"),
            "'b.ply' byte " + std::to_string(list + 1 + 4 * 4) +
                ": non-finite texture coordinate in 'texcoord' in face 0 of 1");
}

// --- Round trips -----------------------------------------------------------------------------

// Awkward doubles for uvs: thirds, tiny, huge, negative zero, negatives, outside [0, 1].
TriangleMesh AwkwardUvMesh(bool per_vertex) {
  Expected<TriangleMesh> box = Box({1.0, 2.0, 3.0});
  EXPECT_TRUE(box.ok());
  TriangleMesh m = *box;
  const double values[] = {1.0 / 3.0, 2.0 / 3.0, 1e-300, -0.0, -1.25, 7.1e22, 0.1, 0.7};
  for (std::size_t i = 0; i < m.uvs.size(); ++i) {
    m.uvs[i] = {values[i % 8] * (1.0 + i), values[(i * 3 + 1) % 8]};
  }
  if (!per_vertex) {
    // Face-varying: one extra uv used by the last face, so uv_faces != faces.
    m.uvs.push_back({std::nextafter(1.0, 0.0), 5e-324});
    m.uv_faces.back()[1] = static_cast<std::uint32_t>(m.uvs.size() - 1);
  }
  return m;
}

TEST(MeshUvIo, WriteThenReadGivesBitIdenticalUvs) {
  TempDir dir;
  Expected<TriangleMesh> sphere = UvSphere(1.5, 12, 7);
  ASSERT_TRUE(sphere.ok());
  const TriangleMesh meshes[] = {AwkwardUvMesh(true), AwkwardUvMesh(false), *sphere};
  struct Case {
    std::string name;
    WriteOptions options;
  } cases[] = {{"a.obj", {}},
               {"n.obj", {false, false}},
               {"a.ply", {}},
               {"b.ply", {true, true}},
               {"c.ply", {true, false}}};
  for (std::size_t i = 0; i < std::size(meshes); ++i) {
    const TriangleMesh& mesh = meshes[i];
    const bool per_vertex = mesh.uv_faces == mesh.faces && mesh.uvs.size() == mesh.positions.size();
    for (const Case& c : cases) {
      SCOPED_TRACE(c.name + " mesh " + std::to_string(i));
      ASSERT_TRUE(WriteMesh(dir / c.name, mesh, c.options).ok());
      const std::string text = ReadFile(dir / c.name);
      MeshReport report;
      Expected<TriangleMesh> back = ReadMesh(dir / c.name, {}, &report);
      ASSERT_TRUE(back.ok()) << back.error().message;
      EXPECT_TRUE(report.warnings.empty()) << report.warnings.front();
      EXPECT_EQ(back->positions, mesh.positions);
      EXPECT_EQ(back->faces, mesh.faces);
      ASSERT_EQ(back->uv_faces.size(), mesh.uv_faces.size());
      if (c.name.ends_with(".obj") || per_vertex) {
        // Same uvs and indices; compared by bits (-0 == +0 would pass operator==).
        EXPECT_EQ(back->uv_faces, mesh.uv_faces);
        ASSERT_EQ(back->uvs.size(), mesh.uvs.size());
        for (std::size_t t = 0; t < mesh.uvs.size(); ++t) {
          ASSERT_TRUE(SameBits(back->uvs[t].x, mesh.uvs[t].x) &&
                      SameBits(back->uvs[t].y, mesh.uvs[t].y))
              << t;
        }
      } else {
        // Face-varying PLY: one uv per corner, the same values.
        EXPECT_EQ(back->uvs.size(), 3 * mesh.face_count());
        for (std::size_t f = 0; f < mesh.face_count(); ++f) {
          for (int k = 0; k < 3; ++k) {
            const glm::dvec2 a = CornerUv(*back, f, k), b = CornerUv(mesh, f, k);
            ASSERT_TRUE(SameBits(a.x, b.x) && SameBits(a.y, b.y)) << f << " " << k;
          }
        }
      }
      if (c.name.ends_with(".ply")) {
        EXPECT_EQ(Contains(text, "property double u\nproperty double v\n"), per_vertex);
        EXPECT_EQ(Contains(text, "property list uchar double texcoord\n"), !per_vertex);
      }
    }
  }
  // OFF and STL have no uvs.
  for (const char* name : {"d.off", "d.stl"}) {
    ASSERT_TRUE(WriteMesh(dir / name, *sphere).ok());
    Expected<TriangleMesh> back = ReadMesh(dir / name);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_FALSE(back->has_uvs());
    EXPECT_TRUE(back->uvs.empty());
  }
}

TEST(MeshUvIo, ObjCornerFormsFollowTheUvsAndNormals) {
  TempDir dir;
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}};
  m.uvs = {{0.5, 0.25}, {1, 0}, {0, 1}};
  m.uv_faces = {{2, 0, 1}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  ASSERT_TRUE(WriteMesh(dir / "n.obj", m).ok());
  EXPECT_TRUE(Contains(ReadFile(dir / "n.obj"), "\nvt 0.5 0.25\nvt 1 0\nvt 0 1\n"));
  EXPECT_TRUE(Contains(ReadFile(dir / "n.obj"), "\nf 1/3/1 2/1/2 3/2/3\n"));
  ASSERT_TRUE(WriteMesh(dir / "p.obj", m, {false, false}).ok());
  EXPECT_TRUE(Contains(ReadFile(dir / "p.obj"), "\nf 1/3 2/1 3/2\n"));
  m.uvs.clear();
  m.uv_faces.clear();
  ASSERT_TRUE(WriteMesh(dir / "q.obj", m).ok());
  EXPECT_TRUE(Contains(ReadFile(dir / "q.obj"), "\nf 1//1 2//2 3//3\n"));
  EXPECT_FALSE(Contains(ReadFile(dir / "q.obj"), "vt"));
}

// --- Repairs and checks --------------------------------------------------------------------

TEST(MeshUvMeasure, RemoveDegenerateFacesKeepsUvFacesInStep) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
  m.faces = {{0, 0, 1}, {0, 1, 2}, {0, 1, 3}, {1, 3, 2}, {2, 2, 2}};
  m.uvs = {{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0.5, 0.5}};
  m.uv_faces = {{4, 4, 4}, {0, 1, 2}, {3, 3, 3}, {1, 3, 2}, {4, 4, 4}};
  EXPECT_EQ(RemoveDegenerateFaces(m), 3u);
  EXPECT_EQ(m.faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.uv_faces, (Faces{{0, 1, 2}, {1, 3, 2}}));
  EXPECT_EQ(m.uvs.size(), 5u);
  EXPECT_TRUE(CheckMesh(m).ok());
  // Without uvs they stay empty.
  m.uvs.clear();
  m.uv_faces.clear();
  m.faces.push_back({0, 0, 0});
  EXPECT_EQ(RemoveDegenerateFaces(m), 1u);
  EXPECT_TRUE(m.uv_faces.empty());
}

TEST(MeshUvMeasure, WeldByPositionCarriesUvsOverUnchanged) {
  Expected<TriangleMesh> box = Box({1, 1, 1});
  ASSERT_TRUE(box.ok());
  const TriangleMesh w = WeldByPosition(*box);
  EXPECT_EQ(w.vertex_count(), 8u);
  EXPECT_EQ(w.uvs, box->uvs);
  EXPECT_EQ(w.uv_faces, box->uv_faces);
  EXPECT_NE(w.uv_faces, w.faces);  // the seams are still seams
  EXPECT_TRUE(CheckMesh(w).ok());
}

TEST(MeshUvMeasure, CheckMeshReportsUvErrors) {
  TriangleMesh good;
  good.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  good.faces = {{0, 1, 2}, {0, 2, 1}};
  good.uvs = {{0, 0}, {1, 0}};
  good.uv_faces = {{0, 1, 1}, {1, 0, 0}};
  ASSERT_TRUE(CheckMesh(good).ok());
  auto message = [](const TriangleMesh& m) {
    Status s = CheckMesh(m, "probe");
    return s.ok() ? std::string("ok") : s.error().message;
  };
  TriangleMesh m = good;
  m.uv_faces.pop_back();
  EXPECT_EQ(message(m), "probe: 1 uv faces for 2 faces");
  m = good;
  m.uv_faces.clear();
  EXPECT_EQ(message(m), "probe: 2 uvs but no uv faces");
  m = good;
  m.uv_faces[1][2] = 2;
  EXPECT_EQ(message(m), "probe: face 1 uses uv 2, out of range (2 uvs)");
  m = good;
  m.uvs[1].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message(m), "probe: uv 1 is not finite");
  m = good;
  m.uvs[0].x = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(m), "probe: uv 0 is not finite");
  // WriteMesh refuses such a mesh and names the file.
  TempDir dir;
  m = good;
  m.uv_faces[0][0] = 7;
  Status s = WriteMesh(dir / "bad.obj", m);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.error().message, "bad.obj': face 0 uses uv 7")) << s.error().message;
}

// --- Primitives ------------------------------------------------------------------------------

// A biconvex lens with a rim band.
const LensShape kLens{
    .rho1 = 0.4, .rho2 = -0.25, .thickness = 0.8, .diameter = 2.0, .segments = 24, .rings = 5};

// How a primitive's uvs are laid out, for the checks that differ.
enum class Layout {
  wrapped,  // u wraps around z, seams duplicated at u = 1: no face spans more than half in u
  shifted,  // the icosphere: as wrapped, but u exceeds 1 on the faces straddling the seam
  squares,  // Box, Plate: every face spans its own [0, 1]^2 square
};

struct Named {
  std::string name;
  TriangleMesh mesh;
  Layout layout;
};

std::vector<Named> AllPrimitives() {
  std::vector<Named> out;
  auto add = [&](const std::string& name, Expected<TriangleMesh> m,
                 Layout layout = Layout::wrapped) {
    EXPECT_TRUE(m.ok()) << name << ": " << m.error().message;
    if (m.ok()) out.push_back({name, std::move(*m), layout});
  };
  for (int s = 0; s <= 4; ++s) {
    add("Sphere s" + std::to_string(s), Sphere(2.0, s), Layout::shifted);
  }
  add("Ellipsoid", Ellipsoid({1.0, 2.0, 0.5}, 3), Layout::shifted);
  add("UvSphere", UvSphere(1.0, 16, 9));
  add("UvSphere 3x2", UvSphere(1.0, 3, 2));
  add("Torus", Torus(2.0, 0.6, 20, 11));
  add("Box", Box({1.0, 2.0, 3.0}), Layout::squares);
  add("Plate", Plate(4.0, 3.0, 0.5), Layout::squares);
  add("SphericalLens biconvex", SphericalLens(kLens));
  LensShape concave = kLens;
  concave.rho1 = -0.3;
  concave.rho2 = 0.2;
  concave.thickness = 0.2;
  add("SphericalLens biconcave", SphericalLens(concave));
  LensShape sharp = kLens;  // edge thickness 0: the caps meet, no rim band
  sharp.rho1 = 0.5;
  sharp.rho2 = -0.5;
  sharp.thickness = 4.0 * (1.0 - std::sqrt(0.75));  // twice the sag 0.5 / (1 + sqrt(0.75))
  add("SphericalLens sharp", SphericalLens(sharp));
  add("Revolution open", Revolution({{1.0, 0.0}, {1.0, 1.0}, {2.0, 2.5}}, 9));
  add("Revolution closed clockwise", Revolution({{0.0, 2.0}, {1.0, 1.0}, {0.0, 0.0}}, 7));
  add("WineGlass", WineGlass());
  return out;
}

TEST(MeshUvPrimitives, EveryPrimitiveHasValidUnmirroredUvsWithTheSeamHandled) {
  for (const Named& p : AllPrimitives()) {
    SCOPED_TRACE(p.name);
    const TriangleMesh& m = p.mesh;
    ASSERT_TRUE(m.has_uvs());
    ASSERT_TRUE(CheckMesh(m).ok()) << CheckMesh(m).error().message;
    const bool shifted = p.layout == Layout::shifted;
    for (const glm::dvec2& t : m.uvs) {
      ASSERT_TRUE(t.x >= 0.0 && (shifted ? t.x < 1.5 : t.x <= 1.0)) << t.x;
      ASSERT_TRUE(t.y >= 0.0 && t.y <= 1.0) << t.y;
    }
    std::size_t shifted_faces = 0;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
      double lo = 2.0, hi = -1.0;
      for (int k = 0; k < 3; ++k) {
        lo = std::min(lo, CornerUv(m, f, k).x);
        hi = std::max(hi, CornerUv(m, f, k).x);
      }
      if (p.layout != Layout::squares) {
        ASSERT_LE(hi - lo, 0.5 + 1e-12) << "face " << f;
      }
      shifted_faces += hi > 1.0 ? 1 : 0;
      // Unmirrored: counter-clockwise in uv as the face is seen from outside.
      ASSERT_GT(UvArea2(m, f), 0.0) << "face " << f;
    }
    // Only the icosphere shifts u past 1 (which faces: SphereAndEllipsoidUvsAreEquirectangular).
    if (shifted) {
      EXPECT_GT(shifted_faces, 0u);
    } else {
      EXPECT_EQ(shifted_faces, 0u);
    }
  }
}

// The icosphere's corner uvs: the formula of the unit position, u + 1 only on a face that
// straddles the seam (the shift narrows it) and only for corners with u < 0.5, poles the mean
// of the other corners.
void ExpectIcosphereUvs(const TriangleMesh& m, const glm::dvec3& radii) {
  std::size_t poles = 0;
  for (std::size_t f = 0; f < m.face_count(); ++f) {
    double u[3];
    bool pole[3];
    double lo = 2.0, hi = -1.0, lo_shifted = 3.0, hi_shifted = -1.0;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = m.positions[m.faces[f][k]] / radii;
      pole[k] = p.x == 0.0 && p.y == 0.0;
      u[k] = Longitude(p);
      if (!pole[k]) {
        lo = std::min(lo, u[k]);
        hi = std::max(hi, u[k]);
        lo_shifted = std::min(lo_shifted, u[k] < 0.5 ? u[k] + 1.0 : u[k]);
        hi_shifted = std::max(hi_shifted, u[k] < 0.5 ? u[k] + 1.0 : u[k]);
      }
      const double v = std::acos(std::clamp(-p.z / glm::length(p), -1.0, 1.0)) / kPi;
      ASSERT_NEAR(CornerUv(m, f, k).y, v, 1e-12) << f << " " << k;
    }
    const bool straddles = lo < 0.5 && hi >= 0.5 && hi_shifted - lo_shifted < hi - lo;
    double sum = 0.0;
    for (int k = 0; k < 3; ++k) {
      if (pole[k]) continue;
      const double expected = u[k] + (straddles && u[k] < 0.5 ? 1.0 : 0.0);
      ASSERT_NEAR(CornerUv(m, f, k).x, expected, 1e-12) << f << " " << k;
      sum += CornerUv(m, f, k).x;
    }
    for (int k = 0; k < 3; ++k) {
      if (!pole[k]) continue;
      ++poles;
      ASSERT_NEAR(CornerUv(m, f, k).x, 0.5 * sum, 1e-15) << f << " " << k;
    }
  }
  if (m.face_count() > 20) {
    EXPECT_GT(poles, 0u);  // the poles are vertices from subdivisions 1 on
  }
}

TEST(MeshUvPrimitives, SphereAndEllipsoidUvsAreEquirectangular) {
  for (int s = 0; s <= 5; ++s) {
    SCOPED_TRACE(s);
    Expected<TriangleMesh> m = Sphere(3.0, s);
    ASSERT_TRUE(m.ok());
    ExpectIcosphereUvs(*m, glm::dvec3(3.0));
  }
  const glm::dvec3 radii(1.0, 2.5, 0.75);
  Expected<TriangleMesh> e = Ellipsoid(radii, 3);
  ASSERT_TRUE(e.ok());
  ExpectIcosphereUvs(*e, radii);
  // Same layout as the sphere's (the ellipsoid is a scaled icosphere).
  Expected<TriangleMesh> sphere = Sphere(1.0, 3);
  ASSERT_TRUE(sphere.ok());
  EXPECT_EQ(e->uv_faces, sphere->uv_faces);
  ASSERT_EQ(e->uvs.size(), sphere->uvs.size());
  for (std::size_t i = 0; i < e->uvs.size(); ++i) {
    ASSERT_NEAR(e->uvs[i].x, sphere->uvs[i].x, 1e-15);
    ASSERT_NEAR(e->uvs[i].y, sphere->uvs[i].y, 1e-15);
  }
}

TEST(MeshUvPrimitives, UvSphereUvsAreTheGridWithTheSeamDuplicated) {
  const int segments = 16, rings = 9;
  Expected<TriangleMesh> m = UvSphere(2.0, segments, rings);
  ASSERT_TRUE(m.ok());
  // Rings 1..rings-1 have segments + 1 uvs, each pole one per face around it.
  EXPECT_EQ(m->uvs.size(), std::size_t((segments + 1) * (rings - 1) + 2 * segments));
  for (std::size_t f = 0; f < m->face_count(); ++f) {
    double sum = 0.0;
    int pole = -1;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = m->positions[m->faces[f][k]];
      const glm::dvec2 t = CornerUv(*m, f, k);
      ASSERT_NEAR(t.y, std::acos(std::clamp(-p.z / 2.0, -1.0, 1.0)) / kPi, 1e-12);
      if (p.x == 0.0 && p.y == 0.0) {
        pole = k;
        continue;
      }
      // The seam column (longitude 0) appears as u = 0 or u = 1.
      const double u = Longitude(p);
      ASSERT_TRUE(std::abs(t.x - u) < 1e-12 || (u == 0.0 && t.x == 1.0)) << t.x << " " << u;
      sum += t.x;
    }
    if (pole >= 0) {
      ASSERT_NEAR(CornerUv(*m, f, pole).x, 0.5 * sum, 1e-15);
    }
  }
}

TEST(MeshUvPrimitives, TorusUvsAreTheTwoAngles) {
  const double major = 2.0, minor = 0.6;
  const int segments = 20, rings = 11;
  Expected<TriangleMesh> m = Torus(major, minor, segments, rings);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->uvs.size(), std::size_t((segments + 1) * (rings + 1)));
  EXPECT_EQ(m->vertex_count(), std::size_t(segments * rings));  // positions not duplicated
  for (std::size_t f = 0; f < m->face_count(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = m->positions[m->faces[f][k]];
      double theta = std::atan2(p.z, std::hypot(p.x, p.y) - major);
      if (theta < 0.0) theta += 2.0 * kPi;
      const double u = Longitude(p), v = theta / (2.0 * kPi);
      const glm::dvec2 t = CornerUv(*m, f, k);
      // u = 1 and v = 1 duplicate the seams u = 0 and v = 0.
      ASSERT_TRUE(std::abs(t.x - u) < 1e-12 || (t.x == 1.0 && u < 1e-12)) << t.x << " " << u;
      ASSERT_TRUE(std::abs(t.y - v) < 1e-12 || (t.y == 1.0 && v < 1e-12)) << t.y << " " << v;
    }
  }
}

// The 3D directions in which a face's u and v grow: [p1 - p0, p2 - p0] = [dP/du, dP/dv] [duv].
std::array<glm::dvec3, 2> UvAxes(const TriangleMesh& m, std::size_t f) {
  const glm::dvec3 p0 = m.positions[m.faces[f][0]];
  const glm::dvec3 e1 = m.positions[m.faces[f][1]] - p0, e2 = m.positions[m.faces[f][2]] - p0;
  const glm::dvec2 t0 = CornerUv(m, f, 0);
  const glm::dvec2 d1 = CornerUv(m, f, 1) - t0, d2 = CornerUv(m, f, 2) - t0;
  const double det = d1.x * d2.y - d2.x * d1.y;
  return {glm::normalize((e1 * d2.y - e2 * d1.y) / det),
          glm::normalize((e2 * d1.x - e1 * d2.x) / det)};
}

TEST(MeshUvPrimitives, BoxAndPlateFacesAreUprightUnmirroredSquares) {
  Expected<TriangleMesh> box = Box({1.0, 2.0, 3.0});
  Expected<TriangleMesh> plate = Plate(4.0, 3.0, 0.5);
  ASSERT_TRUE(box.ok() && plate.ok());
  for (const TriangleMesh* m : {&*box, &*plate}) {
    EXPECT_EQ(m->uv_faces, m->faces);
    for (const glm::dvec2& t : m->uvs) {
      EXPECT_TRUE((t.x == 0.0 || t.x == 1.0) && (t.y == 0.0 || t.y == 1.0));
    }
    for (std::size_t f = 0; f < m->face_count(); ++f) {
      SCOPED_TRACE(f);
      const glm::dvec3 n = m->normals[m->faces[f][0]];
      // Up: +z on the sides, +y on top and bottom; right = up x outward normal.
      const glm::dvec3 up = n.z != 0.0 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
      const glm::dvec3 right = glm::cross(up, n);
      const auto [du, dv] = UvAxes(*m, f);
      EXPECT_NEAR(glm::length(du - right), 0.0, 1e-15);
      EXPECT_NEAR(glm::length(dv - up), 0.0, 1e-15);
      // The face covers a whole half of the square.
      EXPECT_EQ(UvArea2(*m, f), 1.0);
    }
  }
  // Spelled out for two faces: seen from -y (the front) u runs along +x; the bottom along -x.
  const glm::dvec3 fronts[][3] = {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                                  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}}};
  for (const auto& [normal, right, up] : fronts) {
    int found = 0;
    for (std::size_t f = 0; f < box->face_count(); ++f) {
      if (box->normals[box->faces[f][0]] != normal) continue;
      ++found;
      const auto [du, dv] = UvAxes(*box, f);
      EXPECT_NEAR(glm::length(du - right), 0.0, 1e-15);
      EXPECT_NEAR(glm::length(dv - up), 0.0, 1e-15);
    }
    EXPECT_EQ(found, 2);
  }
}

TEST(MeshUvPrimitives, LensCapsAreProjectedAlongTheAxisAndTheRimIsCylindrical) {
  const LensShape& shape = kLens;
  Expected<TriangleMesh> m = SphericalLens(shape);
  ASSERT_TRUE(m.ok());
  const double D = shape.diameter, h = D / 2.0;
  const double z1 = shape.rho1 * h * h / (1.0 + std::sqrt(1.0 - shape.rho1 * shape.rho1 * h * h));
  const double z2 = shape.thickness +
                    shape.rho2 * h * h / (1.0 + std::sqrt(1.0 - shape.rho2 * shape.rho2 * h * h));
  std::size_t entry = 0, exit = 0, rim = 0;
  for (std::size_t f = 0; f < m->face_count(); ++f) {
    // A face's part by its vertex normals (rim normals are horizontal).
    const glm::dvec3 n =
        m->normals[m->faces[f][0]] + m->normals[m->faces[f][1]] + m->normals[m->faces[f][2]];
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = m->positions[m->faces[f][k]];
      const glm::dvec2 t = CornerUv(*m, f, k);
      if (std::abs(n.z) < 1e-12) {
        const double u = Longitude(p);
        ASSERT_TRUE(std::abs(t.x - u) < 1e-12 || (t.x == 1.0 && u < 1e-12)) << t.x << " " << u;
        ASSERT_NEAR(t.y, (p.z - z1) / (z2 - z1), 1e-12);
      } else if (n.z < 0.0) {
        ASSERT_NEAR(t.x, 0.5 - p.x / D, 1e-15);
        ASSERT_NEAR(t.y, 0.5 + p.y / D, 1e-15);
      } else {
        ASSERT_NEAR(t.x, 0.5 + p.x / D, 1e-15);
        ASSERT_NEAR(t.y, 0.5 + p.y / D, 1e-15);
      }
    }
    (std::abs(n.z) < 1e-12 ? rim : n.z < 0.0 ? entry : exit) += 1;
  }
  const std::size_t cap = std::size_t(shape.segments) * (2 * shape.rings - 1);
  EXPECT_EQ(entry, cap);
  EXPECT_EQ(exit, cap);
  EXPECT_EQ(rim, 2u * shape.segments);
  // The lens's axis vertices sit at the centre of the texture.
  EXPECT_EQ(m->uvs[m->uv_faces[0][0]], glm::dvec2(0.5, 0.5));
}

TEST(MeshUvPrimitives, RevolutionVIsTheProfileArcLength) {
  // Open: lengths 1 and sqrt(1 + 2.25), so v = 0, 1 / (1 + sqrt(3.25)), 1 by ring.
  const std::vector<glm::dvec2> open = {{1.0, 0.0}, {1.0, 1.0}, {2.0, 2.5}};
  Expected<TriangleMesh> m = Revolution(open, 9);
  ASSERT_TRUE(m.ok());
  const double total = 1.0 + std::sqrt(3.25);
  for (std::size_t f = 0; f < m->face_count(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = m->positions[m->faces[f][k]];
      const glm::dvec2 t = CornerUv(*m, f, k);
      const double v = p.z == 0.0 ? 0.0 : p.z == 1.0 ? 1.0 / total : 1.0;
      ASSERT_NEAR(t.y, v, 1e-15);
      const double u = Longitude(p);
      ASSERT_TRUE(std::abs(t.x - u) < 1e-12 || (t.x == 1.0 && u < 1e-12)) << t.x << " " << u;
    }
  }
  // Closed and clockwise: reversed, so v = 0 at the given last point (the bottom pole).
  Expected<TriangleMesh> cw = Revolution({{0.0, 2.0}, {1.0, 1.0}, {0.0, 0.0}}, 7);
  ASSERT_TRUE(cw.ok());
  for (std::size_t f = 0; f < cw->face_count(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const double z = cw->positions[cw->faces[f][k]].z;
      ASSERT_NEAR(CornerUv(*cw, f, k).y, z / 2.0, 1e-15);
    }
  }
  // The wine glass: v = 0 at the foot's centre, 1 at the bowl's inner bottom.
  Expected<TriangleMesh> glass = WineGlass();
  Expected<std::vector<glm::dvec2>> profile = WineGlassProfile({});
  ASSERT_TRUE(glass.ok() && profile.ok());
  for (std::size_t f = 0; f < glass->face_count(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 p = glass->positions[glass->faces[f][k]];
      if (p.x != 0.0 || p.y != 0.0) continue;
      const double v = p.z == profile->front().y ? 0.0 : 1.0;
      ASSERT_TRUE(p.z == profile->front().y || p.z == profile->back().y) << p.z;
      ASSERT_EQ(CornerUv(*glass, f, k).y, v);
    }
  }
}

}  // namespace
}  // namespace lensmap::mesh
