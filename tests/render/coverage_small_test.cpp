// Tests of the 32-bit coverage test of small triangles (render/raster.h: MakeSmallEdges,
// CoverageMaskSmall) against Covers, the exact 64-bit test: the same bits wherever
// MakeSmallEdges takes a triangle, and it takes the sub-pixel and few-pixel ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>

#include "render/raster.h"

namespace lensmap::render {
namespace {

// A tile of `w` x `h` pixels at pixel (tx, ty) with `spp` random samples a pixel anywhere in it
// (its far corner included), in fixed point and packed as offsets from the tile's corner, padded
// by 3 as CoverageMaskSmall reads.
struct Tile {
  int tx = 0, ty = 0, w = 0, h = 0, spp = 0;
  std::vector<std::int64_t> x, y;
  std::vector<std::int32_t> packed;
};
Tile MakeTile(int tx, int ty, int w, int h, int spp, std::mt19937& rng) {
  Tile t{tx, ty, w, h, spp, {}, {}, {}};
  std::uniform_int_distribution<std::int64_t> offset(0, kSubpixel);
  for (int py = ty; py < ty + h; ++py)
    for (int px = tx; px < tx + w; ++px)
      for (int s = 0; s < spp; ++s) {
        t.x.push_back(std::int64_t(px) * kSubpixel + offset(rng));
        t.y.push_back(std::int64_t(py) * kSubpixel + offset(rng));
      }
  for (std::size_t k = 0; k < t.x.size(); ++k)
    t.packed.push_back(
        PackOffsets(t.x[k] - std::int64_t(tx) * kSubpixel, t.y[k] - std::int64_t(ty) * kSubpixel));
  t.packed.resize(t.packed.size() + 3, 0);
  return t;
}

// Tests triangle `s` on tile `t` row by row as the tile rasterizer does (its box clipped to the
// tile, runs of up to 64 samples); returns whether MakeSmallEdges took it, and counts the
// covered samples into `covered`.
bool CheckRows(const EdgeSetup& s, const Tile& t, int& covered) {
  const int x0 = std::max(s.min_x, t.tx), x1 = std::min(s.max_x, t.tx + t.w - 1);
  const int y0 = std::max(s.min_y, t.ty), y1 = std::min(s.max_y, t.ty + t.h - 1);
  if (x0 > x1 || y0 > y1) return false;
  SmallEdges small;
  if (!MakeSmallEdges(
          s, std::int64_t(x0) * kSubpixel, std::int64_t(y0) * kSubpixel,
          std::int64_t(x1 - x0 + 1) * kSubpixel, std::int64_t(y1 - y0 + 1) * kSubpixel,
          PackOffsets(std::int64_t(x0 - t.tx) * kSubpixel, std::int64_t(y0 - t.ty) * kSubpixel),
          small))
    return false;
  const std::size_t span = std::size_t(x1 - x0 + 1) * t.spp;
  for (int y = y0; y <= y1; ++y) {
    const std::size_t row = (std::size_t(y - t.ty) * t.w + (x0 - t.tx)) * t.spp;
    for (std::size_t c = 0; c < span; c += 64) {
      const int n = int(std::min<std::size_t>(64, span - c));
      const std::uint64_t mask = CoverageMaskSmall(small, &t.packed[row + c], n);
      EXPECT_EQ(mask, CoverageMaskPortable(s, &t.x[row + c], &t.y[row + c], n));
      for (int i = 0; i < n; ++i) {
        std::array<std::int64_t, 3> e;
        const bool in = Covers(s, t.x[row + c + i], t.y[row + c + i], e);
        EXPECT_EQ(bool(mask >> i & 1), in) << "sample " << row + c + i;
        covered += in;
      }
      if (n < 64) {
        EXPECT_EQ(mask >> n, 0u);
      }
    }
  }
  return true;
}

TEST(RenderSmallCoverage, TheSameBitsAsCoversWhereItTakesATriangle) {
  // Triangles from a fraction of a pixel to 48 pixels across, of both windings, vertices on a
  // quarter-pixel lattice half the time (samples on edges and vertices, the top-left rule's
  // cases), over 32-pixel tiles at 4 spp and a 127-pixel tile at 1 spp.
  std::mt19937 rng(5);
  int taken = 0, refused = 0, covered = 0;
  for (const auto& [w, spp] : {std::pair{32, 4}, {127, 1}}) {
    const Tile tile = MakeTile(96, 64, w, w, spp, rng);
    std::uniform_real_distribution<double> cx_of(tile.tx - 6, tile.tx + w + 6),
        cy_of(tile.ty - 6, tile.ty + w + 6), unit(-1, 1);
    for (int trial = 0; trial < 3000; ++trial) {
      const double size = trial % 3 == 0 ? 0.6 : trial % 3 == 1 ? 3 : 48;
      const double cx = cx_of(rng), cy = cy_of(rng);
      std::array<FixedPoint, 3> v;
      for (auto& p : v) {
        p = ToFixed(glm::dvec2(cx + size * unit(rng), cy + size * unit(rng)));
        if (trial % 2) p = {p.x / 64 * 64, p.y / 64 * 64};
      }
      EdgeSetup s;
      bool back = false;
      if (!SetupTriangle(v, SampleWindow{}, s, back)) continue;
      (CheckRows(s, tile, covered) ? taken : refused)++;
    }
  }
  EXPECT_GT(taken, 1500);
  EXPECT_GT(refused, 200);  // the 48-pixel ones span more than 32 pixels
  EXPECT_GT(covered, 20000);
}

TEST(RenderSmallCoverage, RefusedWhereTheIntegersWouldNotFit) {
  EdgeSetup s;
  bool back = false;
  // An edge of 32767/256 pixels along x fits 16 bits, one a unit longer does not.
  for (const std::int64_t len : {std::int64_t(32767), std::int64_t(32768)}) {
    ASSERT_TRUE(SetupTriangle({FixedPoint{0, 0}, FixedPoint{0, len}, FixedPoint{256, 0}},
                              SampleWindow{}, s, back));
    SmallEdges small;
    EXPECT_EQ(MakeSmallEdges(s, 0, 0, 256, 256, 0, small), len <= 32767) << len;
  }
  // A box wider than 32 pixels, and a corner far from the triangle (|E| beyond 2^30).
  ASSERT_TRUE(SetupTriangle({FixedPoint{0, 0}, FixedPoint{0, 512}, FixedPoint{512, 0}},
                            SampleWindow{}, s, back));
  SmallEdges small;
  EXPECT_TRUE(MakeSmallEdges(s, 0, 0, 8192, 8192, 0, small));
  EXPECT_FALSE(MakeSmallEdges(s, 0, 0, 8193, 256, 0, small));
  EXPECT_FALSE(MakeSmallEdges(s, std::int64_t(1) << 22, 0, 256, 256, 0, small));
}

}  // namespace
}  // namespace lensmap::render
