// `lensmap farm slurm --submit` on a real Slurm cluster (scripts/slurm-local.sh starts one on
// localhost): a job array bit-identical to one process, a cancelled task resubmitted, a frame
// split into regions. Skipped when no cluster answers, unless LENSMAP_SLURM=1 (.ci/run sets
// it after starting the cluster): then they fail.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "frames_test_util.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Q;
using test::RunLensmap;
using test::TempDir;

// `command`'s exit code and stdout.
int Shell(const std::string& command, std::string* out = nullptr) {
  TempDir dir;
  const int status = std::system((command + " > " + Q(dir / "out") + " 2>&1").c_str());
  if (out) *out = test::ReadFile(dir / "out");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Whether a cluster answers and has a node up; when not, the reason. (Looked at once: a
// client without a configuration retries for a minute, so that is checked first.)
bool AskCluster(std::string* why) {
  std::string out;
  if (Shell("command -v scontrol") != 0) {
    *why = "scontrol is not on PATH (Debian: slurm-client)";
    return false;
  }
  const char* conf = std::getenv("SLURM_CONF");
  const std::string file = conf && *conf ? conf : "/etc/slurm/slurm.conf";
  if (!fs::exists(file)) {
    *why = "no Slurm configuration " + file + " (SLURM_CONF)";
    return false;
  }
  if (Shell("timeout 20 scontrol ping", &out) != 0 || out.find("UP") == std::string::npos) {
    *why = "scontrol ping: " + out;
    return false;
  }
  if (Shell("timeout 20 sinfo -h -o %T", &out) != 0 ||
      (out.find("idle") == std::string::npos && out.find("mixed") == std::string::npos &&
       out.find("allocated") == std::string::npos)) {
    *why = "no node up: sinfo says " + out;
    return false;
  }
  return true;
}
bool ClusterUp(std::string* why) {
  static std::string reason;
  static const bool up = AskCluster(&reason);
  *why = reason;
  return up;
}

#define REQUIRE_CLUSTER()                                                                       \
  do {                                                                                          \
    std::string why;                                                                            \
    if (!ClusterUp(&why)) {                                                                     \
      const char* required = std::getenv("LENSMAP_SLURM");                                      \
      if (required && std::string(required) == "1")                                             \
        FAIL() << "LENSMAP_SLURM=1 but no Slurm cluster is reachable: " << why;                 \
      GTEST_SKIP() << "no Slurm cluster reachable (start one: eval \"$(scripts/slurm-local.sh " \
                      "start)\"): "                                                             \
                   << why;                                                                      \
    }                                                                                           \
  } while (0)

// Waits until none of `jobs` (comma-separated ids) is pending or running; false after
// `timeout` or when one can never start. (A bound against hanging, not a timing check.)
bool WaitForJobs(const std::string& jobs, std::string* state,
                 std::chrono::seconds timeout = std::chrono::seconds(240)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    std::string out;
    if (Shell("squeue -h -j " + jobs + " -o '%i %T %r'", &out) != 0) return true;  // purged
    *state = out;
    if (out.find_first_not_of(" \n") == std::string::npos) return true;
    if (out.find("DependencyNeverSatisfied") != std::string::npos) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return false;
}

// Submits the farm and returns its ids ("preprocess", "render", maybe "merge").
json Submit(const std::string& args) {
  const test::RunResult r = RunLensmap("farm slurm " + args + " --submit --json");
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::vector<json> lines = test::JsonLines(r.out);
  EXPECT_EQ(lines.size(), 1u) << r.out;
  return lines.empty() ? json::object() : lines[0];
}

std::string Ids(const json& j) {
  std::string ids;
  for (const char* job : {"preprocess", "render", "merge"})
    if (j.contains(job)) {
      if (!ids.empty()) ids += ',';
      ids += std::to_string(j[job].get<long>());
    }
  return ids;
}

// Every log of the work folder, for failure messages.
std::string Logs(const fs::path& work) {
  std::string all;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(work / "logs", ec)) {
    all += "--- ";
    all += e.path().string();
    all += '\n';
    all += test::ReadFile(e.path());
  }
  return all;
}

// Per frame, how many array tasks rendered it in full and how many skipped it (the render
// tasks' --json lines in their logs).
struct FrameCounts {
  std::map<long, int> rendered, skipped;
};
FrameCounts CountFrames(const fs::path& work) {
  FrameCounts c;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(work / "logs", ec)) {
    if (e.path().filename().string().rfind("render-", 0) != 0) continue;
    for (const json& j : test::JsonLines(test::ReadFile(e.path()))) {
      if (!j.contains("frame")) continue;
      (j.contains("skipped") ? c.skipped : c.rendered)[j["frame"].get<long>()]++;
    }
  }
  return c;
}

// The files of `dir` whose names hold the output transaction's temporaries.
int Temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    n += e.path().filename().string().find(".lensmap-tmp-") != std::string::npos;
  return n;
}

