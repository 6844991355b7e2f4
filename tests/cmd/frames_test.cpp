// `lensmap render --frames / --frame` along camera paths, --skip-existing, `lensmap merge` of
// region crops, and `lensmap farm slurm`'s script (no cluster needed; tests/cmd/farm_slurm_test.cpp
// runs it on one).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "frames_test_util.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::JsonLines;
using test::Pixels;
using test::Q;
using test::RunLensmap;
using test::TempDir;

fs::path WriteFramesScene(const TempDir& dir, const std::string& path = test::kFramesPath,
                          const std::string& name = "path.json") {
  const fs::path scene = dir / name;
  test::WriteFile(scene, test::FramesSceneText(path));
  return scene;
}

TEST(CliFrames, ASequenceIsTheFramesRenderedOneByOne) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  const test::RunResult r =
      RunLensmap("render " + Q(scene) + " --frames 2-8x3 -o " + Q(dir / "a.####.exr") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(lines[std::size_t(i)]["frame"], 2 + 3 * i);
    EXPECT_EQ(lines[std::size_t(i)]["output"],
              (dir / ("a.000" + std::to_string(2 + 3 * i) + ".exr")).string());
    EXPECT_TRUE(lines[std::size_t(i)]["seconds"].is_number());
    EXPECT_EQ(lines[std::size_t(i)]["near_field"]["source"], "baked");
  }
  // The summary: the preprocessing once.
  EXPECT_EQ(lines[3]["frames"], 3);
  EXPECT_EQ(lines[3]["skipped"], 0);
  EXPECT_GT(lines[3]["preprocess_seconds"].get<double>(), 0);
  // Frame 5 alone (--frame, a name without a field) is the sequence's frame 5, bit for bit.
  ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frame 5 -o " + Q(dir / "b.exr")).exit_code, 0);
  const std::vector<float> five = Pixels(dir / "a.0005.exr");
  EXPECT_FALSE(five.empty());
  EXPECT_TRUE(five == Pixels(dir / "b.exr"));
  // Frame 8 is the last key: the static scene with that key's camera.
  const fs::path still = dir / "still.json";
  std::string text = test::FramesSceneText("");
  text.replace(text.find("[0, 1.2, 4]"), 11, "[4, 1.0, -1]");
  text.replace(text.find("\"vfov_deg\": 40"), 14, "\"vfov_deg\": 35");
  test::WriteFile(still, text);
  ASSERT_EQ(RunLensmap("render " + Q(still) + " -o " + Q(dir / "c.exr")).exit_code, 0);
  EXPECT_TRUE(Pixels(dir / "a.0008.exr") == Pixels(dir / "c.exr"));
  // The frames differ (the camera moves); frames past the last key hold it.
  EXPECT_FALSE(Pixels(dir / "a.0002.exr") == five);
  ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frame 12 -o " + Q(dir / "d.%03d.exr")).exit_code,
            0);
  EXPECT_TRUE(Pixels(dir / "d.012.exr") == Pixels(dir / "c.exr"));
}

// "lens": "fit" orients the fitted lens's axis from the camera: a path around it prepares the
// object again on the other side, so every frame is still the frame rendered alone.
TEST(CliFrames, AFittedLensSeenFromBothSidesIsPreparedForEach) {
  TempDir dir;
  const fs::path scene = dir / "fit.json";
  test::WriteFile(scene, R"({"camera": {"position": [0, 0.3, 4], "look_at": [0, 0, 0],
    "width": 24, "height": 16, "path": [{"frame": 1}, {"frame": 2, "position": [4, 0.3, 0.5]},
                                        {"frame": 3, "position": [0.5, 0.3, -4]}]},
  "environment": {"image": ")" +
                             std::string(LENSMAP_SOURCE_DIR) +
                             R"(/data/envmaps/courtyard_512.exr", "layout": "latlong"},
  "objects": [{"name": "lens", "mesh": {"lens": {"rho1": 0.8, "rho2": -0.3, "thickness": 0.5,
                                                 "diameter": 1.6, "segments": 32, "rings": 8}},
               "material": {"glass": {"ior": 1.5, "lens": "fit"}}}],
  "render": {"spp": 1}})");
  ASSERT_EQ(
      RunLensmap("render " + Q(scene) + " --frames 1-3 -o " + Q(dir / "s.####.exr")).exit_code, 0);
  for (int f = 1; f <= 3; ++f) {
    ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frame " + std::to_string(f) + " -o " +
                         Q(dir / "one.exr"))
                  .exit_code,
              0);
    EXPECT_TRUE(Pixels(dir / ("s.000" + std::to_string(f) + ".exr")) == Pixels(dir / "one.exr"))
        << "frame " << f;
  }
}

