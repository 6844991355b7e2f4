// Tests of lib/mesh/primitives: watertightness, orientation, analytic normals and volumes
// (with errors that shrink with resolution), the lens's spheres and axial thickness,
// surfaces of revolution, the wine glass, parameter errors.
#include "mesh/primitives.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "mesh/measure.h"

namespace lensmap::mesh {
namespace {

constexpr double kPi = std::numbers::pi;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

double RelativeError(double value, double reference) {
  return std::abs(value - reference) / std::abs(reference);
}

// Outward, consistent, closed: watertight (after welding when `weld`), positive volume, unit
// normals that agree with each face's geometric normal.
void ExpectClosedAndOutward(const TriangleMesh& m, bool weld, const std::string& what) {
  SCOPED_TRACE(what);
  const EdgeReport edges = CheckEdges(weld ? WeldByPosition(m) : m);
  EXPECT_TRUE(edges.watertight()) << "boundary " << edges.boundary_edges << ", non-manifold "
                                  << edges.nonmanifold_edges << ", misoriented "
                                  << edges.misoriented_edges;
  EXPECT_GT(SignedVolume(m), 0.0);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_TRUE(CheckMesh(m).ok()) << CheckMesh(m).error().message;
  for (const glm::dvec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0, 1e-12);
  std::size_t disagree = 0;
  for (const auto& f : m.faces) {
    const glm::dvec3 g =
        glm::cross(m.positions[f[1]] - m.positions[f[0]], m.positions[f[2]] - m.positions[f[0]]);
    const glm::dvec3 s = m.normals[f[0]] + m.normals[f[1]] + m.normals[f[2]];
    disagree += glm::dot(g, s) > 0.0 ? 0 : 1;
  }
  EXPECT_EQ(disagree, 0u);
}

// Number of crossings of the ray o + t d (t > 0) with the mesh, and the sign of each
// (-1 entering: against the outward normal, +1 leaving), in order of t. Moller-Trumbore.
std::vector<int> Crossings(const TriangleMesh& m, const glm::dvec3& o, const glm::dvec3& d) {
  std::vector<std::pair<double, int>> hits;
  for (const auto& f : m.faces) {
    const glm::dvec3 a = m.positions[f[0]], e1 = m.positions[f[1]] - a, e2 = m.positions[f[2]] - a;
    const glm::dvec3 p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-300) continue;
    const glm::dvec3 s = o - a;
    const double u = glm::dot(s, p) / det;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(d, q) / det;
    const double t = glm::dot(e2, q) / det;
    if (u < 0 || v < 0 || u + v > 1 || t <= 0) continue;
    hits.emplace_back(t, glm::dot(glm::cross(e1, e2), d) < 0 ? -1 : 1);
  }
  std::sort(hits.begin(), hits.end());
  std::vector<int> signs;
  for (const auto& h : hits) signs.push_back(h.second);
  return signs;
}

// --- Spheres and ellipsoids ---------------------------------------------------------------

TEST(MeshPrimitives, IcosphereIsWatertightOnTheSphereWithExactNormals) {
  for (int s = 0; s <= 4; ++s) {
    Expected<TriangleMesh> m = Sphere(2.5, s);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->vertex_count(), 10u * (1u << (2 * s)) + 2u);
    EXPECT_EQ(m->face_count(), 20u * (1u << (2 * s)));
    ExpectClosedAndOutward(*m, false, "sphere " + std::to_string(s));
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      EXPECT_NEAR(glm::length(m->positions[i]), 2.5, 1e-14 * 2.5);
      EXPECT_NEAR(glm::length(m->normals[i] - m->positions[i] / 2.5), 0.0, 1e-15);
    }
  }
}

TEST(MeshPrimitives, SphereVolumeErrorShrinksFourfoldPerSubdivision) {
  // Inscribed polyhedron: relative error O(edge^2), about / 4 per subdivision;
  // stated bounds: s = 3 below 9e-3, s = 5 below 6e-4.
  const double exact = 4.0 / 3.0 * kPi * 8.0;
  double previous = 1.0;
  for (int s = 1; s <= 5; ++s) {
    const double v = SignedVolume(*Sphere(2.0, s));
    const double e = RelativeError(v, exact);
    EXPECT_LT(v, exact);
    EXPECT_LT(e, 0.35 * previous) << s;
    if (s == 3) {
      EXPECT_LT(e, 9e-3);
    }
    if (s == 5) {
      EXPECT_LT(e, 6e-4);
    }
    previous = e;
  }
}

