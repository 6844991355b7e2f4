// Tests for layered distance probes (scene/probe.h, ProbeLayers; lib/scene/probe_layers.cpp):
// probes filled analytically, layer k per texel the (k + 1)-th crossing of the texel's ray from
// the probe point with spheres, solid boxes, a room's walls and a floor; lookups from points off
// the probe point against the analytic first crossing (distance and object); the hit/miss
// mistakes of one layer (disocclusions) against those of several.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "envmap/mapping.h"
#include "scene/probe.h"

namespace lensmap::scene {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A primitive of an analytic scene: a sphere, a solid box, the inside walls of a room (a box
// seen from within) or the floor y = floor_y (seen from above).
struct Prim {
  enum Shape { sphere, box, room, floor } shape;
  glm::dvec3 a{0}, b{0};  // sphere: centre (a), radius b.x; box, room: corners
  int object = 0;
  SurfaceKind kind = SurfaceKind::diffuse;
};

// A crossing of a ray with a primitive's surface: distance, outward normal, object, kind.
struct Crossing {
  double t;
  glm::dvec3 normal;
  int object;
  SurfaceKind kind;
};

// Every crossing of x + t d (d unit), t > 1e-12, nearest first.
std::vector<Crossing> Crossings(const std::vector<Prim>& scene, const glm::dvec3& x,
                                const glm::dvec3& d) {
  std::vector<Crossing> out;
  auto add = [&](double t, const glm::dvec3& n, const Prim& p) {
    if (t > 1e-12 && std::isfinite(t)) out.push_back({t, n, p.object, p.kind});
  };
  for (const Prim& p : scene) {
    switch (p.shape) {
      case Prim::sphere: {
        const glm::dvec3 m = x - p.a;
        const double r = p.b.x, bb = glm::dot(m, d), cc = glm::dot(m, m) - r * r;
        const double disc = bb * bb - cc;
        if (disc <= 0) break;
        for (const double t : {-bb - std::sqrt(disc), -bb + std::sqrt(disc)})
          add(t, (x + t * d - p.a) / r, p);
        break;
      }
      case Prim::box:
      case Prim::room: {
        double t0 = -kInf, t1 = kInf;
        int a0 = 0, a1 = 0;
        for (int k = 0; k < 3; ++k) {
          if (d[k] == 0) {
            if (x[k] < p.a[k] || x[k] > p.b[k]) t0 = kInf;
            continue;
          }
          double lo = (p.a[k] - x[k]) / d[k], hi = (p.b[k] - x[k]) / d[k];
          if (lo > hi) std::swap(lo, hi);
          if (lo > t0) t0 = lo, a0 = k;
          if (hi < t1) t1 = hi, a1 = k;
        }
        if (!(t0 < t1)) break;
        glm::dvec3 n0(0), n1(0);
        n0[a0] = d[a0] > 0 ? -1 : 1;
        n1[a1] = d[a1] > 0 ? 1 : -1;
        if (p.shape == Prim::box) add(t0, n0, p);
        add(t1, p.shape == Prim::box ? n1 : -n1, p);  // a room's walls face inward
        break;
      }
      case Prim::floor:
        if (x.y > p.a.y && d.y < 0) add((p.a.y - x.y) / d.y, {0, 1, 0}, p);
        break;
    }
  }
  std::sort(out.begin(), out.end(), [](const Crossing& u, const Crossing& v) { return u.t < v.t; });
  return out;
}

// A probe at o of face size n with `layers` layers: per texel, layer k is the (k + 1)-th
// crossing of the texel's ray (radiance: the point, Z: its distance; +inf beyond the last), its
// surface the normal facing o, the object and kind.
DistanceProbe LayeredProbe(int n, const glm::dvec3& o, const std::vector<Prim>& scene, int layers) {
  std::vector<envmap::CubeMap> maps(layers, envmap::MakeCubeMap(n, 4));
  std::vector<std::vector<ProbeSurface>> surfaces(layers, std::vector<ProbeSurface>(6 * n * n));
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = glm::normalize(envmap::CubeTexelToDirection(f, i, j, n));
        const std::vector<Crossing> c = Crossings(scene, o, d);
        for (int k = 0; k < layers; ++k) {
          float* px = maps[k].texel(f, i, j);
          if (k >= int(c.size())) {
            px[0] = px[1] = px[2] = 0;
            px[3] = std::numeric_limits<float>::infinity();
            continue;
          }
          const glm::dvec3 x = o + c[k].t * d;
          px[0] = float(x.x), px[1] = float(x.y), px[2] = float(x.z), px[3] = float(c[k].t);
          ProbeSurface& s = surfaces[k][(std::size_t(f) * n + j) * n + i];
          s.normal = glm::vec3(glm::dot(c[k].normal, d) > 0 ? -c[k].normal : c[k].normal);
          s.id = ProbeSurface::Pack(std::uint32_t(c[k].object), c[k].kind);
        }
      }
    }
  }
  envmap::CubeMap first = std::move(maps[0]);
  maps.erase(maps.begin());
  return MakeDistanceProbe(o, std::move(first), std::move(maps), std::move(surfaces));
}

