// The display transform on the command line: previews and 8-bit outputs of render and compare
// through the view (against the view computed in double from the EXR, display_test_util.h),
// --exposure, --view, --alpha, out_of_range_clamped.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <filesystem>
#include <string>

#include "display_test_util.h"
#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using test::Q;
using test::RunLensmap;
using Rgb3 = std::array<double, 3>;
const auto kFilmic = [](const Rgb3& c) { return test::FilmicD(c); };
const auto kStandard = [](const Rgb3& c) { return test::StandardD(c); };

const std::string kDemo = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/demo.json";
// A small render of the demo, the EXR in float so that the test sees the preview's input.
const std::string kRender =
    "render " + Q(kDemo) + " --size 64x36 --spp 1 --threads 2 --quiet --pixel-type float ";
// An 8-bit code's tolerance against the view computed in double: the rounding, OCIO's LUT.
constexpr double kCodeTolerance = 0.5 / 255 + 2e-3;

io::Image Read(const fs::path& path, bool decode = true) {
  io::ReadOptions o;
  o.decode_srgb = decode;
  Expected<io::Image> image = io::ReadImage(path.string(), o);
  EXPECT_TRUE(image) << image.error().message;
  return image ? *image : io::Image{};
}

std::array<double, 3> Rgb(const io::Image& image, int x, int y, double scale = 1) {
  const float* p = image.pixel(x, y);
  return {p[0] * scale, p[1] * scale, p[2] * scale};
}

// Every pixel of the display-encoded `png` is `view` of the scene-linear `exr` times `scale`.
template <typename View>
void ExpectView(const io::Image& png, const io::Image& exr, double scale, View view) {
  ASSERT_EQ(png.width, exr.width);
  ASSERT_EQ(png.height, exr.height);
  int mismatches = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) {
      const std::array<double, 3> want = view(Rgb(exr, x, y, scale));
      for (int c = 0; c < 3; ++c)
        if (std::abs(png.pixel(x, y)[c] - want[c]) > kCodeTolerance && mismatches++ < 5)
          ADD_FAILURE() << "pixel " << x << "," << y << " channel " << c << ": "
                        << png.pixel(x, y)[c] * 255 << " want " << want[c] * 255;
    }
}

