// lensmap render — a scene file to an EXR.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "builder/prepare.h"
#include "common.h"
#include "core/clock.h"
#include "core/phase_times.h"
#include "core/sequence.h"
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
  io::DisplayOptions display;  // --exposure, --view, --alpha: previews and 8-bit outputs
  std::string pixel_type;
  std::string model;
  bool fresnel_split = false;
  int max_depth = 16;
  bool quiet = false;
  bool progress = false;
  bool json = false;
  std::string memory_limit;
  std::string near_field;
  int near_field_layers = 0;
  int layers = -1;
  std::string bake;
  CacheOptions cache;
  std::string frames;  // --frames A-B[xSTEP]
  long frame = -1;     // --frame N
  bool skip_existing = false;
};

// SIGTERM and SIGINT (scancel, Ctrl-C): exit at once, unless outputs are being committed;
// then once they are. A frame's outputs are thus whole or absent (io/output.h writes them to
// temporaries first; an exit while rendering leaves none).
std::atomic<int> g_commit_state{0};  // 0 rendering, 1 committing, 2 a signal came while so
std::atomic<int> g_signal{SIGTERM};  // the signal that came
constexpr int kDying = 3;

extern "C" void OnTerminate(int sig) {
  int idle = 0;
  if (g_commit_state.compare_exchange_strong(idle, kDying)) _exit(128 + sig);
  g_signal.store(sig);
  int committing = 1;
  g_commit_state.compare_exchange_strong(committing, 2);
}

void InstallTerminationHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnTerminate;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}

// Commits `files` with the signals deferred as above.
Status CommitDeferringSignals(io::OutputTransaction& files) {
  int idle = 0;
  while (!g_commit_state.compare_exchange_weak(idle, 1)) {
    if (idle == kDying) pause();  // the handler is exiting
    idle = 0;
  }
  Status st = files.Commit();
  if (g_commit_state.exchange(0) == 2) _exit(128 + g_signal.load());
  return st;
}

// The frames of --frames / --frame (nullopt: neither, one render of the scene's camera).
std::optional<FrameRange> FramesOf(const RenderOptions& opt, std::string* error) {
  if (opt.frame >= 0) return FrameRange{opt.frame, opt.frame, 1};
  if (opt.frames.empty()) return std::nullopt;
  auto r = ParseFrameRange(opt.frames);
  if (!r) {
    *error = "--frames " + r.error().message;
    return std::nullopt;
  }
  return *r;
}

// Where the run's time went, for --json's "times" (docs/cli.md): wall seconds of the loading
// and of each preparation, with the phases each recorded (core/phase_times.h).
using Phases = std::vector<std::pair<std::string, double>>;
struct RunTimings {
  double startup = 0;  // the process's CPU seconds before the command began
  double load = 0;
  Phases load_phases;
};

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::ordered_json PhasesJson(double total, const Phases& phases) {
  nlohmann::ordered_json j = {{"total", total}};
  for (const auto& [name, seconds] : phases) j[name] = seconds;
  return j;
}

// What every frame shares: the scene prepared for the render's model and its near field.
// A camera path whose cameras need differently prepared glass (builder::CameraSides) has one
// of these per set of sides.
struct Prepared {
  scenefile::SceneFile file;
  builder::PrepareStats prepared;
  nearfield::BakeReport bake;
  bool bake_read = false;
  double seconds = 0;  // the preparation's wall time
  Phases phases;       // and its phases
};

