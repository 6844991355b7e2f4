// The command line in lensmap's own words: every error `lensmap ERROR: <command> : ...` with
// "did you mean", exit code 2 for a bad command line and 1 for bad input, extents checked in
// 64 bits, the --help pages, the warning before long work, the progress of frames and of
// stability.
#include <gtest/gtest.h>

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "frames_test_util.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using test::Q;
using test::RunLensmap;
namespace fs = std::filesystem;

const std::string kGlass = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/glass.json";
const std::string kMesh = std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj";

struct Case {
  std::string args;
  int exit_code;
  std::string message;  // the whole first line of stderr
};

void ExpectErrors(const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    const auto r = RunLensmap(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err.substr(0, r.err.find('\n')), c.message) << c.args;
    // One line, lensmap's form, none of CLI11's.
    EXPECT_EQ(r.err.find("Run with --help"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.rfind("lensmap ERROR: ", 0), 0u) << r.err;
  }
}

TEST(CliUsage, SubcommandsAndOptionsMisspeltAreNamedWithWhatWasMeant) {
  test::TempDir dir;
  const std::string out = " -o " + Q(dir / "x.exr");
  const std::string render = "render " + Q(kGlass) + out;
  ExpectErrors({
      {"rendr", 2, "lensmap ERROR: lensmap : unknown subcommand 'rendr' (did you mean render?)"},
      {"stabilty --json", 2,
       "lensmap ERROR: lensmap : unknown subcommand 'stabilty' (did you mean stability?)"},
      {"", 2,
       "lensmap ERROR: lensmap : a subcommand is required: render, bake, trace, stability, "
       "cubemap, compare, fit, merge or farm (lensmap --help)"},
      {"farm slrm", 2, "lensmap ERROR: farm : unknown subcommand 'slrm' (did you mean slurm?)"},
      {render + " --sp 4", 2, "lensmap ERROR: render : unknown option --sp (did you mean --spp?)"},
      {render + " --tiel=4", 2,
       "lensmap ERROR: render : unknown option --tiel (did you mean --tile?)"},
      {render + " --frobnicate", 2, "lensmap ERROR: render : unknown option --frobnicate"},
      {render + " extra", 2, "lensmap ERROR: render : unexpected argument 'extra'"},
      {render + " --spp 0", 2,
       "lensmap ERROR: render : --spp: expected a number in 1..65536, got 0"},
      {render + " --model paraxal", 2,
       "lensmap ERROR: render : --model: 'paraxal' is not one of none, plate, thin, paraxial, "
       "exact, mirror or raytrace (did you mean paraxial?)"},
      {"render", 2,
       "lensmap ERROR: render : SCENE is required (lensmap render --help lists the options)"},
      {"stability --seed abc", 2,
       "lensmap ERROR: stability : --seed: expected a number, got 'abc'"},
      {"stability --case no-such-case", 2,
       "lensmap ERROR: stability : --case no-such-case: no such case"},
  });
}

