// Benchmarks for lib/envmap on 6 x 1024^2 float faces, 3 channels: the exact symmetry path
// against a plain parallel memcpy of the same faces, the resampling path (an arbitrary
// rotation, 4 x 4 sub-samples per texel), and single lookups. Texels/s are reported as items/s;
// the thread count (1 or 2) is the benchmark argument, enforced with tbb::global_control.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "envmap/layout.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "envmap/transform.h"

namespace {

using namespace lensmap::envmap;

constexpr int kSize = 1024;
constexpr int kChannels = 3;

const CubeMap& Source() {
  static const CubeMap m = [] {
    CubeMap c = MakeCubeMap(kSize, kChannels);
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < kSize; ++j) {
        for (int i = 0; i < kSize; ++i) {
          const glm::dvec3 d = glm::normalize(CubeTexelToDirection(f, i, j, kSize));
          float* t = c.texel(f, i, j);
          for (int k = 0; k < kChannels; ++k) {
            t[k] = static_cast<float>(1.0 + std::sin(7 * d.x + k) * std::cos(5 * d.y - d.z));
          }
        }
      }
    }
    return c;
  }();
  return m;
}

void SetTexels(benchmark::State& state, int size) {
  state.SetItemsProcessed(state.iterations() * 6 * static_cast<int64_t>(size) * size);
  state.SetBytesProcessed(state.iterations() * 6 * static_cast<int64_t>(size) * size * kChannels *
                          static_cast<int64_t>(sizeof(float)));
}

// Baseline: copy every face with memcpy, in the same (face, 32-row block) tasks as the
// symmetry path, into a preallocated destination.
void BM_PlainCopy(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, state.range(0));
  const CubeMap& src = Source();
  CubeMap dst = MakeCubeMap(kSize, kChannels);
  const int blocks = kSize / 32;
  const std::size_t row_floats = static_cast<std::size_t>(kSize) * kChannels;
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<int>(0, 6 * blocks),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int t = r.begin(); t != r.end(); ++t) {
                          const int f = t / blocks, b = t % blocks;
                          const std::size_t off = static_cast<std::size_t>(b) * 32 * row_floats;
                          std::memcpy(dst.faces[f].data() + off, src.faces[f].data() + off,
                                      32 * row_floats * sizeof(float));
                        }
                      });
    benchmark::DoNotOptimize(dst.faces[0].data());
    benchmark::ClobberMemory();
  }
  SetTexels(state, kSize);
}
BENCHMARK(BM_PlainCopy)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The exact path for three kinds of symmetry: 0 = mirror about up (Fig. 5: faces swap, rows
// flip: row copies), 1 = the diagonal mirror (0, 1, 1) (Fig. 6: transposes), 2 = a quarter
// turn about +Y (face permutation, rotations by 90 degrees).
void BM_Symmetry(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, state.range(0));
  const CubeMap& src = Source();
  glm::dmat3 m(1.0);
  switch (state.range(1)) {
    case 0:
      m = MirrorMatrix({0, 1, 0}).value();
      state.SetLabel("mirror_up");
      break;
    case 1:
      m = MirrorMatrix({0, 1, 1}).value();
      state.SetLabel("mirror_diag");
      break;
    default:
      m = RotationMatrix({0, 1, 0}, 90).value();
      state.SetLabel("rot_y90");
      break;
  }
  const SignedPermutation p = *AsCubeSymmetry(m);
  CubeMap dst = MakeCubeMap(kSize, kChannels);
  for (auto _ : state) {
    ApplySymmetry(src, p, &dst);
    benchmark::DoNotOptimize(dst.faces[0].data());
    benchmark::ClobberMemory();
  }
  SetTexels(state, kSize);
}
BENCHMARK(BM_Symmetry)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Resampling: 37 degrees about (1, 2, 3), same size, default 4 x 4 sub-samples.
void BM_ResampleRotation(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, state.range(0));
  const CubeMap& src = Source();
  const glm::dmat3 m = RotationMatrix({1, 2, 3}, 37).value();
  ResampleOptions o;
  o.filter = static_cast<Filter>(state.range(1));
  state.SetLabel(std::string(ToString(o.filter)));
  for (auto _ : state) {
    auto out = ResampleCube(src, m, kSize, o);
    benchmark::DoNotOptimize(out->faces[0].data());
  }
  SetTexels(state, kSize);
}
BENCHMARK(BM_ResampleRotation)
    ->ArgsProduct({{1, 2}, {static_cast<int>(Filter::bilinear)}})
    ->Args({1, static_cast<int>(Filter::lanczos3)})
    ->Args({2, static_cast<int>(Filter::lanczos3)})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Single seamless bilinear lookups with float directions (the renderer's call), one thread:
// 0 = random directions (every lookup a cache miss in the 72 MB map), 1 = a coherent scan of a
// 90-degree view across the +Z/+X edge, 512 x 512 directions row by row.
void BM_SampleBilinear(benchmark::State& state) {
  const CubeMap& src = Source();
  std::vector<glm::vec3> dirs;
  if (state.range(0) == 0) {
    std::mt19937 rng(1);
    std::normal_distribution<float> g;
    dirs.resize(1 << 18);
    for (auto& d : dirs) d = glm::vec3(g(rng), g(rng), g(rng));
    state.SetLabel("random");
  } else {
    for (int y = 0; y < 512; ++y) {
      for (int x = 0; x < 512; ++x) {
        const float a = (x + 0.5f) / 256 - 1, b = (y + 0.5f) / 256 - 1;
        dirs.push_back(glm::vec3(0.7f + a, b, 0.7f - a));
      }
    }
    state.SetLabel("coherent");
  }
  float out[kChannels];
  std::size_t k = 0;
  for (auto _ : state) {
    SampleBilinear(src, dirs[k], out);
    if (++k == dirs.size()) k = 0;
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SampleBilinear)->Arg(0)->Arg(1);

// `lensmap cubemap`'s conversions on a real map: data/envmaps/studio.exr (1024 x 512 lat-long)
// to a 256 cube and back, bilinear, the automatic 4 x 4 sub-samples (the command's defaults).
// Texels/s count output texels.
const LatLongMap& Studio() {
  static const LatLongMap m =
      ReadEnvironment(std::string(LENSMAP_DATA_DIR) + "/envmaps/studio.exr", Layout::latlong)
          ->latlong;
  return m;
}

void BM_LatLongToCube(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, state.range(0));
  const LatLongMap& src = Studio();
  for (auto _ : state) {
    auto out = LatLongToCube(src, 256);
    benchmark::DoNotOptimize(out->faces[0].data());
  }
  state.SetItemsProcessed(state.iterations() * 6 * 256 * 256);
}
BENCHMARK(BM_LatLongToCube)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_CubeToLatLong(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, state.range(0));
  static const CubeMap cube = *LatLongToCube(Studio(), 256);
  for (auto _ : state) {
    auto out = CubeToLatLong(cube, 1024, 512);
    benchmark::DoNotOptimize(out->pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * 1024 * 512);
}
BENCHMARK(BM_CubeToLatLong)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