TEST(CliFrames, BadFramesAndPatternsAreCommandLineErrors) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  for (const std::string frames : {"5-1", "abc", "1-4x0", "1-", "-2"}) {
    const test::RunResult r =
        RunLensmap("render " + Q(scene) + " --frames=" + frames + " -o " + Q(dir / "x.####.exr"));
    EXPECT_EQ(r.exit_code, 2) << frames << ": " << r.err;
    EXPECT_NE(r.err.find("--frames"), std::string::npos) << r.err;
  }
  // Several frames into one name: refused before any work.
  test::RunResult r = RunLensmap("render " + Q(scene) + " --frames 1-3 -o " + Q(dir / "x.exr"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("3 frames need a frame field"), std::string::npos) << r.err;
  r = RunLensmap("render " + Q(scene) + " --frames 1-3 -o " + Q(dir / "x.####.exr") +
                 " --preview " + Q(dir / "x.png"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("x.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.exr"));
  EXPECT_FALSE(fs::exists(dir / "x.0001.exr"));
  r = RunLensmap("render " + Q(scene) + " --frames 1-3 --frame 2 -o " + Q(dir / "x.####.exr"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunLensmap("render " + Q(scene) + " --frame -1 -o " + Q(dir / "x.####.exr"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

TEST(CliFrames, PathErrorsAreLocated) {
  TempDir dir;
  test::ExpectRenderErrors(
      dir,
      {{test::FramesSceneText(R"([{"frame": 3}, {"frame": 3}])"),
        "camera.path[1].frame: frames must increase from key to key: 3 follows 3"},
       {test::FramesSceneText(R"([{"frame": 1, "zoom": 2}])"),
        "camera.path[0].zoom: unknown field \"zoom\""},
       {test::FramesSceneText(R"([{"position": [1, 1, 1]}])"), "camera.path[0]: missing \"frame\""},
       {test::FramesSceneText(R"([{"frame": 1.5}])"),
        "camera.path[0].frame: expected a whole number"},
       {test::FramesSceneText(R"([])"), "camera.path: expected a non-empty array"},
       {test::FramesSceneText(R"([{"frame": 1, "position": [0, 0.4, 0]}])"),
        "camera.path[0]: camera: look_at must differ"},
       {test::FramesSceneText(R"([{"frame": 1}])", 32, 24, 1, "cubic"),
        "camera.interpolation: expected \"linear\" or \"catmull-rom\""}},
      "path");
}

TEST(CliFrames, SkipExistingRendersOnlyWhatIsMissingOrIncomplete) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  const std::string out = Q(dir / "f.@@.exr");
  ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frames 1-4 -o " + out).exit_code, 0);
  const std::vector<float> two = Pixels(dir / "f.02.exr"), four = Pixels(dir / "f.04.exr");
  // Frame 2 truncated (not a complete EXR), frame 3 removed with a stray temporary beside
  // it, frame 4 a crop of another window: all three rendered again, frame 1 skipped.
  const std::string bytes = test::ReadFile(dir / "f.02.exr");
  test::WriteFile(dir / "f.02.exr", bytes.substr(0, bytes.size() / 2));
  fs::remove(dir / "f.03.exr");
  test::WriteFile(dir / "f.03.lensmap-tmp-1-0.exr", bytes);
  ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frame 4 --region 0,0,8,8 -o " + out).exit_code,
            0);
  const test::RunResult r =
      RunLensmap("render " + Q(scene) + " --frames 1-4 -o " + out + " --skip-existing --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 5u) << r.out;
  EXPECT_EQ(lines[0]["frame"], 1);
  EXPECT_EQ(lines[0]["skipped"], true);
  for (std::size_t i = 1; i < 4; ++i) EXPECT_FALSE(lines[i].contains("skipped")) << lines[i];
  EXPECT_EQ(lines[4]["frames"], 3);
  EXPECT_EQ(lines[4]["skipped"], 1);
  EXPECT_TRUE(Pixels(dir / "f.02.exr") == two);
  EXPECT_TRUE(Pixels(dir / "f.04.exr") == four);
  // All there: nothing rendered, and nothing prepared.
  const test::RunResult again =
      RunLensmap("render " + Q(scene) + " --frames 1-4 -o " + out + " --skip-existing --json");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const std::vector<json> all = JsonLines(again.out);
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all[4]["frames"], 0);
  EXPECT_EQ(all[4]["skipped"], 4);
  EXPECT_EQ(all[4]["preprocess_seconds"], 0.0);
}

TEST(CliFrames, ATerminatedRunLeavesWholeFramesOnly) {
  TempDir dir;
  const fs::path scene = dir / "slow.json";
  test::WriteFile(scene, test::FramesSceneText(test::kFramesPath, 96, 64, 16));
  // SIGTERM once the first frame is there (as scancel sends it), then what the run left.
  const std::string script =
      "'" + std::string(LENSMAP_EXE) + "' render " + Q(scene) + " --frames 1-8 -o " +
      Q(dir / "f.####.exr") + " --threads 1 --quiet & pid=$!; while [ ! -e " +
      Q(dir / "f.0001.exr") + " ]; do sleep 0.01; done; kill -TERM $pid; wait $pid; echo $? > " +
      Q(dir / "code");
  test::WriteFile(dir / "run.sh", script);
  ASSERT_EQ(std::system(("sh " + Q(dir / "run.sh") + " 2>/dev/null").c_str()), 0);
  EXPECT_EQ(test::ReadFile(dir / "code"), "143\n");
  int frames = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find("lensmap-tmp"), std::string::npos) << name;
    if (name.rfind("f.", 0) == 0 && name.size() == 10) {
      ++frames;
      EXPECT_FALSE(Pixels(e.path()).empty()) << name;
    }
  }
  EXPECT_GE(frames, 1);
  EXPECT_LT(frames, 8);
}

TEST(CliMerge, RegionCropsMergeIntoTheUnsplitFrameBitForBit) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  ASSERT_EQ(
      RunLensmap("render " + Q(scene) + " --frames 3-4 -o " + Q(dir / "full.####.exr")).exit_code,
      0);
  // Three uneven windows of the 32x24 image.
  const std::vector<std::string> windows = {"0,0,13,24", "13,0,32,10", "13,10,32,24"};
  std::string parts;
  for (std::size_t k = 0; k < windows.size(); ++k) {
    const std::string part = Q(dir / ("part" + std::to_string(k) + ".####.exr"));
    ASSERT_EQ(
        RunLensmap("render " + Q(scene) + " --frames 3-4 --region " + windows[k] + " -o " + part)
            .exit_code,
        0);
    parts += " " + part;
  }
  const test::RunResult r =
      RunLensmap("merge --frames 3-4 -o " + Q(dir / "merged.####.exr") + parts + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(JsonLines(r.out).size(), 2u);
  for (const char* f : {"0003", "0004"}) {
    const std::vector<float> full = Pixels(dir / ("full." + std::string(f) + ".exr"));
    EXPECT_FALSE(full.empty());
    EXPECT_TRUE(Pixels(dir / ("merged." + std::string(f) + ".exr")) == full) << f;
  }
  // Overlapping and incomplete sets are refused, naming the parts; nothing is written.
  const std::string p0 = Q(dir / "part0.0003.exr"), p1 = Q(dir / "part1.0003.exr");
  test::RunResult bad = RunLensmap("merge -o " + Q(dir / "m.exr") + " " + p0 + " " + p1);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("pixels are in no part's window (the first at 13,10)"), std::string::npos)
      << bad.err;
  bad = RunLensmap("merge -o " + Q(dir / "m.exr") + " " + p0 + " " + p1 + " " + p0);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("overlaps " + p0 + " (window 0,0,"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("''"), std::string::npos) << bad.err;  // a name's quote not doubled
  EXPECT_FALSE(fs::exists(dir / "m.exr"));
  bad = RunLensmap("merge --frames 3-4 -o " + Q(dir / "m.exr") + parts);
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
}

TEST(CliFarm, SlurmScriptHasThePreprocessingTheArrayAndItsDependency) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  test::RunResult r =
      RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 --chunk 2 -o " +
                 Q(dir / "out.####.exr") + " --partition p1 --time 0:10:00 " + "--cpus-per-task 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* want :
       {"#!/bin/bash", " bake ", "--cache-dir", "--dependency=afterok:\"$pre\"", "--array=0-2",
        "SLURM_ARRAY_TASK_ID", "--skip-existing", "--partition='p1'", "--time='0:10:00'",
        "--cpus-per-task=2", "--frames \"$first-${last}x1\"", "out.####.exr"})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  EXPECT_EQ(r.out.find(" merge "), std::string::npos);
  test::WriteFile(dir / "s.sh", r.out);
  EXPECT_EQ(std::system(("bash -n " + Q(dir / "s.sh")).c_str()), 0);
  // Regions: an array task per chunk and region, then the merge job.
  ASSERT_EQ(RunLensmap("farm slurm " + Q(scene) + " --frames 1-6x2 --chunk 2 --regions 2x2 -o " +
                       Q(dir / "out.####.exr") + " --script " + Q(dir / "r.sh"))
                .exit_code,
            0);
  const std::string script = test::ReadFile(dir / "r.sh");
  for (const char* want : {"--array=0-7", "0,0,16,12 16,0,32,12 0,12,16,24 16,12,32,24",
                           " merge --frames 1-6x2", "--dependency=afterok:\"$render\""})
    EXPECT_NE(script.find(want), std::string::npos) << want << "\n" << script;
  EXPECT_EQ(std::system(("bash -n " + Q(dir / "r.sh")).c_str()), 0);
  // Previews: passed to the tasks; not with regions.
  r = RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 -o " + Q(dir / "out.####.exr") +
                 " --preview " + Q(dir / "out.####.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--preview " + Q(dir / "out.####.png")), std::string::npos) << r.out;
  r = RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 --regions 2x1 -o " +
                 Q(dir / "out.####.exr") + " --preview " + Q(dir / "out.####.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no previews with --regions"), std::string::npos) << r.err;
  // Bad command lines.
  EXPECT_EQ(RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 -o " + Q(dir / "x.exr")).exit_code,
            2);
  EXPECT_EQ(
      RunLensmap("farm slurm " + Q(scene) + " --frames 6-1 -o " + Q(dir / "x.####.exr")).exit_code,
      2);
  EXPECT_EQ(
      RunLensmap("farm slurm " + Q(scene) + " --frames 1-2 --regions 2 -o " + Q(dir / "x.####.exr"))
          .exit_code,
      2);
}

