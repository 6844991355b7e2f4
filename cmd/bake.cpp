// lensmap bake — a scene's near-field probes to a folder, for `lensmap render --bake`
// (lib/nearfield/bake_file.h). A probe does not depend on the camera (the paper, Section 7), so
// a static scene bakes once for every frame and every camera.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <system_error>

#include <nlohmann/json.hpp>

#include "builder/prepare.h"
#include "common.h"
#include "core/text.h"
#include "io/output.h"
#include "nearfield/bake.h"
#include "nearfield/bake_file.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCommand = "bake";

struct BakeOptions {
  std::string scene;
  scenefile::GltfOptions gltf;  // for a glTF SCENE
  std::string output;
  int face_size = 0;
  int near_field_layers = 0;
  std::string near_field;
  std::string model;
  int threads = 0;
  bool json = false;
  CacheOptions cache;
};

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The folders that creating `dir` makes, deepest first (empty when it exists).
std::vector<fs::path> MissingFolders(const fs::path& dir) {
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = fs::absolute(dir, ec).lexically_normal(); !p.empty() && !fs::exists(p, ec);
       p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  return missing;
}

// Removes the folders MissingFolders named, if still empty.
void RemoveFolders(const std::vector<fs::path>& folders) {
  std::error_code ec;
  for (const fs::path& p : folders) fs::remove(p, ec);
}

int RunBake(const BakeOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  auto loaded = scenefile::LoadAnyScene(opt.scene, opt.gltf);
  if (!loaded) return Fail(kCommand, loaded.error().message);
  scenefile::SceneFile& sc = *loaded;
  for (const std::string& w : sc.warnings) Warn(kCommand, w);

  const fs::path dir = !opt.output.empty() ? fs::path(opt.output) : fs::path(sc.render.bake);
  if (dir.empty()) return Fail(kCommand, "no output folder: give -o DIR or render.bake");
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  const bool exists = fs::exists(status);
  if (exists && !fs::is_directory(status))
    return Fail(kCommand, Quote(dir.string()) +
                              " exists and is not a folder (a bake is a folder "
                              "of probe files and manifest.json)");

  // The model of glass seen in the probes: the render's (the scene's, or --model, which
  // overrides every object's own as render's does).
  scene::RenderModel model = sc.render.model;
  if (!opt.model.empty()) {
    model = *scene::ParseModelName(opt.model);
    builder::OverrideObjectModels(sc.scene);
  }
  if (model == scene::RenderModel::raytrace)
    return Fail(kCommand, opt.scene +
                              ": render.model is raytrace, which traces the scene itself "
                              "and reads no probe; give --model for glass in the probes");
  builder::PrepareStats prepared;
  if (const Status st =
          scenefile::PrepareScene(sc, {&model, 1}, {CacheDirOf(opt.cache)}, &prepared);
      !st)
    return Fail(kCommand, st.error().message);
  for (const std::string& w : prepared.warnings) Warn(kCommand, opt.scene + ": " + w);
  nearfield::NearFieldRequest request = NearFieldRequestOf(sc.render.near_field, opt.near_field);
  request.face_size = opt.face_size;
  request.layers = opt.near_field_layers;
  auto plans = nearfield::PlanProbes(sc.scene, request);
  if (!plans) return Fail(kCommand, opt.scene + ": " + plans.error().message);

  // The outputs, checked before any work: none may be one of the scene's inputs.
  if (exists) {
    std::vector<fs::path> outputs = {dir / nearfield::kManifestName};
    for (const nearfield::ProbePlan& p : *plans)
      outputs.push_back(dir / nearfield::ProbeFileName(p.object, sc.scene.objects[p.object].name));
    if (const Status st = io::CheckOutputs(outputs, sc.inputs); !st)
      return Fail(kCommand, st.error().message);
  }

  nearfield::BakeManifest manifest;
  manifest.scene = fs::path(opt.scene).filename().string();
  if (opt.face_size > 0) manifest.face_size = opt.face_size;
  if (opt.near_field_layers > 0) manifest.layers = opt.near_field_layers;
  if (!opt.model.empty()) manifest.model = model;
  std::vector<scene::DistanceProbe> probes;
  std::vector<double> seconds;
  for (const nearfield::ProbePlan& plan : *plans) {
    const auto t = std::chrono::steady_clock::now();
    auto probe = nearfield::BakeProbe(sc.scene, plan, {model, opt.threads});
    if (!probe)
      return Fail(kCommand, opt.scene + ": object \"" + sc.scene.objects[plan.object].name +
                                "\": its near-field probe: " + probe.error().message);
    manifest.probes.push_back(nearfield::MakeBakeEntry(sc.scene, plan, model, *probe));
    probes.push_back(std::move(*probe));
    seconds.push_back(SecondsSince(t));
  }

  // The folder is made only now, once everything is baked, and removed again if the bake
  // cannot be written.
  const std::vector<fs::path> made = MissingFolders(dir);
  if (!exists) fs::create_directories(dir, ec);
  if (ec)
    return Fail(kCommand, "cannot make the folder " + Quote(dir.string()) + ": " + ec.message());
  if (const Status st = nearfield::WriteBake(dir, manifest, probes); !st) {
    RemoveFolders(made);
    return Fail(kCommand, st.error().message);
  }
  if (plans->empty())
    Warn(kCommand, opt.scene +
                       ": no object needs a probe (no glass or mirror with other objects "
                       "around it, or the near field is off): " +
                       Quote((dir / nearfield::kManifestName).string()) + " lists none");

  if (opt.json) {
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < manifest.probes.size(); ++i) {
      const nearfield::BakeEntry& e = manifest.probes[i];
      list.push_back({{"object", e.object},
                      {"file", (dir / e.file).string()},
                      {"face_size", e.plan.face_size},
                      {"probe", {e.plan.center.x, e.plan.center.y, e.plan.center.z}},
                      {"hash", nearfield::HashHex(e.hash)},
                      {"seconds", seconds[i]}});
      if (e.plan.layers > 1) list.back()["layers"] = e.plan.layers;
    }
    const nlohmann::ordered_json j = {{"output", dir.string()},
                                      {"manifest", (dir / nearfield::kManifestName).string()},
                                      {"model", scene::ModelName(model)},
                                      {"probes", list},
                                      {"seconds", SecondsSince(t0)}};
    std::cout << j.dump() << std::endl;
  }
  return kExitOk;
}

}  // namespace