glm::dvec3 RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    const glm::dvec3 v(g(rng), g(rng), g(rng));
    const double l = glm::length(v);
    if (l > 1e-6) return v / l;
  }
}

glm::dvec3 RandomInBall(std::mt19937_64& rng, double r) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return RandomUnit(rng) * (r * std::cbrt(u(rng)));
}

double TexelAngle(int n) {
  return 0.5 * std::numbers::pi / n;
}

// Lookups of random rays from points within `radius` of o against the analytic first crossing.
struct Tally {
  int rays = 0;
  int hits = 0;        // the exact ray meets a surface
  int wrong_hit = 0;   // it meets none, the lookup returns a surface (or unconverged)
  int wrong_miss = 0;  // it meets one, the lookup returns the environment
  int good = 0;        // a hit found within a texel angle at its distance, on the right object
  int wrong_object = 0;
  double mistakes() const { return double(wrong_hit + wrong_miss) / rays; }
};

Tally Measure(const DistanceProbe& probe, const std::vector<Prim>& scene, double radius, int count,
              std::uint64_t seed, bool (*skip)(const glm::dvec3&) = nullptr) {
  const double tau = TexelAngle(probe.map.size);
  std::mt19937_64 rng(seed);
  Tally t;
  while (t.rays < count) {
    const glm::dvec3 p = probe.center + RandomInBall(rng, radius), s = RandomUnit(rng);
    if (skip && skip(s)) continue;
    // Rays from inside a solid are not in the count.
    const std::vector<Crossing> from_p = Crossings(scene, p, s);
    if (!from_p.empty() && glm::dot(from_p[0].normal, s) > 0) continue;
    ++t.rays;
    const ProbeLookup r = TraceProbe(probe, p, s);
    if (from_p.empty()) {
      t.wrong_hit += r.hit != ProbeHit::environment;
      continue;
    }
    ++t.hits;
    if (r.hit == ProbeHit::environment) {
      ++t.wrong_miss;
      continue;
    }
    const glm::dvec3 x = p + from_p[0].t * s;
    const double d = glm::length(x - probe.center);
    if (r.hit == ProbeHit::surface && glm::length(r.point - x) < tau * d) {
      ++t.good;
      if (!probe.layers.surfaces.empty() && r.object != from_p[0].object) ++t.wrong_object;
    }
  }
  return t;
}

