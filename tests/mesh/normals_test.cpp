// Tests of lib/mesh/normals and lib/mesh/measure: smooth normals against analytic ones,
// weighting, fallbacks; edge topology, welding, volume, degenerate faces, CheckMesh.
#include "mesh/normals.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "mesh/measure.h"
#include "mesh/primitives.h"

namespace lensmap::mesh {
namespace {

double AngleDegrees(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180.0 / std::numbers::pi;
}

// Largest angle between recomputed normals and the sphere's analytic normals.
double MaxSphereNormalError(int subdivisions, NormalWeighting weighting) {
  TriangleMesh m = *Sphere(3.0, subdivisions);
  const std::vector<glm::dvec3> analytic = m.normals;
  EXPECT_EQ(ComputeVertexNormals(m, weighting).fallback_vertices, 0u);
  double worst = 0.0;
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    EXPECT_NEAR(glm::length(m.normals[i]), 1.0, 1e-14);
    worst = std::max(worst, AngleDegrees(m.normals[i], analytic[i]));
  }
  return worst;
}

TEST(MeshNormals, IcosphereNormalsAreWithinAStatedAngleOfTheAnalyticNormals) {
  // Stated bounds (degrees): angle-weighted 0.65 at s = 2, 0.16 at s = 4; area-weighted 1.4
  // and 0.35. The error halves with every subdivision (edge length halves).
  EXPECT_LT(MaxSphereNormalError(2, NormalWeighting::angle), 0.65);
  EXPECT_LT(MaxSphereNormalError(4, NormalWeighting::angle), 0.16);
  EXPECT_LT(MaxSphereNormalError(2, NormalWeighting::area), 1.4);
  EXPECT_LT(MaxSphereNormalError(4, NormalWeighting::area), 0.35);
  for (int s = 2; s < 5; ++s) {
    EXPECT_LT(MaxSphereNormalError(s + 1, NormalWeighting::angle),
              0.55 * MaxSphereNormalError(s, NormalWeighting::angle));
  }
  // The icosahedron and its first subdivision are symmetric enough to be exact.
  EXPECT_LT(MaxSphereNormalError(0, NormalWeighting::angle), 1e-12);
}

TEST(MeshNormals, AngleWeightingIgnoresHowFacesAreSplit) {
  // A welded box: each face is two triangles, so a corner sits in one or two triangles of a
  // face. Angle weighting gives each face 90 degrees at every corner: exact diagonals.
  TriangleMesh box = WeldByPosition(*Box({1.0, 2.0, 3.0}));
  ASSERT_EQ(box.vertex_count(), 8u);
  ComputeVertexNormals(box, NormalWeighting::angle);
  for (std::size_t i = 0; i < 8; ++i) {
    const glm::dvec3 diagonal = glm::sign(box.positions[i]) / std::sqrt(3.0);
    EXPECT_NEAR(glm::length(box.normals[i] - diagonal), 0.0, 1e-15);
  }
  ComputeVertexNormals(box, NormalWeighting::area);
  double worst = 0.0;
  for (std::size_t i = 0; i < 8; ++i) {
    worst = std::max(worst, AngleDegrees(box.normals[i], glm::sign(box.positions[i])));
  }
  EXPECT_GT(worst, 1.0);  // area weighting leans toward the big faces
}

TEST(MeshNormals, FallbackNormalsAreCountedAndNeverNaN) {
  TriangleMesh m;
  m.positions = {{0, 0, 0},
                 {1, 0, 0},
                 {0, 1, 0},  // 0-2: a good triangle
                 {5, 5, 5},  // 3: isolated
                 {0, 0, 1},
                 {1, 0, 1},
                 {2, 0, 1},  // 4-6: a zero-area triangle
                 {0, 0, 2},
                 {1, 0, 2},
                 {0, 1, 2},                                          // 7-9: a two-sided sheet
                 {std::numeric_limits<double>::quiet_NaN(), 0, 0}};  // 10: broken
  m.faces = {{0, 1, 2}, {4, 5, 6}, {7, 8, 9}, {7, 9, 8}, {10, 0, 1}};
  const NormalReport report = ComputeVertexNormals(m);
  EXPECT_EQ(report.fallback_vertices, 1u + 3u + 3u + 1u);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (const glm::dvec3& n : m.normals) {
    EXPECT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z));
    EXPECT_NEAR(glm::length(n), 1.0, 1e-15);
  }
  EXPECT_EQ(m.normals[0], glm::dvec3(0, 0, 1));
  EXPECT_EQ(m.normals[3], glm::dvec3(0, 0, 1));  // the fallback
  EXPECT_EQ(report.fallback, (std::vector<std::uint8_t>{0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1}));
  // Out-of-range faces are ignored rather than read.
  m.faces.push_back({0, 1, 99});
  EXPECT_EQ(ComputeVertexNormals(m).fallback_vertices, 8u);
}

TEST(MeshNormals, CancellationBoundIsAParameter) {
  // Two faces folded onto each other, 1e-10 apart: at vertices 0 and 2 their normals nearly
  // cancel (the sum is 5e-11 of the weight).
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 1e-10}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  for (NormalWeighting w : {NormalWeighting::area, NormalWeighting::angle}) {
    NormalReport r = ComputeVertexNormals(m, w);
    EXPECT_EQ(r.fallback, (std::vector<std::uint8_t>{1, 0, 1, 0}));
    EXPECT_EQ(m.normals[0], glm::dvec3(0, 0, 1));
    r = ComputeVertexNormals(m, w, 1e-12);
    EXPECT_EQ(r.fallback_vertices, 0u);
    EXPECT_NEAR(glm::length(m.normals[0] - glm::dvec3(1, 0, 0)), 0.0, 1e-6);
  }
}

