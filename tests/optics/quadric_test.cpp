// Tests of refraction at osculating quadrics (optics/quadric.h) against independent traces: a
// glass cylinder and a glass ball, whose osculating quadrics are the surfaces themselves, and a
// shell whose inner sphere reflects totally.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>

#include "optics/quadric.h"

namespace lensmap::optics {
namespace {

using V = glm::dvec3;

// Snell in vector form (unit d, unit n against d's side), false on total internal reflection.
bool Snell(const V& d, V n, double n1, double n2, V* out) {
  if (glm::dot(n, d) > 0) n = -n;
  const double eta = n1 / n2, c = -glm::dot(n, d), k = 1 - eta * eta * (1 - c * c);
  if (k < 0) return false;
  *out = glm::normalize(eta * d + (eta * c - std::sqrt(k)) * n);
  return true;
}

// Through a solid cylinder of radius r about the y axis: the two crossings of the infinite
// cylinder, Snell at each (in double, by hand).
bool TraceCylinder(V o, V d, double r, double nu, V* out) {
  for (int i = 0; i < 2; ++i) {
    const double a = d.x * d.x + d.z * d.z, b = o.x * d.x + o.z * d.z;
    const double c = o.x * o.x + o.z * o.z - r * r, disc = b * b - a * c;
    if (disc < 0) return false;
    const double t = i == 0 ? (-b - std::sqrt(disc)) / a : (-b + std::sqrt(disc)) / a;
    o += t * d;
    const V n = glm::normalize(V(o.x, 0, o.z));
    if (!Snell(d, n, i == 0 ? 1 : nu, i == 0 ? nu : 1, &d)) return false;
  }
  *out = d;
  return true;
}

// Through a ball of radius r at the origin.
bool TraceBall(V o, V d, double r, double nu, V* out) {
  for (int i = 0; i < 2; ++i) {
    const double b = glm::dot(o, d), c = glm::dot(o, o) - r * r, disc = b * b - c;
    if (disc < 0) return false;
    o += (i == 0 ? -b - std::sqrt(disc) : -b + std::sqrt(disc)) * d;
    if (!Snell(d, o / r, i == 0 ? 1 : nu, i == 0 ? nu : 1, &d)) return false;
  }
  *out = d;
  return true;
}

// (atan2 of the cross and dot products: exact near 0, where acos loses half the digits.)
double AngleDeg(const V& a, const V& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b)) * 180 / M_PI;
}

TEST(Quadric, ACylinderBendsAsTheCylinder) {
  // Entry and exit points of straight rays through the cylinder (radius 0.4, axis y) stand
  // for the peeled points; the bent ray meets the exit quadric elsewhere on the same cylinder.
  const double r = 0.4, nu = 1.5;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int n = 0;
  for (int i = 0; i < 500; ++i) {
    const V o(u(rng) * 0.35, u(rng), 3);
    const V d = glm::normalize(V(u(rng) * 0.1, u(rng) * 0.3, -1));
    // The straight line's two crossings and the cylinder's data there.
    const double a = d.x * d.x + d.z * d.z, b = o.x * d.x + o.z * d.z;
    const double c = o.x * o.x + o.z * o.z - r * r, disc = b * b - a * c;
    if (disc <= 0) continue;
    auto quadric_at = [&](double t) {
      const V p = o + t * d, normal = glm::normalize(V(p.x, 0, p.z));
      // k1 = 1/r around the axis (d1 the circle's tangent), k2 = 0 along it.
      return OsculatingQuadric<double>::Make(p, normal, 1 / r, 0.0, glm::cross(V(0, 1, 0), normal));
    };
    const auto q1 = quadric_at((-b - std::sqrt(disc)) / a);
    const auto q2 = quadric_at((-b + std::sqrt(disc)) / a);
    V want;
    const bool exists = TraceCylinder(o, d, r, nu, &want);
    const QuadricTraced<double> got = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d);
    ASSERT_EQ(exists, got.status == Status::ok) << i;
    if (!exists) continue;
    EXPECT_LT(AngleDeg(got.direction, want), 1e-7) << i;
    EXPECT_NEAR(got.origin.x * got.origin.x + got.origin.z * got.origin.z, r * r, 1e-12);
    ++n;
  }
  EXPECT_GT(n, 300);
}

