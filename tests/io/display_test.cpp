// Tests of lib/io/display: the shipped config's views against their definitions computed in
// double (display_test_util.h), exposure, the clipped-pixel count, opacity, unknown views.
#include "io/display.h"

#include <gtest/gtest.h>

#include <array>
#include <string>

#include "display_test_util.h"
#include "io/image.h"
#include "test_util.h"

namespace lensmap::io {
namespace {

using test::FilmicD;
using test::StandardD;

// A 1-row RGB image of `colours`.
Image Row(const std::vector<std::array<double, 3>>& colours) {
  Image image = MakeImage(int(colours.size()), 1, 3);
  for (std::size_t i = 0; i < colours.size(); ++i)
    for (int c = 0; c < 3; ++c) image.pixel(int(i), 0)[c] = float(colours[i][c]);
  return image;
}

const std::vector<std::array<double, 3>> kColours =
    {
        {4.0, 4.0, 4.0},    {4.0, 2.0, 1.0},  {0.18, 0.18, 0.18}, {1.0, 0.5, 0.1},
        {0.02, 0.3, 0.05},  {30.0, 3.0, 0.3}, {0.0, 0.0, 0.0},    {-0.5, 0.2, 0.1},
        {100.0, 10.0, 1.0},  // red past Filmic's white (64): clipped
};

TEST(IoDisplay, TheShippedConfigHasFilmicAsItsDefaultView) {
  Expected<DisplayViews> views = ListViews();
  ASSERT_TRUE(views) << views.error().message;
  EXPECT_EQ(views->display, "sRGB");
  EXPECT_EQ(views->views, (std::vector<std::string>{"Filmic", "Standard", "Raw"}));
  EXPECT_EQ(views->default_view, "Filmic");
}

TEST(IoDisplay, FilmicKeepsFourBelowWhiteAndTheHueOrder) {
  Image image = Row(kColours);
  long long clipped = 0;
  ASSERT_TRUE(ApplyDisplay(image, {}, {}, &clipped).ok());
  EXPECT_EQ(clipped, 1);
  EXPECT_GT(FilmicD(kColours.back(), false)[0], 1.0);
  for (std::size_t i = 0; i < kColours.size(); ++i) {
    SCOPED_TRACE(i);
    const std::array<double, 3> want = FilmicD(kColours[i]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.pixel(int(i), 0)[c], want[c], 1e-3);
  }
  // 4.0 (grey and orange) stays below the 8-bit code 255, the orange keeps R > G > B.
  for (int c = 0; c < 3; ++c) EXPECT_LT(image.pixel(0, 0)[c] * 255.0f, 254.5f);
  const float* orange = image.pixel(1, 0);
  EXPECT_LT(orange[0] * 255.0f, 254.5f);
  EXPECT_GT(orange[0], orange[1]);
  EXPECT_GT(orange[1], orange[2]);
  // Middle grey as the plain sRGB encoding shows it.
  EXPECT_NEAR(image.pixel(2, 0)[0], test::SrgbEncodeD(0.18), 1e-3);
  // Written as PNG: no code 255 for 4.0.
  test::TempDir dir;
  const std::string path = (dir / "f.png").string();
  WriteOptions wo;
  wo.display = DisplayOptions{};
  WriteCounts counts;
  wo.counts = &counts;
  ASSERT_TRUE(WriteImage(path, Row(kColours), wo).ok());
  EXPECT_EQ(counts.display_clipped, 1);
  ReadOptions raw;
  raw.decode_srgb = false;
  Expected<Image> png = ReadImage(path, raw);
  ASSERT_TRUE(png) << png.error().message;
  EXPECT_EQ(png->source_type, PixelType::uint8);
  for (int c = 0; c < 3; ++c) EXPECT_LT(png->pixel(0, 0)[c], 1.0f);
  for (std::size_t i = 0; i < kColours.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(png->pixel(int(i), 0)[c], FilmicD(kColours[i])[c], 0.5 / 255 + 1e-3);
}

TEST(IoDisplay, StandardClipsAndCountsThePixels) {
  Image image = Row(kColours);
  long long clipped = 0;
  DisplayOptions standard;
  standard.view = "Standard";
  ASSERT_TRUE(ApplyDisplay(image, standard, {}, &clipped).ok());
  // 4.0 grey, the orange (R 4), the reds (30, 3 and 100, 10): any channel above 1.
  EXPECT_EQ(clipped, 4);
  for (std::size_t i = 0; i < kColours.size(); ++i)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(image.pixel(int(i), 0)[c], StandardD(kColours[i])[c], 1e-4) << i;
  EXPECT_EQ(image.pixel(0, 0)[0], 1.0f);
  // Through the writer: counted in WriteCounts::display_clipped, code 255 in the file.
  test::TempDir dir;
  const std::string path = (dir / "s.png").string();
  WriteOptions wo;
  wo.display = standard;
  WriteCounts counts;
  wo.counts = &counts;
  ASSERT_TRUE(WriteImage(path, Row(kColours), wo).ok());
  EXPECT_EQ(counts.display_clipped, 4);
  EXPECT_EQ(counts.out_of_range, 0);
}

TEST(IoDisplay, ExposureScalesTheLinearValuesBeforeTheView) {
  for (double ev : {1.0, -2.0, 3.5}) {
    SCOPED_TRACE(ev);
    Image image = Row(kColours);
    DisplayOptions o;
    o.exposure = ev;
    ASSERT_TRUE(ApplyDisplay(image, o).ok());
    for (std::size_t i = 0; i < kColours.size(); ++i) {
      std::array<double, 3> scaled = kColours[i];
      for (double& v : scaled) v *= std::exp2(ev);
      const std::array<double, 3> want = FilmicD(scaled);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.pixel(int(i), 0)[c], want[c], 1e-3) << i;
    }
  }
}

TEST(IoDisplay, AlphaIsOpaqueUnlessKept) {
  Image image = MakeImage(2, 1, 4);
  image.pixel(0, 0)[3] = 0.0f;
  image.pixel(1, 0)[3] = 0.25f;
  Image kept = image;
  ASSERT_TRUE(ApplyDisplay(image, {}).ok());
  EXPECT_EQ(image.pixel(0, 0)[3], 1.0f);
  EXPECT_EQ(image.pixel(1, 0)[3], 1.0f);
  DisplayOptions alpha;
  alpha.alpha = true;
  ASSERT_TRUE(ApplyDisplay(kept, alpha).ok());
  EXPECT_EQ(kept.pixel(0, 0)[3], 0.0f);
  EXPECT_EQ(kept.pixel(1, 0)[3], 0.25f);
  // The preview image: RGB alone, or RGBA with alpha.
  EXPECT_EQ(PreviewImage(kept, false).channels, 3);
  EXPECT_EQ(PreviewImage(kept, true).channels, 4);
  EXPECT_EQ(PreviewImage(kept, true).pixel(1, 0)[3], 0.25f);
}

TEST(IoDisplay, AnUnknownViewNamesTheConfigsViews) {
  EXPECT_TRUE(CheckView("").ok());
  EXPECT_TRUE(CheckView("Standard").ok());
  const Status st = CheckView("bogus");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("has no view 'bogus'"), std::string::npos)
      << st.error().message;
  EXPECT_NE(st.error().message.find("Filmic, Standard, Raw"), std::string::npos)
      << st.error().message;
  Image image = Row(kColours);
  DisplayOptions o;
  o.view = "bogus";
  EXPECT_FALSE(ApplyDisplay(image, o).ok());
}

}  // namespace
}  // namespace lensmap::io
