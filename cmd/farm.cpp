// lensmap farm slurm — a sequence rendered on a Slurm cluster: an sbatch submission script
// with one preprocessing job (the near-field bake and the curvature fits, to a work folder),
// then a job array after it (--dependency=afterok), each task rendering its chunk of frames
// with --skip-existing; with --regions, every frame in tiles and a merge job after the array.
// The scheduling, queueing and retries are Slurm's.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common.h"
#include "core/text.h"
#include "io/output.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCommand = "farm slurm";

struct FarmOptions {
  std::string scene;
  std::string frames;
  int chunk = 1;
  std::string output;
  std::string preview;
  io::DisplayOptions display;  // the previews' --exposure, --view, --alpha, passed to render
  std::string work_dir;
  bool submit = false;
  std::string partition;
  std::string time;
  int cpus_per_task = 0;
  std::string regions;
  std::string script;
  std::string job_name = "lensmap";
  bool json = false;
  scenefile::GltfOptions gltf;  // for a glTF SCENE (and --environment for any), passed on
};

// `text` for a POSIX shell, in single quotes.
std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  out += '\'';
  return out;
}

// The path of this executable, for the jobs to run.
std::string SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("lensmap") : self.string();
}

// Whether `tool` is an executable on $PATH.
bool OnPath(const std::string& tool) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':'))
    if (!dir.empty() && ::access((fs::path(dir) / tool).c_str(), X_OK) == 0) return true;
  return false;
}

// What the script needs, resolved.
struct Plan {
  std::string lensmap, scene, output, preview, work;
  std::string display_args;  // the previews' --exposure, --view, --alpha
  std::string scene_args;    // the glTF options and --environment, for bake
  std::string render_args;   // the same and --fps, for render
  FrameRange range;
  long chunks = 1;
  int columns = 1, rows = 1;  // regions
  int width = 0, height = 0;
  bool bake = true;  // not for raytrace (it reads no probe)
  int regions() const { return columns * rows; }
  long tasks() const { return chunks * regions(); }
};

// The #SBATCH-style options every job gets.
std::string JobOptions(const FarmOptions& opt, const std::string& name) {
  std::string o = " --job-name=" + ShellQuote(opt.job_name + "-" + name);
  if (!opt.partition.empty()) o += " --partition=" + ShellQuote(opt.partition);
  if (!opt.time.empty()) o += " --time=" + ShellQuote(opt.time);
  if (opt.cpus_per_task > 0) o += " --cpus-per-task=" + std::to_string(opt.cpus_per_task);
  return o;
}

