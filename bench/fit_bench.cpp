// Benchmarks of lib/fit: per-vertex curvature at the default settings (3 rings, degree 2) on
// regular tori of about 10k, 100k and 1M vertices, with 1 and 2 threads (tbb::global_control),
// by the default estimator (estimator:0, positions: no normals), from the torus's exact normals
// (estimator:1) and by the jet alone
// (estimator:3, the fit before issue 28), paired in one run. Run: build/bench/fit_bench
// [--benchmark_filter=...]
// "Time" is wall time, "CPU" the process's CPU time over all threads: on an idle machine
// the wall time with 2 threads is about CPU / 2.
#include <benchmark/benchmark.h>

#include <map>

#include <tbb/global_control.h>

#include "fit/curvature.h"
#include "mesh/primitives.h"

namespace {

using lensmap::mesh::TriangleMesh;

// A torus with segments = 4 rings (square-ish quads), V = segments * rings.
// With `normals`, its exact normals as the file's (what the normals estimator reads).
const TriangleMesh& TorusOf(int rings, bool normals) {
  static std::map<std::pair<int, bool>, TriangleMesh> cache;
  auto it = cache.find({rings, normals});
  if (it == cache.end()) {
    TriangleMesh m = *lensmap::mesh::Torus(2.0, 0.5, 4 * rings, rings);
    if (normals) {
      m.file_normals = m.normals;
      m.file_normal_faces = m.faces;
    }
    it = cache.emplace(std::make_pair(rings, normals), std::move(m)).first;
  }
  return it->second;
}

void BM_Curvature(benchmark::State& state) {
  const int rings = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  lensmap::fit::CurvatureSettings settings;
  settings.estimator = static_cast<lensmap::fit::CurvatureEstimator>(state.range(2));
  const TriangleMesh& m =
      TorusOf(rings, settings.estimator == lensmap::fit::CurvatureEstimator::normals);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  for (auto _ : state) {
    auto field = lensmap::fit::ComputeCurvature(m, settings);
    if (!field) state.SkipWithError(field.error().message.c_str());
    benchmark::DoNotOptimize(field);
  }
  state.counters["vertices"] = static_cast<double>(m.vertex_count());
  state.counters["vertices/s"] = benchmark::Counter(static_cast<double>(m.vertex_count()),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

// rings 50 -> 10'000 vertices, 158 -> 99'856, 500 -> 1'000'000.
BENCHMARK(BM_Curvature)
    ->ArgsProduct({{50, 158, 500}, {1, 2}, {0, 1, 3}})
    ->ArgNames({"torus_rings", "threads", "estimator"})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()  // CPU of all threads: wall time lies on a loaded machine
    ->UseRealTime()
    ->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
