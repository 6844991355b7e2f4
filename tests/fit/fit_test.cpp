// Tests of lib/fit: curvature against analytic surfaces, repairs and flags, lens fitting,
// the cache and the per-vertex files.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fit/cache.h"
#include "fit/curvature.h"
#include "fit/lens_fit.h"
#include "fit/per_vertex.h"
#include "mesh/measure.h"
#include "mesh/mesh_io.h"
#include "mesh/primitives.h"
#include "test_util.h"

namespace lensmap::fit {
namespace {

using glm::dvec3;
using mesh::TriangleMesh;

// Error of a fitted quantity against its analytic value over the usable vertices.
struct ErrorStats {
  std::size_t count = 0;
  double max_abs = 0, rms = 0;
};

template <class Fn>
ErrorStats Errors(const TriangleMesh& m, const CurvatureField& f, Fn&& expected_minus_fitted,
                  std::uint32_t skip = kUnusableMask) {
  ErrorStats s;
  double sum = 0;
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    if (f.vertices[i].flags & skip) continue;
    const double e = std::abs(expected_minus_fitted(m.positions[i], f.vertices[i]));
    s.max_abs = std::max(s.max_abs, e);
    sum += e * e;
    ++s.count;
  }
  s.rms = s.count ? std::sqrt(sum / s.count) : 0;
  return s;
}

double MeanEdge(const TriangleMesh& m) {
  double sum = 0;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k)
      sum += glm::distance(m.positions[f[k]], m.positions[f[(k + 1) % 3]]);
  return sum / (3.0 * m.face_count());
}

// Moves every vertex by a Gaussian offset of `sigma` per coordinate (seeded).
TriangleMesh Noisy(TriangleMesh m, double sigma, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  for (dvec3& p : m.positions) p += dvec3(g(rng), g(rng), g(rng));
  m.normals.clear();
  return m;
}

CurvatureField Fit(const TriangleMesh& m, int rings = 3, int degree = 2) {
  CurvatureSettings s;
  s.rings = rings;
  s.degree = degree;
  auto f = ComputeCurvature(m, s);
  EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message);
  return f.ok() ? std::move(*f) : CurvatureField{};
}

void ExpectAllFinite(const CurvatureField& f) {
  for (const VertexCurvature& v : f.vertices) {
    ASSERT_TRUE(std::isfinite(v.k1) && std::isfinite(v.k2) && std::isfinite(v.H));
    for (int i = 0; i < 3; ++i)
      ASSERT_TRUE(std::isfinite(v.normal[i]) && std::isfinite(v.d1[i]) && std::isfinite(v.d2[i]));
    ASSERT_NEAR(glm::length(v.normal), 1.0, 1e-9);
    ASSERT_GE(v.k1, v.k2);
  }
}

// A SphericalLens of diameter 2 (the default resolution).
TriangleMesh Lens(double rho1, double rho2, double thickness) {
  mesh::LensShape shape;
  shape.rho1 = rho1;
  shape.rho2 = rho2;
  shape.thickness = thickness;
  shape.diameter = 2.0;
  return *mesh::SphericalLens(shape);
}

// --- Spheres: H = 1/r, K = 1/r^2, outward normals ------------------------------------------

TEST(FitCurvature, SpheresOfSeveralRadiiAndResolutions) {
  // Bounds reached (relative error of H, max over all vertices): 3 rings, d = 2.
  for (double r : {0.01, 1.0, 250.0}) {
    for (int sub : {3, 4, 5}) {
      const TriangleMesh m = *mesh::Sphere(r, sub);
      const CurvatureField f = Fit(m);
      ExpectAllFinite(f);
      EXPECT_EQ(f.report.flagged_vertices, 0u);
      const ErrorStats h =
          Errors(m, f, [&](const dvec3&, const VertexCurvature& v) { return v.H * r - 1.0; });
      const ErrorStats k = Errors(
          m, f, [&](const dvec3&, const VertexCurvature& v) { return v.k1 * v.k2 * r * r - 1.0; });
      const ErrorStats n = Errors(m, f, [&](const dvec3& p, const VertexCurvature& v) {
        return 1.0 - glm::dot(v.normal, glm::normalize(p));
      });
      // The bias of a quadric jet on a sphere falls as h^2 with the edge length h.
      const double bound = sub == 3 ? 6.5e-2 : sub == 4 ? 1.7e-2 : 4.5e-3;
      EXPECT_LT(h.max_abs, bound) << "r " << r << " sub " << sub;
      EXPECT_LT(k.max_abs, 2 * bound) << "r " << r << " sub " << sub;
      EXPECT_LT(n.max_abs, 1e-6) << "r " << r << " sub " << sub;
      std::printf("sphere r=%g sub=%d: |dH|/H max %.2e rms %.2e, |dK|/K max %.2e\n", r, sub,
                  h.max_abs, h.rms, k.max_abs);
    }
  }
}

TEST(FitCurvature, NoisySphereThreeRingsHoldUpOneRingDoesNot) {
  const double r = 1.0;
  const TriangleMesh clean = *mesh::Sphere(r, 5);
  const TriangleMesh m = Noisy(clean, 0.02 * MeanEdge(clean));
  auto rel = [&](const dvec3&, const VertexCurvature& v) { return v.H * r - 1.0; };
  const ErrorStats three = Errors(m, Fit(m, 3), rel);
  const ErrorStats one = Errors(m, Fit(m, 1), rel);
  std::printf(
      "noisy sphere (2%% of the edge): 3 rings rms %.3f max %.3f; 1 ring rms %.3f max %.3f\n",
      three.rms, three.max_abs, one.rms, one.max_abs);
  EXPECT_LT(three.rms, 0.08);
  EXPECT_LT(three.max_abs, 0.3);
  EXPECT_GT(one.rms, 10 * three.rms);
}