TEST(MeshPrimitives, UvSphereIsWatertightWithSinglePoles) {
  double previous = 1.0;
  for (int n : {8, 16, 32, 64}) {
    Expected<TriangleMesh> m = UvSphere(1.5, 2 * n, n);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->vertex_count(), static_cast<std::size_t>(2 * n * (n - 1) + 2));
    ExpectClosedAndOutward(*m, false, "uv sphere");
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      EXPECT_NEAR(glm::length(m->positions[i]), 1.5, 1e-14);
      EXPECT_NEAR(glm::length(m->normals[i] - m->positions[i] / 1.5), 0.0, 1e-14);
    }
    // Relative volume error O(1/n^2): n = 64 below 1.1e-3.
    const double e = RelativeError(SignedVolume(*m), 4.0 / 3.0 * kPi * 1.5 * 1.5 * 1.5);
    EXPECT_LT(e, 0.3 * previous);
    previous = e;
  }
  EXPECT_LT(previous, 1.1e-3);
}

TEST(MeshPrimitives, EllipsoidIsAScaledIcosphereWithExactNormals) {
  const glm::dvec3 radii(1.0, 2.0, 0.5);
  Expected<TriangleMesh> m = Ellipsoid(radii, 3);
  ASSERT_TRUE(m.ok()) << m.error().message;
  ExpectClosedAndOutward(*m, false, "ellipsoid");
  // Volume scales exactly by a b c from the unit icosphere (analytic: 4/3 pi a b c).
  EXPECT_NEAR(SignedVolume(*m), SignedVolume(*Sphere(1.0, 3)) * 1.0, 1e-12);
  EXPECT_LT(RelativeError(SignedVolume(*m), 4.0 / 3.0 * kPi), 9e-3);
  for (std::size_t i = 0; i < m->vertex_count(); ++i) {
    const glm::dvec3 p = m->positions[i], u = p / radii;
    EXPECT_NEAR(glm::dot(u, u), 1.0, 1e-14);  // on the surface
    const glm::dvec3 gradient = glm::normalize(p / (radii * radii));
    EXPECT_NEAR(glm::length(m->normals[i] - gradient), 0.0, 1e-14);
  }
}

// --- Torus, box, plate ----------------------------------------------------------------------

TEST(MeshPrimitives, TorusIsWatertightWithExactNormalsAndConvergingVolume) {
  const double R = 2.0, r = 0.5, exact = 2.0 * kPi * kPi * R * r * r;
  double previous = 1.0;
  for (int n : {8, 16, 32, 64}) {
    Expected<TriangleMesh> m = Torus(R, r, 2 * n, n);
    ASSERT_TRUE(m.ok()) << m.error().message;
    ExpectClosedAndOutward(*m, false, "torus");
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      const glm::dvec3 p = m->positions[i];
      const glm::dvec3 centre = R * glm::normalize(glm::dvec3(p.x, p.y, 0.0));
      EXPECT_NEAR(glm::length(p - centre), r, 1e-14);
      EXPECT_NEAR(glm::length(m->normals[i] - (p - centre) / r), 0.0, 1e-13);
    }
    // Relative volume error O(1/n^2), about / 4 per doubling; n = 64 below 2.1e-3.
    const double e = RelativeError(SignedVolume(*m), exact);
    EXPECT_LT(e, 0.3 * previous);
    previous = e;
  }
  EXPECT_LT(previous, 2.1e-3);
}

TEST(MeshPrimitives, BoxHasFlatNormalsAndExactVolume) {
  Expected<TriangleMesh> m = Box({1.0, 2.0, 3.0});
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->vertex_count(), 24u);
  EXPECT_EQ(m->face_count(), 12u);
  ExpectClosedAndOutward(*m, true, "box");
  EXPECT_FALSE(CheckEdges(*m).watertight());  // crease vertices are duplicated
  EXPECT_EQ(WeldByPosition(*m).vertex_count(), 8u);
  EXPECT_NEAR(SignedVolume(*m), 6.0, 1e-14);
  EXPECT_NEAR(SurfaceArea(*m), 22.0, 1e-14);
  for (const auto& f : m->faces) {
    const glm::dvec3 g = glm::normalize(glm::cross(m->positions[f[1]] - m->positions[f[0]],
                                                   m->positions[f[2]] - m->positions[f[0]]));
    for (std::uint32_t i : f) EXPECT_EQ(m->normals[i], g);
  }
  const Bounds b = ComputeBounds(*m);
  EXPECT_EQ(b.lo, glm::dvec3(-0.5, -1.0, -1.5));
  EXPECT_EQ(b.hi, glm::dvec3(0.5, 1.0, 1.5));
}

