// Tests for scene::TraceProbe (lib/scene/probe.h): probes filled analytically (per texel the
// radial distance of a known surface from the probe point, radiance = the surface point's
// coordinates, so the looked-up radiance says where the lookup landed), lookups against the
// analytic ray intersections; the plain cube lookup from the probe point itself; no NaN.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "scene/probe.h"

namespace lensmap::scene {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Distance along the unit direction d from x to the surface, +inf when it is missed.
using Intersect = std::function<double(const glm::dvec3& x, const glm::dvec3& d)>;

// A probe at o of face size n, texel(d, px) filling each texel from its centre's unit
// direction d.
DistanceProbe FillProbe(int n, const glm::dvec3& o,
                        const std::function<void(const glm::dvec3&, float*)>& texel) {
  DistanceProbe probe;
  probe.center = o;
  probe.map = envmap::MakeCubeMap(n, 4);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        texel(glm::normalize(envmap::CubeTexelToDirection(f, i, j, n)), probe.map.texel(f, i, j));
      }
    }
  }
  return probe;
}

// Per texel the distance to the surface and, as radiance, the surface point itself
// (R, G, B = x, y, z; 0 where nothing is hit).
DistanceProbe MakeProbe(int n, const glm::dvec3& o, const Intersect& hit) {
  return FillProbe(n, o, [&](const glm::dvec3& d, float* px) {
    const double t = hit(o, d);
    const glm::dvec3 x = std::isfinite(t) ? o + t * d : glm::dvec3(0);
    px[0] = float(x.x), px[1] = float(x.y), px[2] = float(x.z);
    px[3] = float(t);
  });
}

// The floor y = -1 (hit from above only).
double Floor(const glm::dvec3& x, const glm::dvec3& d) {
  if (!(x.y > -1.0) || !(d.y < 0.0)) return kInf;
  return (-1.0 - x.y) / d.y;
}

// The walls of the box [lo, hi] seen from a point inside it: the exit distance.
double InsideBox(const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& x,
                 const glm::dvec3& d) {
  double t = kInf;
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0.0) t = std::min(t, (hi[k] - x[k]) / d[k]);
    if (d[k] < 0.0) t = std::min(t, (lo[k] - x[k]) / d[k]);
  }
  return t;
}

