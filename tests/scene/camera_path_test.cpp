// Camera paths (scene/camera_path.h) against values worked out by hand, and frame ranges and
// output patterns (core/sequence.h) as oiiotool writes them.
#include <gtest/gtest.h>

#include "core/sequence.h"
#include "scene/camera_path.h"

namespace lensmap {
namespace {

using scene::CameraAt;
using scene::CameraKey;
using scene::CameraPath;
using scene::PathInterpolation;

CameraKey Key(double frame, double x, double vfov = 40) {
  CameraKey k;
  k.frame = frame;
  k.position = {x, 0, 4};
  k.vfov_deg = vfov;
  return k;
}

TEST(CameraPath, NoKeysIsTheBaseCamera) {
  scene::Camera base;
  base.position = {1, 2, 3};
  const scene::Camera c = CameraAt({}, base, 17);
  EXPECT_EQ(c.position, base.position);
  EXPECT_EQ(c.vfov_deg, base.vfov_deg);
}

TEST(CameraPath, LinearInterpolatesAndHoldsTheEnds) {
  scene::Camera base;
  base.width = 64;
  base.near = 0.5;
  CameraPath path;
  path.keys = {Key(10, 0, 30), Key(20, 2, 50)};
  CameraKey& last = path.keys[1];
  last.look_at = {0, 1, 0};
  last.up = {1, 1, 0};
  // Frame 15: halfway; 12.5: a quarter.
  scene::Camera c = CameraAt(path, base, 15);
  EXPECT_DOUBLE_EQ(c.position.x, 1.0);
  EXPECT_DOUBLE_EQ(c.look_at.y, 0.5);
  EXPECT_DOUBLE_EQ(c.up.x, 0.5);
  EXPECT_DOUBLE_EQ(c.vfov_deg, 40.0);
  EXPECT_EQ(c.width, 64);  // size and near stay the base camera's
  EXPECT_EQ(c.near, 0.5);
  EXPECT_DOUBLE_EQ(CameraAt(path, base, 12.5).position.x, 0.5);
  // Before the first key and after the last: held.
  EXPECT_EQ(CameraAt(path, base, 0).position.x, 0.0);
  EXPECT_EQ(CameraAt(path, base, 0).vfov_deg, 30.0);
  EXPECT_EQ(CameraAt(path, base, 99).position.x, 2.0);
  EXPECT_EQ(CameraAt(path, base, 99).vfov_deg, 50.0);
}

TEST(CameraPath, KeysAreMetExactly) {
  CameraPath path;
  path.interpolation = PathInterpolation::catmull_rom;
  path.keys = {Key(1, 0.1), Key(4, 0.7), Key(6, -0.3), Key(11, 0.9)};
  for (const CameraKey& k : path.keys) {
    const scene::Camera c = CameraAt(path, {}, k.frame);
    EXPECT_EQ(c.position, k.position);  // bit for bit
    EXPECT_EQ(c.vfov_deg, k.vfov_deg);
  }
}

TEST(CameraPath, CatmullRomEvenlySpaced) {
  // x at frames 0, 1, 2, 3: 0, 1, 4, 9. Tangents (per frame): m0 = (1 - 0) / 2 = 0.5 (the
  // end key repeated), m1 = (4 - 0) / 2 = 2, m2 = (9 - 1) / 2 = 4, m3 = (9 - 4) / 2 = 2.5.
  // At u = 1/2 the Hermite basis is h00 = h01 = 1/2, h10 = 1/8, h11 = -1/8:
  //   [1, 2]: 0.5 + 2 + (2 - 4) / 8 = 2.25;  [0, 1]: 0.5 + (0.5 - 2) / 8 = 0.3125;
  //   [2, 3]: 6.5 + (4 - 2.5) / 8 = 6.6875.
  CameraPath path;
  path.interpolation = PathInterpolation::catmull_rom;
  path.keys = {Key(0, 0), Key(1, 1), Key(2, 4), Key(3, 9)};
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 1.5).position.x, 2.25);
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 0.5).position.x, 0.3125);
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 2.5).position.x, 6.6875);
  // u = 1/4 in [1, 2]: h00 = 27/32, h10 = 9/64, h01 = 5/32, h11 = -3/64:
  //   27/32 + 2 * 9/64 + 4 * 5/32 - 4 * 3/64 = 1.5625.
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 1.25).position.x, 1.5625);
  // A constant field stays constant; the others stay the keys' (the base's).
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 1.25).position.z, 4.0);
  EXPECT_DOUBLE_EQ(CameraAt(path, {}, 1.25).vfov_deg, 40.0);
}