TEST(CliFarm, AGltfSceneGivesItsOptionsToTheTasks) {
  // The bundled animated glTF: --environment (absolute), --camera and --fps reach the render
  // tasks, the same but --fps the bake; a scene file refuses the glTF-only options.
  TempDir dir;
  const std::string glb = std::string(LENSMAP_SOURCE_DIR) + "/data/gltf/glass_on_floor_orbit.glb";
  const std::string env = std::string(LENSMAP_SOURCE_DIR) + "/data/envmaps/courtyard_512.exr";
  const test::RunResult r =
      RunLensmap("farm slurm " + Q(glb) + " --frames 0-3 --chunk 2 -o " + Q(dir / "o.####.exr") +
                 " --environment " + Q(env) + " --camera 0 --fps 12");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string args = " --camera '0' --environment '" + env + "'";
  const std::size_t bake = r.out.find(" bake "), render = r.out.find(" render ");
  ASSERT_NE(bake, std::string::npos) << r.out;
  ASSERT_NE(render, std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" bake '" + glb + "'" + args + " -o "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" render '" + glb + "'" + args + " --fps 12 --frames"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.substr(bake, render - bake).find("--fps"), std::string::npos) << r.out;
  test::WriteFile(dir / "s.sh", r.out);
  EXPECT_EQ(std::system(("bash -n " + Q(dir / "s.sh")).c_str()), 0);
  const fs::path scene = WriteFramesScene(dir);
  EXPECT_NE(RunLensmap("farm slurm " + Q(scene) + " --frames 1-2 -o " + Q(dir / "o.####.exr") +
                       " --camera 0")
                .exit_code,
            0);
}