// A sphere behind a sphere: the rear one half hidden from o by the front one. From points within
// 0.25 of o toward the spheres, with 4 layers (each sphere's near and far sides): measured 87% of
// the hits within a texel angle of the analytic first crossing, none on the wrong object, 3.2% of
// the rays a wrong hit or miss (0.7% wrong hits; the misses are rays whose crossing of the rear
// sphere lies far along the ray, within a fraction of the search's last step, and rays that
// leave the front sphere through its silhouette within a step); one layer: 6.4%.
TEST(ProbeLayersTest, SphereBehindSphereFromOffCentrePoints) {
  const std::vector<Prim> scene = {
      {Prim::sphere, {0.0, 0.0, -1.6}, {0.5, 0, 0}, 1, SurfaceKind::glass},
      {Prim::sphere, {0.35, 0.15, -3.2}, {0.8, 0, 0}, 2, SurfaceKind::mirror}};
  const int n = 256;
  const DistanceProbe layered = LayeredProbe(n, glm::dvec3(0), scene, 4);
  ASSERT_EQ(layered.layer_count(), 4);
  // Rays toward the spheres (within 35 degrees of -z).
  auto away = [](const glm::dvec3& s) { return s.z > -0.82; };
  const Tally t = Measure(layered, scene, 0.25, 20000, 21, away);
  EXPECT_GT(t.hits, 0.3 * t.rays);
  EXPECT_GT(t.good, 0.86 * t.hits) << t.good << " of " << t.hits;
  EXPECT_LT(t.wrong_object, 0.001 * t.hits);
  EXPECT_LT(t.wrong_hit, 0.01 * t.rays);
  EXPECT_LT(t.mistakes(), 0.035) << t.wrong_hit << " wrong hits, " << t.wrong_miss << " misses";
  const Tally one = Measure(LayeredProbe(n, glm::dvec3(0), scene, 1), scene, 0.25, 20000, 21, away);
  EXPECT_GT(one.mistakes(), 1.8 * t.mistakes());
}

// A box inside a room (the walls of a larger box around o), from points within 0.5 of o off its
// centre: the first crossing is the small box's near side or the wall, whichever the ray meets
// first, at the analytic ray-box distance, on the right object; the wall behind the small box,
// hidden from o, is found from points that see it. Measured: 98.4% within a texel angle.
TEST(ProbeLayersTest, BoxInsideABoxFromOffCentrePoints) {
  const std::vector<Prim> scene = {
      {Prim::room, {-2.0, -1.5, -2.5}, {2.5, 1.8, 2.2}, 1, SurfaceKind::diffuse},
      {Prim::box, {0.6, -0.4, -0.5}, {1.2, 0.3, 0.4}, 2, SurfaceKind::glass}};
  const int n = 256;
  const glm::dvec3 o(-0.1, 0.05, 0.1);
  const DistanceProbe probe = LayeredProbe(n, o, scene, 3);
  ASSERT_EQ(probe.layer_count(), 3);
  const Tally t = Measure(probe, scene, 0.5, 20000, 22);
  EXPECT_EQ(t.hits, t.rays);  // inside the room, every ray meets a surface
  EXPECT_GT(t.good, 0.98 * t.hits) << t.good << " of " << t.hits;
  EXPECT_LT(t.wrong_object, 0.002 * t.hits);
  EXPECT_LT(t.mistakes(), 0.003) << t.wrong_miss << " misses";
}

