// What the reference's paths met, per pixel (RaytraceStats::specular_events, glass_objects):
// counted on balls in a row along the view axis, where the centre pixel's path is known in
// closed form (every interface met at normal incidence), and on a lone ball.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "env_test_util.h"
#include "mesh/primitives.h"
#include "reference/raytrace.h"

namespace lensmap::reference {
namespace {

using scene::Glass;
using scene::Mirror;
using scene::Scene;

constexpr int kSide = 33;  // odd: the centre pixel's sample (spp 1) is on the view axis

// A camera on the z axis looking down it, a uniform sky, and a glass ball of radius 0.5 at the
// origin; `rear` (when given) a ball of radius 1 at z = -3 behind it, on the axis.
Scene BallsInARow(const std::optional<scene::Material>& rear) {
  Scene s;
  s.camera.position = {0, 0, 6};
  s.camera.look_at = {0, 0, 0};
  s.camera.vfov_deg = 24;
  s.camera.width = s.camera.height = kSide;
  s.environment =
      test::LatLongEnvironment(64, 32, [](const glm::dvec3&) { return glm::vec3(0.5f); });
  Glass glass;
  glass.ior = 1.5f;
  s.objects.push_back(scene::MakeObject("front", *mesh::Sphere(0.5, 4), glass));
  if (rear) {
    mesh::TriangleMesh ball = *mesh::Sphere(1.0, 4);
    for (auto& p : ball.positions) p += glm::dvec3(0, 0, -3);
    s.objects.push_back(scene::MakeObject("rear", std::move(ball), *rear));
  }
  return s;
}

struct Counts {
  std::uint8_t events = 0, glass = 0;
};

Counts At(const RaytraceStats& st, int x, int y) {
  const std::size_t i = std::size_t(y) * kSide + x;
  return {st.specular_events[i], st.glass_objects[i]};
}

RaytraceStats Trace(const Scene& s) {
  render::RenderSettings rs;
  rs.spp = 1;
  RaytraceStats st;
  EXPECT_TRUE(RenderRaytrace(s, rs, {}, nullptr, &st));
  EXPECT_EQ(st.specular_events.size(), std::size_t(kSide) * kSide);
  EXPECT_EQ(st.glass_objects.size(), std::size_t(kSide) * kSide);
  return st;
}

TEST(ReferencePaths, ALoneBallIsOneEventEverywhere) {
  // Entering, total internal reflections near the facets of the rim and leaving are one event.
  const RaytraceStats st = Trace(BallsInARow(std::nullopt));
  long long glass = 0;
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      const Counts c = At(st, x, y);
      const bool hit = st.first_glass_object[std::size_t(y) * kSide + x] >= 0;
      EXPECT_EQ(c.events, hit ? 1 : 0) << x << "," << y;
      EXPECT_EQ(c.glass, hit ? 1 : 0) << x << "," << y;
      glass += hit;
    }
  EXPECT_GT(glass, 100);
  EXPECT_EQ(At(st, 0, 0).events, 0);  // the sky
}

TEST(ReferencePaths, GlassBehindGlassIsTwoObjects) {
  const RaytraceStats st = Trace(BallsInARow(Glass{}));
  // The centre: straight through the front ball, then through the rear one.
  EXPECT_EQ(At(st, kSide / 2, kSide / 2).events, 2);
  EXPECT_EQ(At(st, kSide / 2, kSide / 2).glass, 2);
  // Beside the front ball, the rear one alone (its angular radius 6.3 degrees, the front's 4.8).
  const Counts beside = At(st, kSide / 2 + 8, kSide / 2);
  EXPECT_EQ(beside.events, 1);
  EXPECT_EQ(beside.glass, 1);
  EXPECT_EQ(At(st, 0, 0).events, 0);
}

TEST(ReferencePaths, AMirrorBehindGlassIsSeenThroughItAndShowsItAgain) {
  // The centre: through the front ball, back off the mirror at normal incidence, and through
  // the front ball again (the same object met again after leaving it): three events, one glass.
  const RaytraceStats st = Trace(BallsInARow(Mirror{}));
  EXPECT_EQ(At(st, kSide / 2, kSide / 2).events, 3);
  EXPECT_EQ(At(st, kSide / 2, kSide / 2).glass, 1);
  const Counts beside = At(st, kSide / 2 + 8, kSide / 2);  // the mirror seen directly
  EXPECT_EQ(beside.events, 1);
  EXPECT_EQ(beside.glass, 0);
}

}  // namespace
}  // namespace lensmap::reference