// --- Ellipsoid: closed-form H and K from the implicit function -----------------------------

// F(p) = x^2/a^2 + y^2/b^2 + z^2/c^2 - 1: with g = grad F, Hs = Hessian F (outward normals),
// H = (|g|^2 tr Hs - g.Hs g) / (2 |g|^3), K = g.adj(Hs) g / |g|^4.
void EllipsoidCurvature(const dvec3& radii, const dvec3& p, double& H, double& K) {
  const dvec3 h = 2.0 / (radii * radii);  // Hessian diagonal
  const dvec3 g = h * p;
  const double g2 = glm::dot(g, g), gl = std::sqrt(g2);
  H = (g2 * (h.x + h.y + h.z) - glm::dot(g, h * g)) / (2 * g2 * gl);
  const dvec3 adj(h.y * h.z, h.x * h.z, h.x * h.y);
  K = glm::dot(g, adj * g) / (g2 * g2);
}

TEST(FitCurvature, EllipsoidMatchesClosedFormEverywhere) {
  const dvec3 radii(1.0, 1.6, 2.5);
  for (int sub : {4, 5}) {
    const TriangleMesh m = *mesh::Ellipsoid(radii, sub);
    const CurvatureField f = Fit(m);
    ExpectAllFinite(f);
    const ErrorStats h = Errors(m, f, [&](const dvec3& p, const VertexCurvature& v) {
      double H, K;
      EllipsoidCurvature(radii, p, H, K);
      return (v.H - H) / H;
    });
    const ErrorStats k = Errors(m, f, [&](const dvec3& p, const VertexCurvature& v) {
      double H, K;
      EllipsoidCurvature(radii, p, H, K);
      return (v.k1 * v.k2 - K) / K;
    });
    std::printf("ellipsoid sub=%d: |dH|/H max %.2e rms %.2e; |dK|/K max %.2e rms %.2e\n", sub,
                h.max_abs, h.rms, k.max_abs, k.rms);
    EXPECT_LT(h.max_abs, sub == 4 ? 0.045 : 0.02);
    EXPECT_LT(k.max_abs, sub == 4 ? 0.09 : 0.04);
    EXPECT_LT(h.rms, sub == 4 ? 0.017 : 0.006);
  }
}

// --- Torus: saddle signs, closed-form H and K ----------------------------------------------

TEST(FitCurvature, TorusSaddleSigns) {
  const double R = 2.0, rt = 0.7;
  for (int scale : {1, 2}) {
    const TriangleMesh m = *mesh::Torus(R, rt, 128 * scale, 48 * scale);
    const CurvatureField f = Fit(m);
    ExpectAllFinite(f);
    // At the tube angle v (cos v = (rho - R) / rt, rho = distance from the z axis):
    // k_tube = 1/rt, k_around = cos v / (R + rt cos v), H = their mean, K = their product.
    std::size_t inner = 0, outer = 0;
    double max_dh = 0, max_dk = 0, max_dk1 = 0;
    for (std::size_t i = 0; i < m.vertex_count(); ++i) {
      const dvec3 p = m.positions[i];
      const double rho = std::hypot(p.x, p.y), c = (rho - R) / rt;
      const double ka = c / (R + rt * c), kt = 1 / rt;
      const VertexCurvature& v = f.vertices[i];
      max_dh = std::max(max_dh, std::abs(v.H - 0.5 * (ka + kt)));
      max_dk = std::max(max_dk, std::abs(v.k1 * v.k2 - ka * kt));
      max_dk1 = std::max(max_dk1, std::abs(v.k1 - kt) / kt);
      if (c < -0.2) {
        ++inner;
        EXPECT_LT(v.k2, 0) << "saddle inside";
        EXPECT_LT(v.k1 * v.k2, 0);
      } else if (c > 0.2) {
        ++outer;
        EXPECT_GT(v.k2, 0) << "convex outside";
      }
    }
    std::printf("torus x%d: max |dH| %.2e, max |dK| %.2e, max |dk1|/k1 %.2e (k_tube = %.3f)\n",
                scale, max_dh, max_dk, max_dk1, 1 / rt);
    EXPECT_GT(inner, 100u);
    EXPECT_GT(outer, 100u);
    const double bound = scale == 1 ? 1.0 : 0.27;  // h^2
    EXPECT_LT(max_dh, 0.05 * bound);
    EXPECT_LT(max_dk, 0.045 * bound);
    EXPECT_LT(max_dk1, 0.05 * bound);
  }
}

// --- Cylinder: k1 = 1/r, k2 = 0 --------------------------------------------------------------

