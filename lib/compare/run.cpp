#include "compare/run.h"

#include <glm/vector_relational.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <variant>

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

// The index of channel `name` in `names`, names.size() when absent.
std::size_t ChannelIndex(const std::vector<std::string>& names, const std::string& name) {
  return std::size_t(std::find(names.begin(), names.end(), name) - names.begin());
}

// A model's PSNR and angles over the masked pixels (the angles where `valid`).
struct MaskedFigures {
  double psnr_db = 0;
  Stats angles;
};
MaskedFigures OverMask(const render::Frame& f, const render::Frame& ref,
                       const std::vector<std::uint8_t>& valid, const std::vector<float>& angles,
                       const std::vector<std::uint8_t>& mask) {
  MaskedFigures m;
  m.psnr_db = ComputeImageError(f.pixels, f.channels(), ref.pixels, ref.channels(), mask).psnr_db;
  std::vector<double> in;
  for (std::size_t i = 0; i < valid.size() && i < mask.size(); ++i)
    if (valid[i] && mask[i]) in.push_back(angles[i]);
  m.angles = ComputeStats(in);
  return m;
}

// One row from its renders and the reference; `*angles` the per-pixel angles; `part_masks`
// one per Report::parts.
ModelRow Row(scene::RenderModel model, bool near_field, const Timed& t, const Comparison& c,
             const std::vector<glm::vec3>& ref_exit,
             const std::vector<std::vector<std::uint8_t>>& part_masks, std::vector<float>* angles) {
  const Report& report = c.report;
  const render::Frame& ref = c.reference;
  ModelRow row;
  row.model = std::string(scene::ModelName(model));
  row.near_field = near_field;
  row.seconds_median = Median(t.seconds);
  row.seconds_min = *std::min_element(t.seconds.begin(), t.seconds.end());
  row.seconds_max = *std::max_element(t.seconds.begin(), t.seconds.end());
  row.speedup_vs_reference =
      row.seconds_median > 0 ? report.reference_seconds / row.seconds_median : 0;
  row.cost_vs_mirror = report.mirror_seconds > 0 ? row.seconds_median / report.mirror_seconds : 0;
  const ImageError ie = ComputeImageError(t.frame.pixels, t.frame.channels(), ref.pixels,
                                          ref.channels(), c.glass_mask);
  row.rmse = ie.rmse;
  row.psnr_db = ie.psnr_db;
  row.mae = ie.mae;
  if (report.near_field) {
    const ImageError me = ComputeImageError(t.frame.pixels, t.frame.channels(), ref.pixels,
                                            ref.channels(), c.mirror_mask);
    row.mirror_rmse = me.rmse;
    row.mirror_psnr_db = me.psnr_db;
    row.mirror_mae = me.mae;
    row.probe_lookups = t.stats.probe_lookups;
    row.probe_hits = t.stats.probe_hits;
    row.probe_unconverged = t.stats.probe_unconverged;
  }
  std::vector<std::uint8_t> valid;
  const Stats as = AngleErrors(t.frame.directions, ref_exit, angles, &valid);
  row.angle_mean_deg = as.mean;
  row.angle_p95_deg = as.p95;
  row.angle_max_deg = as.max;
  row.angle_pixels = as.count;
  // The model's domain: lens.status tells the pixels where a sample fell back.
  const auto& names = t.frame.channel_names;
  const int status = int(ChannelIndex(names, "lens.status"));
  std::vector<double> in_domain;
  for (std::size_t i = 0; i < valid.size(); ++i)
    if (valid[i] && t.frame.pixels[i * t.frame.channels() + status] == 0.0f)
      in_domain.push_back((*angles)[i]);
  const Stats ds = ComputeStats(in_domain);
  row.domain_angle_mean_deg = ds.mean;
  row.domain_angle_p95_deg = ds.p95;
  row.domain_pixels = ds.count;
  if (report.series_pixels > 0) {
    const MaskedFigures ss = OverMask(t.frame, ref, valid, *angles, c.series_mask);
    row.series_psnr_db = ss.psnr_db;
    row.series_angle_mean_deg = ss.angles.mean;
    row.series_angle_p95_deg = ss.angles.p95;
  }
  for (int g = 0; g < kPixelGroupCount; ++g) {
    if (!report.HasGroup(PixelGroup(g))) continue;
    const std::vector<std::uint8_t>& mask = c.group_masks[g];
    const ImageError ge =
        ComputeImageError(t.frame.pixels, t.frame.channels(), ref.pixels, ref.channels(), mask);
    const MaskedFigures gs = OverMask(t.frame, ref, valid, *angles, mask);
    row.groups[g] = {ge.rmse, ge.psnr_db, ge.mae, gs.angles.mean, gs.angles.p95};
  }
  for (std::size_t k = 0; k < part_masks.size(); ++k) {
    const MaskedFigures ps = OverMask(t.frame, ref, valid, *angles, part_masks[k]);
    row.parts.push_back(
        {report.parts[k].first, report.parts[k].second, ps.angles.mean, ps.angles.p95, ps.psnr_db});
  }
  row.nan_count = t.nan_count;
  row.glass_samples = t.stats.glass_samples;
  for (int f = 0; f < render::kFallbackCount; ++f)
    row.fallbacks.emplace_back(std::string(render::ToString(render::Fallback(f))),
                               t.stats.fallbacks[f]);
  for (int p = 0; p < render::kLensPathCount; ++p)
    row.lens_paths.emplace_back(std::string(render::ToString(render::LensPath(p))),
                                t.stats.lens_paths[p]);
  return row;
}

