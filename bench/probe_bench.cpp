// ns per near-field lookup (scene::TraceProbe) on a 256 face-size probe of a floor and a box,
// for random rays from points near the probe point (as from the surface of a glass object
// around it), with the probe's acceleration data and without ("bare"), against one plain
// bilinear lookup of the same cube; the time to build the acceleration data. Counters: the
// share of lookups that hit the stored surface, met the environment, or did not converge.
// Layered: the same scene with 1, 2 and 3 depth layers (the box's near and far sides, the floor
// behind it; scene/probe.h ProbeLayers), the cost of a lookup per layer searched, and
// MakeDistanceProbe with the layers.
#include <benchmark/benchmark.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "scene/probe.h"

namespace {

using namespace lensmap;

constexpr int kFaceSize = 256;
constexpr int kRays = 1 << 14;

// The floor y = -1 and the box [0.6, 1.6] x [-1, 0.2] x [-0.5, 0.5] standing on it: the
// distance from x along the unit d to the first of them (+inf: none).
double Scene(const glm::dvec3& x, const glm::dvec3& d) {
  double t = d.y < 0.0 ? (-1.0 - x.y) / d.y : std::numeric_limits<double>::infinity();
  const glm::dvec3 lo(0.6, -1.0, -0.5), hi(1.6, 0.2, 0.5);
  double t0 = 0.0, t1 = t;
  for (int k = 0; k < 3 && t0 <= t1; ++k) {
    const double a = (lo[k] - x[k]) / d[k], b = (hi[k] - x[k]) / d[k];
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  return t0 <= t1 ? t0 : t;
}

// The probe at the origin, its texels from Scene: a checkerboard floor and a grey box.
const envmap::CubeMap& ProbeMap() {
  static const envmap::CubeMap map = [] {
    envmap::CubeMap m = envmap::MakeCubeMap(kFaceSize, 4);
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < kFaceSize; ++j) {
        for (int i = 0; i < kFaceSize; ++i) {
          const glm::dvec3 d = glm::normalize(envmap::CubeTexelToDirection(f, i, j, kFaceSize));
          const double t = Scene(glm::dvec3(0), d);
          float* px = m.texel(f, i, j);
          const bool checker =
              std::isfinite(t) && (int(std::floor(4 * (t * d.x)) + std::floor(4 * (t * d.z))) & 1);
          px[0] = px[1] = px[2] = checker ? 0.8f : 0.2f;
          px[3] = float(t);
        }
      }
    }
    return m;
  }();
  return map;
}

// As baked (scene::MakeDistanceProbe, with the acceleration data), or the bare map.
const scene::DistanceProbe& Probe(bool accelerated = true) {
  static const scene::DistanceProbe fast = scene::MakeDistanceProbe(glm::dvec3(0), ProbeMap());
  static const scene::DistanceProbe bare = [] {
    scene::DistanceProbe pr;
    pr.map = ProbeMap();
    return pr;
  }();
  return accelerated ? fast : bare;
}

// Every crossing of the ray from the origin along d with the box and the floor, nearest first:
// the box's entry and exit, the floor (behind the box, or alone).
std::vector<double> Crossings(const glm::dvec3& d) {
  std::vector<double> t;
  const glm::dvec3 lo(0.6, -1.0, -0.5), hi(1.6, 0.2, 0.5);
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3 && t0 <= t1; ++k) {
    const double a = lo[k] / d[k], b = hi[k] / d[k];
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  if (t0 < t1 && t0 > 0.0) t.insert(t.end(), {t0, t1});
  if (d.y < 0.0) {
    const double f = -1.0 / d.y;
    if (t.empty() || f > t.back()) t.push_back(f);
  }
  return t;
}

// The layers of the floor and box scene: layer 0 as ProbeMap (radiance alike), then the further
// crossings, with surfaces (the floor object 0, diffuse; the box object 1, glass).
struct LayerData {
  std::vector<envmap::CubeMap> deeper;
  std::vector<std::vector<scene::ProbeSurface>> surfaces;
};
LayerData Layers(int layers) {
  LayerData l;
  const std::size_t n2 = std::size_t(kFaceSize) * kFaceSize;
  l.deeper.assign(layers - 1, envmap::MakeCubeMap(kFaceSize, 4));
  l.surfaces.assign(layers, std::vector<scene::ProbeSurface>(6 * n2));
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < kFaceSize; ++j) {
      for (int i = 0; i < kFaceSize; ++i) {
        const glm::dvec3 d = glm::normalize(envmap::CubeTexelToDirection(f, i, j, kFaceSize));
        const std::vector<double> c = Crossings(d);
        const bool box = c.size() >= 2;
        for (int k = 0; k < layers && k < int(c.size()); ++k) {
          const bool on_box = box && k < 2;
          l.surfaces[k][f * n2 + std::size_t(j) * kFaceSize + i].id = scene::ProbeSurface::Pack(
              on_box ? 1 : 0, on_box ? scene::SurfaceKind::glass : scene::SurfaceKind::diffuse);
          if (k == 0) continue;
          float* px = l.deeper[k - 1].texel(f, i, j);
          px[0] = px[1] = px[2] = 0.5f;
          px[3] = float(c[k]);
        }
        for (int k = std::max<int>(1, int(c.size())); k < layers; ++k) {
          float* px = l.deeper[k - 1].texel(f, i, j);
          px[0] = px[1] = px[2] = 0.0f;
          px[3] = std::numeric_limits<float>::infinity();
        }
      }
    }
  }
  return l;
}

