// lensmap compare — every refraction model against the exact reference, error against run time.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "builder/prepare.h"
#include "common.h"
#include "compare/legend.h"
#include "compare/metrics.h"
#include "compare/report.h"
#include "compare/run.h"
#include "io/image.h"
#include "io/output.h"
#include "nearfield/bake.h"
#include "render/frame_image.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCmd = "compare";

struct CompareOptions {
  std::string scene;
  scenefile::GltfOptions gltf;  // for a glTF SCENE
  std::string models;           // default: every model but raytrace
  std::string reference = "raytrace";
  int runs = 5;
  int spp = 0;
  int threads = 0;
  std::string size;
  std::string output;
  std::string near_field;
  int near_field_layers = 0;
  bool json = false;
  bool quiet = false;
  std::vector<std::string> parts;  // --part NAME=X0,Y0,Z0,X1,Y1,Z1
  CacheOptions cache;
  int max_depth = 256;
  io::DisplayOptions display;  // the PNG previews' --exposure, --view
};

// A --part value: NAME=X0,Y0,Z0,X1,Y1,Z1 (the box's min then max corner); nullopt when
// malformed (the name and the box are checked with the scene's parts: compare::CheckParts).
std::optional<compare::Part> ParsePartOption(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos) return std::nullopt;
  const std::string box = text.substr(eq + 1);
  std::size_t third = 0;
  for (int k = 0; k < 3 && third != std::string::npos; ++k)
    third = box.find(',', k ? third + 1 : 0);
  if (third == std::string::npos) return std::nullopt;
  const auto lo = ParseVec3(box.substr(0, third)), hi = ParseVec3(box.substr(third + 1));
  if (!lo || !hi) return std::nullopt;
  return compare::Part{text.substr(0, eq), *lo, *hi, {}};
}

// The options of lensmap compare, into opt.
void AddCompareOptions(CLI::App& sub, CompareOptions* opt) {
  sub.add_option("SCENE", opt->scene, kSceneHelp)->required();
  AddGltfOptions(sub, &opt->gltf);
  for (const std::string& m : CliModelNames(false))
    opt->models += (opt->models.empty() ? "" : ",") + m;
  sub.add_option("--models", opt->models,
                 "Models to measure, comma-separated (default " + opt->models + ")");
  sub.add_option("--reference", opt->reference, "The reference (raytrace)")
      ->check(CLI::IsMember({"raytrace"}));
  sub.add_option("--max-depth", opt->max_depth,
                 "The reference's interfaces followed per path (default 256: paths trapped by "
                 "total internal reflection finish)")
      ->check(CLI::Range(1, 1024));
  sub.add_option("--runs", opt->runs, "Timed renders per model (median, min, max)")
      ->check(CLI::Range(1, 1000));
  sub.add_option("--spp", opt->spp, "Samples per pixel (default: the scene's)")
      ->check(CLI::Range(1, render::kMaxSpp));
  AddCacheOptions(sub, &opt->cache);
  sub.add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  sub.add_option("--size", opt->size, "Image size WxH (overrides the camera's)");
  sub.add_option("-o,--output", opt->output, "Output folder (default ./compare-<scene stem>)");
  sub.add_option("--near-field", opt->near_field,
                 "Near-field probes: auto (rows with and without them where the scene has any) "
                 "or off (no probes); overrides the scene's")
      ->check(CLI::IsMember({"auto", "off"}));
  sub.add_option(
         "--near-field-layers", opt->near_field_layers,
         "Depth layers per near-field probe texel (1..8; depth peeling from the probe point: "
         "surfaces hidden from it are found); overrides the scene's near_field.layers")
      ->check(CLI::Range(1, scene::kMaxProbeLayers));
  sub.add_option("--part", opt->parts,
                 "A part of the image reported apart, after the scene's (compare.parts): the "
                 "glass pixels whose first glass hit lies in the world box; repeatable")
      ->type_name("NAME=X0,Y0,Z0,X1,Y1,Z1")
      ->check(CLI::Validator(
          [](const std::string& v) {
            return ParsePartOption(v) ? std::string()
                                      : "expected NAME=X0,Y0,Z0,X1,Y1,Z1, got '" + v + "'";
          },
          ""));
  AddDisplayOptions(sub, &opt->display, false);
  sub.add_flag("--json", opt->json, "Print report.json on stdout");
  sub.add_flag("--quiet", opt->quiet, "No table on stderr");
}

