// What lensmap render says about a run that would otherwise do the wrong thing silently: a
// scene with nothing to see, an output written beside the scene file, --fresnel-split without
// the model that reads it.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "test_paths.h"
#include "test_util.h"

namespace lensmap::test {
namespace {

namespace fs = std::filesystem;

TEST(CliRenderNotices, ASceneWithNothingToSeeWarnsWithTheDefaults) {
  TempDir dir;
  WriteFile(dir / "empty.json", R"({"camera": {}})");
  RunResult r = RunLensmap("render " + Q(dir / "empty.json") + " -o " + Q(dir / "e.exr"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* want :
       {"lensmap WARNING: render : ", "empty.json: nothing to see: no objects and no environment",
        "position [0, 0, 4], look_at [0, 0, 0], up [0, 1, 0], vfov_deg 40, size 640x480"})
    EXPECT_NE(r.err.find(want), std::string::npos) << want << "\n" << r.err;
  // Only the fields left out are named; an environment is something to see.
  WriteFile(dir / "some.json",
            R"({"camera": {"position": [1, 2, 3], "vfov_deg": 30, "width": 8, "height": 6}})");
  r = RunLensmap("render " + Q(dir / "some.json") + " -o " + Q(dir / "s.exr"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("(the camera's defaults: look_at [0, 0, 0], up [0, 1, 0])"),
            std::string::npos)
      << r.err;
  WriteFile(dir / "sky.json",
            R"({"camera": {"width": 8, "height": 6}, "environment": {"image": ")" +
                std::string(LENSMAP_SOURCE_DIR) + R"(/data/envmaps/courtyard_512.exr"}})");
  r = RunLensmap("render " + Q(dir / "sky.json") + " -o " + Q(dir / "k.exr"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST(CliRenderNotices, TheScenesOutputIsNamed) {
  TempDir dir;
  WriteFile(dir / "s.json", R"({"camera": {"width": 8, "height": 6},
    "objects": [{"mesh": {"sphere": {"radius": 1}}, "material": {"diffuse": {}}}],
    "render": {"output": "out/s.exr", "preview": "out/s.png"}})");
  fs::create_directories(dir / "out");
  RunResult r = RunLensmap("render " + Q(dir / "s.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("lensmap: render : wrote '" + (dir / "out" / "s.exr").string() + "' and '" +
                       (dir / "out" / "s.png").string() + "'"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(dir / "out" / "s.exr"));
  r = RunLensmap("render " + Q(dir / "s.json") + " --quiet");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.err, "");
  r = RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "given.exr"));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.err.find("wrote"), std::string::npos) << r.err;
}

TEST(CliRenderNotices, FresnelSplitNeedsRaytrace) {
  TempDir dir;
  WriteFile(dir / "s.json", R"({"camera": {"width": 8, "height": 6},
    "objects": [{"mesh": {"sphere": {"radius": 1}}, "material": {"glass": {}}}]})");
  RunResult r =
      RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "a.exr") + " --fresnel-split");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--fresnel-split is for --model raytrace (this render's model is paraxial)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "a.exr"));
  r = RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "a.exr") +
                 " --model exact --fresnel-split");
  EXPECT_EQ(r.exit_code, 2);
  r = RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "a.exr") +
                 " --model raytrace --fresnel-split --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace lensmap::test