// A solid box [lo, hi] seen from outside: the entry distance (slabs).
double SolidBox(const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& x,
                const glm::dvec3& d) {
  double t0 = 0.0, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (x[k] < lo[k] || x[k] > hi[k]) return kInf;
      continue;
    }
    double a = (lo[k] - x[k]) / d[k], b = (hi[k] - x[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 && t0 > 0.0 ? t0 : kInf;
}

// The sphere |x - c| = r seen from inside: the exit distance.
double InsideSphere(const glm::dvec3& c, double r, const glm::dvec3& x, const glm::dvec3& d) {
  const glm::dvec3 m = x - c;
  const double b = glm::dot(m, d), cc = glm::dot(m, m) - r * r;
  return -b + std::sqrt(b * b - cc);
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

bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

double TexelAngle(int n) {
  return 0.5 * std::numbers::pi / n;
}

bool Finite(const glm::vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// The floor seen from o = 0: rays from points near o that go down hit it where the ray meets
// the plane; rays that go up meet the environment. Tolerance: half a texel angle at the hit's
// distance from o. Inside a face the bilinear 1/D of a plane is second-order accurate (errors
// ~ 1/N^2); next to cube edges the folded lookup is first-order (envmap/sample.h): the worst
// measured here is 0.29 of a texel.
TEST(ProbeTest, FloorHitsWhereTheRayMeetsThePlane) {
  const int n = 64;
  const DistanceProbe probe = MakeProbe(n, glm::dvec3(0), Floor);
  const double tau = TexelAngle(n);
  std::mt19937_64 rng(1);
  int down = 0, up = 0;
  while (down < 3000 || up < 1000) {
    const glm::dvec3 p = RandomInBall(rng, 0.3), s = RandomUnit(rng);
    const ProbeLookup r = TraceProbe(probe, p, s);
    if (s.y >= 0.1) {
      ++up;
      EXPECT_EQ(r.hit, ProbeHit::environment) << "p " << p.x << " " << p.y << " " << p.z;
      continue;
    }
    if (s.y > -0.2) continue;
    ++down;
    const glm::dvec3 x = p + Floor(p, s) * s;
    const double tol = 0.5 * tau * glm::length(x);
    ASSERT_EQ(r.hit, ProbeHit::surface);
    EXPECT_LT(glm::length(r.point - x), tol);
    // The radiance is the floor point (bilinear between texels, so within a texel's spacing).
    EXPECT_LT(glm::length(glm::dvec3(r.radiance) - x), 2 * tau * glm::length(x) / -s.y);
  }
}

// A point behind the floor (below it) as seen from o: unconverged, the floor's radiance in the
// direction of p.
TEST(ProbeTest, PointBehindTheStoredSurfaceIsUnconverged) {
  const DistanceProbe probe = MakeProbe(32, glm::dvec3(0), Floor);
  const ProbeLookup r = TraceProbe(probe, {0.2, -1.5, 0.1}, {0.3, 1.0, 0.0});
  EXPECT_EQ(r.hit, ProbeHit::unconverged);
  EXPECT_NEAR(r.point.y, -1.0, 1e-3);
  EXPECT_NEAR(r.radiance.y, -1.0f, 1e-2f);
}

// The walls of a box around o, from points off the centre: the hit is on the wall the ray
// leaves through, at the ray's exit point. Tolerance: half a texel angle at the hit's distance
// (the box's edges are kinks of 1/D, smoothed over a texel by the bilinear lookup; measured
// 0.22), 0.05 of one three texels or more from the edges (measured 0.011).
TEST(ProbeTest, BoxFromInsideHitsTheRightWall) {
  const int n = 64;
  const glm::dvec3 lo(-1.0, -1.2, -0.9), hi(1.3, 1.1, 1.4), o(0.1, -0.05, 0.2);
  const DistanceProbe probe = MakeProbe(
      n, o, [&](const glm::dvec3& x, const glm::dvec3& d) { return InsideBox(lo, hi, x, d); });
  const double tau = TexelAngle(n);
  std::mt19937_64 rng(2);
  double worst = 0, worst_inside = 0;
  for (int k = 0; k < 4000; ++k) {
    const glm::dvec3 p = o + RandomInBall(rng, 0.5), s = RandomUnit(rng);
    const glm::dvec3 x = p + InsideBox(lo, hi, p, s) * s;
    const ProbeLookup r = TraceProbe(probe, p, s);
    ASSERT_EQ(r.hit, ProbeHit::surface);
    const double d = glm::length(x - o), e = glm::length(r.point - x) / (tau * d);
    worst = std::max(worst, e);
    // The wall: the axis on whose bound x lies; the margin: x's distance to the wall's edges.
    double dist[3];
    for (int a = 0; a < 3; ++a) dist[a] = std::min(x[a] - lo[a], hi[a] - x[a]);
    const int wall = int(std::min_element(dist, dist + 3) - dist);
    double margin = kInf;
    for (int a = 0; a < 3; ++a) {
      if (a != wall) margin = std::min(margin, dist[a]);
    }
    const double bound = x[wall] - lo[wall] < hi[wall] - x[wall] ? lo[wall] : hi[wall];
    EXPECT_NEAR(r.point[wall], bound, tau * d);
    if (margin > 3 * tau * d) worst_inside = std::max(worst_inside, e);
  }
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(worst_inside, 0.05);
}

// A probe whose map holds a smooth radiance and distances with some +inf (environment) texels.
DistanceProbe MixedProbe(int n, const glm::dvec3& o) {
  return FillProbe(n, o, [](const glm::dvec3& d, float* px) {
    for (int c = 0; c < 3; ++c) px[c] = float(1.0 + 0.5 * std::sin(3 * d.x + c) * d.y + d.z);
    px[3] = d.y > 0.3 ? std::numeric_limits<float>::infinity() : float(2.0 + d.x + 0.5 * d.z);
  });
}

// From the probe point itself: the plain bilinear cube lookup along s (envmap::SampleBilinear,
// bit for bit), the hit at the interpolated distance (1/D bilinear), the environment where s
// sees only environment texels.
TEST(ProbeTest, LookupFromTheProbePointIsThePlainCubeLookup) {
  const int n = 32;
  const glm::dvec3 o(0.5, -0.25, 2.0);
  const DistanceProbe probe = MixedProbe(n, o);
  std::mt19937_64 rng(4);
  std::vector<glm::dvec3> dirs = {{1, 0, 0},  {0, -1, 0}, {0, 0, -1},    {1, 1, 1},
                                  {-1, 1, 0}, {1, -1, 1}, {0, -1, 1e-9}, {0.3, -2, 5}};
  for (int k = 0; k < 3000; ++k) dirs.push_back(RandomUnit(rng) * 3.0);
  int env = 0;
  for (const glm::dvec3& s : dirs) {
    const ProbeLookup r = TraceProbe(probe, o, s);
    float ref[4];
    envmap::SampleBilinear(probe.map, s, ref);
    const envmap::BilinearFootprint f = envmap::LocateBilinear(probe.map, s);
    double w = 0;
    bool corner = false;
    for (int t = 0; t < 4; ++t) {
      corner |= !f.texel[t];
      if (f.texel[t] && std::isfinite(f.texel[t][3])) w += f.weight[t] / f.texel[t][3];
    }
    if (w == 0) {
      ++env;
      EXPECT_EQ(r.hit, ProbeHit::environment);
      continue;
    }
    ASSERT_EQ(r.hit, ProbeHit::surface);
    // Bit for bit, but at the cube's corners (the weights renormalised before the sum there).
    for (int c = 0; c < 3; ++c) {
      if (corner) {
        EXPECT_NEAR(r.radiance[c], ref[c], 1e-6 * std::abs(ref[c]));
      } else {
        EXPECT_EQ(r.radiance[c], ref[c]);
      }
    }
    const glm::dvec3 x = o + glm::normalize(s) / w;
    EXPECT_LT(glm::length(r.point - x), 1e-6 * glm::length(x - o));
  }
  EXPECT_GT(env, 100);
}

// A sphere of radius R around o (1/D exact everywhere): from any point inside, the hit is the
// ray's exit point. The search converges to |q| within kTolerance = 1e-5 of R: along the ray
// that is 1e-5 R / cos(beta), beta the angle between the ray and the radius at the exit.
TEST(ProbeTest, SphereAroundTheProbePointHitsTheExitPoint) {
  const double radius = 2.0;
  const glm::dvec3 o(0.3, -0.2, 0.1);
  const DistanceProbe probe = MakeProbe(16, o, [&](const glm::dvec3& x, const glm::dvec3& d) {
    return InsideSphere(o, radius, x, d);
  });
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const glm::dvec3 e = RandomUnit(rng);
    // Anywhere inside, a third of them within 1% of the sphere.
    const double r = radius * (k % 3 == 0 ? 0.99 + 0.0099 * u(rng) : 0.99 * u(rng));
    const glm::dvec3 p = o + r * e;
    glm::dvec3 s = RandomUnit(rng);
    if (k % 50 == 1) s = e;                            // radially outward
    if (k % 50 == 2) s = -e;                           // through o
    if (k % 50 == 3) s = -e + 1e-9 * RandomUnit(rng);  // nearly through o
    const double t = InsideSphere(o, radius, p, s);
    const glm::dvec3 x = p + t * s;
    const double cos_beta = glm::dot(x - o, s) / radius;
    const ProbeLookup l = TraceProbe(probe, p, s);
    ASSERT_EQ(l.hit, ProbeHit::surface);
    EXPECT_NEAR(glm::length(l.point - o), radius, 1.02e-5 * radius);
    EXPECT_LT(glm::length(l.point - x), 1.02e-5 * radius / std::max(cos_beta, 1e-3) + 1e-12);
    // On the ray, ahead of p.
    EXPECT_GT(glm::dot(l.point - p, s), 0.0);
    EXPECT_LT(glm::length(glm::cross(l.point - p, s)), 1e-9 * radius);
  }
  // From outside the sphere: p is behind the stored surface.
  EXPECT_EQ(TraceProbe(probe, o + glm::dvec3(0, 0, 2.5), {0, 0, -1}).hit, ProbeHit::unconverged);
}

// The floor and a box standing on it at N = 256, rays from points within 0.4 of o in all
// directions, against the exact first hit: the method's accuracy where the exact hit point is
// visible from o (elsewhere the probe has not seen it). Measured on 20000 rays: of the visible
// hits 99.0% within a texel angle at the hit's distance, 0.32% missed (a step over the
// crossing, near the box's corners: the environment instead; 0.72% with 8 steps, 0.15% with
// 32), 0.11% unconverged (rays that graze the box's silhouette); of the rays that meet nothing
// 3% find the box's silhouette where the exact ray passes behind it (a disocclusion; with three
// depth layers 0.21%: tests/scene/probe_layers_test.cpp, DisocclusionsOfOneLayerAndOfThree).
TEST(ProbeTest, FloorAndBoxAgainstTheExactFirstHit) {
  auto scene = [](const glm::dvec3& x, const glm::dvec3& d) {
    return std::min(Floor(x, d), SolidBox({0.6, -1.0, -0.5}, {1.6, 0.2, 0.5}, x, d));
  };
  const int n = 256;
  const DistanceProbe probe = MakeProbe(n, glm::dvec3(0), scene);
  const double tau = TexelAngle(n);
  std::mt19937_64 rng(3);
  int visible = 0, good = 0, missed = 0, unconverged = 0, env = 0, env_good = 0;
  for (int k = 0; k < 20000; ++k) {
    const glm::dvec3 p = RandomInBall(rng, 0.4), s = RandomUnit(rng);
    const double t = scene(p, s);
    const ProbeLookup r = TraceProbe(probe, p, s);
    if (!std::isfinite(t)) {
      ++env;
      env_good += r.hit == ProbeHit::environment;
      continue;
    }
    const glm::dvec3 x = p + t * s;
    const double d = glm::length(x);
    if (std::abs(scene(glm::dvec3(0), x / d) - d) > 1e-6 * d) continue;
    ++visible;
    missed += r.hit == ProbeHit::environment;
    unconverged += r.hit == ProbeHit::unconverged;
    good += r.hit == ProbeHit::surface && glm::length(r.point - x) < tau * d;
  }
  EXPECT_GT(good, 0.985 * visible);
  EXPECT_LT(missed, 0.005 * visible);
  EXPECT_LT(unconverged, 0.004 * visible);
  EXPECT_GT(env_good, 0.95 * env);
}

// Anything: random points (inside and outside the stored surface, far away, at o), directions
// (tiny, huge, axis-aligned, parallel and anti-parallel to p - o), texels (random, +-inf, NaN,
// 0, negative, denormal): a valid result, never a NaN or an infinity.
TEST(ProbeTest, PropertyAlwaysFiniteAndValid) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const float specials[] = {std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN(),
                            0.0f,
                            -1.0f,
                            1e-40f,
                            1e-30f,
                            3e38f,
                            -3e38f};
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (int m = 0; m < 40; ++m) {
    const int n = 1 + m % 9;
    DistanceProbe probe;
    probe.center = m % 4 == 0 ? glm::dvec3(0) : RandomUnit(rng) * (m * 10.0);
    probe.map = envmap::MakeCubeMap(n, 4);
    const double corrupt = (m % 5) * 0.1;
    for (auto& face : probe.map.faces) {
      for (std::size_t k = 0; k < face.size(); ++k) {
        if (u(rng) < corrupt) {
          face[k] = specials[rng() % std::size(specials)];
        } else {
          face[k] = k % 4 == 3 ? float(std::exp(8 * u(rng) - 4)) : float(u(rng) * 10);
        }
      }
    }
    for (int k = 0; k < 600; ++k) {
      glm::dvec3 p;
      switch (k % 6) {
        case 0:
          p = probe.center;
          break;
        case 1:
          p = probe.center + RandomUnit(rng) * 1e-12;
          break;
        case 2:
          p = probe.center + RandomUnit(rng) * std::exp(10 * u(rng) - 5);
          break;
        case 3:
          p = RandomUnit(rng) * 1e6;
          break;
        case 4:
          p = RandomUnit(rng) * 1e300;
          break;
        default:
          p = probe.center + glm::dvec3(rng() % 3, 0, 0);
          break;
      }
      glm::dvec3 s = RandomUnit(rng);
      switch ((k / 6) % 8) {
        case 0:
          s *= 1e-300;
          break;
        case 1:
          s *= 1e300;
          break;
        case 2:
          s = glm::dvec3(0, 0, 0);
          s[rng() % 3] = u(rng) < 0.5 ? -1 : 1;
          break;
        case 3:
          s = p - probe.center;
          break;
        case 4:
          s = probe.center - p;
          break;
        case 5:
          s = (probe.center - p) + 1e-13 * RandomUnit(rng);
          break;
        default:
          break;
      }
      const ProbeLookup r = TraceProbe(probe, p, s);
      ASSERT_TRUE(r.hit == ProbeHit::surface || r.hit == ProbeHit::environment ||
                  r.hit == ProbeHit::unconverged);
      ASSERT_TRUE(Finite(r.radiance)) << m << " " << k;
      ASSERT_TRUE(Finite(r.point)) << m << " " << k;
    }
    // Invalid input: the environment.
    EXPECT_EQ(TraceProbe(probe, {kNaN, 0, 0}, {1, 0, 0}).hit, ProbeHit::environment);
    EXPECT_EQ(TraceProbe(probe, {0, 0, 0}, {0, kInf, 0}).hit, ProbeHit::environment);
    EXPECT_EQ(TraceProbe(probe, {0, 0, 0}, {0, 0, 0}).hit, ProbeHit::environment);
  }
  // p - o overflows: the environment.
  DistanceProbe far = MakeProbe(4, glm::dvec3(-1.5e308, 0, 0), Floor);
  EXPECT_EQ(TraceProbe(far, {1.5e308, 0, 0}, {1, 0, 0}).hit, ProbeHit::environment);
  // Maps that are not probes: the environment.
  DistanceProbe empty;
  EXPECT_EQ(TraceProbe(empty, {0.1, 0, 0}, {1, 0, 0}).hit, ProbeHit::environment);
  DistanceProbe rgb;
  rgb.map = envmap::MakeCubeMap(4, 3);
  EXPECT_EQ(TraceProbe(rgb, {0.1, 0, 0}, {1, 0, 0}).hit, ProbeHit::environment);
  DistanceProbe torn = MakeProbe(4, glm::dvec3(0), Floor);
  torn.map.faces[3].pop_back();
  EXPECT_EQ(TraceProbe(torn, {0.1, 0, 0}, {0, -1, 0}).hit, ProbeHit::environment);
}

// ---- The acceleration data (MakeDistanceProbe) ---------------------------------------------

// The probes of the tests above, and maps with random and special distances.
std::vector<DistanceProbe> TestProbes() {
  std::vector<DistanceProbe> probes;
  probes.push_back(MakeProbe(64, glm::dvec3(0), Floor));
  const glm::dvec3 lo(-1.0, -1.2, -0.9), hi(1.3, 1.1, 1.4), o(0.1, -0.05, 0.2);
  probes.push_back(MakeProbe(
      64, o, [&](const glm::dvec3& x, const glm::dvec3& d) { return InsideBox(lo, hi, x, d); }));
  probes.push_back(MixedProbe(32, {0.5, -0.25, 2.0}));
  probes.push_back(MakeProbe(16, {0.3, -0.2, 0.1}, [](const glm::dvec3& x, const glm::dvec3& d) {
    return InsideSphere({0.3, -0.2, 0.1}, 2.0, x, d);
  }));
  // A face size that is not a multiple of the blocks', and the floor and box at N = 256.
  probes.push_back(MakeProbe(37, glm::dvec3(0), [](const glm::dvec3& x, const glm::dvec3& d) {
    return std::min(Floor(x, d), SolidBox({0.6, -1.0, -0.5}, {1.6, 0.2, 0.5}, x, d));
  }));
  probes.push_back(MakeProbe(256, glm::dvec3(0), [](const glm::dvec3& x, const glm::dvec3& d) {
    return std::min(Floor(x, d), SolidBox({0.6, -1.0, -0.5}, {1.6, 0.2, 0.5}, x, d));
  }));
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const float specials[] = {std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN(),
                            0.0f,
                            -1.0f,
                            1e-40f,
                            1e-30f,
                            3e38f};
  for (int n : {1, 2, 3, 5, 8, 9, 17}) {
    DistanceProbe probe;
    probe.center = RandomUnit(rng) * 3.0;
    probe.map = envmap::MakeCubeMap(n, 4);
    for (auto& face : probe.map.faces) {
      for (std::size_t k = 0; k < face.size(); ++k) {
        face[k] = k % 4 != 3     ? float(u(rng))
                  : u(rng) < 0.2 ? specials[rng() % std::size(specials)]
                                 : float(std::exp(6 * u(rng) - 3));
      }
    }
    probes.push_back(probe);
  }
  return probes;
}

// What the lookups read in unit direction d: the bilinear 1/D (envmap::LocateBilinear's taps,
// 1/Z over what was seen) and the 1/Z of the texel whose cell holds d.
double BilinearInverse(const envmap::CubeMap& map, const glm::dvec3& d) {
  const envmap::BilinearFootprint f = envmap::LocateBilinear(map, d);
  double w = 0;
  for (int k = 0; k < 4; ++k) {
    const float z = f.texel[k] ? f.texel[k][3] : 0.0f;
    if (z > 0 && std::isfinite(z)) w += f.weight[k] / double(std::max(z, 1e-30f));
  }
  return w;
}

double NearestInverse(const envmap::CubeMap& map, const glm::dvec3& d) {
  int face, col, row;
  envmap::DirectionToCubeTexel(d, map.size, &face, &col, &row);
  const float z = map.texel(face, col, row)[3];
  return z > 0 && std::isfinite(z) ? 1.0 / double(std::max(z, 1e-30f)) : 0.0;
}

// The coarse level bounds every 1/D the lookups can read: for random directions, directions on
// and next to cube edges and corners, and each perturbed by up to 1e-5 (the search locates its
// samples in float), the bound is at least the bilinear and the nearest 1/D there. And it is
// tight enough to clear the sky: above the floor it is 0.
TEST(ProbeTest, CoarseBoundIsConservative) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const DistanceProbe& bare : TestProbes()) {
    const DistanceProbe probe = MakeDistanceProbe(bare.center, bare.map);
    ASSERT_EQ(probe.acceleration.size, bare.map.size);
    int checked = 0, low = 0;
    for (int k = 0; k < 20000; ++k) {
      glm::dvec3 d = RandomUnit(rng);
      const double major = std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)});
      auto sign = [&] { return u(rng) > 0 ? 1.0 : -1.0; };
      if (k % 3 == 1) d[rng() % 3] = sign() * major;            // two major components: an edge
      if (k % 3 == 2) d = glm::dvec3(sign(), sign(), sign());   // a corner
      d = glm::normalize(d + 1e-7 * u(rng) * RandomUnit(rng));  // on or next to them
      const double w = std::max(BilinearInverse(probe.map, d), NearestInverse(probe.map, d));
      for (int j = 0; j < 3; ++j) {
        const glm::vec3 near(d + 1e-5 * std::abs(u(rng)) * RandomUnit(rng));
        const double bound = ProbeCoarseBound(probe, near);
        ++checked;
        if (!(bound >= w)) ++low;
      }
    }
    EXPECT_EQ(low, 0) << "face size " << probe.map.size << ", " << checked << " directions";
  }
  // The floor seen from o = 0 at N = 256: every direction 0.15 above the horizon sees only the
  // environment all around (blocks of 2.8 degrees, cells of about 3.6).
  const DistanceProbe floor =
      MakeDistanceProbe(glm::dvec3(0), MakeProbe(256, glm::dvec3(0), Floor).map);
  for (int k = 0; k < 2000; ++k) {
    const glm::dvec3 d = RandomUnit(rng);
    if (d.y > 0.15) {
      EXPECT_EQ(ProbeCoarseBound(floor, glm::vec3(d)), 0.0f);
    }
  }
  // Without acceleration data: no bound; any direction is a valid query.
  EXPECT_EQ(ProbeCoarseBound(DistanceProbe{}, {0, 1, 0}), std::numeric_limits<float>::infinity());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const glm::vec3 d : {glm::vec3(1e30f, -1e30f, 0), glm::vec3(nan, 0, 1), glm::vec3(0)}) {
    EXPECT_GE(ProbeCoarseBound(floor, d), 0.0f);
  }
}