TEST(CliDisplay, PngOutputIsOpaqueByDefaultAndAlphaKeepsCoverage) {
  test::TempDir dir;
  ASSERT_EQ(RunLensmap(kRender + "-o " + Q(dir / "x.exr")).exit_code, 0);
  auto r = RunLensmap(kRender + "-o " + Q(dir / "x.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunLensmap(kRender + "-o " + Q(dir / "a.png") + " --alpha");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::Image exr = Read(dir / "x.exr");
  const io::Image png = Read(dir / "x.png", false);
  const io::Image kept = Read(dir / "a.png", false);
  ASSERT_EQ(exr.alpha_channel, 3);
  EXPECT_EQ(png.source_type, io::PixelType::uint8);
  // Opaque: the alpha channel absent or 1 everywhere, the environment seen where nothing is.
  int uncovered = 0;
  double brightness = 0;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < png.width; ++x) {
      if (png.alpha_channel >= 0) {
        EXPECT_EQ(png.pixel(x, y)[png.alpha_channel], 1.0f);
      }
      if (exr.pixel(x, y)[3] == 0.0f) {
        ++uncovered;
        brightness += std::max({png.pixel(x, y)[0], png.pixel(x, y)[1], png.pixel(x, y)[2]});
      }
    }
  ASSERT_GT(uncovered, 0) << "the demo shows its environment at the top";
  EXPECT_GT(brightness / uncovered, 0.5) << "the courtyard, not black";
  ExpectView(png, exr, 1, kFilmic);
  // --alpha: the coverage kept, the colour the same.
  ASSERT_EQ(kept.channels, 4);
  for (int y = 0; y < kept.height; ++y)
    for (int x = 0; x < kept.width; ++x)
      EXPECT_NEAR(kept.pixel(x, y)[3], exr.pixel(x, y)[3], 0.5 / 255 + 1e-6);
  ExpectView(kept, exr, 1, kFilmic);
}

TEST(CliDisplay, ExposureDoublesTheLinearValuesBeforeTheView) {
  test::TempDir dir;
  auto r = RunLensmap(kRender + "-o " + Q(dir / "e.exr") + " --preview " + Q(dir / "p0.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunLensmap(kRender + "-o " + Q(dir / "e1.exr") + " --preview " + Q(dir / "p1.png") +
                 " --exposure 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::Image exr = Read(dir / "e.exr");
  // The EXR stays scene-linear: --exposure changes the previews alone.
  EXPECT_EQ(Read(dir / "e1.exr").pixels, exr.pixels);
  const io::Image p0 = Read(dir / "p0.png", false), p1 = Read(dir / "p1.png", false);
  EXPECT_EQ(p0.channels, 3);
  ExpectView(p0, exr, 1, kFilmic);
  ExpectView(p1, exr, 2, kFilmic);
  EXPECT_NE(p0.pixels, p1.pixels);
}

// out_of_range_clamped: the pixels of the 8-bit outputs with any channel outside [0, 1] after
// the view: the Standard view clips the demo's sky, Filmic none of it.
TEST(CliDisplay, StandardClipsAndCountsOutOfRange) {
  test::TempDir dir;
  auto r = RunLensmap(kRender + "-o " + Q(dir / "s.exr") + " --preview " + Q(dir / "s.png") +
                      " --view Standard --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const long long standard = nlohmann::json::parse(r.out)["out_of_range_clamped"];
  const io::Image exr = Read(dir / "s.exr");
  long long above = 0, near_one = 0;
  for (int y = 0; y < exr.height; ++y)
    for (int x = 0; x < exr.width; ++x) {
      const float m = std::max({exr.pixel(x, y)[0], exr.pixel(x, y)[1], exr.pixel(x, y)[2]});
      above += m > 1.0f;
      near_one += std::abs(m - 1.0f) < 1e-4f;
    }
  EXPECT_GT(above, 0);
  EXPECT_NEAR(double(standard), double(above), double(near_one));
  ExpectView(Read(dir / "s.png", false), exr, 1, kStandard);

  r = RunLensmap(kRender + "-o " + Q(dir / "f.exr") + " --preview " + Q(dir / "f.png") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["out_of_range_clamped"], 0);
  r = RunLensmap(kRender + "-o " + Q(dir / "n.exr") + " --view Standard --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["out_of_range_clamped"], 0) << "no 8-bit output";
}

TEST(CliDisplay, AnUnknownViewIsACommandLineErrorNamingTheViews) {
  test::TempDir dir;
  for (const std::string& cmd :
       {kRender + "-o " + Q(dir / "x.exr") + " --preview " + Q(dir / "x.png") + " --view bogus",
        "compare " + Q(std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/compare_thin_lens.json") +
            " --runs 1 --size 40x30 --view bogus -o " + Q(dir / "c")}) {
    SCOPED_TRACE(cmd);
    const auto r = RunLensmap(cmd);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--view bogus"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("no view 'bogus'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("Filmic, Standard, Raw"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// A farm's tasks write their previews with the farm's --exposure, --view and --alpha.
TEST(CliDisplay, FarmTasksGetTheDisplayOptions) {
  test::TempDir dir;
  const std::string orbit = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/orbit.json";
  auto r =
      RunLensmap("farm slurm " + Q(orbit) + " --frames 1-4 -o " + Q(dir / "o.#.exr") +
                 " --preview " + Q(dir / "o.#.png") + " --exposure -1.5 --view Standard --alpha");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--preview " + Q(dir / "o.#.png") + " --exposure -1.5 --view " +
                       Q("Standard") + " --alpha"),
            std::string::npos)
      << r.out;
  r = RunLensmap("farm slurm " + Q(orbit) + " --frames 1-4 -o " + Q(dir / "o.#.exr") +
                 " --preview " + Q(dir / "o.#.png") + " --view bogus");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("Filmic, Standard, Raw"), std::string::npos) << r.err;
}

TEST(CliDisplay, CompareWritesPreviewsBesideItsRenders) {
  test::TempDir dir;
  const fs::path out = dir / "c";
  const auto r = RunLensmap(
      "compare " + Q(std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/compare_thin_lens.json") +
      " --models exact,mirror --runs 1 --size 40x30 --threads 2 --quiet --view Standard -o " +
      Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const std::string stem : {"reference", "exact", "mirror"}) {
    SCOPED_TRACE(stem);
    const io::Image exr = Read(out / (stem + ".exr"));
    const io::Image png = Read(out / (stem + ".png"), false);
    EXPECT_EQ(png.source_type, io::PixelType::uint8);
    EXPECT_EQ(png.channels, 3);
    // (The EXR is half: its rounding is within the tolerance after the encoding.)
    ExpectView(png, exr, 1, kStandard);
  }
}

}  // namespace
}  // namespace lensmap