// Prepares `p.file.scene` (its camera set) for `rs.model`: the glass pass, then the near
// field, read from `bake_dir` when `read_bake` (it was baked for this glass), else baked.
// Returns the exit code, 0 when done.
int PrepareForRender(const RenderOptions& opt, const render::RenderSettings& rs,
                     const std::string& bake_dir, bool read_bake,
                     const std::vector<std::filesystem::path>& outputs, Prepared& p) {
  scenefile::SceneFile& sc = p.file;
  // The glass prepared for the models it is rendered with, wherever they were chosen.
  if (const Status st =
          scenefile::PrepareScene(sc, {&rs.model, 1}, {CacheDirOf(opt.cache)}, &p.prepared);
      !st)
    return Fail("render", st.error().message);
  for (const std::string& w : p.prepared.warnings) Warn("render", opt.scene + ": " + w);
  // The near field (the rasterizer's; the reference traces the scene itself).
  if (rs.model == scene::RenderModel::raytrace) return kExitOk;
  nearfield::NearFieldRequest request = NearFieldRequestOf(sc.render.near_field, opt.near_field);
  request.layers = opt.near_field_layers;
  if (read_bake) {
    // Read back (lensmap bake) instead of baking: a probe does not depend on the camera.
    auto plans = nearfield::PlanProbes(sc.scene, request);
    if (!plans) return Fail("render", opt.scene + ": " + plans.error().message);
    PhaseTimer timer("probe_read");
    auto read = nearfield::ReadBake(bake_dir, sc.scene, *plans, rs.model);
    if (!read) return Fail("render", read.error().message);
    timer.Stop();
    if (const Status st = io::CheckOutputs(outputs, read->files); !st)
      return Fail("render", st.error().message);
    nearfield::AttachProbes(sc.scene, *read);
    p.bake.probes = read->probes;
    p.bake.seconds = read->seconds;
    p.bake_read = true;
  } else {
    auto baked =
        nearfield::BakeProbes(sc.scene, request, {rs.model, rs.threads, CacheDirOf(opt.cache)});
    if (!baked) return Fail("render", opt.scene + ": " + baked.error().message);
    for (const std::string& w : baked->warnings) Warn("render", opt.scene + ": " + w);
    p.bake = std::move(*baked);
  }
  return kExitOk;
}

// One frame's job: its camera (set in the scene), its outputs.
struct FrameJob {
  std::optional<long> frame;  // none: a render without --frames / --frame
  std::string output, preview;
  bool scene_output = false;         // the output is the scene's render.output (no -o)
  std::size_t index = 0, count = 0;  // of a sequence: "frame 3/49" among the frames rendered
};

