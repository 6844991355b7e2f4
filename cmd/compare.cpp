// lensmap compare — every refraction model against the exact reference, error against run time.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common.h"
#include "compare/legend.h"
#include "compare/metrics.h"
#include "compare/report.h"
#include "fit/curvature.h"
#include "fit/lens_fit.h"
#include "io/image.h"
#include "io/output.h"
#include "reference/raytrace.h"
#include "render/renderer.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCmd = "compare";

struct CompareOptions {
  std::string scene;
  std::string models = "none,plate,thin,paraxial,exact,mirror";
  std::string reference = "raytrace";
  int runs = 5;
  int spp = 0;
  int threads = 0;
  std::string size;
  std::string output;
  bool json = false;
  bool quiet = false;
};


// The scene's per-object preparation for every model, whatever model it was loaded for: the
// curvature of the lattice of lenses, the fitted per-object lens, the mirrored environment of
// Procedure 11. Done once, before any timing.
Status PrepareAllModels(scene::Scene& data, scene::RenderModel loaded_model) {
  for (scene::Object& obj : data.objects) {
    auto* g = std::get_if<scene::Glass>(&obj.material);
    if (!g) continue;
    const scene::RenderModel m = g->model.value_or(loaded_model);
    const bool prepared = m != scene::RenderModel::none && m != scene::RenderModel::raytrace;
    const std::string what = "object \"" + obj.name + "\"";
    if (g->lens == scene::LensSource::local && obj.curvature.empty()) {
      auto field = fit::ComputeCurvature(obj.mesh, {}, what);
      if (!field) return field.error();
      obj.curvature.resize(field->vertices.size());
      for (std::size_t i = 0; i < field->vertices.size(); ++i)
        obj.curvature[i] = float(field->vertices[i].H);
    }
    if (g->lens == scene::LensSource::fit && !prepared) {
      // As the scene loader fits it: the thinnest principal axis, oriented from the camera.
      auto field = fit::ComputeCurvature(obj.mesh, {}, what);
      if (!field) return field.error();
      const fit::PrincipalFrame pf = fit::SurfacePrincipalFrame(obj.mesh);
      fit::LensFitSettings fs;
      fs.axis = pf.axes[0];
      if (glm::dot(*fs.axis, pf.centroid - data.camera.position) < 0) fs.axis = -*fs.axis;
      fs.nu = g->ior;
      auto lens = fit::FitLens(obj.mesh, *field, fs, what);
      if (!lens) return lens.error();
      const fit::LensElement& e = lens->front();
      g->object_lens = {e.rho1, e.rho2, e.d, lens->axis, e.vertex1};
    }
    if (g->lens != scene::LensSource::local && !obj.mirrored_environment && data.environment) {
      auto mirrored = scene::MakeMirroredEnvironment(*data.environment, g->object_lens.axis);
      if (!mirrored) return mirrored.error();
      obj.mirrored_environment = *mirrored;
    }
    g->model.reset();  // every glass object uses the model under test
  }
  return ok_status();
}

io::Image FrameImage(const render::Frame& f, const std::string& scene, const std::string& model,
                     int spp, double seconds) {
  io::Image img;
  img.width = f.region.width();
  img.height = f.region.height();
  img.channels = f.channels();
  img.channel_names = f.channel_names;
  img.alpha_channel = 3;
  img.pixels = f.pixels;
  img.source_type = io::PixelType::kFloat;
  img.set_meta("Software", std::string("lensmap ") + LENSMAP_VERSION);
  img.set_meta("lensmap:version", LENSMAP_VERSION);
  img.set_meta("lensmap:scene", scene);
  img.set_meta("lensmap:model", model);
  img.set_meta("lensmap:spp", std::to_string(spp));
  img.set_meta("lensmap:render_seconds", std::to_string(seconds));
  return img;
}

struct Timed {
  render::Frame frame;        // of the first run
  render::RenderStats stats;  // of the first run
  std::vector<double> seconds;
  long long nan_count = 0;  // the most over the runs
};

Expected<Timed> RenderRuns(const scene::Scene& data, const render::RenderSettings& rs,
                           int runs) {
  Timed t;
  for (int k = 0; k < runs; ++k) {
    render::RenderStats st;
    auto f = render::Render(data, rs, &st);
    if (!f) return f.error();
    t.seconds.push_back(st.seconds);
    t.nan_count = std::max(t.nan_count, compare::CountNonFinite(f->pixels));
    if (k == 0) {
      t.frame = std::move(*f);
      t.stats = st;
    }
  }
  return t;
}

}  // namespace

