#include "compare/run.h"

#include <algorithm>
#include <string>

#include "builder/prepare.h"
#include "compare/metrics.h"
#include "reference/raytrace.h"
#include "render/renderer.h"

namespace lensmap::compare {
namespace {

struct Timed {
  render::Frame frame;        // of the first run
  render::RenderStats stats;  // of the first run
  std::vector<double> seconds;
  long long nan_count = 0;  // the most over the runs
};

// `runs` renders; `tick` after each.
Expected<Timed> RenderRuns(const scene::Scene& scene, const render::RenderSettings& rs, int runs,
                           const std::function<void()>& tick) {
  Timed t;
  for (int k = 0; k < runs; ++k) {
    render::RenderStats st;
    auto f = render::Render(scene, rs, &st);
    if (!f) return f.error();
    t.seconds.push_back(st.seconds);
    t.nan_count = std::max(t.nan_count, CountNonFinite(f->pixels));
    if (k == 0) {
      t.frame = std::move(*f);
      t.stats = st;
    }
    tick();
  }
  return t;
}

// One model's row from its renders and the reference; `*angles` the per-pixel angles, `*peak`
// the PSNR's peak.
ModelRow Row(scene::RenderModel model, const Timed& t, const Comparison& c,
             const std::vector<glm::vec3>& ref_exit, std::vector<float>* angles, double* peak) {
  const Report& report = c.report;
  const render::Frame& ref = c.reference;
  ModelRow row;
  row.model = std::string(scene::ModelName(model));
  row.seconds_median = Median(t.seconds);
  row.seconds_min = *std::min_element(t.seconds.begin(), t.seconds.end());
  row.seconds_max = *std::max_element(t.seconds.begin(), t.seconds.end());
  row.speedup_vs_reference =
      row.seconds_median > 0 ? report.reference_seconds / row.seconds_median : 0;
  row.cost_vs_mirror = report.mirror_seconds > 0 ? row.seconds_median / report.mirror_seconds : 0;
  const ImageError ie = ComputeImageError(t.frame.pixels, t.frame.channels(), ref.pixels,
                                          ref.channels(), c.glass_mask);
  *peak = ie.peak;
  row.rmse = ie.rmse;
  row.psnr_db = ie.psnr_db;
  row.mae = ie.mae;
  std::vector<std::uint8_t> valid;
  const Stats as = AngleErrors(t.frame.directions, ref_exit, angles, &valid);
  row.angle_mean_deg = as.mean;
  row.angle_p95_deg = as.p95;
  row.angle_max_deg = as.max;
  row.angle_pixels = as.count;
  // The model's domain: lens.status tells the pixels where a sample fell back.
  const auto& names = t.frame.channel_names;
  const int status = int(std::find(names.begin(), names.end(), "lens.status") - names.begin());
  std::vector<double> in_domain;
  for (std::size_t i = 0; i < valid.size(); ++i)
    if (valid[i] && t.frame.pixels[i * t.frame.channels() + status] == 0.0f)
      in_domain.push_back((*angles)[i]);
  const Stats ds = ComputeStats(in_domain);
  row.domain_angle_mean_deg = ds.mean;
  row.domain_angle_p95_deg = ds.p95;
  row.domain_pixels = ds.count;
  row.nan_count = t.nan_count;
  row.glass_samples = t.stats.glass_samples;
  for (int f = 0; f < render::kFallbackCount; ++f)
    row.fallbacks.emplace_back(std::string(render::ToString(render::Fallback(f))),
                               t.stats.fallbacks[f]);
  return row;
}

}  // namespace

Expected<Comparison> RunComparison(scene::Scene& scene, const RunOptions& options,
                                   const RunProgress& progress) {
  bool has_glass = false;
  for (const auto& o : scene.objects)
    has_glass |= std::holds_alternative<scene::Glass>(o.material);
  if (!has_glass) return Error{"the scene has no glass object to compare"};
  builder::OverrideObjectModels(scene);
  if (Status st = builder::Prepare(scene, options.models); !st) return st.error();

  const int total = 1 + options.runs * int(1 + options.models.size());
  int done = 0;
  auto tick = [&]() {
    if (progress) progress(++done, total);
  };

  render::RenderSettings rs;
  rs.spp = options.spp;
  rs.tile = options.tile;
  rs.threads = options.threads;
  rs.record_directions = true;

  // The reference, once.
  Comparison c;
  render::RenderStats ref_stats;
  reference::RaytraceStats ref_trace;
  auto ref_or = reference::RenderRaytrace(scene, rs, {}, &ref_stats, &ref_trace);
  if (!ref_or) return Error{"reference: " + ref_or.error().message};
  tick();
  c.reference = std::move(*ref_or);
  const render::Frame& ref = c.reference;
  const std::size_t npix = std::size_t(ref.region.width()) * ref.region.height();
  c.glass_mask.assign(npix, 0);
  long long glass_pixels = 0;
  for (std::size_t i = 0; i < npix && i < ref_trace.exit_direction.size(); ++i)
    if (ref_trace.exit_direction[i] != glm::vec3(0.0f)) {
      c.glass_mask[i] = 1;
      ++glass_pixels;
    }

  Report& report = c.report;
  report.width = ref.full_width;
  report.height = ref.full_height;
  report.spp = rs.spp;
  report.runs = options.runs;
  report.threads = ref_stats.threads;
  report.reference_seconds = ref_trace.seconds;
  report.reference_build_seconds = ref_trace.build_seconds;
  report.reference_rays = ref_trace.rays;
  report.reference_mray_per_s =
      ref_trace.seconds > 0 ? double(ref_trace.rays) / ref_trace.seconds / 1e6 : 0;
  report.glass_pixels = glass_pixels;

  // The mirror-material render of the same scene: the cost of a reflection lookup.
  {
    scene::Scene mirror_scene = scene;
    for (auto& o : mirror_scene.objects)
      if (std::holds_alternative<scene::Glass>(o.material)) o.material = scene::Mirror{};
    render::RenderSettings ms = rs;
    ms.record_directions = false;
    auto t = RenderRuns(mirror_scene, ms, options.runs, tick);
    if (!t) return Error{"mirror material: " + t.error().message};
    report.mirror_seconds = Median(t->seconds);
  }

  // The models' renders also carry the lens channels: lens.status tells the pixels where a
  // sample fell back, outside the model's domain.
  render::RenderSettings model_rs = rs;
  model_rs.aov_lens = true;
  for (const scene::RenderModel model : options.models) {
    model_rs.model = model;
    auto t = RenderRuns(scene, model_rs, options.runs, tick);
    if (!t) return Error{std::string(scene::ModelName(model)) + ": " + t.error().message};
    std::vector<float> angles;
    report.models.push_back(
        Row(model, *t, c, ref_trace.exit_direction, &angles, &report.peak));
    c.frames.push_back(std::move(t->frame));
    c.angle_maps.push_back(std::move(angles));
  }
  // One colour scale for every heat map: the largest p95 of the models other than `none`
  // (which would flatten the others), rounded up.
  double scale = 0;
  for (const auto& row : report.models)
    if (row.model != "none" || report.models.size() == 1)
      scale = std::max(scale, row.angle_p95_deg);
  report.heatmap_scale_deg = scale > 0 ? NiceCeil(scale) : 1.0;
  return c;
}

}  // namespace lensmap::compare
