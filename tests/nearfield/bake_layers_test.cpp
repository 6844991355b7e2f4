// Tests of layered probe bakes (nearfield/bake.h, plan.layers > 1: depth peeling from the probe
// point): each layer's distances against the closed-form crossings of a box inside a room, the
// surfaces recorded (object, kind, normal facing the probe point), layer 0 the one-layer bake's
// bit for bit, the same texels for any thread count, and the packed texels' round trip.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "env_test_util.h"
#include "envmap/mapping.h"
#include "mesh/primitives.h"
#include "nearfield/bake.h"
#include "nearfield/probe_cache.h"
#include "render/raster.h"
#include "test_util.h"

namespace lensmap::nearfield {
namespace {

using scene::Scene;

mesh::TriangleMesh Translated(mesh::TriangleMesh m, const glm::dvec3& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

// A room [-1, 1] x [-0.5, 0.5] x [-2, 2] (diffuse), a mirror box of half size 0.2 at (0.5, 0, -1)
// inside it, and a small mirror ball (the probe's own object) at the probe point.
constexpr glm::dvec3 kRoomHalf(1, 0.5, 2), kBoxCentre(0.5, 0.0, -1.0), kBoxHalf(0.2, 0.2, 0.2);
constexpr glm::dvec3 kCentre(0.1, 0.05, -0.2);

Scene BoxInRoom() {
  Scene s;
  s.environment = test::LatLongEnvironment(
      16, 8, [](const glm::dvec3& d) { return glm::vec3(0.5f + 0.4f * float(d.y), 0.1f, 0.2f); });
  s.objects.push_back(
      scene::MakeObject("ball", Translated(*mesh::Sphere(0.05, 2), kCentre), scene::Mirror{}));
  s.objects.push_back(
      scene::MakeObject("room", *mesh::Box(2.0 * kRoomHalf), scene::Diffuse{glm::vec3(0.5f), {}}));
  s.objects.push_back(scene::MakeObject("box", Translated(*mesh::Box(2.0 * kBoxHalf), kBoxCentre),
                                        scene::Mirror{glm::vec3(0.9f)}));
  return s;
}

// The crossings of the ray from kCentre along d with the box and the room, nearest first.
std::vector<double> Crossings(const glm::dvec3& dir) {
  const glm::dvec3 d = glm::normalize(dir);
  std::vector<double> t;
  double t0 = -1e300, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    double lo = (kBoxCentre[a] - kBoxHalf[a] - kCentre[a]) / d[a];
    double hi = (kBoxCentre[a] + kBoxHalf[a] - kCentre[a]) / d[a];
    if (lo > hi) std::swap(lo, hi);
    t0 = std::max(t0, lo), t1 = std::min(t1, hi);
  }
  if (t0 < t1 && t0 > 0) {
    t.push_back(t0);
    t.push_back(t1);
  }
  double exit = 1e300;
  for (int a = 0; a < 3; ++a)
    if (d[a] != 0)
      exit = std::min(exit, ((d[a] > 0 ? kRoomHalf[a] : -kRoomHalf[a]) - kCentre[a]) / d[a]);
  t.push_back(exit);
  return t;
}

ProbePlan Plan(int layers) {
  ProbePlan plan;
  plan.object = 0;
  plan.center = kCentre;
  plan.face_size = 32;
  plan.layers = layers;
  return plan;
}

// Each layer k of every texel is the (k + 1)-th crossing (within the analytic distances of the
// directions within the rasterizer's snapping of the texel centre; texels where the count of
// crossings changes within that are left out), +inf beyond the last; its surface the box's or
// the room's, the normal facing the probe point.
TEST(NearFieldBakeLayers, LayersOfABoxInARoomAreAnalytic) {
  const Scene s = BoxInRoom();
  auto probe = BakeProbe(s, Plan(4), {});
  ASSERT_TRUE(probe) << probe.error().message;
  ASSERT_EQ(probe->layer_count(), 3);  // the box's two sides, the wall; a fourth sees nothing
  ASSERT_EQ(probe->layers.surfaces.size(), 3u);
  const int n = 32;
  const double eps = 1.0 / (double(render::kSubpixel) * n);
  int checked = 0, outside = 0, wrong_surface = 0, box_texels = 0;
  for (int face = 0; face < 6; ++face)
    for (int row = 0; row < n; ++row)
      for (int col = 0; col < n; ++col) {
        const double s0 = (col + 0.5) / n, t0 = (row + 0.5) / n;
        const glm::dvec3 dir = envmap::CubeTexelToDirection(face, s0, t0);
        const std::vector<double> c = Crossings(dir);
        std::vector<double> lo = c, hi = c;
        bool stable = true;
        for (int i = -1; i <= 1; ++i)
          for (int j = -1; j <= 1; ++j) {
            const std::vector<double> cij =
                Crossings(envmap::CubeTexelToDirection(face, s0 + i * eps, t0 + j * eps));
            if (cij.size() != c.size()) {
              stable = false;
              continue;
            }
            for (std::size_t k = 0; k < c.size(); ++k)
              lo[k] = std::min(lo[k], cij[k]), hi[k] = std::max(hi[k], cij[k]);
          }
        if (!stable) continue;
        box_texels += c.size() == 3;
        const std::size_t index = (std::size_t(face) * n + row) * n + col;
        for (int k = 0; k < 3; ++k) {
          const envmap::CubeMap& m = k == 0 ? probe->map : probe->layers.deeper[k - 1];
          const float z = m.texel(face, col, row)[3];
          const scene::ProbeSurface& sf = probe->layers.surfaces[k][index];
          ++checked;
          if (std::size_t(k) >= c.size()) {
            outside += !std::isinf(z);
            wrong_surface += sf.object() != -1;
            continue;
          }
          outside += z < lo[k] * (1 - 1e-6) || z > hi[k] * (1 + 1e-6);
          const bool on_box = c.size() == 3 && k < 2;
          wrong_surface += sf.object() != (on_box ? 2 : 1);
          wrong_surface +=
              sf.kind() != (on_box ? scene::SurfaceKind::mirror : scene::SurfaceKind::diffuse);
          wrong_surface += !(glm::dot(glm::dvec3(sf.normal), dir) < 0);  // faces the probe point
        }
      }
  EXPECT_GT(box_texels, 20);
  EXPECT_GT(checked, 15000);
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(wrong_surface, 0);
}

// Layer 0 of a layered bake is the one-layer bake's map bit for bit; a layered bake's texels
// are the same for any thread count; the packed texels (probe cache, bake files) round-trip.
TEST(NearFieldBakeLayers, FirstLayerIsTheOneLayerBakeAndThreadsDoNotMatter) {
  const Scene s = BoxInRoom();
  BakeSettings one_thread, two_threads;
  one_thread.threads = 1;
  two_threads.threads = 2;
  auto single = BakeProbe(s, Plan(1), one_thread);
  auto a = BakeProbe(s, Plan(3), one_thread);
  auto b = BakeProbe(s, Plan(3), two_threads);
  ASSERT_TRUE(single && a && b);
  EXPECT_EQ(single->layer_count(), 1);
  EXPECT_TRUE(single->layers.surfaces.empty());
  EXPECT_EQ(TexelHash(single->map), TexelHash(a->map));
  const envmap::CubeMap pa = scene::PackProbeTexels(*a), pb = scene::PackProbeTexels(*b);
  EXPECT_EQ(pa.channels, 24);
  EXPECT_EQ(TexelHash(pa), TexelHash(pb));
  const scene::DistanceProbe back = scene::UnpackProbeTexels(kCentre, pa);
  EXPECT_EQ(back.layer_count(), 3);
  EXPECT_EQ(TexelHash(scene::PackProbeTexels(back)), TexelHash(pa));
  EXPECT_EQ(TexelHash(scene::PackProbeTexels(*single)), TexelHash(single->map));
}

// BakeProbes with a probe cache: a layered probe is stored packed (8 channels a layer) and read
// back the same texels bit for bit, as the second bake's.
TEST(NearFieldBakeLayers, TheProbeCacheHoldsTheLayers) {
  test::TempDir dir;
  BakeSettings settings;
  settings.cache_dir = dir / "cache";
  NearFieldRequest request;
  request.layers = 3;
  Scene first = BoxInRoom(), second = BoxInRoom();
  auto baked = BakeProbes(first, request, settings);
  ASSERT_TRUE(baked) << baked.error().message;
  EXPECT_EQ(baked->cached, 0);
  auto read = BakeProbes(second, request, settings);
  ASSERT_TRUE(read) << read.error().message;
  EXPECT_EQ(read->cached, 2);
  EXPECT_TRUE(read->warnings.empty());
  for (std::size_t o : {0u, 2u}) {
    ASSERT_TRUE(first.objects[o].probe && second.objects[o].probe);
    EXPECT_EQ(second.objects[o].probe->layer_count(), first.objects[o].probe->layer_count());
    EXPECT_EQ(TexelHash(scene::PackProbeTexels(*first.objects[o].probe)),
              TexelHash(scene::PackProbeTexels(*second.objects[o].probe)));
  }
  EXPECT_EQ(first.objects[0].probe->layer_count(), 3);
  // A cache entry of more layers than the plan asks for is of another key: a different hash.
  const ProbePlan one = Plan(1), three = Plan(3);
  EXPECT_NE(
      ProbeCachePath(settings.cache_dir, ProbeHash(first, one, scene::RenderModel::paraxial)),
      ProbeCachePath(settings.cache_dir, ProbeHash(first, three, scene::RenderModel::paraxial)));
}

// The plan takes the layers from the command line, the object, the render block, else 1; the
// hash covers them above 1 only (a one-layer probe's hash is the one before layers).
TEST(NearFieldBakeLayers, PlanAndHashCoverTheLayers) {
  Scene s = BoxInRoom();
  NearFieldRequest request;
  auto plans = PlanProbes(s, request);
  ASSERT_TRUE(plans);
  ASSERT_EQ(plans->size(), 2u);  // the ball and the box
  EXPECT_EQ((*plans)[0].layers, 1);
  request.defaults.layers = 3;
  s.objects[0].near_field.layers = 2;
  plans = PlanProbes(s, request);
  EXPECT_EQ((*plans)[0].layers, 2);
  EXPECT_EQ((*plans)[1].layers, 3);
  request.layers = 4;
  plans = PlanProbes(s, request);
  EXPECT_EQ((*plans)[0].layers, 4);
  s.objects[0].near_field.layers = 9;
  request.layers = 0;
  plans = PlanProbes(s, request);
  ASSERT_FALSE(plans);
  EXPECT_EQ(plans.error().message, "object \"ball\": near_field.layers: 9 is outside 1..8");
  const ProbePlan one = Plan(1), three = Plan(3);
  EXPECT_NE(ProbeHash(s, one, scene::RenderModel::paraxial),
            ProbeHash(s, three, scene::RenderModel::paraxial));
}

}  // namespace
}  // namespace lensmap::nearfield