TEST(MeshPrimitives, PlateSpansTheLensFrame) {
  Expected<TriangleMesh> m = Plate(4.0, 3.0, 0.25);
  ASSERT_TRUE(m.ok()) << m.error().message;
  ExpectClosedAndOutward(*m, true, "plate");
  const Bounds b = ComputeBounds(*m);
  EXPECT_EQ(b.lo, glm::dvec3(-2.0, -1.5, 0.0));
  EXPECT_EQ(b.hi, glm::dvec3(2.0, 1.5, 0.25));
  EXPECT_NEAR(SignedVolume(*m), 3.0, 1e-14);
}

// --- Spherical lens ---------------------------------------------------------------------------

double Sag(double rho, double r) {
  return rho * r * r / (1.0 + std::sqrt(1.0 - rho * rho * r * r));
}

// Analytic volume (see SphericalLens in primitives.h).
double LensVolume(const LensShape& s) {
  const double h = 0.5 * s.diameter;
  auto S = [&](double rho) {
    if (rho == 0.0) return 0.0;
    return kPi * h * h / rho -
           2.0 * kPi * (1.0 - std::pow(1.0 - rho * rho * h * h, 1.5)) / (3.0 * rho * rho * rho);
  };
  return kPi * h * h * s.thickness + S(s.rho2) - S(s.rho1);
}

struct NamedLens {
  const char* name;
  LensShape shape;
};

std::vector<NamedLens> Lenses() {
  const double sharp = 2.0 * Sag(0.5, 1.5);  // equiconvex with a knife edge
  return {
      {"biconvex", {0.5, -0.5, 1.5, 3.0, 48, 12}},  {"biconcave", {-0.5, 0.5, 0.2, 3.0, 48, 12}},
      {"meniscus", {0.5, 0.2, 0.5, 3.0, 48, 12}},   {"plano-convex", {0.0, -0.4, 1.2, 4.0, 48, 12}},
      {"hemisphere", {0.5, 0.0, 2.5, 4.0, 48, 12}}, {"knife edge", {0.5, -0.5, sharp, 3.0, 48, 12}},
      {"coarse", {0.25, -0.1, 1.0, 2.0, 3, 1}}};
}

TEST(MeshPrimitives, LensVerticesLieOnTheirSpheresAndTheAxisThicknessIsExact) {
  for (const NamedLens& lens : Lenses()) {
    SCOPED_TRACE(lens.name);
    const LensShape& s = lens.shape;
    Expected<TriangleMesh> m = SphericalLens(s);
    ASSERT_TRUE(m.ok()) << m.error().message;
    ExpectClosedAndOutward(*m, true, lens.name);
    const double h = 0.5 * s.diameter, d = s.thickness, tol = 1e-12 * std::max(h, d);
    // Vertex 0 is the first vertex at the origin; the second vertex is exactly at z = d.
    EXPECT_EQ(m->positions[0], glm::dvec3(0.0));
    EXPECT_EQ(m->normals[0], glm::dvec3(0.0, 0.0, -1.0));
    std::size_t on_axis = 0;
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      if (m->positions[i] == glm::dvec3(0.0, 0.0, d)) {
        ++on_axis;
        EXPECT_EQ(m->normals[i], glm::dvec3(0.0, 0.0, 1.0));
      }
    }
    EXPECT_EQ(on_axis, 1u);
    // Every vertex is on sphere 1, sphere 2 or the rim, with that surface's outward normal.
    std::size_t counts[3] = {0, 0, 0};
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      const glm::dvec3 p = m->positions[i], n = m->normals[i];
      const double r = std::hypot(p.x, p.y);
      const glm::dvec3 q(p.x, p.y, p.z - d);
      const glm::dvec3 n1 =
          glm::normalize(glm::dvec3(s.rho1 * p.x, s.rho1 * p.y, s.rho1 * p.z - 1));
      const glm::dvec3 n2 =
          glm::normalize(glm::dvec3(-s.rho2 * q.x, -s.rho2 * q.y, 1 - s.rho2 * q.z));
      const glm::dvec3 nr(p.x / h, p.y / h, 0.0);
      const bool on[3] = {
          glm::length(n - n1) < 1e-12 && std::abs(0.5 * s.rho1 * glm::dot(p, p) - p.z) < tol,
          glm::length(n - n2) < 1e-12 && std::abs(0.5 * s.rho2 * glm::dot(q, q) - q.z) < tol,
          glm::length(n - nr) < 1e-12 && std::abs(r - h) < tol};
      for (int k = 0; k < 3; ++k) counts[k] += on[k] ? 1 : 0;
      EXPECT_TRUE(on[0] || on[1] || on[2]) << "vertex " << i << " (" << p.x << ", " << p.y << ", "
                                           << p.z << ") is on no surface of the lens";
      EXPECT_LE(r, h * (1 + 1e-15));
    }
    // Counts are exclusive unless a cap is a hemisphere (its rim normal is the rim's).
    const std::size_t cap = 1 + static_cast<std::size_t>(s.segments) * s.rings;
    const double edge = *LensEdgeThickness(s);
    EXPECT_NEAR(edge, d + Sag(s.rho2, h) - Sag(s.rho1, h), 1e-14);
    if (std::max(std::abs(s.rho1), std::abs(s.rho2)) * h < 1.0 - 1e-9) {
      EXPECT_EQ(counts[0], cap);
      EXPECT_EQ(counts[1], cap);
      // The rim: two duplicated rings, or none for a knife edge (edge thickness 0).
      EXPECT_EQ(counts[2], edge == 0.0 ? 0u : 2u * s.segments);
    } else {
      EXPECT_GE(counts[0] + counts[1] + counts[2], 2 * cap + 2u * s.segments);
    }
  }
}

