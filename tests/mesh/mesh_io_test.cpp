// Tests of lib/mesh readers and writers: OBJ, OFF, PLY (ascii and both binaries), STL (ascii
// and binary, welded), repairs, limits, malformed and truncated files, round trips.
#include "mesh/mesh_io.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bytes_util.h"
#include "mesh/measure.h"
#include "mesh/primitives.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::mesh {
namespace {

namespace fs = std::filesystem;
using lensmap::test::ReadFile;
using lensmap::test::TempDir;
using lensmap::test::WriteFile;

using Face = std::array<std::uint32_t, 3>;

glm::dvec3 RoundToFloat(const glm::dvec3& p) {
  glm::dvec3 q;
  for (int i = 0; i < 3; ++i) q[i] = static_cast<double>(static_cast<float>(p[i]));
  return q;
}

// Reads `text` written to `dir/name`; fails the test on error.
TriangleMesh ReadOk(const TempDir& dir, const std::string& name, const std::string& text,
                    MeshReport* report = nullptr) {
  WriteFile(dir / name, text);
  Expected<TriangleMesh> m = ReadMesh(dir / name, {}, report);
  EXPECT_TRUE(m.ok()) << m.error().message;
  return m.ok() ? *m : TriangleMesh{};
}

// Reads `text` written to `dir/name`, expects an error; returns its message.
std::string ReadError(const TempDir& dir, const std::string& name, const std::string& text,
                      const ReadLimits& limits = {}) {
  WriteFile(dir / name, text);
  Expected<TriangleMesh> m = ReadMesh(dir / name, limits);
  EXPECT_FALSE(m.ok()) << name << " was read without error";
  return m.ok() ? std::string() : m.error().message;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A unit square (two triangles) plus an apex: a small pyramid, as data for several formats.
const std::vector<glm::dvec3> kPyramid = {
    {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
// Its faces after fan triangulation of the base quad (0 3 2 1, seen from below) and 4 sides.
const std::vector<Face> kPyramidFaces = {{0, 3, 2}, {0, 2, 1}, {0, 1, 4},
                                         {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

using test::Bytes;

// The pyramid as a binary PLY with assorted types, extra properties and an extra element.
std::string PyramidBinaryPly(bool big) {
  const std::string format = big ? "binary_big_endian" : "binary_little_endian";
  Bytes b;
  b.big = big;
  b.data = "ply\nformat " + format +
           " 1.0\ncomment assorted types\nelement vertex 5\nproperty float x\n"
           "property uchar red\nproperty double y\nproperty list uchar short junk\n"
           "property float z\nelement edge 1\nproperty int a\nproperty int b\n"
           "element face 5\nproperty ushort flags\nproperty list uint ushort vertex_index\n"
           "end_header\n";
  for (const glm::dvec3& p : kPyramid) {
    b.Put(static_cast<float>(p.x)).Put(std::uint8_t{200}).Put(p.y);
    b.Put(std::uint8_t{2}).Put(std::int16_t{-7}).Put(std::int16_t{9});
    b.Put(static_cast<float>(p.z));
  }
  b.Put(std::int32_t{0}).Put(std::int32_t{1});
  const std::vector<std::vector<std::uint16_t>> faces = {
      {0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  for (const auto& f : faces) {
    b.Put(std::uint16_t{1}).Put(static_cast<std::uint32_t>(f.size()));
    for (std::uint16_t i : f) b.Put(i);
  }
  return b.data;
}

const char kPyramidObj[] =
    "# a pyramid\n"
    "mtllib pyramid.mtl\n"
    "o pyramid\n"
    "v 0 0 0\nv 1 0 0\nv 1.0 1.0 0.0 1.0\nv 0 1 0\n"
    "v +0.5 0.5e0 1\n"
    "vt 0 0\nvn 0 0 1\n"
    "g base\nusemtl glass\ns 1\n"
    "f 1/1/1 4/1/1 3/1/1 2/1/1 # the base, a quad\n"
    "g sides\ns off\n"
    "f 1//1 2//1 5//1\n"
    "f -4/1 -3/1 -1/1\n"
    "f \\\n 3 4 5\n"
    "f 4 1 5\n";

TEST(MeshIo, ObjCornerFormsNegativeIndicesPolygonsCommentsAndIgnoredLines) {
  TempDir dir;
  MeshReport report;
  const TriangleMesh m = ReadOk(dir, "pyramid.obj", kPyramidObj, &report);
  EXPECT_EQ(m.positions, kPyramid);
  EXPECT_EQ(m.faces, kPyramidFaces);
  EXPECT_EQ(report.format, MeshFormat::obj);
  EXPECT_EQ(report.polygons, 5u);
  EXPECT_EQ(report.triangles, 6u);
  EXPECT_EQ(report.degenerate_faces, 0u);
  // Only the base and one side name a vt: the other three faces share an added uv (0, 0).
  // Only the base and another side name a vn: none are kept.
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_EQ(report.warnings[0], "3 of 5 faces have no texture coordinates (given the uv (0, 0))");
  EXPECT_EQ(report.warnings[1],
            "3 of 5 faces have no normals: the file's normals are ignored (normals computed)");
  EXPECT_FALSE(m.has_file_normals());
  EXPECT_EQ(m.uvs, (std::vector<glm::dvec2>{{0, 0}, {0, 0}}));
  ASSERT_EQ(m.normals.size(), m.positions.size());
  EXPECT_TRUE(CheckEdges(m).watertight());
  EXPECT_NEAR(SignedVolume(m), 1.0 / 3.0, 1e-15);
}

TEST(MeshIo, ObjForwardReferencesAndUnknownKeywords) {
  TempDir dir;
  MeshReport report;
  const TriangleMesh m =
      ReadOk(dir, "fwd.obj", "f 1 2 3\nfrobnicate 1\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", &report);
  EXPECT_EQ(m.faces, (std::vector<Face>{{0, 1, 2}}));
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_TRUE(Contains(report.warnings[0], "line 2")) << report.warnings[0];
  EXPECT_TRUE(Contains(report.warnings[0], "frobnicate")) << report.warnings[0];
}

TEST(MeshIo, ObjErrorsNameFileLineAndProblem) {
  TempDir dir;
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  struct Case {
    std::string text, line, what;
  } cases[] = {
      {tri + "f 1 2 4\n", "line 4", "out of range (the file has 3 vertices)"},
      {tri + "f 1 2 -4\n", "line 4", "out of range"},
      {tri + "f 0 1 2\n", "line 4", "index 0"},
      {tri + "f 1 2\n", "line 4", "at least 3 corners"},
      {tri + "f 1 2 x\n", "line 4", "not an integer"},
      {tri + "f 1/2/3/4 2 3\n", "line 4", "malformed face corner"},
      {"v 0 0\n", "line 1", "needs 3 coordinates"},
      {"\n\nv 0 nan 0\n", "line 3", "non-finite"},
      {"v 0 1e999 0\n", "line 1", "non-finite"},
      {"v 0 0 0z\n", "line 1", "not a number"},
  };
  for (const Case& c : cases) {
    const std::string message = ReadError(dir, "bad.obj", c.text);
    EXPECT_TRUE(Contains(message, (dir / "bad.obj").string())) << message;
    EXPECT_TRUE(Contains(message, c.line)) << message;
    EXPECT_TRUE(Contains(message, c.what)) << message;
  }
}

TEST(MeshIo, MissingFileUnknownExtensionAndNoFaces) {
  TempDir dir;
  Expected<TriangleMesh> missing = ReadMesh(dir / "nothing.obj");
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(Contains(missing.error().message, "nothing.obj"));
  EXPECT_TRUE(Contains(missing.error().message, "mesh file not found"));

  WriteFile(dir / "mesh.xyz", "v 0 0 0\n");
  Expected<TriangleMesh> unknown = ReadMesh(dir / "mesh.xyz");
  ASSERT_FALSE(unknown.ok());
  EXPECT_TRUE(Contains(unknown.error().message, "unknown mesh file extension '.xyz'"));

  EXPECT_TRUE(Contains(ReadError(dir, "empty.obj", "v 0 0 0\n"), "no faces"));
  EXPECT_TRUE(Contains(ReadError(dir, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
                       "all 1 triangles are degenerate"));
  EXPECT_TRUE(Contains(ReadError(dir, "none.off", "OFF\n0 0 0\n"), "no faces"));
}

TEST(MeshIo, ExtensionIsCaseInsensitive) {
  TempDir dir;
  EXPECT_EQ(ReadOk(dir, "PYRAMID.OBJ", kPyramidObj).face_count(), 6u);
  EXPECT_EQ(MeshFormatFromPath("a/b.Ply"), MeshFormat::ply);
  EXPECT_EQ(MeshFormatFromPath("a/b.sTl"), MeshFormat::stl);
  EXPECT_EQ(MeshFormatFromPath("a/b.off"), MeshFormat::off);
  EXPECT_EQ(MeshFormatFromPath("a/obj"), MeshFormat::unknown);
}

TEST(MeshIo, DegenerateFacesRemovedUnreferencedVerticesCounted) {
  TempDir dir;
  MeshReport report;
  const TriangleMesh m = ReadOk(dir, "repair.obj",
                                std::string(kPyramidObj) +
                                    "v 7 7 7\n"     // 6: unused
                                    "v 2 0 0\n"     // 7: collinear with 1 and 2
                                    "f 1 2 2\n"     // repeated index
                                    "f 1 2 7\n"     // zero area
                                    "f 1 1 1 1\n",  // a quad of one point: two triangles
                                &report);
  EXPECT_EQ(m.faces, kPyramidFaces);
  EXPECT_EQ(report.triangles, 10u);
  EXPECT_EQ(report.degenerate_faces, 4u);
  EXPECT_EQ(report.unreferenced_vertices, 2u);
  EXPECT_EQ(report.vertices, 7u);
  EXPECT_EQ(m.vertex_count(), 7u);  // unreferenced vertices are kept
  // Degenerate, unreferenced, faces without vt, faces without vn.
  EXPECT_EQ(report.warnings.size(), 4u);
  EXPECT_GE(report.normal_fallbacks, 2u);
  for (const glm::dvec3& n : m.normals) EXPECT_NEAR(glm::length(n), 1.0, 1e-12);
}

const char kPyramidOff[] =
    "OFF # header comment\n"
    "# a pyramid\n"
    "\n"
    "5 5 8\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n"
    "4 0 3 2 1\n"
    "3 0 1 4 # comment\n"
    "3 1 2 4\n3 2 3 4\n3 3 0 4\n";

TEST(MeshIo, OffHeaderVariantsCommentsAndPolygons) {
  TempDir dir;
  EXPECT_EQ(ReadOk(dir, "a.off", kPyramidOff).faces, kPyramidFaces);
  EXPECT_EQ(ReadOk(dir, "a.off", kPyramidOff).positions, kPyramid);
  // COFF with vertex and face colours, counts on the header line, CRLF line ends.
  const std::string coff =
      "COFF 5 5 0\r\n0 0 0 255 0 0 255\r\n1 0 0 1 1 1 1\r\n1 1 0 0 0 0 0\r\n"
      "0 1 0 0 0 0 0\r\n0.5 0.5 1 0 0 0 0\r\n4 0 3 2 1 0.5 0.5 0.5\r\n3 0 1 4 1 0 0\r\n"
      "3 1 2 4\r\n3 2 3 4\r\n3 3 0 4\r\n";
  EXPECT_EQ(ReadOk(dir, "b.off", coff).faces, kPyramidFaces);
  // NOFF with normals; no header keyword at all; a 2-gon skipped with a warning.
  const std::string noff =
      "NOFF\n5 6 0\n0 0 0 0 0 -1\n1 0 0 0 0 -1\n1 1 0 0 0 -1\n0 1 0 0 0 -1\n0.5 0.5 1 0 0 1\n"
      "4 0 3 2 1\n3 0 1 4\n3 1 2 4\n3 2 3 4\n3 3 0 4\n2 0 1\n";
  MeshReport report;
  EXPECT_EQ(ReadOk(dir, "c.off", noff, &report).faces, kPyramidFaces);
  EXPECT_EQ(report.degenerate_faces, 1u);
  EXPECT_EQ(report.warnings.size(), 1u);
  const std::string bare = std::string(kPyramidOff).substr(std::string(kPyramidOff).find("5 5 8"));
  EXPECT_EQ(ReadOk(dir, "d.off", bare).faces, kPyramidFaces);
}

TEST(MeshIo, OffErrors) {
  TempDir dir;
  struct Case {
    std::string text, line, what;
  } cases[] = {
      {"", "line 1", "bad header"},
      {"PLY\n", "line 1", "bad header: expected 'OFF'"},
      {"4OFF\n1 1 0\n", "line 1", "4D"},
      {"OFF BINARY\n", "line 1", "binary OFF"},
      {"OFF\n3\n", "line 2", "counts"},
      {"OFF\n3 -1 0\n", "line 2", "face count"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n", "line 4", "truncated: the file ends after 2 of 3 vertices"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6", "out of range"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "line 6", "lists 2 of its 3"},
      {"OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", "line 4", "non-finite"},
      {"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 6", "1 of 2 faces"},
  };
  for (const Case& c : cases) {
    const std::string message = ReadError(dir, "bad.off", c.text);
    EXPECT_TRUE(Contains(message, (dir / "bad.off").string())) << message;
    EXPECT_TRUE(Contains(message, c.line)) << c.text << " -> " << message;
    EXPECT_TRUE(Contains(message, c.what)) << c.text << " -> " << message;
  }
}

TEST(MeshIo, OffTruncatedAtEveryLengthFailsWithFileAndLine) {
  const std::string text = kPyramidOff;
  // Every prefix that cuts into the data is an error (the last "\n" alone is optional).
  for (std::size_t n = 0; n + 1 < text.size(); ++n) {
    Expected<TriangleMesh> m = ParseMesh(text.substr(0, n), MeshFormat::off, "cut.off");
    ASSERT_FALSE(m.ok()) << "prefix of " << n << " bytes was accepted";
    EXPECT_TRUE(Contains(m.error().message, "'cut.off' line ")) << m.error().message;
  }
  EXPECT_TRUE(ParseMesh(text.substr(0, text.size() - 1), MeshFormat::off, "cut.off").ok());
}

const char kPyramidPlyAscii[] =
    "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info none\r\n"
    "element vertex 5\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
    "property float nx\r\nproperty uchar red\r\n"
    "element face 5\r\nproperty list uchar int vertex_indices\r\nproperty uchar flags\r\n"
    "element material 2\r\nproperty list uchar float values\r\n"
    "end_header\r\n"
    "0 0 0 0.5 255\r\n1 0 0 0.5 255\r\n1 1 0 0.5 255\r\n0 1 0 0.5 255\r\n0.5 0.5 1 0.5 255\r\n"
    "4 0 3 2 1 7\r\n3 0 1 4 7\r\n3 1 2 4 7\r\n3 2 3 4 7\r\n3 3 0 4 7\r\n"
    "2 1.5 2.5\r\n0\r\n";

TEST(MeshIo, PlyAsciiAndBinaryBothEndiansWithSkippedPropertiesAndElements) {
  TempDir dir;
  MeshReport report;
  const TriangleMesh a = ReadOk(dir, "a.ply", kPyramidPlyAscii, &report);
  EXPECT_EQ(a.positions, kPyramid);
  EXPECT_EQ(a.faces, kPyramidFaces);
  EXPECT_EQ(report.encoding, "ascii");
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_TRUE(Contains(report.warnings[0], "material")) << report.warnings[0];
  for (bool big : {false, true}) {
    const TriangleMesh b = ReadOk(dir, "b.ply", PyramidBinaryPly(big), &report);
    EXPECT_EQ(b.positions, kPyramid);
    EXPECT_EQ(b.faces, kPyramidFaces);
    EXPECT_EQ(report.encoding, big ? "binary_big_endian" : "binary_little_endian");
  }
}

TEST(MeshIo, PlyBadHeaders) {
  TempDir dir;
  const std::string v = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string f = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  struct Case {
    std::string text, line, what;
  } cases[] = {
      {"plyx\n", "line 1", "not a PLY file"},
      {"ply\nformat ascii 2.0\n", "line 2", "version"},
      {"ply\nformat utf8 1.0\n", "line 2", "unknown format"},
      {"ply\nformat ascii 1.0\n" + v + f, "line 8", "no 'end_header'"},
      {"ply\nformat ascii 1.0\nproperty float x\n", "line 3", "before any 'element'"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\n", "line 4", "unknown type"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty list float int x\n", "line 4",
       "not an integer type"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n" + f + body,
       "line 3", "no scalar property 'z'"},
      {"ply\nformat ascii 1.0\n" + v + body, "line", "no faces"},
      {"ply\nformat ascii 1.0\n" + v + "element face 1\nproperty list uchar int corners\n" + body,
       "line 7", "no list property 'vertex_indices'"},
      {"ply\n" + v + f + body, "line", "no 'format' line"},
      {"ply\nformat ascii 1.0\nhello\n", "line 3", "unknown keyword"},
      {"ply\nformat ascii 1.0\n" + v + f + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 13",
       "out of range"},
      {"ply\nformat ascii 1.0\n" + v + f + "end_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
       "line 11", "non-finite"},
      {"ply\nformat ascii 1.0\n" + v + f + "end_header\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "line 11",
       "not a number"},
  };
  for (const Case& c : cases) {
    const std::string message = ReadError(dir, "bad.ply", c.text);
    EXPECT_TRUE(Contains(message, (dir / "bad.ply").string())) << message;
    EXPECT_TRUE(Contains(message, c.line)) << c.text << " -> " << message;
    EXPECT_TRUE(Contains(message, c.what)) << c.text << " -> " << message;
  }
}

TEST(MeshIo, PlyBinaryErrorsNameTheByteOffset) {
  const std::string good = PyramidBinaryPly(false);
  const std::size_t body = good.find("end_header\n") + 11;
  // First vertex record: float x (4), uchar (1), double y (8), list (1 + 2 * 2), float z (4).
  const std::size_t vertex_bytes = 4 + 1 + 8 + 5 + 4;
  // A non-finite x in vertex 2.
  std::string nan = good;
  const float bad = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + body + 2 * vertex_bytes, &bad, 4);
  Expected<TriangleMesh> m = ParseMesh(nan, MeshFormat::ply, "nan.ply");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message,
                       "'nan.ply' byte " + std::to_string(body + 2 * vertex_bytes) + ":"))
      << m.error().message;
  EXPECT_TRUE(Contains(m.error().message, "non-finite")) << m.error().message;
  // An out-of-range index: the last index of the last face is 4 (ushort) -> 9.
  std::string range = good;
  range[range.size() - 2] = 9;
  m = ParseMesh(range, MeshFormat::ply, "range.ply");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "byte " + std::to_string(good.size() - 2) + ":"))
      << m.error().message;
  EXPECT_TRUE(Contains(m.error().message, "index 9 is out of range")) << m.error().message;
}

TEST(MeshIo, PlyTruncatedAtEveryLengthFails) {
  for (bool big : {false, true}) {
    const std::string good = PyramidBinaryPly(big);
    const std::size_t body = good.find("end_header\n") + 11;
    for (std::size_t n = 0; n < good.size(); ++n) {
      Expected<TriangleMesh> m = ParseMesh(good.substr(0, n), MeshFormat::ply, "cut.ply");
      ASSERT_FALSE(m.ok()) << "prefix of " << n << " bytes was accepted";
      // "end_header" without its newline ends the header too: the body is then empty.
      const std::string where = n + 1 < body ? "'cut.ply' line " : "'cut.ply' byte ";
      EXPECT_TRUE(Contains(m.error().message, where)) << n << ": " << m.error().message;
      if (n >= body) {
        EXPECT_TRUE(Contains(m.error().message, "truncated")) << m.error().message;
      }
    }
  }
  const std::string text = kPyramidPlyAscii;
  for (std::size_t n = 0; n + 3 < text.size(); ++n) {  // "0\r\n" ends the last element
    Expected<TriangleMesh> m = ParseMesh(text.substr(0, n), MeshFormat::ply, "cut.ply");
    ASSERT_FALSE(m.ok()) << "prefix of " << n << " bytes was accepted";
    EXPECT_TRUE(Contains(m.error().message, "'cut.ply' line ")) << m.error().message;
  }
}

// A regular tetrahedron's 4 faces as STL triangles (12 corners, 4 distinct positions).
const std::vector<std::array<glm::vec3, 3>> kTetra = {{{{1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}}},
                                                      {{{1, 1, 1}, {-1, -1, 1}, {1, -1, -1}}},
                                                      {{{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}}},
                                                      {{{-1, 1, -1}, {1, -1, -1}, {-1, -1, 1}}}};

std::string TetraBinaryStl(const std::string& header = "binary") {
  Bytes b;
  b.data = header;
  b.data.resize(80, ' ');
  b.Put(static_cast<std::uint32_t>(kTetra.size()));
  for (const auto& t : kTetra) {
    for (int k = 0; k < 3; ++k) b.Put(0.0f);
    for (const glm::vec3& p : t) b.Put(p.x).Put(p.y).Put(p.z);
    b.Put(std::uint16_t{0});
  }
  return b.data;
}

std::string TetraAsciiStl() {
  std::string s = "solid tetra made by hand\n";
  for (const auto& t : kTetra) {
    s += "  FACET normal 0 0 0\n    outer loop\n";
    for (const glm::vec3& p : t) {
      s += "      vertex " + std::to_string(p.x) + " " + std::to_string(p.y) + " " +
           std::to_string(p.z) + "\n";
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid tetra\n";
}

void ExpectWeldedTetra(const TriangleMesh& m, const MeshReport& report) {
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.face_count(), 4u);
  EXPECT_EQ(report.welded_corners, 8u);
  EXPECT_TRUE(CheckEdges(m).watertight());
  EXPECT_NEAR(SignedVolume(m), 8.0 / 3.0, 1e-12);  // a cube of side 2 minus 4 corners
}

TEST(MeshIo, StlBinaryAndAsciiAreWeldedIntoIndexedMeshes) {
  TempDir dir;
  MeshReport report;
  ExpectWeldedTetra(ReadOk(dir, "t.stl", TetraBinaryStl(), &report), report);
  EXPECT_EQ(report.encoding, "binary");
  // A binary STL whose header starts with "solid" is still binary (size 84 + 50 n).
  ExpectWeldedTetra(ReadOk(dir, "t.stl", TetraBinaryStl("solid trap"), &report), report);
  EXPECT_EQ(report.encoding, "binary");
  ExpectWeldedTetra(ReadOk(dir, "t.stl", TetraAsciiStl(), &report), report);
  EXPECT_EQ(report.encoding, "ascii");
  // Two solids in one file.
  const TriangleMesh two = ReadOk(dir, "t.stl", TetraAsciiStl() + TetraAsciiStl(), &report);
  EXPECT_EQ(two.vertex_count(), 4u);
  EXPECT_EQ(two.face_count(), 8u);
}

TEST(MeshIo, StlTruncatedAndMalformed) {
  const std::string bin = TetraBinaryStl();
  for (std::size_t n = 0; n < bin.size(); ++n) {
    Expected<TriangleMesh> m = ParseMesh(bin.substr(0, n), MeshFormat::stl, "cut.stl");
    ASSERT_FALSE(m.ok()) << n;
    EXPECT_TRUE(Contains(m.error().message, "'cut.stl' byte ")) << m.error().message;
    EXPECT_TRUE(Contains(m.error().message, "truncated")) << m.error().message;
  }
  // Truncated inside a triangle: the offset is that of the incomplete triangle.
  Expected<TriangleMesh> m = ParseMesh(bin.substr(0, 84 + 50 + 20), MeshFormat::stl, "c.stl");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "byte 134:")) << m.error().message;
  EXPECT_TRUE(Contains(m.error().message, "triangle 1 is incomplete")) << m.error().message;

  const std::string text = TetraAsciiStl();
  const std::size_t end = text.rfind("endsolid") + 8;
  for (std::size_t n = 0; n < end; ++n) {
    Expected<TriangleMesh> cut = ParseMesh(text.substr(0, n), MeshFormat::stl, "cut.stl");
    ASSERT_FALSE(cut.ok()) << n;
    EXPECT_TRUE(Contains(cut.error().message, "'cut.stl' ")) << cut.error().message;
  }
  m = ParseMesh(
      "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
      "vertex 0 1 nan\nendloop\nendfacet\nendsolid\n",
      MeshFormat::stl, "nan.stl");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "'nan.stl' line 6: non-finite")) << m.error().message;
  m = ParseMesh("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n", MeshFormat::stl,
                "short.stl");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "line 5: facet 0 has 1 vertices")) << m.error().message;
  // An empty binary STL has no faces.
  Bytes empty;
  empty.data.assign(80, ' ');
  empty.Put(std::uint32_t{0});
  m = ParseMesh(empty.data, MeshFormat::stl, "empty.stl");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "no faces")) << m.error().message;
}