TEST(CliUsage, ExitCodesFollowTheReadme) {
  test::TempDir dir;
  const std::string out = " -o " + Q(dir / "x.exr");
  const std::string render = "render " + Q(kGlass) + out;
  ExpectErrors({
      // A bad command line: 2.
      {render + " --size 0x0", 2,
       "lensmap ERROR: render : --size: width and height must be at least 1, got 0x0, e.g. "
       "1920x1080"},
      {render + " --size 64by36", 2,
       "lensmap ERROR: render : --size: expected WxH (two whole numbers), got '64by36', e.g. "
       "1920x1080"},
      {render + " --region 0,0,5000,10", 2,
       "lensmap ERROR: render : --region: 0,0,5000,10 is outside the image 640x360 (0 <= X0 < "
       "X1 <= 640, 0 <= Y0 < Y1 <= 360)"},
      {render + " --region 5,0,5,10", 2,
       "lensmap ERROR: render : --region: 5,0,5,10 is empty (X1 must exceed X0 and Y1 Y0)"},
      {"compare " + Q(kGlass) + " --size 0x5 -o " + Q(dir / "c"), 2,
       "lensmap ERROR: compare : --size: width and height must be at least 1, got 0x5, e.g. "
       "160x120"},
      {"compare " + Q(kGlass) + " --models fancy -o " + Q(dir / "c"), 2,
       "lensmap ERROR: compare : --models: unknown model \"fancy\" (expected none, plate, thin, "
       "paraxial, exact or mirror)"},
      {"fit " + Q(kMesh) + " --axis 0,0,0", 2,
       "lensmap ERROR: fit : --axis 0,0,0: expected 'auto' or three finite numbers X,Y,Z, not "
       "all zero"},
      {"trace --lens 1,-1,2,0", 2,
       "lensmap ERROR: trace : --lens RHO1,RHO2,D,NU: the lens index NU must be > 0, got 0"},
      {"cubemap in.exr -o out.exr --filter box", 2,
       "lensmap ERROR: cubemap : --filter: unknown filter 'box' (expected bilinear, bicubic, "
       "catmull-rom, bspline, b-spline, lanczos3)"},
      // Bad input: 1, a missing scene file like a missing mesh.
      {"render " + Q(dir / "no.json") + out, 1,
       "lensmap ERROR: render : scene file not found: '" + (dir / "no.json").string() +
           "' (no such file)"},
      {"fit " + Q(dir / "no.obj"), 1,
       "lensmap ERROR: fit : mesh file not found: '" + (dir / "no.obj").string() +
           "' (no such file)"},
      {"compare " + Q(dir / "no.json") + " -o " + Q(dir / "c"), 1,
       "lensmap ERROR: compare : scene file not found: '" + (dir / "no.json").string() +
           "' (no such file)"},
  });
  EXPECT_FALSE(fs::exists(dir / "x.exr"));
}