TEST(FitCurvature, OpenCylinderHasZeroMinimalCurvature) {
  const double r = 0.8, length = 4.0;
  for (int segments : {48, 96}) {
    std::vector<glm::dvec2> profile;
    const int rows = segments / 2;
    for (int k = 0; k <= rows; ++k) profile.push_back({r, length * k / rows});
    const TriangleMesh m = *mesh::Revolution(profile, segments);
    const CurvatureField f = Fit(m);
    ExpectAllFinite(f);
    EXPECT_GT(f.report.boundary_vertices, 0u);
    double max_d1 = 0, max_d2 = 0, max_axis = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < m.vertex_count(); ++i) {
      const dvec3 p = m.positions[i];
      if (p.z < 0.25 * length || p.z > 0.75 * length) continue;  // away from the borders
      const VertexCurvature& v = f.vertices[i];
      EXPECT_EQ(v.flags & ~kInformationalMask, 0u);
      max_d1 = std::max(max_d1, std::abs(v.k1 * r - 1));
      max_d2 = std::max(max_d2, std::abs(v.k2 * r));
      max_axis = std::max(max_axis, std::abs(v.d2.z) < 1 ? 1 - std::abs(v.d2.z) : 0.0);
      EXPECT_GT(glm::dot(v.normal, glm::normalize(dvec3(p.x, p.y, 0))), 0.999);
      ++count;
    }
    std::printf("cylinder %d segments: |k1 r - 1| max %.2e, |k2 r| max %.2e, d2 off axis %.2e\n",
                segments, max_d1, max_d2, max_axis);
    EXPECT_GT(count, 100u);
    EXPECT_LT(max_d1, segments == 48 ? 4.5e-2 : 1.2e-2);  // h^2
    EXPECT_LT(max_d2, segments == 48 ? 1e-3 : 2.5e-4);
    EXPECT_LT(max_axis, 1e-6);  // the direction of k2 = 0 is the axis
  }
}

// --- Settings, threads ----------------------------------------------------------------------

TEST(FitCurvature, BitIdenticalForAnyThreadCount) {
  const TriangleMesh m = Noisy(*mesh::Ellipsoid({1, 2, 3}, 4), 0.002);
  CurvatureSettings one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = ComputeCurvature(m, one), b = ComputeCurvature(m, two);
  ASSERT_TRUE(a.ok() && b.ok());
  for (std::size_t i = 0; i < m.vertex_count(); ++i) {
    ASSERT_EQ(a->vertices[i].H, b->vertices[i].H);
    ASSERT_EQ(a->vertices[i].k1, b->vertices[i].k1);
    ASSERT_EQ(a->vertices[i].normal, b->vertices[i].normal);
  }
}

TEST(FitCurvature, HigherDegreesAndRingsWork) {
  const TriangleMesh m = *mesh::Sphere(2.0, 4);
  for (int d = kMinDegree; d <= kMaxDegree; ++d) {
    for (int rings : {1, 2, 3, 5}) {
      const CurvatureField f = Fit(m, rings, d);
      ExpectAllFinite(f);
      const ErrorStats h =
          Errors(m, f, [&](const dvec3&, const VertexCurvature& v) { return v.H * 2.0 - 1.0; });
      std::printf("sphere sub=4 degree %d rings %d: |dH|/H max %.2e\n", d, rings, h.max_abs);
      // The bias grows as the square of the neighbourhood's radius for d < 4.
      // d = 3 needs 10 points: one ring (7) is widened to two.
      const int used = d == 3 ? std::max(rings, 2) : rings;
      EXPECT_LT(h.max_abs, d < 4 ? 2.5e-3 * used * used : 2e-3)
          << "degree " << d << " rings " << rings;
    }
  }
}

TEST(FitCurvature, RejectsBadSettings) {
  const TriangleMesh m = *mesh::Sphere(1.0, 2);
  CurvatureSettings s;
  s.rings = 0;
  EXPECT_FALSE(ComputeCurvature(m, s).ok());
  s.rings = 3;
  s.degree = 1;
  auto r = ComputeCurvature(m, s, "x.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("degree"), std::string::npos);
  EXPECT_NE(r.error().message.find("x.obj"), std::string::npos);
}

// --- Bad meshes: repaired or flagged, never NaN, errors name the mesh ------------------------

TEST(FitRobustness, NoFacesIsAnErrorNamingTheMesh) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}};
  auto r = ComputeCurvature(m, {}, "points.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("points.obj"), std::string::npos);
  EXPECT_NE(r.error().message.find("no faces"), std::string::npos);
  m.faces = {{0, 1, 5}};
  EXPECT_FALSE(ComputeCurvature(m, {}, "bad.obj").ok());  // index out of range
  m.positions.push_back({1, 1, 0});
  m.faces = {{0, 1, 1}};
  r = ComputeCurvature(m, {}, "degenerate.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("degenerate.obj"), std::string::npos);
}

TEST(FitRobustness, IsolatedVerticesAreFlagged) {
  TriangleMesh m = *mesh::Sphere(1.0, 3);
  m.positions.push_back({5, 5, 5});
  m.positions.push_back({-5, 5, 5});
  m.normals.clear();
  const CurvatureField f = Fit(m);
  ASSERT_EQ(f.vertices.size(), m.vertex_count());
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.isolated_vertices, 2u);
  EXPECT_TRUE(f.vertices.back().flags & kFlagIsolated);
  EXPECT_EQ(f.vertices.back().H, 0.0);
  EXPECT_EQ(f.report.flagged_vertices, 2u);
  EXPECT_NEAR(MeanCurvatureStats(f).median, 1.0, 0.065);  // sub 3 bias
}

TEST(FitRobustness, DegenerateFacesAreIgnored) {
  TriangleMesh m = *mesh::Sphere(1.0, 4);
  const std::uint32_t a = m.faces[0][0], b = m.faces[0][1];
  m.faces.push_back({a, b, a});  // repeated index
  m.positions.push_back(m.positions[a]);
  m.faces.push_back({a, static_cast<std::uint32_t>(m.vertex_count() - 1), b});  // zero area
  const CurvatureField f = Fit(m);
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.degenerate_faces, 2u);
  const ErrorStats h =
      Errors(m, f, [&](const dvec3&, const VertexCurvature& v) { return v.H - 1.0; });
  EXPECT_LT(h.max_abs, 0.017);  // as the clean sphere
}