TEST(MeshIo, LimitsAreCheckedBeforeAllocating) {
  TempDir dir;
  // Header counts far beyond the default limits, in tiny files.
  std::string message = ReadError(dir, "huge.off", "OFF\n4000000000 1 0\n0 0 0\n");
  EXPECT_TRUE(Contains(message, "line 2: 4000000000 vertices exceed the limit of 50000000"))
      << message;
  message = ReadError(dir, "huge.off", "OFF\n3 3000000000000 0\n");
  EXPECT_TRUE(Contains(message, "max_faces")) << message;
  message = ReadError(dir, "huge.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 100000000000\n"
                      "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                      "property list uchar int vertex_indices\nend_header\n");
  EXPECT_TRUE(Contains(message, "line 3: 100000000000 vertices exceed")) << message;
  // Header counts within the limits but far beyond the file's size: truncated, not a crash.
  message = ReadError(dir, "lie.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex 40000000\n"
                      "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                      "property list uchar int vertex_indices\nend_header\n");
  EXPECT_TRUE(Contains(message, "truncated")) << message;
  // A list count beyond the end of the file.
  Bytes lie;
  lie.data =
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uint int vertex_indices\nend_header\n";
  lie.Put(std::uint32_t{0xFFFFFFFF});
  Expected<TriangleMesh> m = ParseMesh(lie.data, MeshFormat::ply, "list.ply");
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "runs past the end")) << m.error().message;
  // Tight limits on small files.
  ReadLimits tight;
  tight.max_vertices = 4;
  message = ReadError(dir, "p.obj", kPyramidObj, tight);
  EXPECT_TRUE(Contains(message, "line 8: more than 4 vertices")) << message;
  message = ReadError(dir, "p.off", kPyramidOff, tight);
  EXPECT_TRUE(Contains(message, "5 vertices exceed the limit of 4")) << message;
  tight = {};
  tight.max_faces = 5;
  message = ReadError(dir, "p.obj", kPyramidObj, tight);
  EXPECT_TRUE(Contains(message, "more than 5 triangles")) << message;
  tight.max_faces = 3;
  message = ReadError(dir, "t.stl", TetraBinaryStl(), tight);
  EXPECT_TRUE(Contains(message, "byte 80: 4 triangles exceed the limit of 3")) << message;
  tight = {};
  tight.max_vertices = 3;
  message = ReadError(dir, "t.stl", TetraAsciiStl(), tight);
  EXPECT_TRUE(Contains(message, "more than 3 vertices")) << message;
}

