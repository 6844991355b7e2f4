// Tests of surface textures: the pyramid against independent area means, bilinear lookups
// against the texels and linear functions, wrap modes, level selection, anisotropic probes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "scene/texture.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

std::shared_ptr<const Texture> MakeOrDie(int w, int h, int c, const std::vector<float>& px,
                                         int alpha = -1) {
  auto t = Texture::Make(w, h, c, px, alpha);
  EXPECT_TRUE(t.ok()) << (t ? "" : t.error().message);
  return t ? *t : nullptr;
}

// A grey texture from f(i, j) (texel column i, row j from the top).
template <class F>
std::shared_ptr<const Texture> Grey(int w, int h, F f) {
  std::vector<float> px(std::size_t(w) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) px[std::size_t(j) * w + i] = float(f(i, j));
  return MakeOrDie(w, h, 1, px);
}

// The texture coordinates of texel (i, j)'s centre in a level of w x h.
glm::dvec2 Centre(double i, double j, int w, int h) {
  return {(i + 0.5) / w, 1.0 - (j + 0.5) / h};
}

TEST(Texture, RejectsBadInput) {
  EXPECT_FALSE(Texture::Make(0, 4, 3, std::vector<float>(0)).ok());
  EXPECT_FALSE(
      Texture::Make(Texture::kMaxSide + 1, 1, 1, std::vector<float>(Texture::kMaxSide + 1)).ok());
  EXPECT_FALSE(Texture::Make(2, 2, 3, std::vector<float>(11)).ok());  // too few
  std::vector<float> px(12, 0.5f);
  px[7] = std::nanf("");
  auto t = Texture::Make(2, 2, 3, px);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().message, "texture: texel (0, 1) is not finite");
  EXPECT_FALSE(Texture::Make(1, 1, 1, {1.0f}, 0).ok());  // alpha only
}

TEST(Texture, ChannelsAreChosenAroundAlpha) {
  // Grey, grey + alpha, RGBA and ARGB: the colour is the same every time.
  auto g = MakeOrDie(1, 1, 1, {0.25f});
  EXPECT_EQ(g->Texel(0, 0, 0), glm::vec3(0.25f));
  auto ga = MakeOrDie(1, 1, 2, {0.25f, 0.9f}, 1);
  EXPECT_EQ(ga->Texel(0, 0, 0), glm::vec3(0.25f));
  auto rgba = MakeOrDie(1, 1, 4, {0.1f, 0.2f, 0.3f, 0.9f}, 3);
  EXPECT_EQ(rgba->Texel(0, 0, 0), glm::vec3(0.1f, 0.2f, 0.3f));
  auto argb = MakeOrDie(1, 1, 4, {0.9f, 0.1f, 0.2f, 0.3f}, 0);
  EXPECT_EQ(argb->Texel(0, 0, 0), glm::vec3(0.1f, 0.2f, 0.3f));
}

TEST(Texture, PyramidLevelsAreAreaMeans) {
  // Odd sizes at every level: 37 x 23 -> 18 x 11 -> 9 x 5 -> 4 x 2 -> 2 x 1 -> 1 x 1.
  std::uint64_t s = 7;
  auto rnd = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) * 0x1.0p-53;
  };
  const int w = 37, h = 23;
  std::vector<double> ref(w * h);
  for (double& v : ref) v = rnd() * 4;  // HDR values
  auto t = Grey(w, h, [&](int i, int j) { return ref[j * w + i]; });
  ASSERT_EQ(t->levels(), 6);
  const int sizes[6][2] = {{37, 23}, {18, 11}, {9, 5}, {4, 2}, {2, 1}, {1, 1}};
  double mean0 = 0;
  for (double v : ref) mean0 += v;
  mean0 /= ref.size();
  for (int l = 0; l < t->levels(); ++l) {
    ASSERT_EQ(t->width(l), sizes[l][0]);
    ASSERT_EQ(t->height(l), sizes[l][1]);
    // Independently: every texel of level l is the mean of level 0 over its rectangle
    // [i W/w, (i+1) W/w) x [j H/h, (j+1) H/h) (the reductions compose to area means),
    // integrated here in one step with fractional coverage.
    const double sx = double(w) / t->width(l), sy = double(h) / t->height(l);
    double mean = 0;
    for (int j = 0; j < t->height(l); ++j)
      for (int i = 0; i < t->width(l); ++i) {
        const double v = t->Texel(l, i, j).r;
        mean += v;
        if (l != 1) continue;  // one step: the rectangle rule is exact for a single reduction
        double acc = 0;
        for (int y = int(j * sy); y < std::min(h, int(std::ceil((j + 1) * sy))); ++y)
          for (int x = int(i * sx); x < std::min(w, int(std::ceil((i + 1) * sx))); ++x) {
            const double ox = std::min(x + 1.0, (i + 1) * sx) - std::max(double(x), i * sx);
            const double oy = std::min(y + 1.0, (j + 1) * sy) - std::max(double(y), j * sy);
            acc += std::max(ox, 0.0) * std::max(oy, 0.0) * ref[y * w + x];
          }
        EXPECT_NEAR(v, acc / (sx * sy), 1e-6) << "texel " << i << "," << j;
      }
    mean /= t->width(l) * t->height(l);
    EXPECT_NEAR(mean, mean0, 1e-5 * mean0) << "level " << l;
  }
}