TEST(FitRobustness, InsideOutAndInconsistentOrientationAreRepaired) {
  const TriangleMesh good = *mesh::Sphere(1.0, 4);
  // Every face reversed: the component is turned outward again.
  TriangleMesh inside_out = good;
  for (auto& f : inside_out.faces) std::swap(f[1], f[2]);
  CurvatureField f = Fit(inside_out);
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.reoriented_faces, good.face_count());
  EXPECT_GT(MeanCurvatureStats(f).min, 0.99);
  // One face in seven reversed.
  TriangleMesh mixed = good;
  for (std::size_t k = 0; k < mixed.face_count(); k += 7)
    std::swap(mixed.faces[k][1], mixed.faces[k][2]);
  f = Fit(mixed);
  ExpectAllFinite(f);
  EXPECT_TRUE(f.report.used_cgal_repair);
  EXPECT_EQ(f.report.reoriented_faces, (good.face_count() + 6) / 7);
  const ErrorStats h =
      Errors(mixed, f, [&](const dvec3&, const VertexCurvature& v) { return v.H - 1.0; });
  EXPECT_LT(h.max_abs, 0.017);  // as the clean sphere
  for (std::size_t i = 0; i < mixed.vertex_count(); ++i)
    EXPECT_GT(glm::dot(f.vertices[i].normal, mixed.positions[i]), 0.999);
}

TEST(FitRobustness, NonManifoldVerticesAndEdgesAreFlagged) {
  // Two spheres touching at one vertex (a singular vertex with two fans).
  TriangleMesh a = *mesh::Sphere(1.0, 3);
  const std::size_t n = a.vertex_count();
  std::size_t top = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (a.positions[i].z > a.positions[top].z) top = i;
  TriangleMesh m = a;
  for (std::size_t i = 0; i < n; ++i) {
    dvec3 p = a.positions[i];
    p.z = 2 * a.positions[top].z - p.z;  // mirrored above the top vertex
    m.positions.push_back(p);
  }
  for (const auto& f : a.faces) {
    std::array<std::uint32_t, 3> g;
    for (int k = 0; k < 3; ++k)
      g[k] = f[k] == top ? static_cast<std::uint32_t>(top) : static_cast<std::uint32_t>(f[k] + n);
    std::swap(g[1], g[2]);  // the mirror reverses the orientation: make it outward again
    m.faces.push_back(g);
  }
  CurvatureField f = Fit(m);
  ExpectAllFinite(f);
  EXPECT_TRUE(f.vertices[top].flags & kFlagNonManifold);
  EXPECT_NEAR(f.vertices[top].H, 1.0, 0.065);  // fitted on one sphere only (sub 3 bias)
  EXPECT_GE(f.report.nonmanifold_vertices, 1u);

  // A fin: a third face on an edge of a closed sphere.
  TriangleMesh fin = *mesh::Sphere(1.0, 3);
  const auto e = fin.faces[0];
  fin.positions.push_back(2.0 * (fin.positions[e[0]] + fin.positions[e[1]]));
  fin.faces.push_back({e[0], e[1], static_cast<std::uint32_t>(fin.vertex_count() - 1)});
  f = Fit(fin);
  ExpectAllFinite(f);
  EXPECT_TRUE(f.vertices[e[0]].flags & kFlagNonManifold);
  EXPECT_TRUE(f.vertices[e[1]].flags & kFlagNonManifold);
}

TEST(FitRobustness, BoundariesAndTinyNeighbourhoods) {
  // An open hemisphere: border vertices flagged, curvature still close to 1/r.
  TriangleMesh s = *mesh::Sphere(1.0, 4);
  TriangleMesh hemi;
  hemi.positions = s.positions;
  for (const auto& f : s.faces)
    if (s.positions[f[0]].z > 0 && s.positions[f[1]].z > 0 && s.positions[f[2]].z > 0)
      hemi.faces.push_back(f);
  CurvatureField f = Fit(hemi);
  ExpectAllFinite(f);
  EXPECT_GT(f.report.boundary_vertices, 10u);
  const ErrorStats h =
      Errors(hemi, f, [&](const dvec3&, const VertexCurvature& v) { return v.H - 1.0; });
  EXPECT_LT(h.max_abs, 0.05);

  // A single triangle: 3 points < 6 needed even widened.
  TriangleMesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.faces = {{0, 1, 2}};
  f = Fit(tri);
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.too_few_points, 3u);
  for (const auto& v : f.vertices) {
    EXPECT_TRUE(v.flags & kFlagTooFewPoints);
    EXPECT_EQ(v.normal, dvec3(0, 0, 1));
  }
  // Two triangles with one ring: widened to reach 6 points? Only 4 exist: too few.
  // A strip of two rows: the fit is rank-deficient across the strip.
  TriangleMesh strip;
  for (int i = 0; i < 30; ++i) {
    strip.positions.push_back({i * 0.1, 0, 0});
    strip.positions.push_back({i * 0.1, 0.1, 0});
  }
  for (std::uint32_t i = 0; i + 1 < 30; ++i) {
    strip.faces.push_back({2 * i, 2 * i + 2, 2 * i + 1});
    strip.faces.push_back({2 * i + 1, 2 * i + 2, 2 * i + 3});
  }
  f = Fit(strip);
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.fit_failed, strip.vertex_count());
}