TEST(CliUsage, ExtentsAreCheckedIn64Bits) {
  // Each once overflowed an int (UBSan: render/frame.h, 1 - -2147483648) or was taken modulo.
  test::TempDir dir;
  const std::string out = " -o " + Q(dir / "x.exr");
  const std::string render = "render " + Q(kGlass) + out + " --quiet";
  ExpectErrors({
      {render + " --region -2147483648,0,1,1", 2,
       "lensmap ERROR: render : --region: -2147483648,0,1,1 is outside the image 640x360 (0 <= "
       "X0 < X1 <= 640, 0 <= Y0 < Y1 <= 360)"},
      {render + " --region 2147483647,0,-2147483648,1", 2,
       "lensmap ERROR: render : --region: 2147483647,0,-2147483648,1 is outside the image "
       "640x360 (0 <= X0 < X1 <= 640, 0 <= Y0 < Y1 <= 360)"},
      {render + " --region 0,-2147483648,640,2147483647", 2,
       "lensmap ERROR: render : --region: 0,-2147483648,640,2147483647 is outside the image "
       "640x360 (0 <= X0 < X1 <= 640, 0 <= Y0 < Y1 <= 360)"},
      {render + " --size 4294967297x1", 2,
       "lensmap ERROR: render : --size: width and height must be at most 32768, got "
       "4294967297x1, e.g. 1920x1080"},
      {render + " --size 99999999999999999999x1", 2,
       "lensmap ERROR: render : --size: expected WxH (two whole numbers), got "
       "'99999999999999999999x1', e.g. 1920x1080"},
      {render + " --size -1x5", 2,
       "lensmap ERROR: render : --size: expected WxH (two whole numbers), got '-1x5', e.g. "
       "1920x1080"},
      {render + " --tile 4294967328", 2,
       "lensmap ERROR: render : --tile: expected a number in 1..4096, got 4294967328"},
      {"farm slurm " + Q(kGlass) + " --frames 1-2 --regions 4294967298x2", 2,
       "lensmap ERROR: farm slurm : --regions: columns and rows must be at most 32768, got "
       "4294967298x2, e.g. 2x2"},
  });
  // The largest window that is the whole image still renders.
  const auto r = RunLensmap(render + " --size 8x4 --region 0,0,8,4 --spp 1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(CliHelp, GroupsDefaultsAndNoTypeNoise) {
  const auto render = RunLensmap("render --help");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const std::string& h = render.out;
  // The groups, in this order.
  std::size_t at = 0;
  for (const char* group : {"\nOutput:\n", "\nQuality:\n", "\nGlass:\n", "\nNear field:\n",
                            "\nEnvironment:\n", "\nglTF:\n", "\nFrames:\n", "\nOther:\n"}) {
    const std::size_t found = h.find(group, at);
    EXPECT_NE(found, std::string::npos) << group << "\n" << h;
    if (found != std::string::npos) at = found;
  }
  // Defaults shown; type names plain.
  for (const char* line :
       {"--spp N", "(default the scene's render.spp, else 4)", "--tile N",
        "(default the scene's render.tile, else 32)", "--max-depth N", "(default 16)", "--size WxH",
        "--region X0,Y0,X1,Y1", "--pixel-type half|float", "-o,--output FILE", "--threads N",
        "(default 0)", "--frame N", "(not with --frames)"})
    EXPECT_NE(h.find(line), std::string::npos) << line << "\n" << h;
  const auto compare = RunLensmap("compare --help");
  EXPECT_NE(compare.out.find("--runs N"), std::string::npos) << compare.out;
  EXPECT_NE(compare.out.find("(default 5)"), std::string::npos) << compare.out;
  // No CLI11 noise on any page, and no line over 100 columns.
  for (const char* command : {"", "render", "bake", "trace", "stability", "cubemap", "compare",
                              "fit", "merge", "farm", "farm slurm"}) {
    const auto r = RunLensmap(std::string(command) + " --help");
    EXPECT_EQ(r.exit_code, 0) << command;
    for (const char* noise : {"INT:", "FLOAT:", "TEXT:", " in [", "Excludes:", "REQUIRED"})
      EXPECT_EQ(r.out.find(noise), std::string::npos) << command << ": " << noise << "\n" << r.out;
    std::size_t start = 0;
    while (start < r.out.size()) {
      const std::size_t end = std::min(r.out.find('\n', start), r.out.size());
      EXPECT_LE(end - start, 100u) << command << ": " << r.out.substr(start, end - start);
      start = end + 1;
    }
  }
}

TEST(CliRender, WarnsBeforeLongWork) {
  test::TempDir dir;
  const std::string render = "render " + Q(kGlass) + " -o " + Q(dir / "x.exr") +
                             " --size 16x9 --spp 1 --threads 2 --quiet --model exact";
  // 144 samples: no warning by default ...
  auto r = RunLensmap(render);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("estimated"), std::string::npos) << r.err;
  // ... and one above a threshold it exceeds.
  ::setenv("LENSMAP_LONG_RUN_SECONDS", "0.00001", 1);
  r = RunLensmap(render);
  ::unsetenv("LENSMAP_LONG_RUN_SECONDS");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("lensmap WARNING: render : " + kGlass +
                       ": 144 samples (16x9 pixels x 1 spp), estimated 4.68e-05 s on 2 threads "
                       "at about 650 ns a sample (exact)"),
            std::string::npos)
      << r.err;
}

TEST(CliFrames, ASequenceShowsFrameProgress) {
  test::TempDir dir;
  test::WriteFile(dir / "s.json", test::FramesSceneText(test::kFramesPath, 16, 12));
  const auto r = RunLensmap("render " + Q(dir / "s.json") + " --frames 2-4 --progress -o " +
                            Q(dir / "f.#.exr") + " --no-cache");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* label : {"frame 1/3 (2)", "frame 2/3 (3)", "frame 3/3 (4)"})
    EXPECT_NE(r.err.find(label), std::string::npos) << label << "\n" << r.err;
}

TEST(CliStability, ShowsProgressOnRequest) {
  auto r = RunLensmap("stability --case critical_angle --progress");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find(" cases "), std::string::npos) << r.err;
  r = RunLensmap("stability --case critical_angle");  // stderr is a file: no bar
  EXPECT_EQ(r.err, "");
}

}  // namespace
}  // namespace lensmap