// Renders one frame of `p`'s scene and writes its outputs (and its JSON line with --json, with
// the loading's and the preparation's times when given: the frame they were done for).
// Returns the exit code.
int RenderFrame(const RenderOptions& opt, render::RenderSettings rs, const Prepared& p,
                const std::string& bake_dir, const FrameJob& job, const RunTimings* loaded,
                const Prepared* prepared) {
  const scenefile::SceneFile& sc = p.file;
  const std::string where =
      opt.scene + (job.frame ? ": frame " + std::to_string(*job.frame) : std::string());
  ProgressBar progress(!opt.quiet && (opt.progress || StderrIsTerminal()),
                       job.count
                           ? "tiles, frame " + std::to_string(job.index) + "/" +
                                 std::to_string(job.count) + " (" + std::to_string(*job.frame) + ")"
                           : "tiles");
  rs.progress = [&progress](int done, int total) {
    progress.Update(std::size_t(done), std::size_t(total));
  };

  render::RenderStats stats;
  // `raytrace`: the exact reference through the actual mesh (Embree), same conventions.
  reference::RaytraceOptions ro;
  ro.fresnel_split = opt.fresnel_split;
  ro.max_depth = opt.max_depth;
  auto frame_or = rs.model == scene::RenderModel::raytrace
                      ? reference::RenderRaytrace(sc.scene, rs, ro, &stats)
                      : render::Render(sc.scene, rs, &stats);
  if (!frame_or) return Fail("render", where + ": " + frame_or.error().message);
  render::Frame& frame = *frame_or;
  const auto write0 = std::chrono::steady_clock::now();

  // (The pixels move into the image, not copied: the frame can be most of memory. Its sizes
  // and region, for the report, are read before.)
  const int full_width = frame.full_width, full_height = frame.full_height;
  const render::Region region = frame.region;
  io::Image img = render::FrameToImage(
      std::move(frame), {std::filesystem::absolute(opt.scene).string(),
                         std::string(scene::ModelName(rs.model)), rs.spp, stats.seconds});
  const std::string pt = !opt.pixel_type.empty() ? opt.pixel_type : sc.render.pixel_type;
  img.source_type = pt == "float" ? io::PixelType::float32 : io::PixelType::half;
  const std::string& output = job.output;
  const std::string& preview = job.preview;
  // One transaction: every file is written to a temporary first, then all are renamed.
  io::OutputTransaction files;
  io::WriteCounts counts;
  io::WriteOptions wo;
  wo.counts = &counts;
  wo.format = "openexr";     // for a name without an extension, such as /dev/stdout
  wo.display = opt.display;  // an 8-bit output (-o out.png, the preview) through the view
  io::AddImage(files, output, img, wo);
  io::Image pv;
  if (!preview.empty()) {
    // The preview: the colour (and the coverage with --alpha), 8-bit through the view.
    pv = io::PreviewImage(img, opt.display.alpha);
    wo.format = "png";
    io::AddImage(files, preview, pv, wo);
  }
  if (const Status st = CommitDeferringSignals(files); !st)
    return Fail("render", st.error().message);
  // Without -o the output is the scene's, beside the scene file: say where it went.
  if (job.scene_output && !opt.quiet)
    std::cerr << "lensmap: render : wrote " << Quote(output)
              << (preview.empty() ? std::string() : " and " + Quote(preview)) << std::endl;
  const double write_seconds = SecondsSince(write0);
  if (counts.non_finite + counts.out_of_range > 0)
    Warn("render", output + ": " + DescribeCleaned(counts) +
                       (img.source_type == io::PixelType::half
                            ? " (--pixel-type float keeps values beyond half's range)"
                            : ""));

  if (opt.json) {
    nlohmann::ordered_json j;
    if (job.frame) j["frame"] = *job.frame;
    j["seconds"] = stats.seconds;
    j["cpu_seconds"] = stats.cpu_seconds;
    j["width"] = full_width;
    j["height"] = full_height;
    j["region"] = {region.x0, region.y0, region.x1, region.y1};
    j["spp"] = rs.spp;
    j["triangles"] = stats.triangles;
    j["threads"] = stats.threads;
    j["tiles"] = stats.tiles;
    j["output"] = output;
    if (!preview.empty()) j["preview"] = preview;
    nlohmann::ordered_json fb = nlohmann::ordered_json::object();
    for (int f = 0; f < render::kFallbackCount; ++f)
      fb[std::string(render::ToString(render::Fallback(f)))] = stats.fallbacks[f];
    nlohmann::ordered_json lens_paths = nlohmann::ordered_json::object();
    for (int p = 0; p < render::kLensPathCount; ++p)
      lens_paths[std::string(render::ToString(render::LensPath(p)))] = stats.lens_paths[p];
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
    // Only where some lens's exit reflected totally under exact (render/tir_walk.h).
    if (stats.tir_walks > 0 || stats.tir_exhausted > 0)
      j["tir_walks"] = {{"rays", stats.tir_walks},
                        {"reflections", stats.tir_reflections},
                        {"exhausted", stats.tir_exhausted}};
    nlohmann::ordered_json probes = nlohmann::ordered_json::array();
    for (const nearfield::ProbePlan& pp : p.bake.probes)
      probes.push_back({{"object", sc.scene.objects[pp.object].name},
                        {"face_size", pp.face_size},
                        {"probe", {pp.center.x, pp.center.y, pp.center.z}}});
    for (std::size_t i = 0; i < p.bake.probes.size(); ++i)
      if (p.bake.probes[i].layers > 1) probes[i]["layers"] = p.bake.probes[i].layers;
    j["near_field"] = {{"source", p.bake_read             ? "read"
                                  : p.bake.probes.empty() ? "none"
                                                          : "baked"},
                       {"probes", probes},
                       {"bake_seconds", p.bake.seconds},
                       {"lookups", stats.probe_lookups},
                       {"hits", stats.probe_hits},
                       {"unconverged", stats.probe_unconverged}};
    if (p.bake_read) j["near_field"]["bake"] = bake_dir;
    j["fallbacks"] = fb;
    j["lens_paths"] = lens_paths;
    j["curvature"] = {{"fitted", p.prepared.fitted},
                      {"cached", p.prepared.cached},
                      {"closed_form", p.prepared.closed_form}};
    j["non_finite_cleaned"] = counts.non_finite;
    j["out_of_range_clamped"] = counts.out_of_range + counts.display_clipped;
    nlohmann::ordered_json timings;
    if (loaded) {
      timings["startup"] = loaded->startup;
      timings["load"] = PhasesJson(loaded->load, loaded->load_phases);
    }
    if (prepared) timings["prepare"] = PhasesJson(prepared->seconds, prepared->phases);
    timings["frame"] = stats.seconds;
    timings["write"] = write_seconds;
    timings["process_cpu"] = ProcessCpuSeconds();
    j["times"] = timings;
    std::cout << j.dump() << std::endl;
  }
  return kExitOk;
}