TEST(FitRobustness, HugeFansAreTruncatedNotQuadratic) {
  // A disc of 10'000 triangles around one vertex, slightly domed: every rim vertex's 2-ring
  // holds the whole rim.
  TriangleMesh fan;
  const int n = 10'000;
  fan.positions.push_back({0, 0, 0.1});
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * k / n;
    fan.positions.push_back({std::cos(a), std::sin(a), 0});
  }
  for (std::uint32_t k = 0; k < n; ++k) fan.faces.push_back({0, k + 1, (k + 1) % n + 1});
  const CurvatureField f = Fit(fan);
  ExpectAllFinite(f);
  EXPECT_GT(f.report.truncated_vertices, 0u);
  EXPECT_TRUE(f.vertices[0].flags & kFlagTruncated);
}

TEST(FitRobustness, WeldsSeamsButKeepsCreases) {
  // A triangle soup (every face with its own corners, as an unwelded STL): welded back into
  // the sphere, with the same curvature.
  const TriangleMesh sphere = *mesh::Sphere(1.0, 4);
  TriangleMesh soup;
  for (const auto& f : sphere.faces) {
    const auto base = static_cast<std::uint32_t>(soup.vertex_count());
    for (std::uint32_t v : f) soup.positions.push_back(sphere.positions[v]);
    soup.faces.push_back({base, base + 1, base + 2});
  }
  const CurvatureField welded = Fit(soup), reference = Fit(sphere);
  ExpectAllFinite(welded);
  EXPECT_EQ(welded.report.welded_vertices, soup.vertex_count() - sphere.vertex_count());
  EXPECT_EQ(welded.report.boundary_vertices, 0u);
  EXPECT_EQ(welded.report.flagged_vertices, 0u);
  for (std::size_t f = 0; f < sphere.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(welded.vertices[3 * f + k].flags & kFlagWelded);
      EXPECT_NEAR(welded.vertices[3 * f + k].H, reference.vertices[sphere.faces[f][k]].H, 1e-9);
    }

  // SphericalLens duplicates its rim vertices on a sharp crease: kept apart, each cap fitted
  // on its own, flagged "crease" (not "boundary").
  const TriangleMesh m = Lens(0.5, -0.5, 1.0);
  const CurvatureField f = Fit(m);
  ExpectAllFinite(f);
  EXPECT_EQ(f.report.welded_vertices, 0u);
  EXPECT_GT(f.report.crease_vertices, 0u);
  EXPECT_EQ(f.report.boundary_vertices, 0u);
  EXPECT_EQ(f.report.flagged_vertices, 0u);
  EXPECT_EQ(f.report.reoriented_faces, 0u);
  EXPECT_NEAR(f.vertices[0].H, 0.5, 0.005);  // vertex of surface 1
}