// The floor and a box of tests/scene/probe_test.cpp (FloorAndBoxAgainstTheExactFirstHit):
// rays that truly miss everything but come back as a surface, or the reverse. One layer: 3.0% of
// the rays that meet nothing come back as a hit; of all rays 1.57% (281 wrong hits: the box's
// silhouette, where the exact ray passes behind it; 33 misses), three layers (the box's two sides,
// the floor behind it): 0.285% (20 wrong hits, 37 misses); of the hits 96.2% within a texel angle
// (hidden ones included).
TEST(ProbeLayersTest, DisocclusionsOfOneLayerAndOfThree) {
  const std::vector<Prim> scene = {{Prim::floor, {0, -1.0, 0}, {}, 1, SurfaceKind::diffuse},
                                   {Prim::box, {0.6, -1.0, -0.5}, {1.6, 0.2, 0.5}, 2}};
  const int n = 256;
  const Tally one = Measure(LayeredProbe(n, glm::dvec3(0), scene, 1), scene, 0.4, 20000, 3);
  const Tally three = Measure(LayeredProbe(n, glm::dvec3(0), scene, 3), scene, 0.4, 20000, 3);
  std::printf(
      "one layer: %d wrong hits, %d wrong misses of %d rays (%.3f%%); three: %d, %d "
      "(%.3f%%)\n",
      one.wrong_hit, one.wrong_miss, one.rays, 100 * one.mistakes(), three.wrong_hit,
      three.wrong_miss, 100 * three.mistakes());
  // Of the rays that meet nothing (FloorAndBoxAgainstTheExactFirstHit's measure of
  // tests/scene/probe_test.cpp): one layer returns 3.0% as a hit, three layers 0.21%.
  const int one_misses = one.rays - one.hits, three_misses = three.rays - three.hits;
  EXPECT_GT(one.wrong_hit, 0.02 * one_misses);
  EXPECT_LT(three.wrong_hit, 0.003 * three_misses);
  EXPECT_GT(one.mistakes(), 0.01);
  EXPECT_LT(three.mistakes(), 0.003);
  EXPECT_GT(three.good, 0.955 * three.hits);
}

// What the lookup reports of the hit: its layer, object, kind and the normal facing o; from the
// probe point the plain lookup of layer 0.
TEST(ProbeLayersTest, LookupReportsLayerObjectKindAndNormal) {
  const std::vector<Prim> scene = {
      {Prim::sphere, {0.0, 0.0, -1.6}, {0.5, 0, 0}, 1, SurfaceKind::glass},
      {Prim::sphere, {0.0, 0.0, -3.2}, {0.8, 0, 0}, 2, SurfaceKind::mirror}};
  const DistanceProbe probe = LayeredProbe(128, glm::dvec3(0), scene, 4);
  // From o along -z: the front sphere's near side, layer 0, normal toward o.
  ProbeLookup r = TraceProbe(probe, glm::dvec3(0), {0, 0, -1});
  ASSERT_EQ(r.hit, ProbeHit::surface);
  EXPECT_EQ(r.layer, 0);
  EXPECT_EQ(r.object, 1);
  EXPECT_EQ(r.kind, SurfaceKind::glass);
  EXPECT_NEAR(r.point.z, -1.1, 1e-3);  // bilinear 1/D of the sphere at N = 128
  EXPECT_GT(r.normal.z, 0.99f);
  // From between the spheres (z = -2.25) along -z: the rear sphere's near side, layer 2.
  r = TraceProbe(probe, {0.01, 0.0, -2.25}, {0.002, 0.001, -1});
  ASSERT_EQ(r.hit, ProbeHit::surface);
  EXPECT_EQ(r.layer, 2);
  EXPECT_EQ(r.object, 2);
  EXPECT_EQ(r.kind, SurfaceKind::mirror);
  EXPECT_NEAR(r.point.z, -2.4, 1e-3);
  // From beside the rear sphere across to the front one's far side, crossing it from behind as
  // seen from o: layer 1.
  r = TraceProbe(probe, {0.8, 0.0, -2.3}, glm::normalize(glm::dvec3(-0.8, 0.0, 0.3)));
  ASSERT_EQ(r.hit, ProbeHit::surface);
  EXPECT_EQ(r.layer, 1);
  EXPECT_EQ(r.object, 1);
  EXPECT_NEAR(glm::length(r.point - glm::dvec3(0, 0, -1.6)), 0.5, 2e-3);
  // From inside the front sphere: unconverged (p is in a solid).
  EXPECT_EQ(TraceProbe(probe, {0.0, 0.05, -1.6}, {0, 0, -1}).hit, ProbeHit::unconverged);
  // One layer with its surfaces: the object of layer 0 where the ray lands.
  const DistanceProbe one = LayeredProbe(128, glm::dvec3(0), scene, 1);
  r = TraceProbe(one, {0.05, 0.0, 0.0}, {0.01, 0.0, -1});
  ASSERT_EQ(r.hit, ProbeHit::surface);
  EXPECT_EQ(r.layer, 0);
  EXPECT_EQ(r.object, 1);
}

