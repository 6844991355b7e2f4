// Tests of the total internal reflection walk (render/tir_walk.h) against closed forms: a ray
// around the wall of a half ball, reflected along equal chords until it leaves through the
// flat face (or uses up the depth), and a slab that reflects a ray back out through its entry.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <string>

#include "render/tir_walk.h"

namespace lensmap::render {
namespace {

constexpr double kNu = 1.5;

SurfacePoint Point(const glm::dvec3& p, const glm::dvec3& n, double curvature) {
  SurfacePoint sp;
  sp.position = p;
  sp.normal = n;
  sp.curvature = curvature;
  return sp;
}

// The path inside the half ball |x| <= 1, z <= 0 from `p` on its flat face along unit `d`,
// in closed form: every chord meets the circle at sin(theta) = b (b the line's distance from
// the centre, the same for every chord), the flat face where a chord crosses z = 0 going up;
// each meeting reflected where Snell has no ray. The exit point and direction, the path, the
// reflections; false where they number more than `limit`.
struct Closed {
  glm::dvec3 exit, direction;
  double path = 0;
  int reflections = 0;
};
bool HalfBallPath(glm::dvec3 p, glm::dvec3 d, int limit, Closed& out) {
  for (;;) {
    const double b = glm::dot(p, d), c = glm::dot(p, p) - 1;
    const double t_ball = -b + std::sqrt(b * b - c);
    const double t_face = d.z > 1e-12 ? -p.z / d.z : INFINITY;
    const bool face = t_face < t_ball;
    const double t = face ? t_face : t_ball;
    out.path += t;
    p += t * d;
    const glm::dvec3 n = face ? glm::dvec3(0, 0, 1) : p;
    const double cos_i = glm::dot(d, n);
    const double sin_o = kNu * std::sqrt(std::max(0.0, 1 - cos_i * cos_i));
    if (sin_o <= 1) {
      // Snell into air: the tangential part scaled by nu, the normal part to unit length.
      const glm::dvec3 tangent = d - cos_i * n;
      out.exit = p;
      out.direction = kNu * tangent + std::sqrt(1 - sin_o * sin_o) * n;
      return true;
    }
    if (++out.reflections > limit) return false;
    d -= 2 * cos_i * n;
  }
}

// A ray that enters the half ball's flat face at x0 = -(1 + b) / 2 (from air, bent by Snell)
// along a line at distance b from the centre; the walk between the face (entry) and the ball
// (exit, met first at its bottom) against the closed form.
struct HalfBallCase {
  double b;
  bool leaves;  // within kTirWalkDepth specular events
};

class TirWalkHalfBall : public ::testing::TestWithParam<HalfBallCase> {};

TEST_P(TirWalkHalfBall, FollowsTheChordsOfTheCircle) {
  const HalfBallCase hc = GetParam();
  const double x0 = -(1 + hc.b) / 2;
  const double cos_in = hc.b / -x0, sin_in = std::sqrt(1 - cos_in * cos_in);
  const glm::dvec3 inside(sin_in, 0, -cos_in);  // |x0| cos = b: the line's distance
  const double sin_air = kNu * sin_in;
  ASSERT_LT(sin_air, 1);
  const glm::dvec3 view(sin_air, 0, -std::sqrt(1 - sin_air * sin_air));
  const glm::dvec3 entry(x0, 0, 0);
  const glm::dvec3 eye = entry - 3.0 * view;

  Closed want;
  const bool leaves = HalfBallPath(entry, inside, kTirWalkDepth - 2, want);
  ASSERT_EQ(leaves, hc.leaves) << want.reflections;

  const SurfacePoint in = Point(entry, {0, 0, 1}, 0);
  const SurfacePoint out = Point({0, 0, -1}, {0, 0, -1}, 1);
  const optics::Extent<double> box{{-1, -1, -1}, {1, 1, 0}, nullptr};
  TileCounters counters;
  const optics::QuadricTraced<double> got =
      WalkTir(in, out, 1.0, kNu, 1.0, eye, view, box, &counters);
  if (!hc.leaves) {
    EXPECT_EQ(got.status, optics::Status::total_internal_reflection);
    EXPECT_EQ(counters.tir_exhausted, 1);
    EXPECT_EQ(counters.tir_walks, 0);
    return;
  }
  ASSERT_EQ(got.status, optics::Status::ok);
  EXPECT_GE(want.reflections, 2);
  EXPECT_EQ(got.reflections, want.reflections);
  EXPECT_TRUE(got.back);  // out through the flat face, the entry's surface
  EXPECT_NEAR(glm::length(got.entry - entry), 0, 1e-9);
  EXPECT_NEAR(glm::length(got.origin - want.exit), 0, 1e-9);
  EXPECT_NEAR(glm::length(got.direction - want.direction), 0, 1e-9);
  EXPECT_NEAR(got.path, want.path, 1e-9);
  EXPECT_EQ(counters.tir_walks, 1);
  EXPECT_EQ(counters.tir_reflections, want.reflections);
  EXPECT_EQ(counters.tir_exhausted, 0);
}

// b = 0.8 to 0.95 leave after a few reflections; b = 0.999 would take more than the depth.
INSTANTIATE_TEST_SUITE_P(Chords, TirWalkHalfBall,
                         ::testing::Values(HalfBallCase{0.8, true}, HalfBallCase{0.9, true},
                                           HalfBallCase{0.95, true}, HalfBallCase{0.999, false}),
                         [](const ::testing::TestParamInfo<HalfBallCase>& info) {
                           std::string name(1, 'b');  // (appended: GCC 12 warns on "b" + string)
                           name += std::to_string(int(std::lround(info.param.b * 1000)));
                           return name;
                         });

TEST(TirWalk, ASlabReflectsTheRayBackOutThroughItsEntry) {
  // A slab of thickness w entered from a medium of its own index (no bend), met at 60 degrees
  // at its face onto air (beyond the critical angle, 41.8 degrees): reflected once, out through
  // the entry face 2 w tan 60 along, mirrored about the slab's normal. (A slab entered from
  // outside cannot trap a ray: the half ball's case tests the depth.)
  const double w = 0.2, theta = 60 * M_PI / 180;
  const glm::dvec3 d(std::sin(theta), 0, -std::cos(theta));
  const glm::dvec3 entry(0, 0, 0), eye = entry - d;
  const SurfacePoint in = Point(entry, {0, 0, 1}, 0);
  const SurfacePoint out = Point({0, 0, -w}, {0, 0, -1}, 0);
  const optics::Extent<double> box{{-10, -10, -w}, {10, 10, 0}, nullptr};
  TileCounters counters;
  const optics::QuadricTraced<double> got = WalkTir(in, out, kNu, kNu, 1.0, eye, d, box, &counters);
  ASSERT_EQ(got.status, optics::Status::ok);
  EXPECT_TRUE(got.back);
  EXPECT_EQ(got.reflections, 1);
  EXPECT_NEAR(glm::length(got.origin - glm::dvec3(2 * w * std::tan(theta), 0, 0)), 0, 1e-12);
  EXPECT_NEAR(glm::length(got.direction - glm::dvec3(d.x, 0, -d.z)), 0, 1e-12);
  EXPECT_NEAR(got.path, 2 * w / std::cos(theta), 1e-12);
  EXPECT_EQ(counters.tir_walks, 1);
  EXPECT_EQ(counters.tir_reflections, 1);
}

TEST(TirWalk, OsculatingAtIsTheSphereOfTheLattice) {
  // Without principal curvatures: the sphere of radius 1 / curvature about position - normal /
  // curvature; a ray through its centre meets it a radius away.
  const SurfacePoint sp = Point({0, 0, 2}, {0, 0, 1}, 0.5);
  const optics::OsculatingQuadric<double> q = OsculatingAt(sp);
  const optics::QuadricHit<double> h =
      optics::Intersect(q, glm::dvec3(0, 0, 0), glm::dvec3(1, 0, 0), true);
  ASSERT_EQ(h.status, optics::Status::ok);
  EXPECT_NEAR(glm::length(h.point - glm::dvec3(2, 0, 0)), 0, 1e-12);
  EXPECT_NEAR(glm::length(h.normal - glm::dvec3(1, 0, 0)), 0, 1e-12);
}

}  // namespace
}  // namespace lensmap::render