TEST(FitRobustness, HugeAndTinyMeshesAreFittedToScale) {
  // The fit squares areas (overflow near 1e77, underflow near 1e-77): far from unit size it
  // runs on a copy scaled by a power of two, so curvature scales as 1/length exactly.
  const TriangleMesh unit = *mesh::Sphere(1.0, 3);
  const CurvatureField reference = Fit(unit);
  for (double s : {1e100, 1e250, 1e-100, 1e-250}) {
    TriangleMesh m = unit;
    for (dvec3& p : m.positions) p *= s;
    const CurvatureField f = Fit(m);
    ASSERT_EQ(f.vertices.size(), unit.vertex_count()) << s;
    EXPECT_EQ(f.report.flagged_vertices, 0u) << s;
    for (std::size_t i = 0; i < m.vertex_count(); ++i) {
      const VertexCurvature &v = f.vertices[i], &r = reference.vertices[i];
      ASSERT_NEAR(v.H * s, r.H, 1e-9 * r.H) << s;
      ASSERT_NEAR(v.k2 * s, r.k2, 1e-9 * r.H) << s;
      ASSERT_NEAR(glm::length(v.normal - r.normal), 0.0, 1e-9) << s;
    }
  }
  // Below 1e-270 the curvature itself would overflow: an error that says so.
  TriangleMesh speck = unit;
  for (dvec3& p : speck.positions) p *= 1e-300;
  const auto r = ComputeCurvature(speck, {}, "speck.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("speck.obj: the mesh is too small to fit"), std::string::npos)
      << r.error().message;
}

// --- The lens of an object -----------------------------------------------------------------

struct LensCase {
  double rho1, rho2, thickness;
};

TEST(FitLens, SphericalLensesRecoverTheirRadiiAndThickness) {
  // Biconvex, biconcave, plano-convex, meniscus, plate (rho = 0 is flat).
  for (const LensCase c :
       {LensCase{0.5, -0.4, 1.0}, LensCase{-0.5, 0.5, 0.3}, LensCase{0.4, 0.0, 0.6},
        LensCase{0.6, 0.3, 0.5}, LensCase{0.0, 0.0, 0.4}}) {
    mesh::LensShape shape;
    shape.rho1 = c.rho1;
    shape.rho2 = c.rho2;
    shape.thickness = c.thickness;
    shape.diameter = 2.0;
    shape.segments = 96;
    shape.rings = 24;
    const TriangleMesh m = *mesh::SphericalLens(shape);
    const CurvatureField field = Fit(m);
    for (bool automatic : {true, false}) {
      LensFitSettings ls;
      if (!automatic) ls.axis = dvec3(0, 0, 3);
      ls.nu = 1.6;
      auto lens = FitLens(m, field, ls);
      ASSERT_TRUE(lens.ok()) << lens.error().message;
      const LensElement& e = lens->front();
      ASSERT_EQ(lens->elements.size(), 1u);
      EXPECT_EQ(lens->automatic_axis, automatic);
      EXPECT_NEAR(lens->axis.z, 1.0, 1e-9);
      EXPECT_NEAR(e.d, c.thickness, 1e-9);
      EXPECT_NEAR(glm::length(e.vertex1), 0.0, 1e-9);
      EXPECT_NEAR(glm::distance(e.vertex2, dvec3(0, 0, c.thickness)), 0.0, 1e-9);
      // The fit's bias on these caps (24 rings to the rim) stays below 0.5%.
      EXPECT_NEAR(e.rho1, c.rho1, 5e-3 * std::abs(c.rho1) + 1e-6)
          << c.rho1 << " " << c.rho2 << " " << c.thickness;
      EXPECT_NEAR(e.rho2, c.rho2, 5e-3 * std::abs(c.rho2) + 1e-6)
          << c.rho1 << " " << c.rho2 << " " << c.thickness;
      EXPECT_EQ(lens->nu, 1.6);
      std::printf("lens %g %g %g: fitted rho1 %.5f rho2 %.5f d %.9f\n", c.rho1, c.rho2, c.thickness,
                  e.rho1, e.rho2, e.d);
    }
  }
}

TEST(FitLens, ReversedAxisFlipsTheLensAndAnyPlacementGivesTheSameLens) {
  mesh::LensShape shape;
  shape.rho1 = 0.5;
  shape.rho2 = -0.25;
  shape.thickness = 0.8;
  shape.diameter = 2.0;
  shape.segments = 96;
  shape.rings = 24;
  const TriangleMesh m = *mesh::SphericalLens(shape);
  const CurvatureField field = Fit(m);
  LensFitSettings ls;
  const auto forward = FitLens(m, field, ls);
  ls.axis = dvec3(0, 0, -1);
  const auto backward = FitLens(m, field, ls);
  ASSERT_TRUE(forward.ok() && backward.ok());
  // Light from the other side: surface 2 comes first, and both signs flip.
  EXPECT_NEAR(backward->front().rho1, -forward->front().rho2, 1e-12);
  EXPECT_NEAR(backward->front().rho2, -forward->front().rho1, 1e-12);
  EXPECT_NEAR(backward->front().d, forward->front().d, 1e-12);

  // Rotated and moved: the same lens along the rotated axis.
  const double ang = 0.7;
  auto place = [&](dvec3 p) {
    const dvec3 r(p.x, std::cos(ang) * p.y - std::sin(ang) * p.z,
                  std::sin(ang) * p.y + std::cos(ang) * p.z);
    return r + dvec3(3, -2, 5);
  };
  TriangleMesh moved = m;
  for (dvec3& p : moved.positions) p = place(p);
  moved.normals.clear();
  const CurvatureField mf = Fit(moved);
  LensFitSettings ms;
  ms.axis = place(dvec3(0, 0, 1)) - place(dvec3(0));
  const auto lens = FitLens(moved, mf, ms);
  ASSERT_TRUE(lens.ok()) << lens.error().message;
  EXPECT_NEAR(lens->front().rho1, forward->front().rho1, 1e-6);
  EXPECT_NEAR(lens->front().rho2, forward->front().rho2, 1e-6);
  EXPECT_NEAR(lens->front().d, 0.8, 1e-9);
  EXPECT_NEAR(glm::distance(lens->front().vertex1, place(dvec3(0))), 0.0, 1e-9);
  ms.axis.reset();  // automatic: the thinnest axis, up to its sign
  const auto automatic = FitLens(moved, mf, ms);
  ASSERT_TRUE(automatic.ok());
  EXPECT_NEAR(std::abs(glm::dot(automatic->axis, lens->axis)), 1.0, 1e-9);
}

TEST(FitLens, HollowSphereIsALensSystem) {
  // Outer wall r = 2 (outward), inner wall r = 1.5 facing the hollow.
  TriangleMesh m = *mesh::Sphere(2.0, 4);
  const TriangleMesh inner = *mesh::Sphere(1.5, 4);
  const auto base = static_cast<std::uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), inner.positions.begin(), inner.positions.end());
  for (auto f : inner.faces) m.faces.push_back({f[0] + base, f[2] + base, f[1] + base});
  m.normals.clear();
  const CurvatureField field = Fit(m);
  EXPECT_EQ(field.report.reoriented_faces, 0u);  // the cavity keeps facing inward
  LensFitSettings ls;
  ls.axis = dvec3(1, 0, 0);
  const auto lens = FitLens(m, field, ls);
  ASSERT_TRUE(lens.ok()) << lens.error().message;
  ASSERT_EQ(lens->elements.size(), 2u);
  EXPECT_EQ(lens->crossings, 4u);
  const LensElement &a = lens->elements[0], &b = lens->elements[1];
  // Front wall: enters the convex outside, leaves into the hollow (concave toward it).
  EXPECT_NEAR(a.rho1, 0.5, 0.5 * 0.017);
  EXPECT_NEAR(a.rho2, 1 / 1.5, 0.017 / 1.5);
  EXPECT_NEAR(a.d, 0.5, 1e-3);
  EXPECT_NEAR(b.gap, 3.0, 2e-3);
  EXPECT_NEAR(b.rho1, -1 / 1.5, 0.017 / 1.5);
  EXPECT_NEAR(b.rho2, -0.5, 0.5 * 0.017);
  EXPECT_FALSE(lens->warnings.empty());
}