TEST(MeshPrimitives, LensVolumeConvergesToTheAnalyticVolume) {
  for (const NamedLens& lens : Lenses()) {
    if (lens.shape.segments < 48) continue;
    SCOPED_TRACE(lens.name);
    // Relative error O(1/n^2), about / 4 per doubling of segments and rings; n = 64 (256
    // segments) below 3e-4.
    double previous = 1.0;
    for (int n : {8, 16, 32, 64}) {
      LensShape s = lens.shape;
      s.segments = 4 * n;
      s.rings = n;
      const double e = RelativeError(SignedVolume(*SphericalLens(s)), LensVolume(s));
      EXPECT_LT(e, 0.3 * previous) << n;
      previous = e;
    }
    EXPECT_LT(previous, 3e-4);
  }
}

TEST(MeshPrimitives, LensParameterErrorsAreClear) {
  struct Case {
    LensShape shape;
    const char* what;
  } cases[] = {
      {{1.0, -0.1, 1.0, 3.0}, "the diameter 3 exceeds the sphere of surface 1 (radius 1"},
      {{0.1, -1.0, 1.0, 3.0}, "exceeds the sphere of surface 2"},
      {{0.5, -0.5, 0.5, 3.0}, "the caps cross before the rim: edge thickness"},
      {{0.5, -0.5, 0.0, 3.0}, "thickness must be finite and > 0 (got 0)"},
      {{0.5, -0.5, 1.0, -2.0}, "diameter must be finite and > 0"},
      {{0.5, -0.5, 1.0, std::nan("")}, "diameter must be finite"},
      {{INFINITY, -0.5, 1.0, 1.0}, "rho1 must be finite"},
      {{0.5, -0.5, 1.0, 1.0, 2, 4}, "segments must be in [3, 65536] (got 2)"},
      {{0.5, -0.5, 1.0, 1.0, 8, 0}, "rings must be in [1, 65536] (got 0)"},
  };
  for (const Case& c : cases) {
    Expected<TriangleMesh> m = SphericalLens(c.shape);
    ASSERT_FALSE(m.ok()) << c.what;
    EXPECT_TRUE(Contains(m.error().message, "SphericalLens: ")) << m.error().message;
    EXPECT_TRUE(Contains(m.error().message, c.what)) << m.error().message;
    EXPECT_FALSE(LensEdgeThickness(c.shape).ok());
  }
}

// --- Revolution and the wine glass ------------------------------------------------------------

// Volume of the faceted solid of revolution of a closed (r, z) polygon: Pappus (2 pi times
// the first moment of area about the axis) times the ratio of a regular N-gon's area to its
// circumcircle's, N sin(2 pi / N) / (2 pi). Exact for planar trapezoid bands.
double FacetedRevolutionVolume(const std::vector<glm::dvec2>& p, int segments) {
  double moment = 0.0;  // integral of r dA, shoelace-style
  for (std::size_t i = 0; i < p.size(); ++i) {
    const glm::dvec2 a = p[i], b = p[(i + 1) % p.size()];
    moment += (a.x + b.x) * (a.x * b.y - b.x * a.y) / 6.0;
  }
  return segments * std::sin(2.0 * kPi / segments) / (2.0 * kPi) * 2.0 * kPi * std::abs(moment);
}