// The options of lensmap render, into opt.
void AddRenderOptions(CLI::App& sub, RenderOptions* opt) {
  sub.add_option("SCENE", opt->scene, kSceneHelp)->required();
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
  sub.add_option("--preview", opt->preview,
                 "Also write an 8-bit preview (PNG, JPEG, ...) through the display view");
  AddDisplayOptions(sub, &opt->display, true);
  sub.add_option("--pixel-type", opt->pixel_type, "EXR pixel type (default half)")
      ->check(CLI::IsMember({"half", "float"}));
  sub.add_option("--model", opt->model, "Refraction model of glass objects (overrides the scene's)")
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
  sub.add_option(
         "--near-field-layers", opt->near_field_layers,
         "Depth layers per near-field probe texel (1..8; depth peeling from the probe point: "
         "surfaces hidden from it are found); overrides the scene's near_field.layers")
      ->check(CLI::Range(1, scene::kMaxProbeLayers));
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
  auto* frames = sub.add_option("--frames", opt->frames,
                                "Render the frames A-B[xSTEP] of the camera path, one output each "
                                "(-o with a frame field: one digit per # or @, %04d)")
                     ->type_name("RANGE");
  sub.add_option("--fps", opt->gltf.fps,
                 "glTF: frames per second of the camera's animation, frame N at N / FPS seconds "
                 "(default 24)")
      ->check(CLI::Range(1e-3, 1e6));
  sub.add_option("--frame", opt->frame, "Render frame N of the camera path")
      ->check(CLI::Range(0l, kMaxFrame))
      ->excludes(frames);
  sub.add_flag("--skip-existing", opt->skip_existing,
               "Leave out a frame whose output is already a complete image of this render's "
               "window (and whose preview exists)");
  sub.add_option("--memory-limit", opt->memory_limit,
                 "Refuse a frame estimated over SIZE, e.g. 16G (default 8G, or "
                 "$LENSMAP_MEMORY_LIMIT; 0 = no limit)")
      ->check(CLI::Validator(
          [](std::string& s) { return ParseByteSize(s) ? "" : "expected a size such as 16G"; },
          "SIZE"));
}