TEST(FitLens, ErrorsAndMisses) {
  const TriangleMesh torus = *mesh::Torus(2.0, 0.5, 64, 24);
  const CurvatureField field = Fit(torus);
  LensFitSettings ls;
  ls.axis = dvec3(0, 0, 1);  // through the hole
  auto r = FitLens(torus, field, ls, "torus.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("misses"), std::string::npos);
  EXPECT_NE(r.error().message.find("torus.obj"), std::string::npos);
  ls.axis = dvec3(1, 0, 0);  // through both sides of the ring: two lenses
  r = FitLens(torus, field, ls);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->elements.size(), 2u);
  EXPECT_GT(r->front().rho1, 0);
  ls.axis = dvec3(0);
  EXPECT_FALSE(FitLens(torus, field, ls).ok());
  ls.axis = dvec3(1, 0, 0);
  ls.nu = 0;
  EXPECT_FALSE(FitLens(torus, field, ls).ok());
  ls.nu = 1.5;
  CurvatureField wrong = field;
  wrong.vertices.pop_back();
  EXPECT_FALSE(FitLens(torus, wrong, ls).ok());
}

TEST(FitLens, FarUnusedVerticesAndHugeMeshesGiveAFiniteAxis) {
  // Unused vertices far away do not move the principal frame (they made it NaN: the axis
  // "along (nan, nan, nan)" in the error).
  const TriangleMesh lens_mesh = Lens(0.5, -0.4, 1.0);
  TriangleMesh m = lens_mesh;
  m.normals.clear();
  m.positions.push_back({1e200, 0, 0});
  m.positions.push_back({1e200, 1, 0});
  const PrincipalFrame clean = SurfacePrincipalFrame(lens_mesh), far = SurfacePrincipalFrame(m);
  EXPECT_NEAR(glm::length(far.axes[0] - clean.axes[0]), 0.0, 1e-12);
  EXPECT_NEAR(glm::length(far.centroid - clean.centroid), 0.0, 1e-12);
  auto lens = FitLens(m, Fit(m), {}, "far.obj");
  ASSERT_TRUE(lens.ok()) << lens.error().message;
  EXPECT_NEAR(std::abs(lens->axis.z), 1.0, 1e-9);
  // A lens 1e100 times larger: the same lens at that scale (its moments overflowed).
  for (double s : {1e100, 1e-100}) {
    TriangleMesh big = lens_mesh;
    for (dvec3& p : big.positions) p *= s;
    LensFitSettings ls;
    ls.axis = dvec3(0, 0, 1);
    for (int automatic = 0; automatic < 2; ++automatic) {
      if (automatic) ls.axis.reset();
      const auto l = FitLens(big, Fit(big), ls, "big.obj");
      ASSERT_TRUE(l.ok()) << s << ": " << l.error().message;
      const double sign = l->axis.z > 0 ? 1 : -1;  // the automatic axis may point either way
      EXPECT_NEAR(l->front().rho1 * s, sign > 0 ? 0.5 : 0.4, 0.01) << s;
      EXPECT_NEAR(l->front().d / s, 1.0, 1e-9) << s;
      EXPECT_NEAR(l->front().vertex1.z / s, sign > 0 ? 0.0 : 1.0, 1e-9) << s;
    }
  }
  // An axis whose square overflows or underflows is still a direction.
  LensFitSettings ls;
  const CurvatureField field = Fit(lens_mesh);
  const dvec3 diagonal = dvec3(0, 1, 1) / std::sqrt(2.0);
  for (const auto& [axis, unit] : {std::pair{dvec3(0, 1e200, 1e200), diagonal},
                                   std::pair{dvec3(0, 0, 1e-200), dvec3(0, 0, 1)}}) {
    ls.axis = axis;
    const auto l = FitLens(lens_mesh, field, ls);
    ASSERT_TRUE(l.ok()) << l.error().message;
    EXPECT_NEAR(glm::length(l->axis - unit), 0.0, 1e-15);
  }
}

// --- The cache ---------------------------------------------------------------------------------

void ExpectSameField(const CurvatureField& a, const CurvatureField& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  EXPECT_EQ(a.rings, b.rings);
  EXPECT_EQ(a.degree, b.degree);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    const VertexCurvature &x = a.vertices[i], &y = b.vertices[i];
    ASSERT_EQ(x.normal, y.normal);
    ASSERT_EQ(x.d1, y.d1);
    ASSERT_EQ(x.d2, y.d2);
    ASSERT_EQ(x.k1, y.k1);
    ASSERT_EQ(x.k2, y.k2);
    ASSERT_EQ(x.H, y.H);
    ASSERT_EQ(x.flags, y.flags);
  }
  EXPECT_EQ(a.report.flagged_vertices, b.report.flagged_vertices);
  EXPECT_EQ(a.report.isolated_vertices, b.report.isolated_vertices);
  EXPECT_EQ(a.report.crease_vertices, b.report.crease_vertices);
  EXPECT_EQ(a.report.warnings, b.report.warnings);
}