TEST(Slurm, ArrayOfSixFramesInChunksOfTwoIsBitIdenticalToOneProcess) {
  REQUIRE_CLUSTER();
  TempDir dir;
  const fs::path scene = dir / "path.json";
  test::WriteFile(scene, test::FramesSceneText(test::kFramesPath));
  const json ids = Submit(Q(scene) + " --frames 1-6 --chunk 2 -o " + Q(dir / "out" / "f.####.exr") +
                          " --job-name lensmap-test");
  fs::create_directories(dir / "out");
  std::string state;
  ASSERT_TRUE(WaitForJobs(Ids(ids), &state)) << state << Logs(dir / "out" / "lensmap-farm");
  EXPECT_EQ(ids["tasks"], 3);
  ASSERT_EQ(
      RunLensmap("render " + Q(scene) + " --frames 1-6 -o " + Q(dir / "one.####.exr")).exit_code,
      0);
  for (int f = 1; f <= 6; ++f) {
    const std::string name = "000" + std::to_string(f) + ".exr";
    ASSERT_TRUE(fs::exists(dir / "out" / ("f." + name))) << Logs(dir / "out" / "lensmap-farm");
    EXPECT_TRUE(test::Pixels(dir / "out" / ("f." + name)) == test::Pixels(dir / ("one." + name)))
        << f;
  }
  const FrameCounts c = CountFrames(dir / "out" / "lensmap-farm");
  EXPECT_EQ(c.rendered.size(), 6u);
  // The tasks read the preprocessing job's bake.
  EXPECT_NE(Logs(dir / "out" / "lensmap-farm").find("\"source\":\"read\""), std::string::npos);
}

TEST(Slurm, ACancelledTaskResubmittedFinishesTheSetWithNoFrameLostOrRenderedTwice) {
  REQUIRE_CLUSTER();
  TempDir dir;
  // Frames slow enough (about half a second each) to cancel a task between two of them.
  const fs::path scene = dir / "path.json";
  test::WriteFile(scene, test::FramesSceneText(test::kFramesPath, 160, 120, 24));
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const std::string args = Q(scene) + " --frames 1-6 --chunk 3 -o " + Q(out / "f.####.exr") +
                           " --work-dir " + Q(dir / "work") + " --job-name lensmap-test";
  const json first = Submit(args);
  const std::string array = std::to_string(first["render"].get<long>());
  // Task 0 has written its first frame: cancel it while it renders the next.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  while (!fs::exists(out / "f.0001.exr") && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(out / "f.0001.exr")) << Logs(dir / "work");
  ASSERT_EQ(Shell("scancel " + array + "_0"), 0);
  std::string state;
  ASSERT_TRUE(WaitForJobs(Ids(first), &state)) << state << Logs(dir / "work");
  // Whole frames or none: no temporary left, every frame there complete.
  EXPECT_EQ(Temporaries(out), 0);
  int missing = 0;
  for (int f = 1; f <= 6; ++f) {
    const fs::path p = out / ("f.000" + std::to_string(f) + ".exr");
    if (!fs::exists(p)) {
      ++missing;
      continue;
    }
    EXPECT_FALSE(test::Pixels(p).empty()) << p;
  }
  EXPECT_GT(missing, 0) << "the cancel came after task 0 had finished";
  // Resubmitted: the set completes, each frame rendered in full once over both runs.
  const json second = Submit(args);
  ASSERT_TRUE(WaitForJobs(Ids(second), &state)) << state << Logs(dir / "work");
  EXPECT_EQ(Temporaries(out), 0);
  const FrameCounts c = CountFrames(dir / "work");
  for (long f = 1; f <= 6; ++f) {
    EXPECT_TRUE(fs::exists(out / ("f.000" + std::to_string(f) + ".exr"))) << f;
    EXPECT_EQ(c.rendered.count(f) ? c.rendered.at(f) : 0, 1) << "frame " << f << "\n"
                                                             << Logs(dir / "work");
  }
  // Frames of the first run were skipped by the second.
  EXPECT_EQ(int(c.skipped.size()), 6 - missing);
  ASSERT_EQ(RunLensmap("render " + Q(scene) + " --frame 3 -o " + Q(dir / "three.exr")).exit_code,
            0);
  EXPECT_TRUE(test::Pixels(out / "f.0003.exr") == test::Pixels(dir / "three.exr"));
}

TEST(Slurm, RegionsMergedByTheFinalJobAreTheUnsplitFrames) {
  REQUIRE_CLUSTER();
  TempDir dir;
  const fs::path scene = dir / "path.json";
  test::WriteFile(scene, test::FramesSceneText(test::kFramesPath));
  const json ids =
      Submit(Q(scene) + " --frames 2-3 --chunk 2 --regions 2x2 -o " + Q(dir / "f.####.exr") +
             " --work-dir " + Q(dir / "work") + " --job-name lensmap-test");
  ASSERT_TRUE(ids.contains("merge")) << ids;
  EXPECT_EQ(ids["tasks"], 4);
  std::string state;
  ASSERT_TRUE(WaitForJobs(Ids(ids), &state)) << state << Logs(dir / "work");
  ASSERT_EQ(
      RunLensmap("render " + Q(scene) + " --frames 2-3 -o " + Q(dir / "one.####.exr")).exit_code,
      0);
  for (const char* f : {"0002", "0003"}) {
    const std::vector<float> whole = test::Pixels(dir / ("one." + std::string(f) + ".exr"));
    EXPECT_FALSE(whole.empty());
    EXPECT_TRUE(test::Pixels(dir / ("f." + std::string(f) + ".exr")) == whole)
        << f << Logs(dir / "work");
  }
}

}  // namespace
}  // namespace lensmap