// The frames to render and their outputs (the command line's over the scene's). Returns the
// exit code, 0 when done.
int FrameJobsOf(const RenderOptions& opt, const scenefile::SceneFile& sc,
                const std::optional<FrameRange>& range, std::vector<FrameJob>& jobs) {
  // Command-line options override the scene's render block.
  std::string output = !opt.output.empty() ? opt.output : sc.render.output;
  if (output.empty()) return Fail("render", "no output: give -o OUT.exr or render.output");
  const std::string preview = !opt.preview.empty() ? opt.preview : sc.render.preview;
  // The frames and their outputs: the patterns expanded (a render without --frames or
  // --frame writes to the names as given).
  const bool scene_output = opt.output.empty();
  if (!range) jobs.push_back({std::nullopt, output, preview, scene_output});
  if (range) {
    std::vector<std::string> names, previews;
    std::string error;
    if (!ExpandFrames(output, *range, names, &error) ||
        (!preview.empty() && !ExpandFrames(preview, *range, previews, &error))) {
      Fail("render", error);
      // (A name from the command line is a bad command line; the scene's, bad input.)
      const bool given = names.empty() ? !opt.output.empty() : !opt.preview.empty();
      return given ? kExitUsage : kExitFailure;
    }
    for (long i = 0; i < range->count(); ++i)
      jobs.push_back({range->at(i), names[std::size_t(i)],
                      previews.empty() ? "" : previews[std::size_t(i)], scene_output});
  }
  return kExitOk;
}

// The render settings: the command line's options over the scene's render block (--size
// sets the scene's camera, --model overrides the objects' own models), within the memory
// budget. Returns the exit code, 0 when done.
int RenderSettingsOf(const RenderOptions& opt, std::uint64_t budget, scenefile::SceneFile& sc,
                     render::RenderSettings& rs) {
  if (!opt.size.empty()) {
    int w, h;
    if (std::string error; !ParseSize(opt.size, render::kMaxImageSide, w, h, &error))
      return FailUsage("render", "--size: " + error + ", e.g. 1920x1080");
    sc.scene.camera.width = w;
    sc.scene.camera.height = h;
  }
  rs.spp = opt.spp > 0 ? opt.spp : sc.render.spp;
  rs.tile = opt.tile > 0 ? opt.tile : sc.render.tile;
  rs.threads = opt.threads;
  rs.layers = opt.layers > 0 ? opt.layers : sc.render.layers;
  if (!opt.region.empty()) {
    if (std::string error;
        !CheckRegion(opt.region, sc.scene.camera.width, sc.scene.camera.height, &error))
      return FailUsage("render", "--region: " + error);
    rs.region = render::Region{opt.region[0], opt.region[1], opt.region[2], opt.region[3]};
  }
  std::vector<std::string> aovs = !opt.aovs.empty() ? opt.aovs : sc.render.aovs;
  for (const std::string& a : aovs) {
    rs.aov_depth |= a == "depth";
    rs.aov_normal |= a == "normal";
    rs.aov_id |= a == "id";
    rs.aov_uv |= a == "uv";
    rs.aov_lens |= a == "lens";
  }
  rs.model = sc.render.model;
  if (!opt.model.empty()) {
    rs.model = *scene::ParseModelName(opt.model);
    // The command line overrides every object's own model too.
    builder::OverrideObjectModels(sc.scene);
  }
  if (opt.fresnel_split && rs.model != scene::RenderModel::raytrace) {
    Fail("render", "--fresnel-split is for --model raytrace (this render's model is " +
                       std::string(scene::ModelName(rs.model)) + ")");
    return kExitUsage;
  }
  // The near-field probes it will bake or read (the plan's errors are PrepareForRender's).
  std::uint64_t probe_bytes = 0;
  if (rs.model != scene::RenderModel::raytrace) {
    nearfield::NearFieldRequest request = NearFieldRequestOf(sc.render.near_field, opt.near_field);
    request.layers = opt.near_field_layers;
    if (auto plans = nearfield::PlanProbes(sc.scene, request))
      for (const nearfield::ProbePlan& plan : *plans)
        probe_bytes += render::EstimateProbeBytes(plan.face_size, plan.layers);
  }
  if (Status st = render::CheckMemoryBudget(rs, sc.scene.camera, budget,
                                            render::PeelsGlass(sc.scene), probe_bytes);
      !st)
    return Fail("render", opt.scene + ": " + st.error().message +
                              " (--memory-limit SIZE or LENSMAP_MEMORY_LIMIT raises it)");
  return kExitOk;
}