TEST(MeshMeasure, CheckEdgesFindsBordersFlipsAndFins) {
  TriangleMesh sphere = *Sphere(1.0, 1);
  ASSERT_TRUE(CheckEdges(sphere).watertight());
  EXPECT_EQ(CheckEdges(sphere).edges, 120u);  // E = 3F / 2
  TriangleMesh flipped = sphere;
  std::swap(flipped.faces[7][1], flipped.faces[7][2]);
  EXPECT_EQ(CheckEdges(flipped).misoriented_edges, 3u);
  EXPECT_FALSE(CheckEdges(flipped).watertight());
  TriangleMesh holed = sphere;
  holed.faces.pop_back();
  EXPECT_EQ(CheckEdges(holed).boundary_edges, 3u);
  TriangleMesh fin = sphere;
  fin.positions.push_back({5, 5, 5});
  fin.faces.push_back({fin.faces[0][0], fin.faces[0][1], 42});
  EXPECT_EQ(CheckEdges(fin).nonmanifold_edges, 1u);
  EXPECT_FALSE(CheckEdges(TriangleMesh{}).watertight());
}

TEST(MeshMeasure, VolumeIsAccurateFarFromTheOrigin) {
  TriangleMesh box = *Box({1.0, 2.0, 3.0});
  for (glm::dvec3& p : box.positions) p += glm::dvec3(1e7, -3e7, 2e7);
  EXPECT_NEAR(SignedVolume(box), 6.0, 1e-7);
  // Reversed faces: negative volume.
  for (auto& f : box.faces) std::swap(f[1], f[2]);
  EXPECT_NEAR(SignedVolume(box), -6.0, 1e-7);
}

TEST(MeshMeasure, WeldMergesSignedZerosAndKeepsOrder) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {-0.0, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  m.faces = {{0, 1, 3}, {2, 3, 4}};
  const TriangleMesh w = WeldByPosition(m);
  EXPECT_EQ(w.positions, (std::vector<glm::dvec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_EQ(w.faces, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 1}}));
  EXPECT_TRUE(w.normals.empty());
  EXPECT_FALSE(std::signbit(w.positions[0].x));
}

TEST(MeshMeasure, DegenerateFacesAtAnySize) {
  // The squares of 1e-100 underflow and those of 1e200 overflow: judged as at unit size.
  for (double s : {1e-200, 1e-100, 1.0, 1e100, 1e200}) {
    TriangleMesh m;
    m.positions = {{0, 0, 0}, {s, 0, 0}, {0, s, 0}, {2 * s, 0, 0}};
    m.faces = {{0, 1, 2}, {0, 1, 3}};
    EXPECT_FALSE(IsDegenerateFace(m, 0)) << s;
    EXPECT_TRUE(IsDegenerateFace(m, 1)) << s;  // collinear
  }
}

TEST(MeshMeasure, CoincidentVerticesPointToTheFirstOne) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {-0.0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}};
  EXPECT_EQ(CoincidentVertices(m), (std::vector<std::uint32_t>{0, 1, 0, 3, 1, 0}));
  EXPECT_TRUE(CoincidentVertices(TriangleMesh{}).empty());
}

TEST(MeshMeasure, CheckGeometryIgnoresNormalsAndUvs) {
  TriangleMesh m = *Sphere(1.0, 1);
  m.normals[5].x = std::numeric_limits<double>::quiet_NaN();
  m.uvs = {{0, 0}};  // uvs without uv faces
  EXPECT_TRUE(CheckGeometry(m).ok());
  EXPECT_FALSE(CheckMesh(m).ok());
  m.faces[3][1] = 42;
  Status s = CheckGeometry(m, "probe");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "probe: face 3 uses vertex 42, out of range (42 vertices)");
  m.positions[7].z = std::numeric_limits<double>::infinity();
  s = CheckGeometry(m, "probe");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "probe: vertex 7 has a non-finite coordinate");
}

TEST(MeshMeasure, DegenerateFacesAndCheckMesh) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {1e-9, 1e-9, 0}};
  m.faces = {{0, 1, 2}, {0, 0, 1}, {0, 1, 3}, {0, 1, 4}};
  EXPECT_FALSE(IsDegenerateFace(m, 0));
  EXPECT_TRUE(IsDegenerateFace(m, 1));   // repeated index
  EXPECT_TRUE(IsDegenerateFace(m, 2));   // collinear
  EXPECT_FALSE(IsDegenerateFace(m, 3));  // tiny but not flat: sin(angle) ~ 0.7
  EXPECT_EQ(RemoveDegenerateFaces(m), 2u);
  EXPECT_EQ(m.faces, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 1, 4}}));
  EXPECT_EQ(CountUnreferencedVertices(m), 1u);
  EXPECT_TRUE(CheckMesh(m).ok());
  m.positions[3].y = std::numeric_limits<double>::infinity();
  Status s = CheckMesh(m, "probe");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "probe: vertex 3 has a non-finite coordinate");
}

}  // namespace
}  // namespace lensmap::mesh