// The probe with `layers` layers (1: ProbeMap with its surfaces).
const scene::DistanceProbe& LayeredProbe(int layers) {
  static std::vector<scene::DistanceProbe> probes(4);
  scene::DistanceProbe& p = probes[layers];
  if (p.map.size == 0) {
    LayerData l = Layers(layers);
    p = scene::MakeDistanceProbe(glm::dvec3(0), ProbeMap(), std::move(l.deeper),
                                 std::move(l.surfaces));
  }
  return p;
}

struct Rays {
  std::vector<glm::dvec3> p, s;
};

// Origins in the ball of radius 0.4 around the probe point, directions uniform.
const Rays& RandomRays() {
  static const Rays rays = [] {
    Rays r;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto unit = [&] {
      for (;;) {
        const glm::dvec3 v(g(rng), g(rng), g(rng));
        if (glm::length(v) > 1e-3) return glm::normalize(v);
      }
    };
    for (int k = 0; k < kRays; ++k) {
      r.p.push_back(unit() * (0.4 * std::cbrt(u(rng))));
      r.s.push_back(unit());
    }
    return r;
  }();
  return rays;
}

// Coherent rays, as a renderer sends them: a 128 x 128 raster of camera rays from (0, 0.5, 4)
// reflected off the sphere of radius 0.4 around the probe point, in scanline order.
const Rays& CoherentRays() {
  static const Rays rays = [] {
    Rays r;
    const glm::dvec3 eye(0, 0.5, 4);
    const glm::dvec3 fwd = glm::normalize(-eye), right = glm::normalize(glm::cross(fwd, {0, 1, 0}));
    const glm::dvec3 up = glm::cross(right, fwd);
    for (int j = 0; int(r.p.size()) < kRays; j = (j + 1) % 128) {
      for (int i = 0; i < 128; ++i) {
        const double a = 0.12 * ((i + 0.5) / 64 - 1), b = 0.12 * ((j + 0.5) / 64 - 1);
        const glm::dvec3 d = glm::normalize(fwd + a * right - b * up);
        const double h = glm::dot(eye, d), c = glm::dot(eye, eye) - 0.16, disc = h * h - c;
        if (disc <= 0) continue;
        const glm::dvec3 x = eye + (-h - std::sqrt(disc)) * d, n = x / 0.4;
        r.p.push_back(x);
        r.s.push_back(d - 2 * glm::dot(d, n) * n);
      }
    }
    r.p.resize(kRays);
    r.s.resize(kRays);
    return r;
  }();
  return rays;
}

void BM_TraceProbe(benchmark::State& state, bool coherent, bool accelerated) {
  const scene::DistanceProbe& probe = Probe(accelerated);
  const Rays& rays = coherent ? CoherentRays() : RandomRays();
  int k = 0;
  long long counts[3] = {0, 0, 0};
  for (auto _ : state) {
    const scene::ProbeLookup r = scene::TraceProbe(probe, rays.p[k], rays.s[k]);
    benchmark::DoNotOptimize(r);
    ++counts[int(r.hit)];
    k = (k + 1) & (kRays - 1);
  }
  const double n = double(state.iterations());
  state.counters["surface"] = double(counts[int(scene::ProbeHit::surface)]) / n;
  state.counters["environment"] = double(counts[int(scene::ProbeHit::environment)]) / n;
  state.counters["unconverged"] = double(counts[int(scene::ProbeHit::unconverged)]) / n;
}

void BM_TraceLayers(benchmark::State& state, bool coherent) {
  const int layers = int(state.range(0));
  const scene::DistanceProbe& probe = LayeredProbe(layers);
  const Rays& rays = coherent ? CoherentRays() : RandomRays();
  int k = 0;
  long long counts[3] = {0, 0, 0};
  for (auto _ : state) {
    const scene::ProbeLookup r = scene::TraceProbe(probe, rays.p[k], rays.s[k]);
    benchmark::DoNotOptimize(r);
    ++counts[int(r.hit)];
    k = (k + 1) & (kRays - 1);
  }
  const double n = double(state.iterations());
  state.counters["layers"] = probe.layer_count();
  state.counters["surface"] = double(counts[int(scene::ProbeHit::surface)]) / n;
  state.counters["environment"] = double(counts[int(scene::ProbeHit::environment)]) / n;
  state.counters["unconverged"] = double(counts[int(scene::ProbeHit::unconverged)]) / n;
}

// Baseline: one seamless bilinear lookup of the same 4-channel cube along s.
void BM_PlainLookup(benchmark::State& state) {
  const scene::DistanceProbe& probe = Probe();
  const Rays& rays = RandomRays();
  int k = 0;
  float out[4];
  for (auto _ : state) {
    envmap::SampleBilinear(probe.map, rays.s[k], out);
    benchmark::DoNotOptimize(out);
    k = (k + 1) & (kRays - 1);
  }
}

// Building the acceleration data of the probe (what a bake or a loader adds).
void BM_MakeDistanceProbe(benchmark::State& state) {
  const envmap::CubeMap& map = ProbeMap();
  for (auto _ : state) {
    scene::DistanceProbe probe = scene::MakeDistanceProbe(glm::dvec3(0), map);
    benchmark::DoNotOptimize(probe);
  }
}

BENCHMARK_CAPTURE(BM_TraceProbe, random, false, true)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_TraceProbe, coherent, true, true)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_TraceProbe, random_bare, false, false)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_TraceProbe, coherent_bare, true, false)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_TraceLayers, random, false)->DenseRange(1, 3)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_TraceLayers, coherent, true)->DenseRange(1, 3)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_PlainLookup)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_MakeDistanceProbe)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