TEST(MeshPrimitives, RevolutionOfAClosedProfileIsWatertightWhateverItsDirection) {
  // A half-disc profile (a sphere of radius 1), both directions.
  std::vector<glm::dvec2> profile;
  for (int k = 0; k <= 16; ++k) {
    const double t = kPi * k / 16;
    profile.push_back({k == 0 || k == 16 ? 0.0 : std::sin(t), -std::cos(t)});
  }
  for (bool reverse : {false, true}) {
    std::vector<glm::dvec2> p = profile;
    if (reverse) std::reverse(p.begin(), p.end());
    Expected<TriangleMesh> m = Revolution(p, 32);
    ASSERT_TRUE(m.ok()) << m.error().message;
    ExpectClosedAndOutward(*m, false, reverse ? "reversed" : "forward");
    EXPECT_NEAR(SignedVolume(*m), FacetedRevolutionVolume(profile, 32), 1e-13);
    // Bisector normals of an evenly sampled arc are the exact sphere normals.
    for (std::size_t i = 0; i < m->vertex_count(); ++i) {
      EXPECT_NEAR(glm::length(m->normals[i] - m->positions[i]), 0.0, 1e-14);
    }
  }
}

TEST(MeshPrimitives, RevolutionCreasesAndOpenProfiles) {
  // A closed cylinder: the two rim corners (90 degrees) are creases.
  const std::vector<glm::dvec2> can = {{0, 0}, {1, 0}, {1, 2}, {0, 2}};
  Expected<TriangleMesh> sharp = Revolution(can, 24);
  ASSERT_TRUE(sharp.ok()) << sharp.error().message;
  EXPECT_EQ(sharp->vertex_count(), 4u * 24 + 2);
  ExpectClosedAndOutward(*sharp, true, "can");
  EXPECT_NEAR(SignedVolume(*sharp), FacetedRevolutionVolume(can, 24), 1e-13);
  for (std::size_t i = 0; i < sharp->vertex_count(); ++i) {
    const glm::dvec3 p = sharp->positions[i], n = sharp->normals[i];
    EXPECT_TRUE(n == glm::dvec3(0, 0, -1) || n == glm::dvec3(0, 0, 1) ||
                std::abs(glm::length(n - glm::dvec3(p.x, p.y, 0.0))) < 1e-15);
  }
  Expected<TriangleMesh> smooth = Revolution(can, 24, 120.0);
  ASSERT_TRUE(smooth.ok());
  EXPECT_EQ(smooth->vertex_count(), 2u * 24 + 2);
  ExpectClosedAndOutward(*smooth, false, "smooth can");

  // An open tube (no end on the axis): two circular borders, orientation as given.
  Expected<TriangleMesh> tube = Revolution({{1, 0}, {1, 1}, {1.5, 2}}, 16);
  ASSERT_TRUE(tube.ok());
  const EdgeReport e = CheckEdges(*tube);
  EXPECT_EQ(e.boundary_edges, 32u);
  EXPECT_EQ(e.misoriented_edges, 0u);
  EXPECT_EQ(e.nonmanifold_edges, 0u);
  EXPECT_GT(tube->normals[0].x, 0.0);  // outward: right of the upward direction of travel
}

TEST(MeshPrimitives, RevolutionProfileErrors) {
  struct Case {
    std::vector<glm::dvec2> profile;
    int segments;
    const char* what;
  } cases[] = {
      {{{0, 0}}, 8, "at least 2 points (got 1)"},
      {{{0, 0}, {1, 0}, {0, 1}, {1, 2}, {0, 3}}, 8, "profile point 2 lies on the axis"},
      {{{0, 0}, {-1, 0}, {0, 1}}, 8, "profile point 1 has r < 0"},
      {{{0, 0}, {1, 0}, {1, 0}, {0, 1}}, 8, "profile point 2 repeats the point before it"},
      {{{0, 0}, {NAN, 0}, {0, 1}}, 8, "profile point 1 is not finite"},
      {{{0, 0}, {0, 1}}, 8, "lies on the axis"},
      {{{0, 0}, {1, 0}, {0, 1}}, 2, "segments must be in [3, 65536] (got 2)"},
  };
  for (const Case& c : cases) {
    Expected<TriangleMesh> m = Revolution(c.profile, c.segments);
    ASSERT_FALSE(m.ok()) << c.what;
    EXPECT_TRUE(Contains(m.error().message, "Revolution: ")) << m.error().message;
    EXPECT_TRUE(Contains(m.error().message, c.what)) << m.error().message;
  }
  EXPECT_FALSE(Revolution({{0, 0}, {1, 0}, {0, 1}}, 8, 200.0).ok());
}