// The probes attached to the scene's objects, one entry per object (null: none).
using Probes = std::vector<std::shared_ptr<const scene::DistanceProbe>>;

Probes ProbesOf(const scene::Scene& scene) {
  Probes p;
  for (const auto& o : scene.objects) p.push_back(o.probe);
  return p;
}

void Attach(scene::Scene& scene, const Probes& probes) {
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    scene.objects[i].probe = i < probes.size() ? probes[i] : nullptr;
}

// Per pixel of `ref`: 1 where its id channel names a mirror object.
std::vector<std::uint8_t> MirrorMask(const scene::Scene& scene, const render::Frame& ref,
                                     long long* count) {
  const std::size_t npix = std::size_t(ref.region.width()) * ref.region.height();
  std::vector<std::uint8_t> mask(npix, 0);
  *count = 0;
  const auto& names = ref.channel_names;
  const std::size_t id = ChannelIndex(names, "id");
  if (id == names.size()) return mask;
  for (std::size_t i = 0; i < npix; ++i) {
    const float v = ref.pixels[i * names.size() + id];
    const std::size_t object = v >= 1 ? std::size_t(v) - 1 : scene.objects.size();
    if (object < scene.objects.size() &&
        std::holds_alternative<scene::Mirror>(scene.objects[object].material)) {
      mask[i] = 1;
      ++*count;
    }
  }
  return mask;
}

// Per pixel: 1 where the frame's lens.layers says every glass sample crossed 4 or more glass
// surfaces (the same for every model: the peeling does not depend on it), among `glass`.
std::vector<std::uint8_t> SeriesMask(const render::Frame& f, const std::vector<std::uint8_t>& glass,
                                     long long* count) {
  const auto& names = f.channel_names;
  const std::size_t ch = ChannelIndex(names, "lens.layers");
  std::vector<std::uint8_t> mask(glass.size(), 0);
  *count = 0;
  if (ch == names.size()) return mask;
  for (std::size_t i = 0; i < glass.size(); ++i)
    if (glass[i] && f.pixels[i * names.size() + ch] >= 4.0f - 1e-4f) {
      mask[i] = 1;
      ++*count;
    }
  return mask;
}

}  // namespace

Status CheckParts(const std::vector<Part>& parts) {
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const Part& p = parts[k];
    const std::string what = "part \"" + p.name + "\": ";
    if (p.name.empty()) return Error{"part " + std::to_string(k + 1) + ": an empty name"};
    for (const char c : p.name)
      if (!(c >= 'a' && c <= 'z') && !(c >= 'A' && c <= 'Z') && !(c >= '0' && c <= '9') &&
          c != '_' && c != '-')
        return Error{what + "a name holds letters, digits, '_' and '-' only"};
    for (std::size_t j = 0; j < k; ++j)
      if (parts[j].name == p.name) return Error{what + "named twice"};
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(p.min[a]) || !std::isfinite(p.max[a]))
        return Error{what + "the box's corners must be finite"};
      if (p.min[a] > p.max[a]) return Error{what + "min." + "xyz"[a] + " exceeds max." + "xyz"[a]};
    }
  }
  return OkStatus();
}

std::vector<int> AssignParts(const std::vector<Part>& parts, std::span<const glm::vec3> hits,
                             std::span<const int> objects, std::span<const std::uint8_t> glass) {
  std::vector<int> part_of(glass.size(), -1);
  for (std::size_t i = 0; i < glass.size() && i < hits.size() && i < objects.size(); ++i) {
    if (!glass[i] || objects[i] < 0) continue;
    const glm::dvec3 p(hits[i]);
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const Part& part = parts[k];
      if (!part.objects.empty() && std::find(part.objects.begin(), part.objects.end(),
                                             std::size_t(objects[i])) == part.objects.end())
        continue;
      if (glm::all(glm::greaterThanEqual(p, part.min)) &&
          glm::all(glm::lessThanEqual(p, part.max))) {
        part_of[i] = int(k);
        break;
      }
    }
  }
  return part_of;
}