TEST(Texture, BilinearHitsTexelCentresAndReproducesLinearFunctions) {
  const int w = 16, h = 8;
  auto lin = [](double i, double j) { return 0.25 + 0.125 * i - 0.0625 * j; };
  auto t = Grey(w, h, [&](int i, int j) { return lin(i, j); });
  TextureSampler s;
  s.wrap_u = s.wrap_v = TextureWrap::clamp;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) EXPECT_EQ(t->Bilinear(0, Centre(i, j, w, h), s), t->Texel(0, i, j));
  // Between interior centres: the linear function itself.
  for (double i = 0; i <= w - 1; i += 0.37)
    for (double j = 0; j <= h - 1; j += 0.29)
      EXPECT_NEAR(t->Bilinear(0, Centre(i, j, w, h), s).r, lin(i, j), 2e-6);
}

TEST(Texture, WrapModes) {
  const int w = 8;
  auto t = Grey(w, 1, [](int i, int) { return double(i); });
  TextureSampler s;
  const double v = 0.5;
  // Repeat: the left border lies halfway between the last and the first texel.
  s.wrap_u = TextureWrap::repeat;
  EXPECT_FLOAT_EQ(t->Bilinear(0, {0.0, v}, s).r, 3.5f);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {1.0, v}, s).r, 3.5f);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {0.3 + 5, v}, s).r, t->Bilinear(0, {0.3, v}, s).r);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {0.3 - 3, v}, s).r, t->Bilinear(0, {0.3, v}, s).r);
  // Far away: no overflow, the same texels.
  EXPECT_NEAR(t->Bilinear(0, {1e9 + 0.3, v}, s).r, t->Bilinear(0, {0.3, v}, s).r, 1e-4);
  // Clamp: the edge texels.
  s.wrap_u = TextureWrap::clamp;
  EXPECT_EQ(t->Bilinear(0, {0.0, v}, s).r, 0.0f);
  EXPECT_EQ(t->Bilinear(0, {-7.0, v}, s).r, 0.0f);
  EXPECT_EQ(t->Bilinear(0, {1.0, v}, s).r, 7.0f);
  EXPECT_EQ(t->Bilinear(0, {1e30, v}, s).r, 7.0f);
  // Mirror: reflected at every border, continuous across it.
  s.wrap_u = TextureWrap::mirror;
  EXPECT_EQ(t->Bilinear(0, {0.0, v}, s).r, 0.0f);
  EXPECT_EQ(t->Bilinear(0, {1.0, v}, s).r, 7.0f);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {-0.3, v}, s).r, t->Bilinear(0, {0.3, v}, s).r);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {1.3, v}, s).r, t->Bilinear(0, {0.7, v}, s).r);
  EXPECT_FLOAT_EQ(t->Bilinear(0, {2.3, v}, s).r, t->Bilinear(0, {0.3, v}, s).r);
  // Non-finite coordinates give a texel, not a NaN.
  EXPECT_TRUE(std::isfinite(t->Bilinear(0, {std::nan(""), v}, s).r));
  EXPECT_TRUE(std::isfinite(t->Sample({INFINITY, v}, {INFINITY, 0}, {0, NAN}, {}).r));
}

TEST(Texture, NearestAndTransform) {
  const int w = 4, h = 4;
  auto t = Grey(w, h, [](int i, int j) { return 10.0 * j + i; });
  TextureSampler s;
  s.filter = TextureFilter::nearest;
  // Texel (1, 0) spans u in [0.25, 0.5), v in (0.75, 1].
  EXPECT_EQ(t->Sample({0.26, 0.99}, {}, {}, s).r, 1.0f);
  EXPECT_EQ(t->Sample({0.49, 0.76}, {}, {}, s).r, 1.0f);
  EXPECT_EQ(t->Sample({0.01, 0.01}, {}, {}, s).r, 30.0f);
  // scale and offset: uv' = uv * scale + offset.
  s.filter = TextureFilter::bilinear;
  TextureSampler plain = s;
  s.scale = {2, 3};
  s.offset = {0.1, -0.2};
  for (double u = 0; u < 1; u += 0.13)
    EXPECT_EQ(t->Sample({u, 0.4}, {}, {}, s), t->Sample({2 * u + 0.1, 1.0}, {}, {}, plain));
}