TEST(MeshIo, RoundTripsAreBitExact) {
  TempDir dir;
  Expected<TriangleMesh> torus = Torus(2.0, 0.7, 24, 12);
  ASSERT_TRUE(torus.ok());
  struct Case {
    std::string name;
    WriteOptions options;
  } cases[] = {{"t.obj", {}},
               {"t.off", {}},
               {"t.ply", {}},
               {"b.ply", {true, true}},
               {"n.obj", {false, false}}};
  for (const Case& c : cases) {
    ASSERT_TRUE(WriteMesh(dir / c.name, *torus, c.options).ok()) << c.name;
    ReadLimits limits;
    limits.compute_normals = false;
    MeshReport report;
    Expected<TriangleMesh> back = ReadMesh(dir / c.name, limits, &report);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->positions, torus->positions) << c.name;
    EXPECT_EQ(back->faces, torus->faces) << c.name;
    EXPECT_TRUE(report.warnings.empty()) << c.name << ": " << report.warnings.front();
  }
  // STL stores floats and no indices: welding restores the vertex count exactly.
  ASSERT_TRUE(WriteMesh(dir / "t.stl", *torus).ok());
  Expected<TriangleMesh> stl = ReadMesh(dir / "t.stl");
  ASSERT_TRUE(stl.ok()) << stl.error().message;
  EXPECT_EQ(stl->vertex_count(), torus->vertex_count());
  ASSERT_EQ(stl->face_count(), torus->face_count());
  for (std::size_t i = 0; i < stl->face_count(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 expected = RoundToFloat(torus->positions[torus->faces[i][k]]);
      EXPECT_EQ(stl->positions[stl->faces[i][k]], expected) << i << " " << k;
    }
  }
  // Only the written files are left (no temporaries).
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    files += 1;
    EXPECT_EQ(entry.path().filename().string().rfind(".", 0), std::string::npos);
  }
  EXPECT_EQ(files, 6);
}