// --models into the models under test and their names, raytrace refused and repeats dropped.
// Returns kExitOk, or the exit code of the error it printed.
int ParseModelsOption(const CompareOptions& opt, std::vector<std::string>& names,
                      std::vector<scene::RenderModel>& models) {
  std::stringstream ss(opt.models);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (name.empty()) continue;
    auto m = scene::ParseModelName(name);
    if (!m || *m == scene::RenderModel::raytrace)
      return FailUsage(kCmd, "--models: unknown model \"" + name + "\" (expected " +
                                 NameList(CliModelNames(false)) + ")");
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    names.push_back(name);
    models.push_back(*m);
  }
  if (models.empty()) return FailUsage(kCmd, "--models: no model given");
  return kExitOk;
}

// A model's heat map (<model>_angle.png): its angles in sRGB-encoded values over the dimmed
// reference elsewhere, its own colour scale (compare::HeatmapScale) drawn below it.
io::Image HeatMapImage(const render::Frame& ref, const std::vector<float>& angles,
                       const std::vector<std::uint8_t>& mask, const compare::ModelRow& row) {
  const int iw = ref.region.width(), ih = ref.region.height();
  const double scale = compare::HeatmapScale(row);
  compare::RgbCanvas heat;
  heat.width = iw;
  heat.height = ih;
  heat.pixels.resize(std::size_t(iw) * ih);
  for (int y = 0; y < ih; ++y)
    for (int x = 0; x < iw; ++x) {
      const std::size_t i = std::size_t(y) * iw + x;
      if (mask[i]) {
        heat.at(x, y) = compare::RampSrgb(angles[i] / scale);
      } else {
        const float* r = &ref.pixels[i * ref.channels()];
        const float lum = std::max(0.0f, 0.2126f * r[0] + 0.7152f * r[1] + 0.0722f * r[2]);
        const float g = std::isfinite(lum) ? 0.25f * lum / (1 + lum) : 0.0f;
        heat.at(x, y) = glm::vec3(compare::LinearToSrgb(g));
      }
    }
  const compare::RgbCanvas legend = compare::WithLegend(heat, scale);
  io::Image p = io::MakeImage(legend.width, legend.height, 3);
  p.source_type = io::PixelType::uint8;
  for (int y = 0; y < legend.height; ++y)
    for (int x = 0; x < legend.width; ++x)
      for (int ch = 0; ch < 3; ++ch) p.pixel(x, y)[ch] = compare::SrgbToLinear(legend.at(x, y)[ch]);
  p.SetMeta("lensmap:heatmap_scale_deg", std::to_string(scale));
  return p;
}