TEST(FitCache, RoundTripsAndIgnoresCorruptOrForeignEntries) {
  test::TempDir dir;
  TriangleMesh m = *mesh::Sphere(1.0, 3);
  m.positions.push_back({3, 3, 3});  // an isolated vertex: a warning and a flag to keep
  m.normals.clear();
  ASSERT_TRUE(mesh::WriteMesh(dir / "s.obj", m).ok());
  const CurvatureField field = Fit(m);
  const auto key = MakeCacheKey(dir / "s.obj", {});
  ASSERT_TRUE(key.ok());
  const auto cache = dir / "cache";
  EXPECT_FALSE(LoadCachedCurvature(cache, *key, m.vertex_count()));  // empty
  ASSERT_TRUE(StoreCachedCurvature(cache, *key, field).ok());
  auto loaded = LoadCachedCurvature(cache, *key, m.vertex_count());
  ASSERT_TRUE(loaded);
  ExpectSameField(field, *loaded);
  // Another vertex count, other settings, other content: misses.
  EXPECT_FALSE(LoadCachedCurvature(cache, *key, m.vertex_count() + 1));
  CacheKey other = *key;
  other.rings = 2;
  EXPECT_FALSE(LoadCachedCurvature(cache, other, m.vertex_count()));
  other = *key;
  other.content_hash ^= 1;
  EXPECT_FALSE(LoadCachedCurvature(cache, other, m.vertex_count()));
  // Corrupt entries are misses: a flipped byte anywhere, truncation at several lengths.
  const auto path = CacheEntryPath(cache, *key);
  const std::string good = test::ReadFile(path);
  for (std::size_t at : {std::size_t{0}, std::size_t{9}, good.size() / 2, good.size() - 1}) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    test::WriteFile(path, bad);
    EXPECT_FALSE(LoadCachedCurvature(cache, *key, m.vertex_count())) << at;
  }
  for (std::size_t len : {std::size_t{0}, std::size_t{7}, std::size_t{40}, good.size() - 9}) {
    test::WriteFile(path, good.substr(0, len));
    EXPECT_FALSE(LoadCachedCurvature(cache, *key, m.vertex_count())) << len;
  }
  // Rewritten over the corrupt one; no temporary file left behind.
  ASSERT_TRUE(StoreCachedCurvature(cache, *key, field).ok());
  EXPECT_TRUE(LoadCachedCurvature(cache, *key, m.vertex_count()));
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1u);
}

TEST(FitCache, KeysFollowContentAndTheFolderFollowsXdg) {
  EXPECT_NE(HashBytes("abc"), HashBytes("abd"));
  EXPECT_NE(HashBytes(std::string(100, 'x')), HashBytes(std::string(101, 'x')));
  EXPECT_EQ(HashBytes("same bytes"), HashBytes("same bytes"));
  const char* old_xdg = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old_xdg ? old_xdg : "";
  setenv("XDG_CACHE_HOME", "/tmp/xdg-test", 1);
  EXPECT_EQ(DefaultCacheDir(), std::filesystem::path("/tmp/xdg-test/lensmap"));
  setenv("XDG_CACHE_HOME", "relative/ignored", 1);
  const char* home = std::getenv("HOME");
  if (home && *home) {
    EXPECT_EQ(DefaultCacheDir(), std::filesystem::path(home) / ".cache/lensmap");
  }
  if (old_xdg)
    setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  else
    unsetenv("XDG_CACHE_HOME");
  EXPECT_FALSE(MakeCacheKey("/nonexistent/mesh.obj", {}).ok());
}

// --- Per-vertex files ---------------------------------------------------------------------------

TEST(FitPerVertex, CsvRoundTripsEveryValue) {
  test::TempDir dir;
  const TriangleMesh m = *mesh::Ellipsoid({1, 2, 3}, 2);
  const CurvatureField f = Fit(m);
  const auto path = dir / "pv.csv";
  ASSERT_TRUE(WritePerVertex(path, m, f).ok());
  std::istringstream in(test::ReadFile(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "x,y,z,nx,ny,nz,k1,k2,H,flag,d1x,d1y,d1z,d2x,d2y,d2z");
  std::size_t row = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(row, m.vertex_count());
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    ASSERT_EQ(v.size(), 16u);
    const VertexCurvature& c = f.vertices[row];
    EXPECT_EQ(v[0], m.positions[row].x);
    EXPECT_EQ(v[5], c.normal.z);
    EXPECT_EQ(v[6], c.k1);
    EXPECT_EQ(v[8], c.H);
    EXPECT_EQ(v[9], c.flags);
    EXPECT_EQ(v[15], c.d2.z);
    ++row;
  }
  EXPECT_EQ(row, m.vertex_count());
  // Mismatched sizes are an error; nothing is written.
  CurvatureField wrong = f;
  wrong.vertices.pop_back();
  EXPECT_FALSE(WritePerVertex(dir / "no.csv", m, wrong).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "no.csv"));
}

TEST(FitPerVertex, PlyHasTheVertexPropertiesAndReadsBack) {
  test::TempDir dir;
  const TriangleMesh m = *mesh::Sphere(2.0, 2);
  const CurvatureField f = Fit(m);
  const auto path = dir / "pv.PLY";
  ASSERT_TRUE(WritePerVertex(path, m, f).ok());
  const std::string bytes = test::ReadFile(path);
  const std::size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex " + std::to_string(m.vertex_count())), std::string::npos);
  for (const char* p : {"double x", "double nx", "double k1", "double k2", "double H", "uint flag",
                        "double d1x", "double d2z"})
    EXPECT_NE(header.find(std::string("property ") + p), std::string::npos) << p;
  // H of vertex 0: after x y z nx ny nz k1 k2.
  double h0;
  std::memcpy(&h0, bytes.data() + end + 11 + 8 * 8, 8);
  EXPECT_EQ(h0, f.vertices[0].H);
  // The mesh reader takes it back (extra properties skipped).
  auto back = mesh::ReadMesh(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->positions, m.positions);
  EXPECT_EQ(back->faces, m.faces);
}

}  // namespace
}  // namespace lensmap::fit