TEST(Quadric, EqualCurvaturesAreTheSphere) {
  const double r = 0.7, nu = 1.6;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int n = 0;
  for (int i = 0; i < 500; ++i) {
    const V o(u(rng) * 0.6, u(rng) * 0.6, 4);
    const V d = glm::normalize(V(u(rng) * 0.05, u(rng) * 0.05, -1));
    const double b = glm::dot(o, d), c = glm::dot(o, o) - r * r, disc = b * b - c;
    if (disc <= 0) continue;
    auto quadric_at = [&](double t) {
      const V p = o + t * d;
      // A random tangent for d1: an umbilic has every direction principal.
      return OsculatingQuadric<double>::Make(p, p / r, 1 / r, 1 / r, V(u(rng), u(rng), u(rng)));
    };
    const auto q1 = quadric_at(-b - std::sqrt(disc)), q2 = quadric_at(-b + std::sqrt(disc));
    V want;
    ASSERT_TRUE(TraceBall(o, d, r, nu, &want));
    const QuadricTraced<double> got = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d);
    ASSERT_EQ(got.status, Status::ok) << i;
    EXPECT_LT(AngleDeg(got.direction, want), 1e-7) << i;
    EXPECT_NEAR(glm::length(got.origin), r, 1e-12);
    EXPECT_FALSE(got.back);
    ++n;
  }
  EXPECT_GT(n, 300);
}

TEST(Quadric, TotalInternalReflectionIsFollowedBackOutThroughTheEntry) {
  // A glass shell (radii 1 and 0.8): a ray 0.85 off the centre enters the outer sphere, meets
  // the inner one beyond the critical angle, reflects, and leaves through the outer sphere.
  // The inner sphere's quadric: concave seen from the glass (k = -1/0.8, the normal toward
  // the centre).
  const double nu = 1.5;
  const V o(0.85, 0, 3), d(0, 0, -1);
  const V entry(0.85, 0, std::sqrt(1 - 0.85 * 0.85));
  const auto q1 = OsculatingQuadric<double>::Make(entry, entry, 1.0, 1.0, V(0, 1, 0));
  V inside;
  ASSERT_TRUE(Snell(d, entry, 1, nu, &inside));
  const double b = glm::dot(entry, inside), c = glm::dot(entry, entry) - 0.64;
  ASSERT_GE(b * b - c, 0);
  const V at = entry + (-b - std::sqrt(b * b - c)) * inside;  // on the inner sphere
  const auto q2 = OsculatingQuadric<double>::Make(at, -at / 0.8, -1.25, -1.25, V(0, 1, 0));
  EXPECT_EQ(TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d).status, Status::total_internal_reflection);
  const QuadricTraced<double> got = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d, 1);
  ASSERT_EQ(got.status, Status::ok);
  EXPECT_TRUE(got.back);
  EXPECT_NEAR(glm::length(got.origin), 1, 1e-12);
  // By hand: mirrored at the inner sphere, out of the outer one.
  const V n_at = at / 0.8;
  const V mirrored = inside - 2 * glm::dot(inside, n_at) * n_at;
  const double b2 = glm::dot(at, mirrored), c2 = glm::dot(at, at) - 1;
  const V exit = at + (-b2 + std::sqrt(b2 * b2 - c2)) * mirrored;
  V want;
  ASSERT_TRUE(Snell(mirrored, exit, nu, 1, &want));
  EXPECT_LT(AngleDeg(got.direction, want), 1e-6);
  EXPECT_NEAR(got.path, glm::length(at - entry) + glm::length(exit - at), 1e-12);
}