// The images of DIR and their paths: reference.exr, <row>.exr, each with its 8-bit preview
// beside it (.png, `previews` true: written through the display view), and per model
// <model>_angle.exr (channel angle_deg) and <model>_angle.png (the colour ramp over the dimmed
// reference), parts.exr when there are parts, groups.exr when a pixel group has pixels. A
// near-field row has the directions of its model: no heat maps of its own.
void CollectImages(const std::string& scene, const fs::path& dir, const compare::Comparison& run,
                   const std::vector<compare::Part>& parts, std::vector<io::Image>& images,
                   std::vector<std::string>& paths, std::vector<bool>& previews) {
  const compare::Report& report = run.report;
  const render::Frame& ref = run.reference;
  const std::vector<render::Frame>& frames = run.frames;
  const std::vector<std::vector<float>>& angle_maps = run.angle_maps;
  const std::vector<std::uint8_t>& mask = run.glass_mask;
  const int iw = ref.region.width(), ih = ref.region.height();
  images.reserve(4 * frames.size() + 3);
  // A render as <stem>.exr and its preview <stem>.png.
  const auto add_render = [&](io::Image image, const std::string& stem) {
    images.push_back(std::move(image));
    paths.push_back((dir / (stem + ".exr")).string());
    images.push_back(io::PreviewImage(images.back(), false));
    paths.push_back((dir / (stem + ".png")).string());
    previews.resize(images.size(), false);
    previews.back() = true;
  };
  add_render(render::FrameToImage(ref, {scene, "raytrace", report.spp, report.reference_seconds}),
             "reference");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const compare::ModelRow& row = report.models[k];
    const std::string& name = row.model;
    add_render(render::FrameToImage(
                   frames[k], {scene, compare::RowLabel(row), report.spp, row.seconds_median}),
               compare::RowFileStem(row));
    if (row.near_field) continue;
    io::Image a = io::MakeImage(iw, ih, 1);
    a.channel_names = {"angle_deg"};
    a.pixels = angle_maps[k];
    a.SetMeta("lensmap:model", name);
    a.SetMeta("ImageDescription",
              "angle in degrees between the model's refracted direction "
              "and the reference's exit direction");
    images.push_back(std::move(a));
    paths.push_back((dir / (name + "_angle.exr")).string());
    images.push_back(HeatMapImage(ref, angle_maps[k], mask, row));
    paths.push_back((dir / (name + "_angle.png")).string());
  }
  // parts.exr: per pixel 1 + the index of its part, 0 elsewhere (glass in no part included).
  if (!parts.empty()) {
    io::Image labels = io::MakeImage(iw, ih, 1);
    labels.channel_names = {"part"};
    for (std::size_t i = 0; i < run.part_of.size(); ++i)
      labels.pixels[i] = float(run.part_of[i] + 1);
    std::string names;
    for (const compare::Part& p : parts) names += (names.empty() ? "" : ",") + p.name;
    labels.SetMeta("lensmap:parts", names);
    labels.SetMeta("ImageDescription",
                   "1 + the index of the part holding the pixel's first glass hit, 0: none");
    images.push_back(std::move(labels));
    paths.push_back((dir / "parts.exr").string());
  }
  // groups.exr: a channel per pixel group, 1 on its pixels (compare::PixelGroup).
  bool any_group = false;
  for (int g = 0; g < compare::kPixelGroupCount; ++g)
    any_group |= report.HasGroup(compare::PixelGroup(g));
  if (any_group) {
    io::Image groups = io::MakeImage(iw, ih, compare::kPixelGroupCount);
    groups.channel_names.clear();
    groups.alpha_channel = -1;
    for (int g = 0; g < compare::kPixelGroupCount; ++g) {
      groups.channel_names.push_back(compare::ToString(compare::PixelGroup(g)));
      for (std::size_t i = 0; i < run.group_masks[g].size(); ++i)
        groups.pixels[i * compare::kPixelGroupCount + g] = float(run.group_masks[g][i]);
    }
    groups.SetMeta("ImageDescription",
                   "1 where the reference's path met a second specular object "
                   "(second_specular), or crossed two glass objects (glass_behind_glass)");
    images.push_back(std::move(groups));
    paths.push_back((dir / "groups.exr").string());
  }
  previews.resize(images.size(), false);
}

// Writes DIR: the images and the reports, one transaction (the folder created for it is
// removed again when it fails); then the table on stderr and report.json on stdout.
int WriteFolder(const CompareOptions& opt, const fs::path& dir, const compare::Report& report,
                const std::vector<io::Image>& images, const std::vector<std::string>& paths,
                const std::vector<bool>& previews) {
  std::error_code ec;
  io::OutputTransaction files;
  for (std::size_t i = 0; i < images.size(); ++i) {
    io::WriteOptions wo;
    if (previews[i]) wo.display = opt.display;
    io::AddImage(files, paths[i], images[i], wo);
  }
  const std::string json = compare::ReportJson(report);
  files.AddBytes(dir / "report.csv", compare::ReportCsv(report));
  files.AddBytes(dir / "plot.svg", compare::PlotSvg(report));
  files.AddBytes(dir / "report.json", json);

  const bool created = !fs::exists(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) return Fail(kCmd, dir.string() + ": cannot create the folder: " + ec.message());
  if (const Status st = files.Commit(); !st) {
    if (created) fs::remove_all(dir, ec);
    return Fail(kCmd, st.error().message);
  }
  if (!opt.quiet) std::cerr << compare::FormatTable(report) << "wrote " << dir.string() << "\n";
  if (opt.json) std::cout << json << std::flush;
  return kExitOk;
}