Runner SetupBake(CLI::App& sub) {
  auto opt = std::make_shared<BakeOptions>();
  sub.add_option("SCENE", opt->scene, kSceneHelp)->required();
  AddGltfOptions(sub, &opt->gltf);
  sub.add_option("-o,--output", opt->output,
                 "Output folder, made if missing (default: the scene's render.bake)")
      ->type_name("DIR");
  sub.add_option("--face-size", opt->face_size,
                 "Face size of every probe, in texels (overrides the scene's)")
      ->check(CLI::Range(1, scene::kMaxProbeFaceSize));
  sub.add_option("--near-field", opt->near_field,
                 "auto (a probe for each glass or mirror object with other objects around it) "
                 "or off (none); overrides the scene's, as render's --near-field")
      ->check(CLI::IsMember({"auto", "off"}));
  sub.add_option("--near-field-layers", opt->near_field_layers,
                 "Depth layers per probe texel (1..8; overrides the scene's near_field.layers; "
                 "render reads them whatever its own)")
      ->check(CLI::Range(1, scene::kMaxProbeLayers));
  sub.add_option("--model", opt->model,
                 "Refraction model of glass seen in the probes (default the scene's render.model; "
                 "render with the same --model)")
      ->check(CLI::IsMember(CliModelNames(false)));
  AddCacheOptions(sub, &opt->cache);
  sub.add_option("--threads", opt->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  sub.add_flag("--json", opt->json, "Print a JSON summary on stdout");
  return [opt]() { return RunBake(*opt); };
}

}  // namespace lensmap::cli
