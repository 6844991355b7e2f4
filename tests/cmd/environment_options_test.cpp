// `--environment` and its options on render: a new image keeps the scene's rotate, intensity
// and colorspace; --environment-rotate, --environment-intensity and --environment-layout
// override them, for scene files and glTF alike.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "frames_test_util.h"
#include "gltf_test_util.h"
#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::test {
namespace {

namespace fs = std::filesystem;

const std::string kSource = LENSMAP_SOURCE_DIR;
const std::string kEnv = kSource + "/data/envmaps/courtyard_512.exr";

// A mirror ball under the courtyard, with the environment block's other fields `env_fields`
// (each with a leading comma).
fs::path WriteBallScene(const TempDir& dir, const std::string& name,
                        const std::string& env_fields) {
  const fs::path path = dir / name;
  WriteFile(path, R"({"camera": {"position": [0, 0.3, 3], "look_at": [0, 0, 0], "vfov_deg": 60,
                                 "width": 40, "height": 30},
    "environment": {"image": ")" +
                      kEnv + "\"" + env_fields + R"(},
    "objects": [{"name": "ball", "mesh": {"sphere": {"radius": 0.8, "subdivisions": 2}},
                 "material": {"mirror": {}}}],
    "render": {"spp": 1, "pixel_type": "float"}})");
  return path;
}

std::vector<float> Render(const fs::path& scene, const fs::path& out, const std::string& args) {
  const RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(out) + " --quiet" + args);
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  return r.exit_code == 0 ? Pixels(out) : std::vector<float>{};
}

TEST(CliEnvironment, TheScenesOwnMapGivenAgainRendersTheSame) {
  TempDir dir;
  const fs::path scene =
      WriteBallScene(dir, "s.json", R"(, "rotate": [0, 1, 0, 90], "intensity": 1.5)");
  const std::vector<float> own = Render(scene, dir / "own.exr", "");
  ASSERT_FALSE(own.empty());
  EXPECT_TRUE(Render(scene, dir / "again.exr", " --environment " + Q(kEnv)) == own);
  // The rotation and the intensity were what kept it so.
  const fs::path plain = WriteBallScene(dir, "plain.json", "");
  EXPECT_FALSE(Render(plain, dir / "plain.exr", "") == own);
}

TEST(CliEnvironment, TheOptionsOverrideTheScenes) {
  TempDir dir;
  const fs::path scene =
      WriteBallScene(dir, "s.json", R"(, "rotate": [0, 1, 0, 90], "intensity": 1.5)");
  const fs::path other =
      WriteBallScene(dir, "other.json", R"(, "rotate": [0, 1, 0, 30], "intensity": 2)");
  const std::vector<float> want = Render(other, dir / "want.exr", "");
  ASSERT_FALSE(want.empty());
  for (const std::string rotate : {"y,30", "0,1,0,30"}) {
    EXPECT_TRUE(Render(scene, dir / "a.exr",
                       " --environment-rotate " + rotate + " --environment-intensity 2") == want)
        << rotate;
    EXPECT_TRUE(Render(scene, dir / "b.exr",
                       " --environment " + Q(kEnv) + " --environment-rotate " + rotate +
                           " --environment-intensity 2") == want)
        << rotate;
  }
  // Bad values are a bad command line.
  for (const char* bad :
       {" --environment-rotate 0,0,0,30", " --environment-rotate y", " --environment-rotate w,30",
        " --environment-intensity -1", " --environment-layout octahedral"}) {
    const RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "bad.exr") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "bad.exr"));
  // Nothing to rotate: a scene without an environment.
  WriteFile(dir / "none.json", R"({"camera": {"width": 8, "height": 6}})");
  const RunResult r = RunLensmap("render " + Q(dir / "none.json") + " -o " + Q(dir / "n.exr") +
                                 " --environment-rotate y,30");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--environment-rotate: the scene has no environment"), std::string::npos)
      << r.err;
}

TEST(CliEnvironment, GltfTakesTheSameOptions) {
  TempDir dir;
  GltfDoc doc;
  const int quad = doc.AddEmissiveQuad();
  doc.j["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1.4}, {"znear", 0.1}}}}};
  doc.SetScene(
      {doc.AddNode({{"mesh", quad}}), doc.AddNode({{"camera", 0}, {"translation", {0, 0, 3}}})});
  doc.WriteGlb(dir / "q.glb");
  const fs::path glb = dir / "q.glb";
  const std::string env = " --size 24x18 --spp 1 --environment " + Q(kEnv);
  const std::vector<float> plain = Render(glb, dir / "a.exr", env);
  const std::vector<float> rotated = Render(glb, dir / "b.exr", env + " --environment-rotate y,90");
  const std::vector<float> bright = Render(glb, dir / "c.exr", env + " --environment-intensity 2");
  ASSERT_FALSE(plain.empty());
  EXPECT_FALSE(rotated == plain);
  ASSERT_EQ(bright.size(), plain.size());
  EXPECT_FALSE(bright == plain);
  const RunResult r =
      RunLensmap("render " + Q(glb) + " -o " + Q(dir / "d.exr") + " --environment-intensity 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--environment-intensity: glTF has no environment"), std::string::npos)
      << r.err;
}

TEST(CliEnvironment, AnUndetectableLayoutNamesEnvironmentLayout) {
  TempDir dir;
  // 1:6 without the envmap attribute: vstrip or exr-cube, which the file does not say.
  io::Image strip = io::MakeImage(8, 48, 3);
  for (float& v : strip.pixels) v = 0.5f;
  ASSERT_TRUE(io::WriteImage((dir / "strip.exr").string(), strip).ok());
  const fs::path scene = WriteBallScene(dir, "s.json", "");
  RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "o.exr") + " --environment " +
                           Q(dir / "strip.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--environment " + (dir / "strip.exr").string() + ": "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("pass --environment-layout vstrip or --environment-layout exr-cube"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("--in-layout"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.exr"));
  r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "o.exr") + " --environment " +
                 Q(dir / "strip.exr") + " --environment-layout vstrip --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "o.exr"));
}

}  // namespace
}  // namespace lensmap::test
