// Mpixel-samples/s of the renderer: an environment-only scene, a mirror sphere and a
// 1M-triangle mesh, at two image sizes and two triangle counts, on 1 and 2 threads; the cost
// per triangle of a 1.3M-triangle mirror sphere, its triangles smaller than a pixel; a
// 327,680-triangle glass ball under the lattice of lenses against its mirror twin.
#include <benchmark/benchmark.h>

#include <glm/geometric.hpp>

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "bench_util.h"
#include "builder/prepare.h"
#include "envmap/layout.h"
#include "mesh/primitives.h"
#include "render/renderer.h"

namespace {

using namespace lensmap;

using bench::Courtyard;

// kind: 0 environment only, 1 mirror sphere (81920 triangles), 2 mirror torus of `tris`
// triangles, 3 a textured diffuse floor, 4 mirror sphere of 20 * 4^8 = 1.31M triangles.
scene::Scene MakeScene(int kind, int width, int height, long long tris) {
  scene::Scene s;
  s.camera.position = {0, 0.5, 4};
  s.camera.width = width;
  s.camera.height = height;
  s.environment = Courtyard();
  scene::Object o;
  o.material = scene::Mirror{};
  o.solid = true;  // (a sphere or a box, as a scene file's primitive: builder::PrimitiveIsSolid)
  if (kind == 1 || kind == 4) {
    o.name = "ball";
    o.mesh = *mesh::Sphere(1.2, kind == 1 ? 6 : 8);
    s.objects.push_back(o);
  }
  if (kind == 3) {
    // A 40 x 40 floor under a 1024^2 checkerboard repeated 20 times each way: grazing
    // footprints toward the horizon, the anisotropic filter's worst case.
    const int n = 1024;
    std::vector<float> px(std::size_t(n) * n * 3);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
          px[(std::size_t(j) * n + i) * 3 + c] = ((i / 64 + j / 64) % 2) ? 0.8f : 0.1f;
    scene::Diffuse d;
    d.texture.texture = *scene::Texture::Make(n, n, 3, px);
    d.texture.sampler.scale = {20, 20};
    o.name = "floor";
    o.mesh = *mesh::Box({40, 0.05, 40});
    for (auto& p : o.mesh.positions) p.y -= 1.2;
    o.material = d;
    s.objects.push_back(o);
  }
  if (kind == 2) {
    // segments * rings * 2 triangles.
    const int rings = 500, segments = int(tris / (2 * rings));
    o.name = "torus";
    o.mesh = *mesh::Torus(1.2, 0.45, segments, rings);
    s.objects.push_back(o);
  }
  return s;
}

void BM_Render(benchmark::State& state, int kind, int width, int height, long long tris, int spp) {
  const scene::Scene scene = MakeScene(kind, width, height, tris);
  render::RenderSettings rs;
  rs.spp = spp;
  rs.threads = int(state.range(0));
  for (auto _ : state) {
    auto f = render::Render(scene, rs);
    benchmark::DoNotOptimize(f);
  }
  state.counters["Mpixel_samples_per_s"] =
      benchmark::Counter(double(width) * height * rs.spp * 1e-6 * double(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["triangles"] = double(tris);
  if (tris > 0)
    state.counters["ns_per_triangle"] =
        benchmark::Counter(double(tris) * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                    benchmark::Counter::kInvert);
}

// Renders `glass` then its mirror twin each iteration (`only`: "glass" or "mirror" renders that
// one alone), the iteration's time the glass's (the mirror's when alone); returns the two sums.
std::pair<double, double> PairedRenders(benchmark::State& state, const scene::Scene& glass,
                                        const scene::Scene& twin, const render::RenderSettings& rs,
                                        const std::string& only = "") {
  double glass_seconds = 0, mirror_seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (only != "mirror") {
      auto f = render::Render(glass, rs);
      benchmark::DoNotOptimize(f);
    }
    const auto t1 = std::chrono::steady_clock::now();
    if (only != "glass") {
      auto m = render::Render(twin, rs);
      benchmark::DoNotOptimize(m);
    }
    const auto t2 = std::chrono::steady_clock::now();
    const double g = std::chrono::duration<double>(t1 - t0).count();
    const double m = std::chrono::duration<double>(t2 - t1).count();
    glass_seconds += g;
    mirror_seconds += m;
    state.SetIterationTime(only == "mirror" ? m : g);
  }
  return {glass_seconds, mirror_seconds};
}

// The same sphere rendered as a mirror and as glass under each model: the cost ratios of the
// paper's claim. model < 0: the mirror material. `per_object`: one lens for the sphere (the
// paper's setting, given as a user lens: no exit layer), else the lattice of lenses (two
// layers, a lens per sample). `fresnel`: the entry's Fresnel reflection, a second lookup.
void BM_Glass(benchmark::State& state, int model, bool per_object, bool fresnel) {
  scene::Scene s = MakeScene(0, 960, 540, 0);
  scene::Object o;
  o.name = "ball";
  o.mesh = *mesh::Sphere(1.2, 6);
  o.solid = true;  // (as a scene file's sphere: builder::PrimitiveIsSolid)
  if (model < 0) {
    o.material = scene::Mirror{};
  } else {
    scene::Glass g;
    g.model = scene::RenderModel(model);
    g.fresnel = fresnel;
    if (per_object) {
      g.lens = scene::LensSource::user;
      const glm::dvec3 axis = glm::normalize(glm::dvec3(0) - s.camera.position);
      g.object_lens = {1 / 1.2, -1 / 1.2, 2.4, axis, -1.2 * axis};
    } else {
      o.curvature.assign(o.mesh.positions.size(), float(1 / 1.2));
    }
    o.material = g;
  }
  if (model == int(scene::RenderModel::mirror) && per_object)
    o.mirrored_environment = *scene::MakeMirroredEnvironment(
        *s.environment, std::get<scene::Glass>(o.material).object_lens.axis);
  s.objects.push_back(o);
  // The mirror-material twin, rendered in the same iterations: the ratio of the two sums is
  // the cost against the mirror, paired so that the machine's drift between benchmarks (on a
  // shared machine larger than the differences measured) does not enter it.
  scene::Scene twin = s;
  twin.objects[0].material = scene::Mirror{};
  twin.objects[0].curvature.clear();
  twin.objects[0].mirrored_environment.reset();
  render::RenderSettings rs;
  rs.spp = 4;
  rs.threads = int(state.range(0));
  const auto [glass_seconds, mirror_seconds] = PairedRenders(state, s, twin, rs);
  state.counters["Mpixel_samples_per_s"] = benchmark::Counter(
      960.0 * 540 * rs.spp * 1e-6 * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["cost_vs_mirror"] = glass_seconds / mirror_seconds;
}

// A 327,680-triangle glass ball (20 * 4^7 faces, most smaller than a pixel) under the lattice
// of lenses (the curvature set as BM_PerSample sets it, Fresnel on, the render's model
// paraxial) at 320x240, 4 spp, and the mirror ball of the same mesh rendered in the same
// iterations (cost_vs_mirror, as BM_Glass pairs them): the glass reads the exit layer, its back
// faces, which the mirror culls. `only`: "glass" or "mirror" renders that one alone (one render
// an iteration, for callgrind), else both.
void BM_LatticeBall(benchmark::State& state, const std::string& only) {
  scene::Scene s = MakeScene(0, 320, 240, 0);
  scene::Object o;
  o.name = "ball";
  o.mesh = *mesh::Sphere(1.2, 7);
  o.solid = true;  // (as a scene file's sphere: builder::PrimitiveIsSolid)
  o.material = scene::Glass{};
  o.curvature.assign(o.mesh.positions.size(), float(1 / 1.2));
  s.objects.push_back(o);
  scene::Scene twin = s;
  twin.objects[0].material = scene::Mirror{};
  twin.objects[0].curvature.clear();
  render::RenderSettings rs;
  rs.spp = 4;
  rs.threads = int(state.range(0));
  const auto [glass_seconds, mirror_seconds] = PairedRenders(state, s, twin, rs, only);
  state.counters["triangles"] = double(s.objects[0].mesh.faces.size());
  if (!only.empty()) return;
  state.counters["mirror_ms"] = 1e3 * mirror_seconds / double(state.iterations());
  state.counters["cost_vs_mirror"] = glass_seconds / mirror_seconds;
}

// compare_sphere.json's glass ball (lattice of lenses, Fresnel, paraxial, the curvature fitted
// by the preparation pass) at 640x480, 4 spp: a single convex glass, the common case, which the
// series of lenses (glass seen through glass) must not slow down.
void BM_RenderGlassSphere(benchmark::State& state) {
  scene::Scene s = MakeScene(0, 640, 480, 0);
  s.camera.position = {0, 0, 9};
  s.camera.vfov_deg = 12;
  scene::Object o;
  o.name = "ball";
  o.mesh = *mesh::Sphere(0.6, 5);
  o.material = scene::Glass{};
  s.objects.push_back(o);
  const scene::RenderModel models[] = {scene::RenderModel::paraxial};
  if (!builder::Prepare(s, models).ok()) {
    state.SkipWithError("prepare failed");
    return;
  }
  render::RenderSettings rs;
  rs.spp = 4;
  rs.threads = int(state.range(0));
  rs.model = scene::RenderModel::paraxial;
  for (auto _ : state) {
    auto f = render::Render(s, rs);
    benchmark::DoNotOptimize(f);
  }
  state.counters["seconds_per_sample"] =
      benchmark::Counter(640.0 * 480 * rs.spp * double(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The per-sample figures (README's performance table, per_sample/*): 1280 x 960 at 4 spp on 1
// thread, the time of a render over all its samples (covered or not), by the thread's CPU time
// (steady on a loaded machine). kind: "env" environment only, "mirror" the mirror ball, else a
// glass ball (the lattice of lenses, Fresnel on) under that model.
void BM_PerSample(benchmark::State& state, const std::string& kind) {
  scene::Scene s = MakeScene(kind == "env" ? 0 : 1, 1280, 960, 81920);
  if (kind != "env" && kind != "mirror") {
    scene::Object& o = s.objects[0];
    scene::Glass g;
    g.model = *scene::ParseModelName(kind);
    o.material = g;
    o.curvature.assign(o.mesh.positions.size(), float(1 / 1.2));
  }
  render::RenderSettings rs;
  rs.spp = 4;
  rs.threads = 1;
  for (auto _ : state) {
    auto f = render::Render(s, rs);
    benchmark::DoNotOptimize(f);
  }
  state.counters["ns_per_sample"] =
      benchmark::Counter(1280.0 * 960 * 4 * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                      benchmark::Counter::kInvert);
}

void Register() {
  for (const char* kind : {"env", "mirror", "paraxial", "exact", "thin", "plate", "none"})
    benchmark::RegisterBenchmark(
        (std::string("per_sample/") + kind).c_str(),
        [k = std::string(kind)](benchmark::State& st) { BM_PerSample(st, k); })
        ->Unit(benchmark::kMillisecond);
  for (const char* only : {"", "glass", "mirror"})
    benchmark::RegisterBenchmark(
        (std::string("lattice_ball_327k/320x240") + (*only ? "/" : "") + only).c_str(),
        [o = std::string(only)](benchmark::State& st) { BM_LatticeBall(st, o); })
        ->ArgName("threads")
        ->Arg(1)
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime();
  benchmark::RegisterBenchmark("glass_sphere_640x480", BM_RenderGlassSphere)
      ->ArgName("threads")
      ->Arg(1)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  const std::pair<const char*, int> glass[] = {
      {"mirror_material", -1}, {"none", 0},  {"plate", 1}, {"thin", 2},
      {"paraxial", 3},         {"exact", 4}, {"mirror", 5}};
  const std::pair<const char*, std::pair<bool, bool>> groups[] = {
      {"glass_sphere/", {false, true}},                  // the lattice of lenses, Fresnel on
      {"glass_sphere_lens/", {true, true}},              // one lens for the sphere, Fresnel on
      {"glass_sphere_lens_nofresnel/", {true, false}}};  // the paper's comparison
  for (const auto& [group, flags] : groups) {
    for (const auto& [name, model] : glass) {
      const int m = model;
      const bool per_object = flags.first, fresnel = flags.second;
      const std::string full = std::string(group) + name;
      benchmark::RegisterBenchmark(
          full.c_str(),
          [m, per_object, fresnel](benchmark::State& st) { BM_Glass(st, m, per_object, fresnel); })
          ->ArgName("threads")
          ->Arg(1)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime();
    }
  }
  struct Case {
    const char* name;
    int kind, w, h;
    long long tris;
    int spp = 4;
  };
  const Case cases[] = {
      {"env_only/960x540", 0, 960, 540, 0},
      {"env_only/1920x1080", 0, 1920, 1080, 0},
      {"mirror_sphere/960x540", 1, 960, 540, 81920},
      {"mirror_sphere/1920x1080", 1, 1920, 1080, 81920},
      {"mesh_250k/1920x1080", 2, 1920, 1080, 250000},
      {"mesh_1M/1920x1080", 2, 1920, 1080, 1000000},
      {"textured_floor/1920x1080", 3, 1920, 1080, 12},
      // Sub-pixel triangles: the time is the per-triangle work (transform, clip, setup, bin).
      {"sphere_1.3M_triangles/320x240_spp1", 4, 320, 240, 1310720, 1},
  };
  for (const Case& c : cases) {
    benchmark::RegisterBenchmark(
        c.name, [c](benchmark::State& st) { BM_Render(st, c.kind, c.w, c.h, c.tris, c.spp); })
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
