// lensmap render — a scene file to an EXR.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "builder/prepare.h"
#include "common.h"
#include "core/text.h"
#include "io/image.h"
#include "nearfield/bake.h"
#include "nearfield/bake_file.h"
#include "reference/raytrace.h"
#include "render/frame_image.h"
#include "render/renderer.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {
namespace {

struct RenderOptions {
  std::string scene;
  scenefile::GltfOptions gltf;  // for a glTF SCENE
  std::string output;
  int spp = 0;
  int threads = 0;
  int tile = 0;
  std::string size;
  std::vector<int> region;
  std::vector<std::string> aovs;
  std::string preview;
  std::string pixel_type;
  std::string model;
  bool fresnel_split = false;
  int max_depth = 16;
  bool quiet = false;
  bool progress = false;
  bool json = false;
  std::string memory_limit;
  std::string near_field;
  int layers = -1;
  std::string bake;
  CacheOptions cache;
};


}  // namespace

Runner SetupRender(CLI::App& sub) {
  auto opt = std::make_shared<RenderOptions>();
  sub.add_option("SCENE", opt->scene, kSceneHelp)->required()->check(CLI::ExistingFile);
  AddGltfOptions(sub, &opt->gltf);
  sub.add_option("-o,--output", opt->output, "Output EXR (default: the scene's render.output)");
  sub.add_option("--spp", opt->spp, "Samples per pixel")->check(CLI::Range(1, render::kMaxSpp));
  sub.add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  sub.add_option("--tile", opt->tile, "Tile size in pixels")->check(CLI::Range(1, 4096));
  sub.add_option("--size", opt->size, "Image size WxH (overrides the camera's)");
  sub.add_option("--region", opt->region, "Render only the pixel window X0,Y0,X1,Y1 (exclusive)")
      ->delimiter(',')
      ->expected(4);
  sub.add_option("--aov", opt->aovs, "Extra channels: depth, normal, id, uv, lens")
      ->delimiter(',')
      ->check(CLI::IsMember(scenefile::kAovNames));
  sub.add_option("--preview", opt->preview, "Also write an 8-bit sRGB preview (PNG, JPEG, ...)");
  sub.add_option("--pixel-type", opt->pixel_type, "EXR pixel type (default half)")
      ->check(CLI::IsMember({"half", "float"}));
  sub.add_option("--model", opt->model,
                 "Refraction model of glass objects (overrides the scene's)")
      ->check(CLI::IsMember(CliModelNames(true)));
  sub.add_flag("--fresnel-split", opt->fresnel_split,
               "raytrace: split every interface into reflected and refracted paths (physically "
               "complete reference)");
  sub.add_option("--max-depth", opt->max_depth, "raytrace: interfaces followed per path")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  sub.add_option("--near-field", opt->near_field,
                 "Near-field probes for glass and mirrors: auto (each that has other objects "
                 "around it) or off (the environment at infinity); overrides the scene's")
      ->check(CLI::IsMember({"auto", "off"}));
  sub.add_option("--bake", opt->bake,
                 "Read the near-field probes from this folder of lensmap bake instead of baking "
                 "them (overrides the scene's render.bake)")
      ->type_name("DIR");
  sub.add_option("--layers", opt->layers,
                 "Glass surfaces peeled per sample for series of lenses (2..8; default as many "
                 "as the glass has, up to 8)")
      ->check(CLI::Range(2, render::kMaxLayers));
  sub.add_flag("--quiet", opt->quiet, "No progress bar");
  sub.add_flag("--progress", opt->progress, "Show the progress bar even when stderr is a pipe");
  sub.add_flag("--json", opt->json, "Print a JSON summary on stdout");
  AddCacheOptions(sub, &opt->cache);
  sub.add_option("--memory-limit", opt->memory_limit,
                 "Refuse a frame estimated over SIZE, e.g. 16G (default 8G, or "
                 "$LENSMAP_MEMORY_LIMIT; 0 = no limit)")
      ->check(CLI::Validator(
          [](std::string& s) { return ParseByteSize(s) ? "" : "expected a size such as 16G"; },
          "SIZE"));

  return [opt]() -> int {
    std::string budget_error;
    std::uint64_t budget = 0;
    if (!MemoryLimit(opt->memory_limit, budget, &budget_error)) {
      Fail("render", budget_error);
      return kExitUsage;
    }
    auto loaded = scenefile::LoadAnyScene(opt->scene, opt->gltf);
    if (!loaded) return Fail("render", loaded.error().message);
    scenefile::SceneFile& sc = *loaded;
    for (const std::string& w : sc.warnings) Warn("render", w);

    // Command-line options override the scene's render block.
    std::string output = !opt->output.empty() ? opt->output : sc.render.output;
    if (output.empty()) return Fail("render", "no output: give -o OUT.exr or render.output");
    const std::string preview = !opt->preview.empty() ? opt->preview : sc.render.preview;
    std::vector<std::filesystem::path> outputs = {output};
    if (!preview.empty()) outputs.emplace_back(preview);
    if (const Status st = io::CheckOutputs(outputs, sc.inputs); !st)
      return Fail("render", st.error().message);
    if (!opt->size.empty()) {
      int w, h;
      if (!ParseSize(opt->size, w, h))
        return Fail("render", "--size " + opt->size + ": expected WxH, e.g. 1920x1080");
      sc.scene.camera.width = w;
      sc.scene.camera.height = h;
    }
    render::RenderSettings rs;
    rs.spp = opt->spp > 0 ? opt->spp : sc.render.spp;
    rs.tile = opt->tile > 0 ? opt->tile : sc.render.tile;
    rs.threads = opt->threads;
    rs.layers = opt->layers > 0 ? opt->layers : sc.render.layers;
    if (opt->region.size() == 4)
      rs.region = render::Region{opt->region[0], opt->region[1], opt->region[2], opt->region[3]};
    std::vector<std::string> aovs = !opt->aovs.empty() ? opt->aovs : sc.render.aovs;
    for (const std::string& a : aovs) {
      rs.aov_depth |= a == "depth";
      rs.aov_normal |= a == "normal";
      rs.aov_id |= a == "id";
      rs.aov_uv |= a == "uv";
      rs.aov_lens |= a == "lens";
    }
    rs.model = sc.render.model;
    if (!opt->model.empty()) {
      rs.model = *scene::ParseModelName(opt->model);
      // The command line overrides every object's own model too.
      builder::OverrideObjectModels(sc.scene);
    }
    if (Status st = render::CheckMemoryBudget(rs, sc.scene.camera, budget,
                                                       render::PeelsGlass(sc.scene));
        !st)
      return Fail("render", opt->scene + ": " + st.error().message +
                                " (--memory-limit SIZE or LENSMAP_MEMORY_LIMIT raises it)");
    // The glass prepared for the models it is rendered with, wherever they were chosen.
    builder::PrepareStats prepared;
    if (const Status st = scenefile::PrepareScene(sc, {&rs.model, 1}, {CacheDirOf(opt->cache)},
                                                  &prepared);
        !st)
      return Fail("render", st.error().message);
    for (const std::string& w : prepared.warnings) Warn("render", opt->scene + ": " + w);
    // The near field (the rasterizer's; the reference traces the scene itself).
    nearfield::BakeReport bake;
    const std::string bake_dir = !opt->bake.empty() ? opt->bake : sc.render.bake;
    bool bake_read = false;
    if (rs.model == scene::RenderModel::raytrace && !opt->bake.empty())
      Warn("render", "--bake: raytrace traces the scene itself; the bake is not read");
    if (rs.model != scene::RenderModel::raytrace) {
      const nearfield::NearFieldRequest request =
          NearFieldRequestOf(sc.render.near_field, opt->near_field);
      if (!bake_dir.empty()) {
        // Read back (lensmap bake) instead of baking: a probe does not depend on the camera.
        auto plans = nearfield::PlanProbes(sc.scene, request);
        if (!plans) return Fail("render", opt->scene + ": " + plans.error().message);
        auto read = nearfield::ReadBake(bake_dir, sc.scene, *plans, rs.model);
        if (!read) return Fail("render", read.error().message);
        if (const Status st = io::CheckOutputs(outputs, read->files); !st)
          return Fail("render", st.error().message);
        nearfield::AttachProbes(sc.scene, *read);
        bake.probes = read->probes;
        bake.seconds = read->seconds;
        bake_read = true;
      } else {
        auto baked = nearfield::BakeProbes(sc.scene, request, {rs.model, rs.threads});
        if (!baked) return Fail("render", opt->scene + ": " + baked.error().message);
        bake = std::move(*baked);
      }
    }
    ProgressBar progress(!opt->quiet && (opt->progress || StderrIsTerminal()), "tiles");
    rs.progress = [&progress](int done, int total) {
      progress.Update(std::size_t(done), std::size_t(total));
    };

    render::RenderStats stats;
    // `raytrace`: the exact reference through the actual mesh (Embree), same conventions.
    reference::RaytraceOptions ro;
    ro.fresnel_split = opt->fresnel_split;
    ro.max_depth = opt->max_depth;
    auto frame_or = rs.model == scene::RenderModel::raytrace
                        ? reference::RenderRaytrace(sc.scene, rs, ro, &stats)
                        : render::Render(sc.scene, rs, &stats);
    if (!frame_or) return Fail("render", opt->scene + ": " + frame_or.error().message);
    render::Frame& frame = *frame_or;

    // (The pixels move into the image, not copied: the frame can be most of memory. The
    // frame's sizes and region stay.)
    io::Image img = render::FrameToImage(
        std::move(frame), {std::filesystem::absolute(opt->scene).string(),
                           std::string(scene::ModelName(rs.model)), rs.spp, stats.seconds});
    const std::string pt = !opt->pixel_type.empty() ? opt->pixel_type : sc.render.pixel_type;
    img.source_type = pt == "float" ? io::PixelType::float32 : io::PixelType::half;
    // One transaction: every file is written to a temporary first, then all are renamed.
    io::OutputTransaction files;
    io::WriteCounts counts;
    io::WriteOptions wo;
    wo.counts = &counts;
    wo.format = "openexr";  // for a name without an extension, such as /dev/stdout
    io::AddImage(files, output, img, wo);
    io::Image pv;
    if (!preview.empty()) {
      // The preview: RGB over black, encoded to 8-bit sRGB through OCIO by the writer.
      pv = io::MakeImage(img.width, img.height, 3);
      pv.x = img.x;
      pv.y = img.y;
      pv.full_width = img.full_width;
      pv.full_height = img.full_height;
      pv.source_type = io::PixelType::uint8;
      pv.metadata = img.metadata;
      for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
          for (int c = 0; c < 3; ++c) pv.pixel(x, y)[c] = std::max(0.0f, img.pixel(x, y)[c]);
      wo.format = "png";
      io::AddImage(files, preview, pv, wo);
    }
    if (const Status st = files.Commit(); !st) return Fail("render", st.error().message);
    if (counts.non_finite + counts.out_of_range > 0)
      Warn("render", output + ": " + DescribeCleaned(counts) +
                         (img.source_type == io::PixelType::half
                              ? " (--pixel-type float keeps values beyond half's range)"
                              : ""));

    if (opt->json) {
      nlohmann::ordered_json j = {{"seconds", stats.seconds},
                                  {"width", frame.full_width},
                                  {"height", frame.full_height},
                                  {"region", {frame.region.x0, frame.region.y0, frame.region.x1,
                                              frame.region.y1}},
                                  {"spp", rs.spp},
                                  {"triangles", stats.triangles},
                                  {"threads", stats.threads},
                                  {"tiles", stats.tiles},
                                  {"output", output}};
      if (!preview.empty()) j["preview"] = preview;
      nlohmann::ordered_json fb = nlohmann::ordered_json::object();
      for (int f = 0; f < render::kFallbackCount; ++f)
        fb[std::string(render::ToString(render::Fallback(f)))] = stats.fallbacks[f];
      j["model"] = scene::ModelName(rs.model);
      // What every glass object was rendered with (its own model, or the render's).
      nlohmann::ordered_json models = nlohmann::ordered_json::object();
      for (const auto& o : sc.scene.objects)
        if (const auto* g = std::get_if<scene::Glass>(&o.material))
          models[o.name] = scene::ModelName(builder::ModelOf(*g, rs.model));
      j["models"] = models;
      j["glass_samples"] = stats.glass_samples;
      j["series_samples"] = stats.series_samples;
      j["series_cut"] = stats.series_cut;
      nlohmann::ordered_json probes = nlohmann::ordered_json::array();
      for (const nearfield::ProbePlan& p : bake.probes)
        probes.push_back({{"object", sc.scene.objects[p.object].name},
                          {"face_size", p.face_size},
                          {"probe", {p.center.x, p.center.y, p.center.z}}});
      j["near_field"] = {{"source", bake_read              ? "read"
                                    : bake.probes.empty() ? "none"
                                                          : "baked"},
                         {"probes", probes},
                         {"bake_seconds", bake.seconds},
                         {"lookups", stats.probe_lookups},
                         {"hits", stats.probe_hits},
                         {"unconverged", stats.probe_unconverged}};
      if (bake_read) j["near_field"]["bake"] = bake_dir;
      j["fallbacks"] = fb;
      j["curvature"] = {{"fitted", prepared.fitted},
                        {"cached", prepared.cached},
                        {"closed_form", prepared.closed_form}};
      j["non_finite_cleaned"] = counts.non_finite;
      j["out_of_range_clamped"] = counts.out_of_range;
      std::cout << j.dump() << std::endl;
    }
    return kExitOk;
  };
}

}  // namespace lensmap::cli