namespace {

// Checks the scene and the options (some glass, or a mirror with a probe; the parts), then
// prepares the glass for every model under test (and the bake's model when there are probes).
Status PrepareComparedScene(scene::Scene& scene, const RunOptions& options) {
  // The objects that will have a probe: those the request plans, and any the scene has.
  std::vector<bool> probed(scene.objects.size(), false);
  if (options.near_field) {
    if (options.bake_model == scene::RenderModel::raytrace)
      return Error{"near field: the bake model is the rasterizer's, not raytrace"};
    auto plans = nearfield::PlanProbes(scene, *options.near_field);
    if (!plans) return Error{"near field: " + plans.error().message};
    for (const nearfield::ProbePlan& p : *plans) probed[p.object] = true;
  }
  bool has_glass = false, mirror_probe = false;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const auto& m = scene.objects[i].material;
    has_glass |= std::holds_alternative<scene::Glass>(m);
    mirror_probe |= std::holds_alternative<scene::Mirror>(m) &&
                    (probed[i] || scene.objects[i].probe != nullptr);
  }
  if (Status st = CheckParts(options.parts); !st) return st.error();
  for (const Part& p : options.parts)
    for (const std::size_t o : p.objects)
      if (o >= scene.objects.size())
        return Error{"part \"" + p.name + "\": object " + std::to_string(o) + " out of range"};
  if (!has_glass && !mirror_probe)
    return Error{"the scene has no glass object to compare (nor a mirror with a near-field probe)"};
  builder::OverrideObjectModels(scene);
  std::vector<scene::RenderModel> prepared = options.models;
  if (std::find(probed.begin(), probed.end(), true) != probed.end())
    prepared.push_back(options.bake_model);
  if (Status st = builder::Prepare(scene, prepared); !st) return st.error();
  return OkStatus();
}

// The near field, baked once, apart from every render's time: the probes (the scene's own
// ones too), detached from the scene, and their description in the report.
Expected<Probes> BakeNearField(scene::Scene& scene, const RunOptions& options, Report& report) {
  if (options.near_field) {
    auto baked =
        nearfield::BakeProbes(scene, *options.near_field, {options.bake_model, options.threads});
    if (!baked) return Error{"near field: " + baked.error().message};
    report.bake_seconds = baked->seconds;
    report.bake_model = std::string(scene::ModelName(options.bake_model));
  }
  Probes probes = ProbesOf(scene);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if (!probes[i]) continue;
    report.near_field = true;
    const glm::dvec3 p = probes[i]->center;
    report.probes.push_back({scene.objects[i].name, probes[i]->map.size, {p.x, p.y, p.z}});
  }
  Attach(scene, {});
  return probes;
}

// The reference, once, into c.reference, with the glass mask (its traced pixels), the mirror
// mask with probes (from its id channel), the PSNR peaks and its figures in the report.
Status RenderReference(const scene::Scene& scene, const RunOptions& options,
                       const render::RenderSettings& rs, const std::function<void()>& tick,
                       Comparison& c, reference::RaytraceStats& ref_trace) {
  Report& report = c.report;
  render::RenderStats ref_stats;
  render::RenderSettings ref_rs = rs;
  ref_rs.aov_id = report.near_field;
  reference::RaytraceOptions ref_options;
  ref_options.max_depth = options.reference_max_depth;
  auto ref_or = reference::RenderRaytrace(scene, ref_rs, ref_options, &ref_stats, &ref_trace);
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
  // The PSNR peaks: the reference's largest value over each set of pixels.
  report.peak =
      ComputeImageError(ref.pixels, ref.channels(), ref.pixels, ref.channels(), c.glass_mask).peak;
  if (report.near_field) {
    c.mirror_mask = MirrorMask(scene, ref, &report.mirror_pixels);
    report.mirror_peak =
        ComputeImageError(ref.pixels, ref.channels(), ref.pixels, ref.channels(), c.mirror_mask)
            .peak;
    // The pixel groups, from what the reference's paths met.
    const std::vector<std::uint8_t>* per_pixel[kPixelGroupCount] = {&ref_trace.specular_events,
                                                                    &ref_trace.glass_objects};
    for (int g = 0; g < kPixelGroupCount; ++g) {
      std::vector<std::uint8_t>& mask = c.group_masks[g];
      mask.assign(npix, 0);
      long long n = 0;
      for (std::size_t i = 0; i < npix && i < per_pixel[g]->size(); ++i)
        if ((*per_pixel[g])[i] >= 2) {
          mask[i] = 1;
          ++n;
        }
      report.groups[g] = {
          n, ComputeImageError(ref.pixels, ref.channels(), ref.pixels, ref.channels(), mask).peak};
    }
  }

  report.width = ref.full_width;
  report.height = ref.full_height;
  report.spp = rs.spp;
  report.runs = options.runs;
  report.threads = ref_stats.threads;
  report.reference_seconds = ref_trace.seconds;
  report.reference_build_seconds = ref_trace.build_seconds;
  report.reference_rays = ref_trace.rays;
  report.reference_max_depth = options.reference_max_depth;
  report.reference_depth_exceeded = ref_trace.depth_exceeded;
  report.reference_mray_per_s =
      ref_trace.seconds > 0 ? double(ref_trace.rays) / ref_trace.seconds / 1e6 : 0;
  report.glass_pixels = glass_pixels;
  return OkStatus();
}