// Random rays against a probe: from points near its centre, at it, far away, behind its
// surface; random, axis-aligned, radial, nearly radial, tiny and huge directions.
struct Ray {
  glm::dvec3 p, s;
};
std::vector<Ray> TestRays(const DistanceProbe& probe, std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Ray> rays;
  for (int k = 0; k < count; ++k) {
    const glm::dvec3 o = probe.center;
    glm::dvec3 p = o + RandomInBall(rng, 1.5);
    if (k % 7 == 1) p = o;
    if (k % 7 == 2) p = o + RandomUnit(rng) * 1e-12;
    if (k % 7 == 3) p = o + RandomUnit(rng) * std::exp(8 * u(rng) - 4);
    if (k % 7 == 4) p = RandomUnit(rng) * (k % 2 ? 1e6 : 1e300);
    glm::dvec3 s = RandomUnit(rng);
    if (k % 11 == 1) s = glm::dvec3(0), s[rng() % 3] = u(rng) < 0.5 ? -1 : 1;
    if (k % 11 == 2) s = p - o;
    if (k % 11 == 3) s = o - p;
    if (k % 11 == 4) s = (o - p) + 1e-9 * RandomUnit(rng);
    if (k % 11 == 5) s *= k % 2 ? 1e-200 : 1e200;
    // Ties between the major components (cube edges and corners), from p and from o.
    if (k % 11 == 6) s = glm::dvec3(rng() % 3 - 1.0, rng() % 3 - 1.0, u(rng) < 0.5 ? -1 : 1);
    if (k % 11 == 7) p = o, s = glm::dvec3(u(rng) < 0.5 ? -1 : 1, u(rng) < 0.5 ? -1 : 1, u(rng));
    rays.push_back({p, s});
  }
  return rays;
}

