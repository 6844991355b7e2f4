// The near field's costs: baking a probe (6 x 256^2 faces of a 100k-triangle scene, on 1 and 2
// threads) and what the probe lookups add to a glass and a mirror render (1 thread, 640x360,
// spp 4, near field on against off).
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "bench_util.h"
#include "envmap/layout.h"
#include "mesh/primitives.h"
#include "nearfield/bake.h"
#include "render/renderer.h"

namespace {

using namespace lensmap;

using bench::Courtyard;

mesh::TriangleMesh Moved(mesh::TriangleMesh m, const glm::dvec3& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

// A ball of `material` (5120 triangles) by a diffuse torus of 96000 triangles on a floor.
scene::Scene MakeScene(const scene::Material& material) {
  scene::Scene s;
  s.camera.position = {0, 1.6, 5.5};
  s.camera.look_at = {0, 0.7, 0};
  s.camera.width = 640;
  s.camera.height = 360;
  s.environment = Courtyard();
  s.objects.push_back(
      scene::MakeObject("ball", Moved(*mesh::Sphere(1, 4), {-0.8, 1, 0}), material));
  s.objects.push_back(scene::MakeObject(
      "ring", Moved(*mesh::Torus(0.6, 0.2, 400, 120), {1.3, 0.75, 0.6}), scene::Diffuse{}));
  s.objects.push_back(scene::MakeObject("floor", Moved(*mesh::Box({8, 0.05, 8}), {0, -0.025, 0}),
                                        scene::Diffuse{}));
  return s;
}

void BM_BakeProbe(benchmark::State& state) {
  const scene::Scene s = MakeScene(scene::Mirror{});
  nearfield::ProbePlan plan;
  plan.object = 0;
  plan.center = {-0.8, 1, 0};
  plan.face_size = int(state.range(1));
  nearfield::BakeSettings settings;
  settings.threads = int(state.range(0));
  for (auto _ : state) {
    auto probe = nearfield::BakeProbe(s, plan, settings);
    benchmark::DoNotOptimize(probe);
  }
  state.counters["triangles"] = 101120;
}
BENCHMARK(BM_BakeProbe)
    ->Args({1, 256})
    ->Args({2, 256})
    ->Args({2, 64})
    ->Args({2, 1024})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// range(0): 0 glass exact, 1 glass paraxial, 2 mirror; range(1): near field on.
void BM_RenderNearField(benchmark::State& state) {
  scene::Glass glass;
  scene::Scene s =
      MakeScene(state.range(0) == 2 ? scene::Material(scene::Mirror{}) : scene::Material(glass));
  if (std::holds_alternative<scene::Glass>(s.objects[0].material)) {
    // The lattice of lenses needs curvature: the sphere's, 1 / radius.
    s.objects[0].curvature.assign(s.objects[0].mesh.positions.size(), 1.0f);
  }
  if (state.range(1)) {
    nearfield::NearFieldRequest request;
    auto baked = nearfield::BakeProbes(s, request, {});
    if (!baked) state.SkipWithError(baked.error().message.c_str());
  }
  render::RenderSettings rs;
  rs.threads = 1;
  rs.model = state.range(0) == 0 ? scene::RenderModel::exact : scene::RenderModel::paraxial;
  render::RenderStats stats;
  for (auto _ : state) {
    auto frame = render::Render(s, rs, &stats);
    benchmark::DoNotOptimize(frame);
  }
  state.counters["lookups"] = double(stats.probe_lookups);
  state.counters["ns_per_sample"] = benchmark::Counter(
      640.0 * 360 * 4, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RenderNearField)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
