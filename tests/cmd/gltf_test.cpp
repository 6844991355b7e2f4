// CLI tests of glTF scenes: lensmap render (and bake) of a .glb with --environment, --camera,
// --gltf-scene; the bundled demo; bad input: exit code 1, a located message, no output written.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "gltf_test_util.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::test {
namespace {

const std::string kSource = LENSMAP_SOURCE_DIR;
const std::string kEnv = kSource + "/data/envmaps/courtyard_512.exr";
const std::string kDemo = kSource + "/data/gltf/glass_on_floor.glb";

GltfDoc Quad() {
  GltfDoc doc;
  const int quad = doc.AddEmissiveQuad();
  doc.j["cameras"] = {{{"type", "perspective"},
                       {"name", "front"},
                       {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}}};
  doc.SetScene(
      {doc.AddNode({{"mesh", quad}}), doc.AddNode({{"camera", 0}, {"translation", {0, 0, 3}}})});
  return doc;
}

TEST(CliGltf, RendersTheBundledDemo) {
  TempDir dir;
  const RunResult r = RunLensmap("render " + Q(kDemo) + " -o " + Q(dir / "out.exr") +
                                 " --preview " + Q(dir / "out.png") + " --environment " + Q(kEnv) +
                                 " --size 90x60 --spp 1 --quiet --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "out.exr"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out.png"));
  EXPECT_NE(r.out.find("\"glass_ball\":\"paraxial\""), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "") << "no warnings expected for the demo";
}

TEST(CliGltf, CameraSceneAndEnvironmentOptions) {
  TempDir dir;
  Quad().WriteGlb(dir / "q.glb");
  const std::string out = " -o " + Q(dir / "o.exr") + " --size 16x12 --spp 1 --quiet";
  // No environment: rendered, with the warning saying so.
  RunResult r = RunLensmap("render " + Q(dir / "q.glb") + out);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no environment (glTF has none)"), std::string::npos) << r.err;
  for (const char* camera : {"0", "front"}) {
    r = RunLensmap("render " + Q(dir / "q.glb") + out + " --camera " + camera + " --environment " +
                   Q(kEnv));
    EXPECT_EQ(r.exit_code, 0) << camera << ": " << r.err;
    EXPECT_EQ(r.err, "");
  }
  std::filesystem::remove(dir / "o.exr");
  r = RunLensmap("render " + Q(dir / "q.glb") + out + " --camera back");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--camera back: no camera named back"), std::string::npos) << r.err;
  r = RunLensmap("render " + Q(dir / "q.glb") + out + " --gltf-scene 3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--gltf-scene 3: the file has 1 scenes"), std::string::npos) << r.err;
  r = RunLensmap("render " + Q(dir / "q.glb") + out + " --environment " + Q(dir / "none.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--environment"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "o.exr"));
  // A scene file takes --environment, not the glTF options.
  r = RunLensmap("render " + Q(kSource + "/data/scenes/demo.json") + out + " --camera 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--gltf-scene and --camera are for glTF scenes"), std::string::npos);
  // bake takes the same SCENE.
  r = RunLensmap("bake " + Q(dir / "q.glb") + " -o " + Q(dir / "probes") + " --environment " +
                 Q(kEnv));
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(CliGltf, BadInputExitsOneWritingNothing) {
  TempDir dir;
  GltfDoc doc = Quad();
  doc.j["accessors"][0]["count"] = 40;
  doc.WriteGltf(dir / "overrun.gltf", "overrun.bin");
  std::string glb = Quad().Glb();
  WriteFile(dir / "truncated.glb", glb.substr(0, glb.size() - 10));
  for (const char* name : {"overrun.gltf", "truncated.glb"}) {
    const RunResult r = RunLensmap("render " + Q(dir / name) + " -o " + Q(dir / "o.exr") +
                                   " --preview " + Q(dir / "o.png") + " --quiet");
    EXPECT_EQ(r.exit_code, 1) << name;
    EXPECT_NE(r.err.find((dir / name).string() + ":"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.exr"));
    EXPECT_FALSE(std::filesystem::exists(dir / "o.png"));
  }
}

}  // namespace
}  // namespace lensmap::test