// The acceleration data changes what is read, not what is returned: on the probes above,
// lookups with and without it are the same bit for bit (hit, radiance, point).
TEST(ProbeTest, AccelerationChangesNoResult) {
  std::mt19937_64 rng(10);
  for (const DistanceProbe& bare : TestProbes()) {
    const DistanceProbe fast = MakeDistanceProbe(bare.center, bare.map);
    int differ = 0, hits = 0;
    const std::vector<Ray> rays = TestRays(bare, rng, bare.map.size >= 256 ? 20000 : 6000);
    for (const Ray& r : rays) {
      const ProbeLookup a = TraceProbe(fast, r.p, r.s), b = TraceProbe(bare, r.p, r.s);
      hits += a.hit == ProbeHit::surface;
      differ += a.hit != b.hit || std::memcmp(&a.radiance, &b.radiance, sizeof a.radiance) != 0 ||
                std::memcmp(&a.point, &b.point, sizeof a.point) != 0;
    }
    EXPECT_EQ(differ, 0) << "face size " << bare.map.size;
    if (bare.map.size >= 16) {
      EXPECT_GT(hits, int(rays.size()) / 10) << "face size " << bare.map.size;
    }
  }
}

// Acceleration data that does not match the map (another size, torn arrays) is not used: the
// lookup reads the map, as without it.
TEST(ProbeTest, MismatchedAccelerationIsIgnored) {
  const DistanceProbe bare = MakeProbe(32, glm::dvec3(0), Floor);
  DistanceProbe other = bare;
  other.acceleration =
      MakeDistanceProbe(glm::dvec3(0), MakeProbe(16, glm::dvec3(0), Floor).map).acceleration;
  DistanceProbe torn = MakeDistanceProbe(bare.center, bare.map);
  torn.acceleration.max_inverse.pop_back();
  DistanceProbe torn_z = MakeDistanceProbe(bare.center, bare.map);
  torn_z.acceleration.z.resize(7);
  std::mt19937_64 rng(11);
  for (const Ray& r : TestRays(bare, rng, 2000)) {
    const ProbeLookup want = TraceProbe(bare, r.p, r.s);
    for (const DistanceProbe* probe : {&other, &torn, &torn_z}) {
      const ProbeLookup got = TraceProbe(*probe, r.p, r.s);
      ASSERT_EQ(got.hit, want.hit);
      ASSERT_EQ(std::memcmp(&got.point, &want.point, sizeof got.point), 0);
    }
  }
  // Maps that are not probes get none, and look up as before: the environment.
  EXPECT_EQ(MakeDistanceProbe({0, 0, 0}, envmap::MakeCubeMap(4, 3)).acceleration.size, 0);
  EXPECT_EQ(MakeDistanceProbe({0, 0, 0}, envmap::CubeMap{}).acceleration.size, 0);
  const DistanceProbe rgb = MakeDistanceProbe({0, 0, 0}, envmap::MakeCubeMap(4, 3));
  EXPECT_EQ(TraceProbe(rgb, {0.1, 0, 0}, {1, 0, 0}).hit, ProbeHit::environment);
}

}  // namespace
}  // namespace lensmap::scene