TEST(CameraPath, CatmullRomUnevenlySpaced) {
  // x at frames 0, 2, 3: 0, 2, 5. m0 = (2 - 0) / 4 = 0.5, m1 = (5 - 0) / 3, m2 = (5 - 2) / 2.
  // Segment [0, 2] at frame 1 (u = 1/2, dt = 2): 0.5 * 0 + 2 * (0.5 - 5/3) / 8 + 0.5 * 2
  //   = 1 - 7/12 * 0.5 = 0.708333...
  CameraPath path;
  path.interpolation = PathInterpolation::catmull_rom;
  path.keys = {Key(0, 0), Key(2, 2), Key(3, 5)};
  EXPECT_NEAR(CameraAt(path, {}, 1).position.x, 1.0 - 7.0 / 24.0, 1e-15);
  // Segment [2, 3] at 2.5 (dt = 1): 0.5 * 2 + 0.5 * 5 + (5/3 - 1.5) / 8 = 3.5 + 1/48.
  EXPECT_NEAR(CameraAt(path, {}, 2.5).position.x, 3.5 + 1.0 / 48.0, 1e-15);
}

TEST(CameraPath, OneKeyHoldsEverywhere) {
  CameraPath path;
  path.interpolation = PathInterpolation::catmull_rom;
  path.keys = {Key(5, 3)};
  EXPECT_EQ(CameraAt(path, {}, 0).position.x, 3.0);
  EXPECT_EQ(CameraAt(path, {}, 9).position.x, 3.0);
}

TEST(FrameRange, Parses) {
  auto r = ParseFrameRange("1-240x8");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->first, 1);
  EXPECT_EQ(r->last, 240);
  EXPECT_EQ(r->step, 8);
  EXPECT_EQ(r->count(), 30);  // 1, 9, ..., 233
  EXPECT_EQ(r->at(29), 233);
  r = ParseFrameRange("7");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->Frames(), std::vector<long>{7});
  r = ParseFrameRange("0-3");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->Frames(), (std::vector<long>{0, 1, 2, 3}));
  for (const char* bad : {"", "a", "1-", "-3", "5-1", "1-5x0", "1-5x", "1-5y2", "1..5", "1-5x2x3",
                          " 1-5", "1-9999999999", "1.5"}) {
    const auto e = ParseFrameRange(bad);
    EXPECT_FALSE(e) << bad;
    if (!e) {
      EXPECT_NE(e.error().message.find("expected N, A-B or A-BxSTEP"), std::string::npos);
    }
  }
}

TEST(FramePattern, OneDigitPerHashOrAt) {
  // A run of N '#' or '@' is N digits (Nuke, Houdini, Blender), not oiiotool's four per '#'.
  EXPECT_EQ(ExpandFramePattern("out.####.exr", 7), "out.0007.exr");
  EXPECT_EQ(ExpandFramePattern("out.#.exr", 7), "out.7.exr");
  EXPECT_EQ(ExpandFramePattern("out.##.exr", 7), "out.07.exr");
  EXPECT_EQ(ExpandFramePattern("out.@@@.exr", 7), "out.007.exr");
  EXPECT_EQ(ExpandFramePattern("out.#@.exr", 7), "out.07.exr");  // one run, mixed
  EXPECT_EQ(ExpandFramePattern("out.@.exr", 12), "out.12.exr");  // wider frames keep digits
  EXPECT_EQ(ExpandFramePattern("out.####.exr", 123456), "out.123456.exr");
  EXPECT_EQ(ExpandFramePattern("out.%04d.exr", 7), "out.0007.exr");
  EXPECT_EQ(ExpandFramePattern("out.%d.exr", 7), "out.7.exr");
  EXPECT_EQ(ExpandFramePattern("a####/b.%03d.exr", 5), "a0005/b.005.exr");  // every field
  EXPECT_EQ(ExpandFramePattern("100%%.####.exr", 5), "100%.0005.exr");
  EXPECT_EQ(ExpandFramePattern("plain.exr", 5), "plain.exr");
  EXPECT_EQ(ExpandFramePattern("odd%s%4d%.exr", 5), "odd%s%4d%.exr");
  EXPECT_TRUE(HasFrameField("x.#.exr"));
  EXPECT_TRUE(HasFrameField("x.@@.exr"));
  EXPECT_TRUE(HasFrameField("x.%05d.exr"));
  EXPECT_FALSE(HasFrameField("x.exr"));
  EXPECT_FALSE(HasFrameField("x%%d.exr"));
  EXPECT_FALSE(HasFrameField("x%4d.exr"));
}

}  // namespace
}  // namespace lensmap