// Long work announced: `frames` renders of `camera` (a sequence when `sequence`), their
// samples and an estimated time, when it is over LongRunSeconds().
void WarnIfLongRender(const RenderOptions& opt, const render::RenderSettings& rs,
                      const scene::Camera& camera, long long frames, bool sequence) {
  const render::Region window =
      rs.region.value_or(render::Region{0, 0, camera.width, camera.height});
  WarnIfLong("render", opt.scene, render::EstimateRun(rs, camera, frames, opt.fresnel_split),
             rs.model,
             std::to_string(window.width()) + "x" + std::to_string(window.height()) + " pixels x " +
                 std::to_string(rs.spp) + " spp" +
                 (sequence ? " x " + std::to_string(frames) + " frames" : ""));
}

// Prepares and renders the frames of `jobs` (the ones whose outputs are there already left out
// with --skip-existing). `sc` is moved from. Returns the exit code.
int RenderJobs(const RenderOptions& opt, const render::RenderSettings& rs, scenefile::SceneFile& sc,
               const std::vector<FrameJob>& jobs, const std::vector<std::filesystem::path>& outputs,
               bool frames, std::chrono::steady_clock::time_point t0, const RunTimings& timings) {
  const std::string bake_dir = !opt.bake.empty() ? opt.bake : sc.render.bake;
  if (rs.model == scene::RenderModel::raytrace && !opt.bake.empty())
    Warn("render", "--bake: raytrace traces the scene itself; the bake is not read");

  // Each frame's camera, and the frames whose outputs are there already.
  const scene::Camera base = sc.scene.camera;
  std::vector<scene::Camera> cameras;
  std::vector<glm::dvec3> positions = {base.position};  // the scene's camera first
  std::vector<bool> skip;
  for (const FrameJob& job : jobs) {
    cameras.push_back(job.frame ? scene::CameraAt(sc.camera_path, base, double(*job.frame)) : base);
    positions.push_back(cameras.back().position);
    const render::Region region = rs.region.value_or(render::Region{0, 0, base.width, base.height});
    skip.push_back(opt.skip_existing &&
                   IsCompleteExr(job.output, base.width, base.height, region) &&
                   (job.preview.empty() || std::filesystem::exists(job.preview)));
  }
  const long long to_render = std::count(skip.begin(), skip.end(), false);
  WarnIfLongRender(opt, rs, base, to_render, frames);
  // The view-independent work, once per set of camera sides (builder::CameraSides; one for
  // nearly every path): the glass pass and the near field. The bake folder was baked with
  // the scene's own camera: read for the frames on its sides.
  const std::vector<std::vector<int>> sides = builder::CameraSides(sc.scene, positions);
  std::optional<scenefile::SceneFile> pristine;  // the scene unprepared, when needed again
  const std::vector<int>* first_sides = nullptr;
  for (std::size_t i = 0; i < jobs.size() && !pristine; ++i) {
    if (skip[i]) continue;
    if (!first_sides) first_sides = &sides[i + 1];
    if (sides[i + 1] != *first_sides) pristine = sc;
  }
  std::map<std::vector<int>, Prepared> prepared;
  double preprocess_seconds = 0;
  int rendered = 0, skipped = 0;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    FrameJob job = jobs[i];
    if (frames) {
      job.index = static_cast<std::size_t>(rendered) + 1;
      job.count = std::size_t(to_render);
    }
    if (skip[i]) {
      ++skipped;
      if (opt.json) {
        nlohmann::ordered_json j;
        if (jobs[i].frame) j["frame"] = *jobs[i].frame;
        j["output"] = jobs[i].output;
        j["skipped"] = true;
        std::cout << j.dump() << std::endl;
      }
      continue;
    }
    auto it = prepared.find(sides[i + 1]);
    bool just_prepared = false;
    if (it == prepared.end()) {
      const auto p0 = std::chrono::steady_clock::now();
      // (sc is moved on the first pass alone: prepared is empty only then.)
      // NOLINTNEXTLINE(bugprone-use-after-move)
      Prepared p{prepared.empty() ? std::move(sc) : *pristine, {}, {}, false, 0, {}};
      p.file.scene.camera = cameras[i];
      const bool read_bake = !bake_dir.empty() && sides[i + 1] == sides[0];
      TakePhaseSeconds();
      if (int code = PrepareForRender(opt, rs, bake_dir, read_bake, outputs, p); code != 0)
        return code;
      p.seconds = SecondsSince(p0);
      p.phases = TakePhaseSeconds();
      if (!bake_dir.empty() && !read_bake)
        Warn("render", opt.scene + ": frame " + std::to_string(*jobs[i].frame) +
                           ": the camera is on the other side of a fitted lens than the "
                           "scene's camera; its near field is baked, not read");
      preprocess_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                          (prepared.empty() ? t0 : p0))
                                .count();
      it = prepared.emplace(sides[i + 1], std::move(p)).first;
      just_prepared = true;
    }
    Prepared& p = it->second;
    p.file.scene.camera = cameras[i];
    if (int code = RenderFrame(opt, rs, p, bake_dir, job, rendered == 0 ? &timings : nullptr,
                               just_prepared ? &p : nullptr);
        code != 0)
      return code;
    ++rendered;
  }
  if (opt.json && frames)
    std::cout << nlohmann::ordered_json{{"frames", rendered},
                                        {"skipped", skipped},
                                        {"preprocess_seconds", preprocess_seconds},
                                        {"seconds", std::chrono::duration<double>(
                                                        std::chrono::steady_clock::now() - t0)
                                                        .count()}}
                     .dump()
              << std::endl;
  return kExitOk;
}