std::string Script(const FarmOptions& opt, const Plan& p) {
  const std::string lensmap = ShellQuote(p.lensmap), scene = ShellQuote(p.scene);
  const std::string logs = p.work + "/logs", bake = p.work + "/bake", fits = p.work + "/fits";
  const std::string threads = " --threads \"${SLURM_CPUS_PER_TASK:-1}\"";
  const std::string pattern = fs::path(p.output).filename().string();
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by lensmap farm slurm: " << p.scene << ", frames " << p.range.first << "-"
    << p.range.last << "x" << p.range.step << " (" << p.range.count() << ") in " << p.chunks
    << " chunks of " << opt.chunk;
  if (p.regions() > 1) s << ", each frame in " << p.columns << "x" << p.rows << " regions";
  s << ".\n"
    << "# Run with bash: it submits the jobs with sbatch and prints \"<job> <id>\" for each.\n"
    << "# Rerun it to finish an interrupted set: frames already written are skipped.\n"
    << "set -euo pipefail\n"
    << "mkdir -p " << ShellQuote(logs) << "\n"
    << "# --parsable prints ID[;CLUSTER]; anything else stops the script (set -e does not reach\n"
    << "# into $(...), so submit checks sbatch's exit code and its output itself).\n"
    << "submit() {\n"
    << "  local out id\n"
    << "  if ! out=$(sbatch --parsable \"$@\"); then\n"
    << "    echo \"lensmap farm: sbatch failed; it printed '$out'\" >&2; return 1\n"
    << "  fi\n"
    << "  id=${out%%;*}\n"
    << "  if [[ ! $id =~ ^[0-9]+$ ]]; then\n"
    << "    echo \"lensmap farm: sbatch printed no job id: '$out'\" >&2; return 1\n"
    << "  fi\n"
    << "  echo \"$id\"\n"
    << "}\n\n";
  // The preprocessing job.
  s << "# The view-independent work, once: the curvature fits and the near-field probes.\n"
    << "pre=$(submit" << JobOptions(opt, "pre") << " --output=" << ShellQuote(logs + "/pre-%j.out")
    << " <<'LENSMAP_JOB'\n#!/bin/bash\nset -euo pipefail\n";
  if (p.bake)
    s << lensmap << " bake " << scene << p.scene_args << " -o " << ShellQuote(bake)
      << " --cache-dir " << ShellQuote(fits) << threads << " --json\n";
  else
    s << "# (raytrace: no probe to bake, no curvature to fit)\ntrue\n";
  s << "LENSMAP_JOB\n)\necho \"preprocess $pre\"\n\n";
  // The array.
  s << "# The frames: task i renders chunk i / " << p.regions() << ", region i % " << p.regions()
    << ".\n"
    << "render=$(submit" << JobOptions(opt, "render") << " --dependency=afterok:\"$pre\""
    << " --array=0-" << p.tasks() - 1 << " --output=" << ShellQuote(logs + "/render-%A_%a.out")
    << " <<'LENSMAP_JOB'\n#!/bin/bash\nset -euo pipefail\n"
    << "task=$SLURM_ARRAY_TASK_ID\n"
    << "chunk=$((task / " << p.regions() << ")) region=$((task % " << p.regions() << "))\n"
    << "first=$((" << p.range.first << " + chunk * " << opt.chunk * p.range.step << "))\n"
    << "last=$((first + " << (opt.chunk - 1) * p.range.step << "))\n"
    << "if ((last > " << p.range.last << ")); then last=" << p.range.last << "; fi\n";
  std::string region_args;
  if (p.regions() > 1) {
    s << "windows=(";
    for (int r = 0; r < p.rows; ++r)
      for (int c = 0; c < p.columns; ++c)
        s << " " << long(c) * p.width / p.columns << "," << long(r) * p.height / p.rows << ","
          << long(c + 1) * p.width / p.columns << "," << long(r + 1) * p.height / p.rows;
    s << " )\n";
    region_args = " --region \"${windows[region]}\" -o " + ShellQuote(p.work + "/tiles/r") +
                  "\"$region\"" + ShellQuote("/" + pattern);
    s << "mkdir -p " << ShellQuote(p.work + "/tiles/r") << "\"$region\"\n";
  } else {
    region_args = " -o " + ShellQuote(p.output);
    if (!p.preview.empty()) region_args += " --preview " + ShellQuote(p.preview) + p.display_args;
  }
  s << lensmap << " render " << scene << p.render_args << " --frames \"$first-${last}x"
    << p.range.step << "\"" << region_args << " --skip-existing";
  if (p.bake) s << " --bake " << ShellQuote(bake) << " --cache-dir " << ShellQuote(fits);
  s << threads << " --quiet --json\nLENSMAP_JOB\n)\necho \"render $render\"\n";
  // The merge.
  if (p.regions() > 1) {
    s << "\n# Every frame's regions pasted into the whole frame.\n"
      << "merge=$(submit" << JobOptions(opt, "merge") << " --dependency=afterok:\"$render\""
      << " --output=" << ShellQuote(logs + "/merge-%j.out")
      << " <<'LENSMAP_JOB'\n#!/bin/bash\nset -euo pipefail\n"
      << lensmap << " merge --frames " << p.range.first << "-" << p.range.last << "x"
      << p.range.step << " -o " << ShellQuote(p.output) << " --skip-existing --json";
    for (int r = 0; r < p.regions(); ++r)
      s << " " << ShellQuote(p.work + "/tiles/r" + std::to_string(r) + "/" + pattern);
    s << "\nLENSMAP_JOB\n)\necho \"merge $merge\"\n";
  }
  return s.str();
}