TEST(Texture, TrilinearPicksTheLevelOfTheFootprint) {
  // A one-texel checkerboard: any footprint over many texels must give its mean.
  const int n = 256;
  auto t = Grey(n, n, [](int i, int j) { return (i + j) % 2 ? 1.0 : 0.0; });
  TextureSampler s;
  s.filter = TextureFilter::trilinear;
  // No footprint: level 0, bit for bit the bilinear lookup.
  const glm::dvec2 uv = Centre(17.3, 40.6, n, n);
  EXPECT_EQ(t->Sample(uv, {0, 0}, {0, 0}, s), t->Bilinear(0, uv, s));
  // Footprints of exactly 2^k texels: level k.
  for (int k = 0; k <= 8; ++k) {
    const double f = std::ldexp(1.0, k) / n;
    EXPECT_EQ(t->Sample(uv, {f, 0}, {0, f}, s), t->Bilinear(k, uv, s)) << k;
  }
  // Past 4 texels the checkerboard is gone: within 1e-6 of the mean at any position.
  for (double u = 0.01; u < 1; u += 0.097) {
    const glm::vec3 c = t->Sample({u, 1 - u}, {8.0 / n, 0}, {0, 8.0 / n}, s);
    EXPECT_NEAR(c.r, 0.5, 1e-6);
  }
  // Between levels: the blend of the two.
  const double f = std::ldexp(1.0, 2) * std::sqrt(2.0) / n;  // lod 2.5
  const glm::vec3 mid = t->Sample(uv, {f, 0}, {0, f}, s);
  const glm::vec3 want = 0.5f * (t->Bilinear(2, uv, s) + t->Bilinear(3, uv, s));
  EXPECT_NEAR(mid.r, want.r, 1e-6);
}

TEST(Texture, AnisotropicKeepsTheShortAxisSharp) {
  // Stripes across x (period 8 texels), constant along y. A footprint 1 texel wide in x and
  // 16 long in y: trilinear blurs to the 16-texel level and loses the stripes; the
  // anisotropic probes stay at level 0 and keep them.
  const int n = 256;
  auto t = Grey(n, n, [](int i, int) { return 0.5 + 0.5 * std::sin(2 * M_PI * (i + 0.5) / 8); });
  TextureSampler aniso;  // the default
  ASSERT_EQ(aniso.filter, TextureFilter::anisotropic);
  TextureSampler tri = aniso;
  tri.filter = TextureFilter::trilinear;
  const glm::dvec2 dx(1.0 / n, 0), dy(0, 16.0 / n);
  double worst_aniso = 0, worst_tri = 0;
  for (int i = 0; i < 16; ++i) {
    const glm::dvec2 uv = Centre(100 + i, 128, n, n);
    const double sharp = t->Bilinear(0, uv, aniso).r;
    worst_aniso = std::max(worst_aniso, std::abs(double(t->Sample(uv, dx, dy, aniso).r) - sharp));
    worst_tri = std::max(worst_tri, std::abs(double(t->Sample(uv, dx, dy, tri).r) - sharp));
  }
  EXPECT_LT(worst_aniso, 1e-5);
  EXPECT_GT(worst_tri, 0.3);
  // No footprint: level 0, one bilinear lookup, bit for bit.
  const glm::dvec2 at = Centre(40.3, 9.7, n, n);
  EXPECT_EQ(t->Sample(at, {0, 0}, {0, 0}, aniso), t->Bilinear(0, at, aniso));
  EXPECT_EQ(t->Sample(at, {NAN, 0}, {0, 0}, aniso), t->Bilinear(0, at, aniso));
  // Round footprints: anisotropic is trilinear.
  const glm::dvec2 uv = Centre(33.2, 71.9, n, n);
  EXPECT_EQ(t->Sample(uv, {3.0 / n, 0}, {0, 3.0 / n}, aniso),
            t->Sample(uv, {3.0 / n, 0}, {0, 3.0 / n}, tri));
}

TEST(Texture, ParsesNames) {
  EXPECT_EQ(*ParseTextureWrap("mirror"), TextureWrap::mirror);
  EXPECT_EQ(*ParseTextureFilter("trilinear"), TextureFilter::trilinear);
  auto bad = ParseTextureWrap("tile");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "unknown wrap mode \"tile\" (expected repeat, clamp or mirror)");
  EXPECT_FALSE(ParseTextureFilter("ewa").ok());
}

}  // namespace
}  // namespace lensmap::render