// lensmap render: the scene, its frames and their outputs, the settings, then the frames.
int RunRender(const RenderOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RunTimings timings;
  timings.startup = ProcessCpuSeconds();
  TakePhaseSeconds();
  InstallTerminationHandlers();
  std::string budget_error;
  std::uint64_t budget = 0;
  if (!MemoryLimit(opt.memory_limit, budget, &budget_error)) {
    Fail("render", budget_error);
    return kExitUsage;
  }
  if (const int code = CheckDisplayOptions("render", opt.display); code != kExitOk) return code;
  std::string frames_error;
  const std::optional<FrameRange> range = FramesOf(opt, &frames_error);
  if (!frames_error.empty()) {
    Fail("render", frames_error);
    return kExitUsage;
  }
  auto loaded = scenefile::LoadAnyScene(opt.scene, opt.gltf);
  if (!loaded) return Fail("render", loaded.error().message);
  scenefile::SceneFile& sc = *loaded;
  for (const std::string& w : sc.warnings) Warn("render", w);

  std::vector<FrameJob> jobs;
  if (const int code = FrameJobsOf(opt, sc, range, jobs); code != kExitOk) return code;
  std::vector<std::filesystem::path> outputs;
  for (const FrameJob& job : jobs) {
    outputs.emplace_back(job.output);
    if (!job.preview.empty()) outputs.emplace_back(job.preview);
  }
  if (const Status st = io::CheckOutputs(outputs, sc.inputs); !st)
    return Fail("render", st.error().message);
  render::RenderSettings rs;
  if (const int code = RenderSettingsOf(opt, budget, sc, rs); code != kExitOk) return code;
  timings.load = SecondsSince(t0);
  timings.load_phases = TakePhaseSeconds();
  return RenderJobs(opt, rs, sc, jobs, outputs, range.has_value(), t0, timings);
}

}  // namespace

Runner SetupRender(CLI::App& sub) {
  auto opt = std::make_shared<RenderOptions>();
  AddRenderOptions(sub, opt.get());
  return [opt]() -> int { return RunRender(*opt); };
}

}  // namespace lensmap::cli