// A Slurm job id: a whole number.
bool IsJobId(const std::string& id) {
  return !id.empty() && id.size() <= 18 &&
         std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Runs the script with bash; its stdout in *out. Returns bash's exit code (-1: not run).
int RunScript(const std::string& file, std::string* out) {
  const std::string cmd = "bash " + ShellQuote(file);
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) out->append(buf, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int RunFarm(const FarmOptions& opt) {
  auto range = ParseFrameRange(opt.frames);
  if (!range) {
    Fail(kCommand, "--frames " + range.error().message);
    return kExitUsage;
  }
  if (const int code = CheckDisplayOptions(kCommand, opt.display); code != kExitOk) return code;
  Plan p;
  p.range = *range;
  if (opt.display.exposure != 0) {
    char ev[32];  // the shortest text that reads back as the same double
    const auto end = std::to_chars(ev, ev + sizeof ev, opt.display.exposure).ptr;
    p.display_args += " --exposure " + std::string(ev, end);
  }
  if (!opt.display.view.empty()) p.display_args += " --view " + ShellQuote(opt.display.view);
  if (opt.display.alpha) p.display_args += " --alpha";
  if (std::string error;
      !opt.regions.empty() && !ParseSize(opt.regions, render::kMaxImageSide, p.columns, p.rows,
                                         &error, "COLUMNSxROWS", "columns and rows"))
    return FailUsage(kCommand, "--regions: " + error + ", e.g. 2x2");
  if (opt.submit && !OnPath("sbatch"))
    return Fail(kCommand,
                "--submit needs Slurm: sbatch is not on PATH (install slurm-client, "
                "or leave out --submit to write the script)");
  auto loaded = scenefile::LoadAnyScene(opt.scene, opt.gltf);
  if (!loaded) return Fail(kCommand, loaded.error().message);
  const scenefile::SceneFile& sc = *loaded;
  p.width = sc.scene.camera.width;
  p.height = sc.scene.camera.height;
  if (p.columns > p.width || p.rows > p.height)
    return FailUsage(kCommand, "--regions " + opt.regions + ": more regions than the " +
                                   std::to_string(p.width) + "x" + std::to_string(p.height) +
                                   " image has pixels across");
  p.bake = sc.render.model != scene::RenderModel::raytrace;
  std::error_code ec;
  p.lensmap = SelfPath();
  p.scene = fs::absolute(opt.scene, ec).lexically_normal().string();
  // (The render tasks get the fps too; bake's probes do not depend on the camera.)
  const scenefile::GltfOptions& g = opt.gltf;
  std::string common, fps;
  if (g.scene >= 0) common += " --gltf-scene " + std::to_string(g.scene);
  if (!g.camera.empty()) common += " --camera " + ShellQuote(g.camera);
  if (!g.environment.empty())
    common +=
        " --environment " + ShellQuote(fs::absolute(g.environment, ec).lexically_normal().string());
  const auto number = [](double x) {
    std::ostringstream f;
    f.precision(17);
    f << x;
    return f.str();
  };
  if (!g.environment_rotate.empty()) {
    common += " --environment-rotate ";
    for (std::size_t i = 0; i < g.environment_rotate.size(); ++i)
      common += (i ? "," : "") + number(g.environment_rotate[i]);
  }
  if (g.environment_intensity >= 0)
    common += " --environment-intensity " + number(g.environment_intensity);
  if (!g.environment_layout.empty())
    common += " --environment-layout " + ShellQuote(g.environment_layout);
  if (g.fps > 0) fps = " --fps " + number(g.fps);
  p.scene_args = common;
  p.render_args = common + fps;
  const std::string output = !opt.output.empty() ? opt.output : sc.render.output;
  if (output.empty()) return Fail(kCommand, "no output: give -o PATTERN or render.output");
  p.output = fs::absolute(output, ec).lexically_normal().string();
  std::vector<std::string> names;
  std::string error;
  if (!ExpandFrames(p.output, p.range, names, &error)) {
    Fail(kCommand, error);
    return opt.output.empty() ? kExitFailure : kExitUsage;
  }
  // The previews: --preview's, else the scene's (which every task would write). A region's
  // crop has none (merge pastes the EXRs only).
  const std::string preview = !opt.preview.empty() ? opt.preview : sc.render.preview;
  if (!preview.empty()) {
    if (p.regions() > 1) {
      Fail(kCommand,
           (!opt.preview.empty() ? "--preview" : "the scene's render.preview " + Quote(preview)) +
               std::string(": no previews with --regions (merge pastes the EXRs)"));
      return opt.preview.empty() ? kExitFailure : kExitUsage;
    }
    p.preview = fs::absolute(preview, ec).lexically_normal().string();
    if (!ExpandFrames(p.preview, p.range, names, &error)) {
      Fail(kCommand, error);
      return opt.preview.empty() ? kExitFailure : kExitUsage;
    }
  }
  p.work = fs::absolute(!opt.work_dir.empty() ? fs::path(opt.work_dir)
                                              : fs::path(p.output).parent_path() / "lensmap-farm",
                        ec)
               .lexically_normal()
               .string();
  p.chunks = (p.range.count() + opt.chunk - 1) / opt.chunk;
  const std::string script = Script(opt, p);

  if (!opt.submit) {
    if (opt.script.empty()) {
      std::cout << script;
      return kExitOk;
    }
    if (const Status st = io::WriteFileAtomic(opt.script, script); !st)
      return Fail(kCommand, st.error().message);
    return kExitOk;
  }
  // Submitted: the script kept (--script FILE) or in the work folder.
  fs::create_directories(p.work, ec);
  const std::string file = !opt.script.empty() ? opt.script : p.work + "/submit.sh";
  if (const Status st = io::WriteFileAtomic(file, script); !st)
    return Fail(kCommand, st.error().message);
  std::string out;
  const int code = RunScript(file, &out);
  // "<job> <id>" lines, a job id a whole number (the script checks too).
  nlohmann::ordered_json j = {{"script", file}};
  std::istringstream lines(out);
  std::string line, bad;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string job, id, rest;
    words >> job >> id >> rest;
    if (!job.empty() && IsJobId(id) && rest.empty())
      j[job] = std::atoll(id.c_str());
    else if (bad.empty())
      bad = line;
  }
  if (code != 0)
    return Fail(kCommand, "submitting " + Quote(file) + " failed (bash exit " +
                              std::to_string(code) + ")" +
                              (j.size() > 1 ? "; submitted: " + j.dump() : std::string()));
  const int jobs = p.regions() > 1 ? 3 : 2;
  if (!bad.empty() || int(j.size()) != 1 + jobs)
    return Fail(kCommand,
                "submitting " + Quote(file) + ": sbatch gave no job id for every job (" +
                    (bad.empty() ? "the script printed " + Quote(out) : "the line " + Quote(bad)) +
                    ")" + (j.size() > 1 ? "; submitted: " + j.dump() : std::string()));
  j["tasks"] = p.tasks();
  j["frames"] = p.range.count();
  if (opt.json)
    std::cout << j.dump() << std::endl;
  else
    std::cout << out;
  return kExitOk;
}

}  // namespace