TEST(CliFarm, SubmitWithoutSlurmSaysSo) {
  TempDir dir;
  const fs::path scene = WriteFramesScene(dir);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (dir / "empty").c_str(), 1);  // (the shell is /bin/sh, the exe absolute)
  const test::RunResult r = RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 -o " +
                                       Q(dir / "out.####.exr") + " --submit");
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--submit needs Slurm: sbatch is not on PATH"), std::string::npos) << r.err;
}

// A fake sbatch's shell script: reads the job, prints `output`.
std::string Prints(const std::string& output) {
  return "cat > /dev/null\nprintf '%s' '" + output + "'\n";
}

// `farm slurm --submit` with a fake sbatch (running the shell commands `sbatch`) first on PATH.
test::RunResult SubmitWithFakeSbatch(const TempDir& dir, const std::string& sbatch,
                                     const std::string& extra = "") {
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  test::WriteFile(bin / "sbatch", "#!/bin/sh\n" + sbatch);
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  const fs::path scene = WriteFramesScene(dir);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (bin.string() + ":" + saved).c_str(), 1);
  const test::RunResult r =
      RunLensmap("farm slurm " + Q(scene) + " --frames 1-6 --chunk 3 -o " +
                 Q(dir / "out.####.exr") + " --work-dir " + Q(dir / "work") + " --submit" + extra);
  ::setenv("PATH", saved.c_str(), 1);
  return r;
}