// lensmap compare: the command line, the scene prepared for every model, the renders, DIR.
int RunCompare(const CompareOptions& opt) {
  // The command line first: nothing is loaded or written when it is wrong.
  std::vector<std::string> names;
  std::vector<scene::RenderModel> models;
  if (const int code = ParseModelsOption(opt, names, models); code != kExitOk) return code;
  int w = 0, h = 0;
  if (std::string error;
      !opt.size.empty() && !ParseSize(opt.size, render::kMaxImageSide, w, h, &error))
    return FailUsage(kCmd, "--size: " + error + ", e.g. 160x120");
  const fs::path dir = !opt.output.empty()
                           ? fs::path(opt.output)
                           : fs::path("compare-" + fs::path(opt.scene).stem().string());
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    return Fail(kCmd, dir.string() + ": exists and is not a folder");
  if (const int code = CheckDisplayOptions(kCmd, opt.display); code != kExitOk) return code;

  auto loaded = scenefile::LoadAnyScene(opt.scene, opt.gltf);
  if (!loaded) return Fail(kCmd, loaded.error().message);
  scenefile::SceneFile& sc = *loaded;
  for (const std::string& warning : sc.warnings) Warn(kCmd, warning);
  // The parts: the scene's, then the command line's.
  std::vector<compare::Part> parts;
  for (const scenefile::ComparePart& p : sc.compare.parts)
    parts.push_back({p.name, p.min, p.max, p.objects});
  for (const std::string& text : opt.parts) parts.push_back(*ParsePartOption(text));
  if (const Status st = compare::CheckParts(parts); !st) {
    Fail(kCmd, "--part: " + st.error().message);
    return kExitUsage;
  }
  if (w > 0) {
    sc.scene.camera.width = w;
    sc.scene.camera.height = h;
  }
  // Every glass object prepared for every model under test, before any timing.
  builder::OverrideObjectModels(sc.scene);
  // The near field as `lensmap render` asks for it; glass seen in a probe is shaded with the
  // scene's model.
  nearfield::NearFieldRequest request = NearFieldRequestOf(sc.render.near_field, opt.near_field);
  request.layers = opt.near_field_layers;
  const scene::RenderModel bake_model = sc.render.model == scene::RenderModel::raytrace
                                            ? scene::RenderModel::paraxial
                                            : sc.render.model;
  auto plans = nearfield::PlanProbes(sc.scene, request);
  if (!plans) return Fail(kCmd, opt.scene + ": " + plans.error().message);
  std::vector<scene::RenderModel> prepared = models;
  if (!plans->empty()) prepared.push_back(bake_model);
  builder::PrepareStats prep;
  builder::PrepareOptions prep_options;
  prep_options.cache_dir = CacheDirOf(opt.cache);
  prep_options.measure_curvature = true;
  if (const Status st = scenefile::PrepareScene(sc, prepared, prep_options, &prep); !st)
    return Fail(kCmd, st.error().message);
  for (const std::string& w : prep.warnings) Warn(kCmd, opt.scene + ": " + w);
  // The files DIR receives, none of them one of the scene's inputs.
  std::vector<fs::path> outputs = {dir / "reference.exr", dir / "reference.png"};
  for (const std::string& name : names) {
    for (const char* suffix : {".exr", ".png", "_angle.exr", "_angle.png"})
      outputs.push_back(dir / (name + suffix));
    if (!plans->empty())
      for (const char* suffix : {"_nf.exr", "_nf.png"}) outputs.push_back(dir / (name + suffix));
  }
  for (const char* name : {"report.csv", "plot.svg", "report.json"}) outputs.push_back(dir / name);
  if (!parts.empty()) outputs.push_back(dir / "parts.exr");
  if (!plans->empty()) outputs.push_back(dir / "groups.exr");
  if (fs::is_directory(dir, ec))
    if (const Status st = io::CheckOutputs(outputs, sc.inputs); !st)
      return Fail(kCmd, st.error().message);

  compare::RunOptions ro;
  ro.models = models;
  ro.runs = opt.runs;
  ro.spp = opt.spp > 0 ? opt.spp : sc.render.spp;
  ro.tile = sc.render.tile;
  ro.threads = opt.threads;
  ro.near_field = request;
  ro.bake_model = bake_model;
  ro.parts = parts;
  ro.reference_max_depth = opt.max_depth;
  ProgressBar bar(!opt.quiet && StderrIsTerminal(), "renders");
  auto run = compare::RunComparison(sc.scene, ro, [&bar](int done, int total) {
    bar.Update(std::size_t(done), std::size_t(total));
  });
  if (!run) return Fail(kCmd, opt.scene + ": " + run.error().message);
  compare::Report& report = run->report;
  report.curvature = prep.objects;
  report.scene = opt.scene;

  std::vector<io::Image> images;
  std::vector<std::string> paths;
  std::vector<bool> previews;
  CollectImages(opt.scene, dir, *run, parts, images, paths, previews);
  return WriteFolder(opt, dir, report, images, paths, previews);
}

}  // namespace

Runner SetupCompare(CLI::App& sub) {
  auto opt = std::make_shared<CompareOptions>();
  AddCompareOptions(sub, opt.get());
  return [opt]() -> int { return RunCompare(*opt); };
}

}  // namespace lensmap::cli