Runner SetupFarm(CLI::App& sub) {
  auto opt = std::make_shared<FarmOptions>();
  sub.require_subcommand(1);
  CLI::App* slurm = sub.add_subcommand(
      "slurm", "Write (or submit) an sbatch script rendering a frame sequence on Slurm");
  slurm->add_option("SCENE", opt->scene, kSceneHelp)->required();
  AddGltfOptions(*slurm, &opt->gltf);
  slurm
      ->add_option("--fps", opt->gltf.fps,
                   "glTF: frames per second of the camera's animation (passed to the tasks)")
      ->check(CLI::Range(1e-3, 1e6));
  slurm->add_option("--frames", opt->frames, "The frames A-B[xSTEP]")
      ->required()
      ->type_name("RANGE");
  slurm->add_option("--chunk", opt->chunk, "Frames per array task")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  slurm->add_option("-o,--output", opt->output,
                    "Output pattern (one digit per # or @, %04d; default the scene's "
                    "render.output)");
  slurm->add_option("--preview", opt->preview,
                    "Preview pattern (PNG, JPEG, ...) every task writes beside its frames "
                    "(default the scene's render.preview)");
  AddDisplayOptions(*slurm, &opt->display, true);
  slurm
      ->add_option("--work-dir", opt->work_dir,
                   "Folder of the bake, the fits, the tiles and the job logs (default "
                   "lensmap-farm beside the outputs); on storage every node sees")
      ->type_name("DIR");
  slurm->add_flag("--submit", opt->submit, "Submit the jobs with sbatch and print their ids");
  slurm->add_option("--partition", opt->partition, "Slurm partition of every job");
  slurm->add_option("--time", opt->time, "Slurm time limit of every job (e.g. 1:00:00)");
  slurm->add_option("--cpus-per-task", opt->cpus_per_task, "CPUs of every job (its threads)")
      ->check(CLI::Range(1, 4096));
  slurm
      ->add_option("--regions", opt->regions,
                   "Split every frame into COLUMNSxROWS regions, one array task each, and "
                   "merge them in a final job")
      ->type_name("CxR");
  slurm->add_option("--script", opt->script, "Write the script to FILE (default: stdout)")
      ->type_name("FILE");
  slurm->add_option("--job-name", opt->job_name, "Prefix of the job names")->capture_default_str();
  slurm->add_flag("--json", opt->json, "With --submit: print the job ids as JSON");
  return [opt]() { return RunFarm(*opt); };
}

}  // namespace lensmap::cli