TEST(Quadric, AnExtentEndsAFlatFloorAtTheFarWall) {
  // A glass cylinder (radius 1 about the y axis, y from 0 to 1). A ray enters its side at
  // y = 0.2 heading down; the straight view ray left through the bottom, so the pair is the
  // side's quadric (the cylinder) and the bottom's (the plane y = 0). The bent ray meets that
  // plane only behind the far wall (z < -1): within the bounding box it leaves through the
  // cylinder's far side, as the solid's exact trace.
  const double nu = 1.5;
  const V d = glm::normalize(V(0, -0.05, -1)), o = V(0.3, 0.2, 0) - 5.0 * d;
  // The entry on the cylinder, by hand.
  const double a = d.x * d.x + d.z * d.z, b = o.x * d.x + o.z * d.z, c = o.x * o.x + o.z * o.z - 1;
  const V entry = o + ((-b - std::sqrt(b * b - a * c)) / a) * d;
  const auto q1 = OsculatingQuadric<double>::Make(entry, glm::normalize(V(entry.x, 0, entry.z)),
                                                  1.0, 0.0, V(-entry.z, 0, entry.x));
  const auto q2 =
      OsculatingQuadric<double>::Make(V(0.3, 0, -0.5), V(0, -1, 0), 0.0, 0.0, V(1, 0, 0));
  V want;
  ASSERT_TRUE(TraceCylinder(o, d, 1, nu, &want));
  // Without it: the plane, met behind the far wall at grazing incidence, reflects totally.
  const QuadricTraced<double> plane = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d);
  EXPECT_EQ(plane.status, Status::total_internal_reflection);
  const Extent<double> box{V(-1, 0, -1), V(1, 1, 1), nullptr};
  const QuadricTraced<double> got = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d, 0, &box);
  ASSERT_EQ(got.status, Status::ok);
  EXPECT_TRUE(got.back);
  EXPECT_NEAR(got.origin.x * got.origin.x + got.origin.z * got.origin.z, 1, 1e-12);
  EXPECT_GT(got.origin.y, 0);
  EXPECT_LT(AngleDeg(got.direction, want), 1e-9);
}

TEST(Quadric, AnExtentsSurfaceStandsInFarFromAQuadricsPoint) {
  // A glass ball of radius 1, whose exit the pair gives wrongly: the tangent plane at a point
  // on the ball far from where the bent ray leaves. The extent's surface (the ball's own
  // quadric, wherever asked) moves the crossing onto the ball: the ball's exact trace. Asked
  // only far from the plane's point, and never for the entry (met at its point).
  const double nu = 1.5;
  const V d = glm::normalize(V(0.1, 0, -1)), o = V(0.4, 0.1, 0) - 5.0 * d;
  const double b = glm::dot(o, d), c = glm::dot(o, o) - 1;
  const V entry = o + (-b - std::sqrt(b * b - c)) * d;
  const auto ball_at = [](const V& p) {
    const V n = glm::normalize(p);
    return OsculatingQuadric<double>::Make(n, n, 1.0, 1.0, V(0, 1, 0));
  };
  const auto q1 = ball_at(entry);
  const V far_point = glm::normalize(V(0, -0.6, -0.8));
  const auto q2 = OsculatingQuadric<double>::Make(far_point, far_point, 0.0, 0.0, V(1, 0, 0));
  int asked = 0;
  Extent<double> box{V(-1), V(1), nullptr};
  box.surface = [&](const OsculatingQuadric<double>& met, const V& at,
                    const V& normal) -> std::optional<OsculatingQuadric<double>> {
    EXPECT_GT(glm::dot(normal, met.n), -1.0);
    if (glm::length(at - met.p) < 0.05) return std::nullopt;
    ++asked;
    return ball_at(at);
  };
  V want;
  ASSERT_TRUE(TraceBall(o, d, 1, nu, &want));
  const QuadricTraced<double> plain = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d);
  ASSERT_EQ(plain.status, Status::ok);
  EXPECT_GT(AngleDeg(plain.direction, want), 1.0);
  const QuadricTraced<double> got = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, d, 0, &box);
  ASSERT_EQ(got.status, Status::ok);
  EXPECT_GT(asked, 0);
  EXPECT_NEAR(glm::length(got.origin), 1, 1e-12);
  EXPECT_LT(AngleDeg(got.direction, want), 1e-9);
}

}  // namespace
}  // namespace lensmap::optics