TEST(MeshPrimitives, WineGlassIsAClosedSolidThatARayCrossesFourTimes) {
  const WineGlassShape shape;
  Expected<TriangleMesh> m = WineGlass(shape);
  ASSERT_TRUE(m.ok()) << m.error().message;
  ExpectClosedAndOutward(*m, true, "wine glass");
  Expected<std::vector<glm::dvec2>> profile = WineGlassProfile(shape);
  ASSERT_TRUE(profile.ok());
  EXPECT_NEAR(SignedVolume(*m), FacetedRevolutionVolume(*profile, shape.segments),
              1e-9 * SignedVolume(*m));
  // Standing on z = 0, as wide as the foot or the bowl.
  const Bounds b = ComputeBounds(*m);
  EXPECT_EQ(b.lo.z, 0.0);
  EXPECT_NEAR(b.hi.x, std::max(shape.foot_radius, shape.bowl_radius), 5e-3);
  // A horizontal ray through the bowl (off the axis and off any vertex): in, out, in, out.
  const double zc = shape.BowlCentreZ();
  EXPECT_EQ(Crossings(*m, {-20.0, 0.0123, zc + 0.0071}, {1.0, 0.0, 0.0}),
            (std::vector<int>{-1, 1, -1, 1}));
  // A vertical ray down through the bowl's middle: bowl bottom, stem and foot are one solid.
  EXPECT_EQ(Crossings(*m, {0.0031, 0.0017, 50.0}, {0.0, 0.0, -1.0}), (std::vector<int>{-1, 1}));
  // Through the stem sideways: in and out once.
  EXPECT_EQ(Crossings(*m, {-20.0, 0.0123, 3.0}, {1.0, 0.0, 0.0}), (std::vector<int>{-1, 1}));
}

TEST(MeshPrimitives, WineGlassParameterErrors) {
  WineGlassShape wide;
  wide.stem_radius = 5.0;
  Expected<TriangleMesh> m = WineGlass(wide);
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "WineGlass: stem_radius must be < bowl_radius"))
      << m.error().message;
  WineGlassShape thin;
  thin.stem_radius = 2.0;
  thin.wall = 0.1;
  m = WineGlass(thin);
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.error().message, "bowl's bottom closes over the stem"))
      << m.error().message;
  WineGlassShape lip;
  lip.lip_degrees = 95.0;
  EXPECT_FALSE(WineGlass(lip).ok());
}

TEST(MeshPrimitives, ParameterErrorsNameThePrimitiveAndTheParameter) {
  struct Case {
    Expected<TriangleMesh> result;
    const char* what;
  } cases[] = {
      {Sphere(-1.0, 2), "Sphere: radius must be finite and > 0 (got -1)"},
      {Sphere(1.0, 10), "Sphere: subdivisions must be in [0, 9] (got 10)"},
      {Sphere(INFINITY, 1), "Sphere: radius must be finite"},
      {UvSphere(1.0, 2, 4), "UvSphere: segments must be in [3"},
      {UvSphere(1.0, 8, 1), "UvSphere: rings must be in [2"},
      {Ellipsoid({1.0, 0.0, 1.0}, 2), "Ellipsoid: radii.y must be finite and > 0"},
      {Torus(1.0, 2.0, 8, 8), "Torus: the minor radius must be < the major radius"},
      {Torus(1.0, 0.5, 8, 2), "Torus: rings must be in [3"},
      {Box({1.0, 1.0, -1.0}), "Box: size.z must be finite and > 0"},
      {Plate(1.0, 1.0, 0.0), "Plate: thickness must be finite and > 0"},
  };
  for (const Case& c : cases) {
    ASSERT_FALSE(c.result.ok()) << c.what;
    EXPECT_TRUE(Contains(c.result.error().message, c.what)) << c.result.error().message;
  }
}

}  // namespace
}  // namespace lensmap::mesh