TEST(MeshIo, WriteErrors) {
  TempDir dir;
  Expected<TriangleMesh> box = Box({1, 2, 3});
  ASSERT_TRUE(box.ok());
  Status s = WriteMesh(dir / "box.dae", *box);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.error().message, "unknown mesh file extension")) << s.error().message;
  s = WriteMesh(dir / "missing" / "box.obj", *box);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.error().message, "box.obj")) << s.error().message;
  TriangleMesh broken = *box;
  broken.faces[3][1] = 99;
  s = WriteMesh(dir / "box.obj", broken);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.error().message, "face 3 uses vertex 99")) << s.error().message;
  broken = *box;
  broken.normals.pop_back();
  EXPECT_FALSE(WriteMesh(dir / "box.ply", broken).ok());
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// Seeded random corruption of valid files: every result is an error or a valid mesh.
TEST(MeshIo, CorruptedFilesNeverCrash) {
  std::mt19937 rng(12345);
  const std::pair<std::string, MeshFormat> inputs[] = {{kPyramidObj, MeshFormat::obj},
                                                       {kPyramidOff, MeshFormat::off},
                                                       {kPyramidPlyAscii, MeshFormat::ply},
                                                       {PyramidBinaryPly(false), MeshFormat::ply},
                                                       {PyramidBinaryPly(true), MeshFormat::ply},
                                                       {TetraBinaryStl(), MeshFormat::stl},
                                                       {TetraAsciiStl(), MeshFormat::stl}};
  const char kNasty[] = {'\0', '\n', ' ', '-', '9', '/', '#', '\xff', 'e', '.'};
  for (const auto& [text, format] : inputs) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string s = text;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = rng() % s.size();
        s[at] = rng() % 2 ? kNasty[rng() % sizeof kNasty] : static_cast<char>(rng());
      }
      Expected<TriangleMesh> m = ParseMesh(s, format, "fuzz");
      if (m.ok()) {
        EXPECT_TRUE(CheckMesh(*m).ok());
        EXPECT_FALSE(m->faces.empty());
      } else {
        EXPECT_EQ(m.error().message.rfind("'fuzz'", 0), 0u) << m.error().message;
      }
    }
  }
}

TEST(MeshIo, SampleMeshesInDataLoad) {
  const fs::path data = fs::path(LENSMAP_SOURCE_DIR) / "data" / "meshes";
  int count = 0;
  for (const auto& entry : fs::directory_iterator(data)) {
    if (MeshFormatFromPath(entry.path()) == MeshFormat::unknown) continue;
    MeshReport report;
    Expected<TriangleMesh> m = ReadMesh(entry.path(), {}, &report);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_TRUE(report.warnings.empty()) << entry.path() << ": " << report.warnings.front();
    EXPECT_TRUE(CheckEdges(WeldByPosition(*m)).watertight()) << entry.path();
    EXPECT_GT(SignedVolume(*m), 0.0) << entry.path();
    ++count;
  }
  EXPECT_GE(count, 2);
}

}  // namespace
}  // namespace lensmap::mesh
