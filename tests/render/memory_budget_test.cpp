// Tests of the frame's memory estimate and budget (render/renderer.h).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "render/renderer.h"

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(MemoryBudget, TheLargestFrameIsRefusedBeforeAllocation) {
  scene::Camera cam;
  cam.width = cam.height = render::kMaxImageSide;  // within the side and sample limits
  render::RenderSettings rs;
  rs.spp = 4;
  EXPECT_GE(render::EstimateFrameBytes(rs, cam), std::uint64_t(16) << 30);
  Status st = render::CheckMemoryBudget(rs, cam, render::kDefaultMemoryBudget);
  ASSERT_FALSE(st);
  EXPECT_TRUE(Contains(st.error().message, "32768x32768 pixels x 4 channels"));
  EXPECT_TRUE(Contains(st.error().message, "over the memory budget of 8 GiB"));
  EXPECT_TRUE(render::CheckMemoryBudget(rs, cam, std::uint64_t(32) << 30));
  EXPECT_TRUE(render::CheckMemoryBudget(rs, cam, 0));  // no budget
  // A region is what is allocated; AOVs add channels.
  rs.region = render::Region{0, 0, 64, 64};
  EXPECT_LT(render::EstimateFrameBytes(rs, cam), std::uint64_t(64) << 20);
  rs.region.reset();
  cam.width = cam.height = 1000;
  const std::uint64_t rgba = render::EstimateFrameBytes(rs, cam);
  rs.aov_normal = true;
  EXPECT_EQ(render::EstimateFrameBytes(rs, cam) - rgba, 1000u * 1000u * 3u * 4u);
}

}  // namespace
}  // namespace lensmap