// Layers that see nothing are dropped: the probe is a one-layer probe, whose lookups are those
// of the map alone bit for bit; layers that do not fit the map are dropped too.
TEST(ProbeLayersTest, EmptyAndMismatchedLayersAreDropped) {
  const std::vector<Prim> scene = {{Prim::floor, {0, -1.0, 0}, {}, 1, SurfaceKind::diffuse}};
  const DistanceProbe three = LayeredProbe(64, glm::dvec3(0), scene, 3);
  EXPECT_EQ(three.layer_count(), 1);
  EXPECT_TRUE(three.layers.z.empty());
  const DistanceProbe bare = MakeDistanceProbe(glm::dvec3(0), three.map);
  DistanceProbe odd = MakeDistanceProbe(glm::dvec3(0), three.map, {envmap::MakeCubeMap(32, 4)});
  EXPECT_EQ(odd.layer_count(), 1);
  std::mt19937_64 rng(23);
  int hits = 0, on_floor = 0;
  for (int k = 0; k < 4000; ++k) {
    const glm::dvec3 p = RandomInBall(rng, 0.5), s = RandomUnit(rng);
    const ProbeLookup a = TraceProbe(three, p, s), b = TraceProbe(bare, p, s);
    ASSERT_EQ(a.hit, b.hit);
    ASSERT_EQ(std::memcmp(&a.point, &b.point, sizeof a.point), 0);
    ASSERT_EQ(std::memcmp(&a.radiance, &b.radiance, sizeof a.radiance), 0);
    // The object at the texel nearest the hit's direction (none where that texel saw the
    // environment, next to the horizon).
    hits += a.hit != ProbeHit::environment;
    on_floor += a.hit != ProbeHit::environment && a.object == 1;
    EXPECT_TRUE(a.object == 1 || a.object == -1);
    EXPECT_EQ(b.object, -1);  // no surfaces recorded
  }
  EXPECT_GT(on_floor, 0.98 * hits);
  EXPECT_EQ(ProbeBytes(256, 1), 6ull * 256 * 256 * 36 + 32ull * 32 * 32 * 4);
  EXPECT_EQ(ProbeBytes(256, 3), 6ull * 256 * 256 * (3 * 36 + 4) + 32ull * 32 * 32 * 4);
}

// Anything (points at, near and far from o; directions radial, through o, tiny): a valid result,
// finite, as the one-layer lookup's contract.
TEST(ProbeLayersTest, PropertyAlwaysFinite) {
  const std::vector<Prim> scene = {
      {Prim::sphere, {0.0, 0.0, -1.6}, {0.5, 0, 0}, 1, SurfaceKind::glass},
      {Prim::box, {-1, -1, 1}, {1, 1, 2}, 2},
      {Prim::floor, {0, -1.5, 0}, {}, 3}};
  const DistanceProbe probe = LayeredProbe(16, glm::dvec3(0.1, 0, 0), scene, 5);
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    glm::dvec3 p = probe.center + RandomInBall(rng, 3.0);
    if (k % 5 == 1) p = probe.center;
    if (k % 5 == 2) p = probe.center + RandomUnit(rng) * 1e-12;
    if (k % 5 == 3) p = RandomUnit(rng) * 1e300;
    glm::dvec3 s = RandomUnit(rng);
    if (k % 7 == 1) s = p - probe.center;
    if (k % 7 == 2) s = probe.center - p;
    if (k % 7 == 3) s *= 1e-300;
    const ProbeLookup r = TraceProbe(probe, p, s);
    ASSERT_TRUE(std::isfinite(r.point.x + r.point.y + r.point.z)) << k;
    ASSERT_TRUE(std::isfinite(r.radiance.x + r.radiance.y + r.radiance.z)) << k;
    ASSERT_GE(r.layer, 0);
    ASSERT_LT(r.layer, probe.layer_count());
  }
}

}  // namespace
}  // namespace lensmap::scene
