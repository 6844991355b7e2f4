// Mray/s of the exact reference (Embree 3): a glass icosphere (81920 triangles) under the
// courtyard environment, 640x480 at 4 samples per pixel, on 1 and 2 threads; plain (first-entry
// Fresnel), with dispersion (three traces per glass sample) and with the Fresnel split. The
// Embree build is done once outside the timed loop (and reported as build_ms).
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "bench_util.h"
#include "envmap/layout.h"
#include "mesh/primitives.h"
#include "reference/raytrace.h"
#include "render/renderer.h"

namespace {

using namespace lensmap;

using bench::Courtyard;

scene::Scene GlassSphere(float abbe) {
  scene::Scene s;
  s.camera.position = {0, 0.5, 4};
  s.camera.width = 640;
  s.camera.height = 480;
  s.environment = Courtyard();
  scene::Glass g;
  g.ior = 1.5f;
  g.abbe = abbe;
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(1.2, 6), g));
  return s;
}

void BM_Reference(benchmark::State& state, float abbe, bool split) {
  const scene::Scene scene = GlassSphere(abbe);
  const reference::Tracer tracer = reference::Tracer::Create(scene).value();
  render::RenderSettings rs;
  rs.spp = 4;
  rs.threads = int(state.range(0));
  reference::RaytraceOptions opt;
  opt.fresnel_split = split;
  long long rays = 0;
  reference::RaytraceStats st;
  for (auto _ : state) {
    auto f = tracer.Render(rs, opt, nullptr, &st);
    benchmark::DoNotOptimize(f);
    rays += st.rays;
  }
  state.counters["Mray_per_s"] =
      benchmark::Counter(double(rays) * 1e-6, benchmark::Counter::kIsRate);
  state.counters["rays_per_sample"] = double(st.rays) / (640.0 * 480 * rs.spp);
  state.counters["build_ms"] = tracer.build_seconds() * 1e3;
}

void Register() {
  struct Case {
    const char* name;
    float abbe;
    bool split;
  };
  const Case cases[] = {{"glass_sphere/640x480/spp4", 0, false},
                        {"glass_sphere_dispersion/640x480/spp4", 40, false},
                        {"glass_sphere_split/640x480/spp4", 0, true}};
  for (const Case& c : cases) {
    benchmark::RegisterBenchmark(c.name,
                                 [c](benchmark::State& st) { BM_Reference(st, c.abbe, c.split); })
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  Register();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
