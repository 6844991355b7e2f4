// Tests of the estimate before long work (render/run_estimate.h) and of windows whose corners
// are anywhere in int (render/frame.h, render/pipeline.h, io/paste.h): sizes taken in 64 bits.
#include <gtest/gtest.h>

#include <climits>
#include <string>
#include <vector>

#include "io/paste.h"
#include "render/pipeline.h"
#include "render/renderer.h"
#include "render/run_estimate.h"

namespace lensmap {
namespace {

TEST(RunEstimate, SamplesTimesACostPerSampleOverTheThreads) {
  scene::Camera cam;
  cam.width = 640;
  cam.height = 360;
  render::RenderSettings rs;
  rs.spp = 16384;
  rs.threads = 2;
  // The run that was accepted and went ten minutes without a word (3.8e9 samples).
  render::RunEstimate e = render::EstimateRun(rs, cam);
  EXPECT_DOUBLE_EQ(e.samples, 640.0 * 360 * 16384);
  EXPECT_EQ(e.threads, 2);
  EXPECT_NEAR(e.seconds, e.samples * 400e-9 / 2, 1e-6);
  EXPECT_GT(e.seconds, 600);
  // Frames, a region, the model and the threads scale it.
  rs.region = render::Region{0, 0, 64, 36};
  rs.model = scene::RenderModel::raytrace;
  rs.threads = 1;
  e = render::EstimateRun(rs, cam, 49, true);
  EXPECT_DOUBLE_EQ(e.samples, 64.0 * 36 * 16384 * 49);
  EXPECT_NEAR(e.seconds, e.samples * 2e-6, 1e-6);
  EXPECT_GT(render::PerSampleSeconds(scene::RenderModel::exact),
            render::PerSampleSeconds(scene::RenderModel::paraxial));
}

TEST(RegionLimits, CornersAnywhereInIntAreRefusedWithoutOverflow) {
  scene::Scene scene;
  scene.camera.width = 64;
  scene.camera.height = 36;
  render::RenderSettings rs;
  for (const render::Region r :
       {render::Region{INT_MIN, 0, 1, 1}, render::Region{INT_MAX, 0, INT_MIN, 1},
        render::Region{0, INT_MIN, 64, INT_MAX},
        render::Region{INT_MIN, INT_MIN, INT_MAX, INT_MAX}}) {
    rs.region = r;
    EXPECT_EQ(r.Width64(), std::int64_t{r.x1} - r.x0);
    // (The estimate of a window that is refused later is still computed in 64 bits.)
    (void)render::EstimateFrameBytes(rs, scene.camera);
    const auto view = render::CheckSettings(scene, rs);
    ASSERT_FALSE(view);
    EXPECT_NE(view.error().message.find("is empty or outside the image 64x36"), std::string::npos)
        << view.error().message;
  }
}

TEST(RegionLimits, PastedWindowsAnywhereInIntAreRefusedWithoutOverflow) {
  io::Image part = io::MakeImage(4, 2, 1);
  part.full_width = 8;
  part.full_height = 2;
  part.x = INT_MAX - 1;  // x + width overflowed an int
  const std::vector<std::string> names = {"part.exr"};
  const auto pasted = io::PasteImages({&part, 1}, names);
  ASSERT_FALSE(pasted);
  EXPECT_NE(pasted.error().message.find("is empty or outside the image"), std::string::npos)
      << pasted.error().message;
}

}  // namespace
}  // namespace lensmap