Runner setup_compare(CLI::App& sub) {
  auto opt = std::make_shared<CompareOptions>();
  sub.add_option("SCENE", opt->scene, "Scene file (JSON)")->required()->check(CLI::ExistingFile);
  sub.add_option("--models", opt->models,
                 "Models to measure, comma-separated (default none,plate,thin,paraxial,exact,"
                 "mirror)");
  sub.add_option("--reference", opt->reference, "The reference (raytrace)")
      ->check(CLI::IsMember({"raytrace"}));
  sub.add_option("--runs", opt->runs, "Timed renders per model (median, min, max)")
      ->check(CLI::Range(1, 1000));
  sub.add_option("--spp", opt->spp, "Samples per pixel (default: the scene's)")
      ->check(CLI::Range(1, render::kMaxSpp));
  sub.add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  sub.add_option("--size", opt->size, "Image size WxH (overrides the camera's)");
  sub.add_option("-o,--output", opt->output, "Output folder (default ./compare-<scene stem>)");
  sub.add_flag("--json", opt->json, "Print report.json on stdout");
  sub.add_flag("--quiet", opt->quiet, "No table on stderr");

  return [opt]() -> int {
    // The command line first: nothing is loaded or written when it is wrong.
    std::vector<std::string> names;
    std::vector<scene::RenderModel> models;
    {
      std::stringstream ss(opt->models);
      std::string name;
      while (std::getline(ss, name, ',')) {
        if (name.empty()) continue;
        auto m = scene::ParseModelName(name);
        if (!m || *m == scene::RenderModel::raytrace)
          return fail(kCmd, "--models: unknown model \"" + name +
                                "\" (expected none, plate, thin, paraxial, exact or mirror)");
        if (std::find(names.begin(), names.end(), name) != names.end()) continue;
        names.push_back(name);
        models.push_back(*m);
      }
      if (models.empty()) return fail(kCmd, "--models: no model given");
    }
    int w = 0, h = 0;
    if (!opt->size.empty() && !parse_size(opt->size, w, h))
      return fail(kCmd, "--size " + opt->size + ": expected WxH, e.g. 160x120");
    const fs::path dir = !opt->output.empty()
                             ? fs::path(opt->output)
                             : fs::path("compare-" + fs::path(opt->scene).stem().string());
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
      return fail(kCmd, dir.string() + ": exists and is not a folder");

    auto loaded = scenefile::LoadScene(opt->scene);
    if (!loaded) return fail(kCmd, loaded.error().message);
    scenefile::SceneFile& sc = *loaded;
    if (w > 0) {
      sc.scene.camera.width = w;
      sc.scene.camera.height = h;
    }
    if (const Status st = PrepareAllModels(sc.scene, sc.render.model); !st)
      return fail(kCmd, opt->scene + ": " + st.error().message);
    bool has_glass = false;
    for (const auto& o : sc.scene.objects)
      has_glass |= std::holds_alternative<scene::Glass>(o.material);
    if (!has_glass) return fail(kCmd, opt->scene + ": the scene has no glass object to compare");
    // The files DIR receives, none of them one of the scene's inputs.
    std::vector<fs::path> outputs = {dir / "reference.exr"};
    for (const std::string& name : names)
      for (const char* suffix : {".exr", "_angle.exr", "_angle.png"})
        outputs.push_back(dir / (name + suffix));
    for (const char* name : {"report.csv", "plot.svg", "report.json"})
      outputs.push_back(dir / name);
    if (fs::is_directory(dir, ec))
      if (const Status st = io::CheckOutputs(outputs, sc.inputs); !st)
        return fail(kCmd, st.error().message);

    render::RenderSettings rs;
    rs.spp = opt->spp > 0 ? opt->spp : sc.render.spp;
    rs.tile = sc.render.tile;
    rs.threads = opt->threads;
    rs.record_directions = true;

    // The reference, once.
    render::RenderStats ref_stats;
    reference::RaytraceStats ref_trace;
    auto ref_or = reference::RenderRaytrace(sc.scene, rs, {}, &ref_stats, &ref_trace);
    if (!ref_or) return fail(kCmd, opt->scene + ": reference: " + ref_or.error().message);
    const render::Frame& ref = *ref_or;
    const std::size_t npix = std::size_t(ref.region.width()) * ref.region.height();
    std::vector<std::uint8_t> mask(npix, 0);
    long long glass_pixels = 0;
    for (std::size_t i = 0; i < npix && i < ref_trace.exit_direction.size(); ++i)
      if (ref_trace.exit_direction[i] != glm::vec3(0.0f)) {
        mask[i] = 1;
        ++glass_pixels;
      }

    compare::Report report;
    report.scene = opt->scene;
    report.width = ref.full_width;
    report.height = ref.full_height;
    report.spp = rs.spp;
    report.runs = opt->runs;
    report.threads = ref_stats.threads;
    report.reference_seconds = ref_trace.seconds;
    report.reference_build_seconds = ref_trace.build_seconds;
    report.reference_rays = ref_trace.rays;
    report.reference_mray_per_s =
        ref_trace.seconds > 0 ? double(ref_trace.rays) / ref_trace.seconds / 1e6 : 0;
    report.glass_pixels = glass_pixels;

    // The mirror-material render of the same scene: the cost of a reflection lookup.
    {
      scene::Scene mirror_scene = sc.scene;
      for (auto& o : mirror_scene.objects)
        if (std::holds_alternative<scene::Glass>(o.material)) o.material = scene::Mirror{};
      render::RenderSettings ms = rs;
      ms.record_directions = false;
      auto t = RenderRuns(mirror_scene, ms, opt->runs);
      if (!t) return fail(kCmd, opt->scene + ": mirror material: " + t.error().message);
      report.mirror_seconds = compare::Median(t->seconds);
    }

    std::vector<render::Frame> frames;
    std::vector<std::vector<float>> angle_maps;
    // The models' renders also carry the lens channels: lens.status tells the pixels where a
    // sample fell back, outside the model's domain.
    render::RenderSettings model_rs = rs;
    model_rs.aov_lens = true;
    for (std::size_t k = 0; k < models.size(); ++k) {
      model_rs.model = models[k];
      auto t = RenderRuns(sc.scene, model_rs, opt->runs);
      if (!t) return fail(kCmd, opt->scene + ": " + names[k] + ": " + t.error().message);
      compare::ModelRow row;
      row.model = names[k];
      row.seconds_median = compare::Median(t->seconds);
      row.seconds_min = *std::min_element(t->seconds.begin(), t->seconds.end());
      row.seconds_max = *std::max_element(t->seconds.begin(), t->seconds.end());
      row.speedup_vs_reference =
          row.seconds_median > 0 ? report.reference_seconds / row.seconds_median : 0;
      row.cost_vs_mirror =
          report.mirror_seconds > 0 ? row.seconds_median / report.mirror_seconds : 0;
      const compare::ImageError ie = compare::ComputeImageError(
          t->frame.pixels, t->frame.channels(), ref.pixels, ref.channels(), mask);
      report.peak = ie.peak;
      row.rmse = ie.rmse;
      row.psnr_db = ie.psnr_db;
      row.mae = ie.mae;
      std::vector<float> angles;
      std::vector<std::uint8_t> valid;
      const compare::Stats as =
          compare::AngleErrors(t->frame.directions, ref_trace.exit_direction, &angles, &valid);
      row.angle_mean_deg = as.mean;
      row.angle_p95_deg = as.p95;
      row.angle_max_deg = as.max;
      row.angle_pixels = as.count;
      {
        const auto& names_k = t->frame.channel_names;
        const int status = int(std::find(names_k.begin(), names_k.end(), "lens.status") -
                               names_k.begin());
        std::vector<double> in_domain;
        for (std::size_t i = 0; i < valid.size(); ++i)
          if (valid[i] && t->frame.pixels[i * t->frame.channels() + status] == 0.0f)
            in_domain.push_back(angles[i]);
        const compare::Stats ds = compare::ComputeStats(in_domain);
        row.domain_angle_mean_deg = ds.mean;
        row.domain_angle_p95_deg = ds.p95;
        row.domain_pixels = ds.count;
      }
      row.nan_count = t->nan_count;
      row.glass_samples = t->stats.glass_samples;
      for (int f = 0; f < render::kFallbackCount; ++f)
        row.fallbacks.emplace_back(std::string(render::ToString(render::Fallback(f))),
                                   t->stats.fallbacks[f]);
      report.models.push_back(std::move(row));
      frames.push_back(std::move(t->frame));
      angle_maps.push_back(std::move(angles));
    }
    // One colour scale for every heat map: the largest p95 of the models other than `none`
    // (which would flatten the others), rounded up.
    double scale = 0;
    for (const auto& row : report.models)
      if (row.model != "none" || report.models.size() == 1)
        scale = std::max(scale, row.angle_p95_deg);
    report.heatmap_scale_deg = scale > 0 ? compare::NiceCeil(scale) : 1.0;

    // The images: reference.exr, <model>.exr, <model>_angle.exr (channel angle_deg) and
    // <model>_angle.png (the colour ramp over the dimmed reference), one transaction.
    const int iw = ref.region.width(), ih = ref.region.height();
    std::vector<io::Image> images;
    std::vector<std::string> paths;
    images.reserve(3 * models.size() + 1);
    images.push_back(FrameImage(ref, opt->scene, "raytrace", rs.spp, ref_trace.seconds));
    paths.push_back((dir / "reference.exr").string());
    for (std::size_t k = 0; k < models.size(); ++k) {
      images.push_back(
          FrameImage(frames[k], opt->scene, names[k], rs.spp, report.models[k].seconds_median));
      paths.push_back((dir / (names[k] + ".exr")).string());
      io::Image a = io::MakeImage(iw, ih, 1);
      a.channel_names = {"angle_deg"};
      a.pixels = angle_maps[k];
      a.set_meta("lensmap:model", names[k]);
      a.set_meta("ImageDescription",
                 "angle in degrees between the model's refracted direction "
                 "and the reference's exit direction");
      images.push_back(std::move(a));
      paths.push_back((dir / (names[k] + "_angle.exr")).string());
      // The heat map in sRGB-encoded values, its colour scale drawn below it.
      compare::RgbCanvas heat;
      heat.width = iw;
      heat.height = ih;
      heat.pixels.resize(std::size_t(iw) * ih);
      for (int y = 0; y < ih; ++y)
        for (int x = 0; x < iw; ++x) {
          const std::size_t i = std::size_t(y) * iw + x;
          if (mask[i]) {
            heat.at(x, y) = compare::RampSrgb(angle_maps[k][i] / report.heatmap_scale_deg);
          } else {
            const float* r = &ref.pixels[i * ref.channels()];
            const float lum = std::max(0.0f, 0.2126f * r[0] + 0.7152f * r[1] + 0.0722f * r[2]);
            const float g = std::isfinite(lum) ? 0.25f * lum / (1 + lum) : 0.0f;
            heat.at(x, y) = glm::vec3(compare::LinearToSrgb(g));
          }
        }
      const compare::RgbCanvas legend = compare::WithLegend(heat, report.heatmap_scale_deg);
      io::Image p = io::MakeImage(legend.width, legend.height, 3);
      p.source_type = io::PixelType::kUint8;
      for (int y = 0; y < legend.height; ++y)
        for (int x = 0; x < legend.width; ++x)
          for (int ch = 0; ch < 3; ++ch) p.pixel(x, y)[ch] = compare::SrgbToLinear(legend.at(x, y)[ch]);
      p.set_meta("lensmap:heatmap_scale_deg", std::to_string(report.heatmap_scale_deg));
      images.push_back(std::move(p));
      paths.push_back((dir / (names[k] + "_angle.png")).string());
    }
    // Every file of DIR, one transaction.
    io::OutputTransaction files;
    for (std::size_t i = 0; i < images.size(); ++i) io::AddImage(files, paths[i], images[i]);
    const std::string json = compare::ReportJson(report);
    files.AddBytes(dir / "report.csv", compare::ReportCsv(report));
    files.AddBytes(dir / "plot.svg", compare::PlotSvg(report));
    files.AddBytes(dir / "report.json", json);

    const bool created = !fs::exists(dir, ec);
    fs::create_directories(dir, ec);
    if (ec) return fail(kCmd, dir.string() + ": cannot create the folder: " + ec.message());
    if (const Status st = files.Commit(); !st) {
      if (created) fs::remove_all(dir, ec);
      return fail(kCmd, st.error().message);
    }
    if (!opt->quiet) std::cerr << compare::FormatTable(report) << "wrote " << dir.string() << "\n";
    if (opt->json) std::cout << json << std::flush;
    return kExitOk;
  };
}

}  // namespace lensmap::cli