// The parts: from the reference's first glass hits, the same for every model; c.part_of, the
// parts' pixel counts in the report, and a mask per part.
std::vector<std::vector<std::uint8_t>> PartMasks(const RunOptions& options,
                                                 const reference::RaytraceStats& ref_trace,
                                                 Comparison& c) {
  std::vector<std::vector<std::uint8_t>> part_masks;
  if (options.parts.empty()) return part_masks;
  const std::size_t npix = c.glass_mask.size();
  c.part_of = AssignParts(options.parts, ref_trace.first_glass_hit, ref_trace.first_glass_object,
                          c.glass_mask);
  for (std::size_t k = 0; k < options.parts.size(); ++k) {
    std::vector<std::uint8_t>& mask = part_masks.emplace_back(npix, 0);
    long long n = 0;
    for (std::size_t i = 0; i < npix; ++i)
      if (c.part_of[i] == int(k)) {
        mask[i] = 1;
        ++n;
      }
    c.report.parts.emplace_back(options.parts[k].name, n);
  }
  return part_masks;
}

// The models' renders, each a row of the report with its angle map. They also carry the lens
// channels: lens.status tells the pixels where a sample fell back, outside the model's domain.
// With probes, each model twice: without them, then with them.
Status RenderModels(scene::Scene& scene, const RunOptions& options,
                    const render::RenderSettings& rs, const Probes& probes,
                    const reference::RaytraceStats& ref_trace,
                    const std::vector<std::vector<std::uint8_t>>& part_masks,
                    const std::function<void()>& tick, Comparison& c) {
  Report& report = c.report;
  render::RenderSettings model_rs = rs;
  model_rs.aov_lens = true;
  for (const scene::RenderModel model : options.models) {
    model_rs.model = model;
    for (const bool near_field : {false, true}) {
      if (near_field && !report.near_field) break;
      Attach(scene, near_field ? probes : Probes{});
      auto t = RenderRuns(scene, model_rs, options.runs, tick);
      if (!t)
        return Error{std::string(scene::ModelName(model)) + (near_field ? "+nf: " : ": ") +
                     t.error().message};
      if (c.frames.empty())
        c.series_mask = SeriesMask(t->frame, c.glass_mask, &report.series_pixels);
      std::vector<float> angles;
      report.models.push_back(
          Row(model, near_field, *t, c, ref_trace.exit_direction, part_masks, &angles));
      c.frames.push_back(std::move(t->frame));
      c.angle_maps.push_back(std::move(angles));
    }
  }
  return OkStatus();
}

}  // namespace

Expected<Comparison> RunComparison(scene::Scene& scene, const RunOptions& options,
                                   const RunProgress& progress) {
  if (Status st = PrepareComparedScene(scene, options); !st) return st.error();
  Comparison c;
  Report& report = c.report;
  Expected<Probes> baked = BakeNearField(scene, options, report);
  if (!baked) return baked.error();
  const Probes probes = std::move(*baked);

  const int rows = int(options.models.size()) * (report.near_field ? 2 : 1);
  const int total = 1 + options.runs * (1 + rows);
  int done = 0;
  const std::function<void()> tick = [&]() {
    if (progress) progress(++done, total);
  };

  render::RenderSettings rs;
  rs.spp = options.spp;
  rs.tile = options.tile;
  rs.threads = options.threads;
  rs.record_directions = true;

  // The reference, once; with probes, its id channel tells the mirror pixels.
  reference::RaytraceStats ref_trace;
  if (Status st = RenderReference(scene, options, rs, tick, c, ref_trace); !st) return st.error();
  const std::vector<std::vector<std::uint8_t>> part_masks = PartMasks(options, ref_trace, c);

  // The mirror-material render of the same scene, without probes: the cost of a reflection
  // lookup.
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

  if (Status st = RenderModels(scene, options, rs, probes, ref_trace, part_masks, tick, c); !st)
    return st.error();
  Attach(scene, probes);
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