TEST(CliFarm, SubmitWithoutAJobIdIsAnError) {
  for (const std::string printed : {"", "sbatch: queue is closed", "12x"}) {
    TempDir dir;
    const test::RunResult r = SubmitWithFakeSbatch(dir, Prints(printed), " --json");
    EXPECT_EQ(r.exit_code, 1) << printed << "\n" << r.out << r.err;
    EXPECT_NE(r.err.find("sbatch printed no job id: '" + printed + "'"), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("lensmap ERROR"), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "") << printed;
    // The script alone stops at the first job without an id too.
    const fs::path bin = dir / "bin";
    const std::string run = "PATH=" + Q(bin) + ":\"$PATH\" bash " + Q(dir / "work" / "submit.sh") +
                            " > " + Q(dir / "o.txt") + " 2>&1";
    EXPECT_NE(std::system(run.c_str()), 0) << printed;
    EXPECT_EQ(test::ReadFile(dir / "o.txt").find("render "), std::string::npos)
        << test::ReadFile(dir / "o.txt");
  }
  // A failing sbatch: its message on stderr, the script's exit code reported.
  TempDir dir;
  const test::RunResult r =
      SubmitWithFakeSbatch(dir, "echo 'sbatch: error: no partition' >&2\nexit 1\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("sbatch: error: no partition"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sbatch failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("failed (bash exit 1)"), std::string::npos) << r.err;
}

TEST(CliFarm, SubmitPrintsTheJobIds) {
  TempDir dir;
  test::RunResult r = SubmitWithFakeSbatch(dir, Prints("4711;cluster"), " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["preprocess"], 4711);
  EXPECT_EQ(j["render"], 4711);
  EXPECT_EQ(j["tasks"], 2);
  r = SubmitWithFakeSbatch(dir, Prints("4712\n"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "preprocess 4712\nrender 4712\n");
}

}  // namespace
}  // namespace lensmap
