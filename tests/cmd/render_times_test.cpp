// `lensmap render --json`'s "times": the run's time broken down (docs/cli.md), on a scene with
// glass of every kind of preparation, one frame and a camera path.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using test::Q;
using test::RunLensmap;

const std::string kGlass = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/glass.json";

std::vector<json> Lines(const std::string& out) {
  std::vector<json> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(json::parse(line));
  return lines;
}

TEST(CliRender, JsonTimesBreakTheRunDown) {
  test::TempDir dir;
  const auto r = RunLensmap("render " + Q(kGlass) + " --size 64x36 --spp 1 --quiet --json " +
                            "--no-cache -o " + Q(dir / "g.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j.contains("times")) << r.out;
  const json& t = j["times"];
  for (const char* key : {"startup", "load", "prepare", "frame", "write", "process_cpu"})
    EXPECT_TRUE(t.contains(key)) << key << ": " << t.dump();
  EXPECT_EQ(t["frame"], j["seconds"]);
  // The phases that ran, each at most its part's total.
  for (const char* phase : {"environment_read", "environment_irradiance", "meshes"}) {
    ASSERT_TRUE(t["load"].contains(phase)) << phase << ": " << t.dump();
    EXPECT_LE(t["load"][phase].get<double>(), t["load"]["total"].get<double>()) << phase;
  }
  for (const char* phase :
       {"curvature_closed_form", "curvature_fit", "cavity", "probe_render", "probe_acceleration"}) {
    ASSERT_TRUE(t["prepare"].contains(phase)) << phase << ": " << t.dump();
    EXPECT_LE(t["prepare"][phase].get<double>(), t["prepare"]["total"].get<double>()) << phase;
  }
  EXPECT_FALSE(t["prepare"].contains("curvature_cache")) << t.dump();  // --no-cache
  EXPECT_GE(t["process_cpu"].get<double>(), t["startup"].get<double>());
}

TEST(CliRender, JsonTimesOfFramesComeWithTheFrameThatDidThem) {
  test::TempDir dir;
  const std::string orbit = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/orbit.json";
  const auto r = RunLensmap("render " + Q(orbit) + " --size 32x18 --spp 1 --quiet --json " +
                            "--no-cache --frames 1-3 -o " + Q(dir / "f#.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;  // three frames and the summary
  EXPECT_TRUE(lines[0]["times"].contains("load"));
  EXPECT_TRUE(lines[0]["times"].contains("prepare"));
  for (int f = 1; f < 3; ++f) {
    EXPECT_FALSE(lines[f]["times"].contains("load")) << f;
    EXPECT_TRUE(lines[f]["times"].contains("frame")) << f;
    EXPECT_TRUE(lines[f]["times"].contains("write")) << f;
  }
}

}  // namespace
}  // namespace lensmap
