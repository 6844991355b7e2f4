// Tests for lib/envmap: face tables, lat-long conventions, seamless lookups, the 48 exact cube
// symmetries, filtered resampling. Independent references: the tables of cubemaps.md written out
// here, the other tools' own formulas (cmft, OIIO, Blender), analytic smooth maps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "core/fastmath.h"

#include <tbb/global_control.h>

#include "envmap/envmap.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "envmap/transform.h"

namespace lensmap::envmap {
namespace {

constexpr double kPi = std::numbers::pi;

// ---- Helpers ------------------------------------------------------------------------------------

// A smooth, band-limited function on the sphere, one value per channel, in about [0.2, 1.9].
double Smooth(const glm::dvec3& dir, int c) {
  const glm::dvec3 d = glm::normalize(dir);
  return 1.0 + 0.5 * std::sin(1.7 * d.x + 0.9 * c + 0.3) * std::cos(1.1 * d.y - 0.5 * c) +
         0.1 * (c + 1) * d.z + 0.2 * d.x * d.y;
}

CubeMap SmoothCube(int n, int channels) {
  CubeMap m = MakeCubeMap(n, channels);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = CubeTexelToDirection(f, i, j, n);
        for (int c = 0; c < channels; ++c) m.texel(f, i, j)[c] = static_cast<float>(Smooth(d, c));
      }
    }
  }
  return m;
}

LatLongMap SmoothLatLong(int w, int h, int channels, LatLongConvention conv) {
  LatLongMap m = MakeLatLongMap(w, h, channels);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const glm::dvec3 d = LatLongToDirection((c + 0.5) / w, (r + 0.5) / h, conv);
      for (int k = 0; k < channels; ++k) m.texel(c, r)[k] = static_cast<float>(Smooth(d, k));
    }
  }
  return m;
}

// Every texel holds (face, col, row): where a texel ends up identifies where it came from.
CubeMap LabelledCube(int n) {
  CubeMap m = MakeCubeMap(n, 3);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        float* t = m.texel(f, i, j);
        t[0] = static_cast<float>(f);
        t[1] = static_cast<float>(i);
        t[2] = static_cast<float>(j);
      }
    }
  }
  return m;
}

CubeMap RandomCube(int n, int channels, unsigned seed, float lo = -10.0f, float hi = 10000.0f) {
  CubeMap m = MakeCubeMap(n, channels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  for (auto& f : m.faces) {
    for (float& v : f) v = u(rng);
  }
  return m;
}

bool SameBytes(const CubeMap& a, const CubeMap& b) {
  if (a.size != b.size || a.channels != b.channels) return false;
  for (int f = 0; f < 6; ++f) {
    if (a.faces[f].size() != b.faces[f].size()) return false;
    if (std::memcmp(a.faces[f].data(), b.faces[f].data(), a.faces[f].size() * sizeof(float))) {
      return false;
    }
  }
  return true;
}

double MaxAbsDiff(const CubeMap& a, const CubeMap& b) {
  double m = 0.0;
  for (int f = 0; f < 6; ++f) {
    for (std::size_t k = 0; k < a.faces[f].size(); ++k) {
      m = std::max(m, std::abs(double(a.faces[f][k]) - b.faces[f][k]));
    }
  }
  return m;
}

// PSNR in dB with the peak taken as the reference's maximum value.
double Psnr(const std::vector<float>& ref, const std::vector<float>& test) {
  double se = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    se += (double(ref[k]) - test[k]) * (double(ref[k]) - test[k]);
    peak = std::max(peak, std::abs(double(ref[k])));
  }
  const double mse = se / ref.size();
  return 10.0 * std::log10(peak * peak / mse);
}

std::vector<float> AllTexels(const CubeMap& m) {
  std::vector<float> v;
  for (const auto& f : m.faces) v.insert(v.end(), f.begin(), f.end());
  return v;
}

glm::dvec3 RandomDirection(std::mt19937& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    glm::dvec3 d(g(rng), g(rng), g(rng));
    if (glm::length(d) > 1e-3) return glm::normalize(d);
  }
}

glm::dmat3 Value(const Expected<glm::dmat3>& m) {
  EXPECT_TRUE(m.ok());
  return m.ok() ? m.value() : glm::dmat3(1.0);
}

// The face table of cubemaps.md, written out independently of the library.
struct DocFace {
  int face;
  double sc, tc, ma;
};
DocFace DocForward(const glm::dvec3& r) {
  const double ax = std::abs(r.x), ay = std::abs(r.y), az = std::abs(r.z);
  if (ax >= ay && ax >= az)
    return r.x > 0 ? DocFace{0, -r.z, -r.y, r.x} : DocFace{1, r.z, -r.y, r.x};
  if (ay >= az) return r.y > 0 ? DocFace{2, r.x, r.z, r.y} : DocFace{3, r.x, -r.z, r.y};
  return r.z > 0 ? DocFace{4, r.x, -r.y, r.z} : DocFace{5, -r.x, -r.y, r.z};
}
glm::dvec3 DocInverse(int face, double a, double b) {
  switch (face) {
    case 0:
      return {1, -b, -a};
    case 1:
      return {-1, -b, a};
    case 2:
      return {a, 1, b};
    case 3:
      return {a, -1, -b};
    case 4:
      return {a, -b, 1};
    default:
      return {-a, -b, -1};
  }
}

// ---- Face tables -------------------------------------------------------------------------------

TEST(EnvmapMapping, FaceTablesMatchTheDocument) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int f = 0; f < 6; ++f) {
    for (int k = 0; k < 200; ++k) {
      const double s = u01(rng), t = u01(rng);
      const glm::dvec3 want = DocInverse(f, 2 * s - 1, 2 * t - 1);
      const glm::dvec3 got = CubeTexelToDirection(f, s, t);
      EXPECT_NEAR(glm::length(got - want), 0.0, 1e-15) << "face " << f;
    }
  }
  for (int k = 0; k < 5000; ++k) {
    const glm::dvec3 r = RandomDirection(rng) * (0.1 + 10 * u01(rng));
    const DocFace d = DocForward(r);
    const CubeCoord c = DirectionToCubeTexel(r);
    ASSERT_EQ(c.face, d.face);
    EXPECT_NEAR(c.s, (d.sc / std::abs(d.ma) + 1) / 2, 1e-14);
    EXPECT_NEAR(c.t, (d.tc / std::abs(d.ma) + 1) / 2, 1e-14);
  }
  // The axes hit the face centres; row 0 of +X looks up (+Y), column 0 of +Z looks at -X.
  const glm::dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int f = 0; f < 6; ++f) {
    const CubeCoord c = DirectionToCubeTexel(axes[f]);
    EXPECT_EQ(c.face, f);
    EXPECT_DOUBLE_EQ(c.s, 0.5);
    EXPECT_DOUBLE_EQ(c.t, 0.5);
  }
  EXPECT_GT(CubeTexelToDirection(0, 0.5, 0.0).y, 0.0);
  EXPECT_LT(CubeTexelToDirection(4, 0.0, 0.5).x, 0.0);
}

TEST(EnvmapMapping, FaceFramesAreOrthonormalAndRightHandedPerTable) {
  for (int f = 0; f < 6; ++f) {
    const FaceFrame& fr = FaceFrames()[f];
    const glm::dvec3 n(fr.normal[0], fr.normal[1], fr.normal[2]);
    const glm::dvec3 u(fr.u_axis[0], fr.u_axis[1], fr.u_axis[2]);
    const glm::dvec3 v(fr.v_axis[0], fr.v_axis[1], fr.v_axis[2]);
    EXPECT_EQ(glm::dot(n, u), 0.0);
    EXPECT_EQ(glm::dot(n, v), 0.0);
    EXPECT_EQ(glm::dot(u, v), 0.0);
    // GL faces as seen from inside the cube: u x v = -normal for every face.
    EXPECT_EQ(glm::cross(u, v), -n) << "face " << f;
  }
}

TEST(EnvmapMapping, CubeRoundTrips) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const glm::dvec3 d = RandomDirection(rng);
    const CubeCoord c = DirectionToCubeTexel(d);
    const glm::dvec3 back = glm::normalize(CubeTexelToDirection(c.face, c.s, c.t));
    EXPECT_NEAR(glm::length(back - d), 0.0, 1e-14);
  }
  for (int f = 0; f < 6; ++f) {
    for (int k = 0; k < 500; ++k) {
      const double s = 0.001 + 0.998 * u01(rng), t = 0.001 + 0.998 * u01(rng);
      const CubeCoord c = DirectionToCubeTexel(CubeTexelToDirection(f, s, t) * 3.0);
      EXPECT_EQ(c.face, f);
      EXPECT_NEAR(c.s, s, 1e-14);
      EXPECT_NEAR(c.t, t, 1e-14);
    }
  }
  // Integer texel centres, every texel of a 7 x 7 and a 64 x 64 cube.
  for (int n : {7, 64}) {
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const glm::dvec3 d = CubeTexelToDirection(f, i, j, n);
          EXPECT_NEAR(glm::length(d - CubeTexelToDirection(f, (i + 0.5) / n, (j + 0.5) / n)), 0.0,
                      1e-15);
          int g, col, row;
          DirectionToCubeTexel(glm::normalize(d), n, &g, &col, &row);
          ASSERT_EQ(g, f);
          ASSERT_EQ(col, i);
          ASSERT_EQ(row, j);
        }
      }
    }
  }
}

TEST(EnvmapMapping, SolidAnglesSumToTheSphere) {
  double total = 0.0;
  const int n = 32;
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        total += CubeSolidAngle(double(i) / n, double(j) / n, double(i + 1) / n, double(j + 1) / n);
      }
    }
  }
  EXPECT_NEAR(total, 4 * kPi, 1e-12);
  EXPECT_NEAR(CubeSolidAngle(0, 0, 1, 1), 4 * kPi / 6, 1e-15);
  // A corner texel subtends less than a centre texel: (1 + 1 + 1)^(3/2) ~ 5.2 times.
  const double centre = CubeSolidAngle(0.5, 0.5, 0.5 + 1.0 / 256, 0.5 + 1.0 / 256);
  const double corner = CubeSolidAngle(1 - 1.0 / 256, 1 - 1.0 / 256, 1, 1);
  EXPECT_NEAR(centre / corner, std::pow(3.0, 1.5), 0.05);
}

// ---- Lat-long conventions ----------------------------------------------------------------------

void ExpectDir(LatLongConvention conv, double u, double v, glm::dvec3 want) {
  const glm::dvec3 got = LatLongToDirection(u, v, conv);
  EXPECT_NEAR(glm::length(got - want), 0.0, 1e-12)
      << ToString(conv) << " u=" << u << " v=" << v << " got (" << got.x << ", " << got.y << ", "
      << got.z << ")";
  const glm::dvec2 uv = DirectionToLatLong(want, conv);
  if (std::abs(v - 0.5) < 0.49) {  // longitude is meaningless at the poles
    EXPECT_NEAR(std::remainder(uv.x - u, 1.0), 0.0, 1e-12) << ToString(conv) << " u=" << u;
  }
  EXPECT_NEAR(uv.y, v, 1e-12) << ToString(conv) << " v=" << v;
}

TEST(EnvmapLatLong, ConventionsPinnedOnKnownDirections) {
  using C = LatLongConvention;
  // OpenEXR: centre +Z, +X at a quarter width, +Y up.
  ExpectDir(C::exr, 0.5, 0.5, {0, 0, 1});
  ExpectDir(C::exr, 0.25, 0.5, {1, 0, 0});
  ExpectDir(C::exr, 0.75, 0.5, {-1, 0, 0});
  ExpectDir(C::exr, 0.0, 0.5, {0, 0, -1});
  ExpectDir(C::exr, 0.3, 0.0, {0, 1, 0});
  ExpectDir(C::exr, 0.3, 1.0, {0, -1, 0});
  // cmft / py360convert / Filament: +X at three quarters.
  ExpectDir(C::cmft, 0.5, 0.5, {0, 0, 1});
  ExpectDir(C::cmft, 0.75, 0.5, {1, 0, 0});
  ExpectDir(C::cmft, 0.25, 0.5, {-1, 0, 0});
  ExpectDir(C::cmft, 0.1, 0.0, {0, 1, 0});
  // OIIO default / RenderMan: centre +X, +Y at three quarters, +Z up.
  ExpectDir(C::oiio_zup, 0.5, 0.5, {1, 0, 0});
  ExpectDir(C::oiio_zup, 0.75, 0.5, {0, 1, 0});
  ExpectDir(C::oiio_zup, 0.25, 0.5, {0, -1, 0});
  ExpectDir(C::oiio_zup, 0.6, 0.0, {0, 0, 1});
  // Blender: centre +X, +Y at a quarter, +Z up.
  ExpectDir(C::blender, 0.5, 0.5, {1, 0, 0});
  ExpectDir(C::blender, 0.25, 0.5, {0, 1, 0});
  ExpectDir(C::blender, 0.75, 0.5, {0, -1, 0});
  ExpectDir(C::blender, 0.6, 1.0, {0, 0, -1});
  // 45 degrees up at the centre of the EXR map.
  ExpectDir(C::exr, 0.5, 0.25, glm::normalize(glm::dvec3(0, 1, 1)));
}

TEST(EnvmapLatLong, ConventionsMatchTheToolsOwnFormulas) {
  std::mt19937 rng(3);
  for (int k = 0; k < 2000; ++k) {
    const glm::dvec3 d = RandomDirection(rng);
    // OpenEXR / OIIO (y up): s = atan2(-x, z)/(2 pi) + 0.5, t = 0.5 - atan2(y, hypot(z, x))/pi.
    glm::dvec2 uv = DirectionToLatLong(d, LatLongConvention::exr);
    EXPECT_NEAR(std::remainder(uv.x - (std::atan2(-d.x, d.z) / (2 * kPi) + 0.5), 1.0), 0, 1e-12);
    EXPECT_NEAR(uv.y, 0.5 - std::atan2(d.y, std::hypot(d.z, d.x)) / kPi, 1e-12);
    // cmft latLongFromVec: u = (pi + atan2(x, z))/(2 pi), v = acos(y)/pi.
    uv = DirectionToLatLong(d, LatLongConvention::cmft);
    EXPECT_NEAR(std::remainder(uv.x - (kPi + std::atan2(d.x, d.z)) / (2 * kPi), 1.0), 0, 1e-12);
    EXPECT_NEAR(uv.y, std::acos(d.y) / kPi, 1e-9);
    // OIIO z-up: s = atan2(y, x)/(2 pi) + 0.5, t = 0.5 - atan2(z, hypot(x, y))/pi.
    uv = DirectionToLatLong(d, LatLongConvention::oiio_zup);
    EXPECT_NEAR(std::remainder(uv.x - (std::atan2(d.y, d.x) / (2 * kPi) + 0.5), 1.0), 0, 1e-12);
    EXPECT_NEAR(uv.y, 0.5 - std::atan2(d.z, std::hypot(d.x, d.y)) / kPi, 1e-12);
    // Cycles direction_to_equirectangular: u = 0.5 - atan2(y, x)/(2 pi), v_up = 1 - acos(z)/pi,
    // with v_up measured from the bottom row.
    uv = DirectionToLatLong(d, LatLongConvention::blender);
    EXPECT_NEAR(std::remainder(uv.x - (0.5 - std::atan2(d.y, d.x) / (2 * kPi)), 1.0), 0, 1e-12);
    EXPECT_NEAR(1.0 - uv.y, 1.0 - std::acos(d.z) / kPi, 1e-9);
  }
}

TEST(EnvmapLatLong, RoundTripsAndRanges) {
  std::mt19937 rng(4);
  for (LatLongConvention conv : {LatLongConvention::exr, LatLongConvention::cmft,
                                 LatLongConvention::oiio_zup, LatLongConvention::blender}) {
    for (int k = 0; k < 2000; ++k) {
      const glm::dvec3 d = RandomDirection(rng);
      const glm::dvec2 uv = DirectionToLatLong(d * 2.5, conv);
      ASSERT_GE(uv.x, 0.0);
      ASSERT_LT(uv.x, 1.0);
      ASSERT_GE(uv.y, 0.0);
      ASSERT_LE(uv.y, 1.0);
      EXPECT_NEAR(glm::length(LatLongToDirection(uv.x, uv.y, conv) - d), 0.0, 1e-14);
    }
  }
}

TEST(EnvmapLatLong, ParsesNames) {
  using C = LatLongConvention;
  const std::pair<const char*, C> names[] = {
      {"exr", C::exr},           {"OpenEXR", C::exr},       {"oiio-yup", C::exr},
      {"cmft", C::cmft},         {"py360convert", C::cmft}, {"filament", C::cmft},
      {"oiio-zup", C::oiio_zup}, {"oiio_zup", C::oiio_zup}, {"RenderMan", C::oiio_zup},
      {"blender", C::blender}};
  for (const auto& [name, want] : names) {
    const auto got = ParseLatLongConvention(name);
    ASSERT_TRUE(got.ok()) << name;
    EXPECT_EQ(*got, want) << name;
  }
  for (C c : {C::exr, C::cmft, C::oiio_zup, C::blender}) {
    EXPECT_EQ(*ParseLatLongConvention(ToString(c)), c);
  }
  const auto bad = ParseLatLongConvention("mercator");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("mercator"), std::string::npos);
  EXPECT_FALSE(ParseLatLongConvention("").ok());
}

// ---- Filters and lookups ------------------------------------------------------------------------

TEST(EnvmapSample, FilterNamesAndKernels) {
  EXPECT_EQ(*ParseFilter("bilinear"), Filter::bilinear);
  EXPECT_EQ(*ParseFilter("bicubic"), Filter::catmull_rom);
  EXPECT_EQ(*ParseFilter("Catmull-Rom"), Filter::catmull_rom);
  EXPECT_EQ(*ParseFilter("b-spline"), Filter::bspline);
  EXPECT_EQ(*ParseFilter("lanczos3"), Filter::lanczos3);
  EXPECT_FALSE(ParseFilter("gaussian").ok());
  for (Filter f : {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
    EXPECT_EQ(*ParseFilter(ToString(f)), f);
    // Partition of unity (Lanczos after its normalisation, so only roughly before).
    for (double frac : {0.0, 0.1, 0.37, 0.5, 0.81}) {
      double sum = 0.0;
      for (int k = -4; k <= 4; ++k) sum += FilterWeight(f, frac - k);
      EXPECT_NEAR(sum, 1.0, f == Filter::lanczos3 ? 0.02 : 1e-12) << ToString(f) << " " << frac;
    }
  }
  EXPECT_DOUBLE_EQ(FilterWeight(Filter::catmull_rom, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(FilterWeight(Filter::catmull_rom, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(FilterWeight(Filter::lanczos3, 0.0), 1.0);
  EXPECT_NEAR(FilterWeight(Filter::lanczos3, 2.0), 0.0, 1e-15);
  EXPECT_LT(FilterWeight(Filter::lanczos3, 1.5), 0.0);
  EXPECT_LT(FilterWeight(Filter::catmull_rom, 1.5), 0.0);
  EXPECT_NEAR(FilterWeight(Filter::bspline, 0.0), 2.0 / 3.0, 1e-15);
}

// The library's lookups against a separable reference computed here from FilterWeight on the
// interior of a face (no edge involved).
TEST(EnvmapSample, InteriorLookupsMatchTheKernelDefinition) {
  const int n = 24;
  const CubeMap m = RandomCube(n, 2, 5, 0.0f, 1.0f);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0.3, 0.7);
  for (Filter filter : {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
    for (int k = 0; k < 200; ++k) {
      const int f = k % 6;
      const double s = u(rng), t = u(rng);
      const double x = s * n - 0.5, y = t * n - 0.5;
      double ref[2] = {0, 0}, wsum = 0;
      double wx[8], wy[8];  // taps floor - 3 .. floor + 4 cover every kernel's support
      double sx = 0, sy = 0;
      for (int d = 0; d < 8; ++d) {
        wx[d] = FilterWeight(filter, x - (std::floor(x) - 3 + d));
        wy[d] = FilterWeight(filter, y - (std::floor(y) - 3 + d));
        sx += wx[d];
        sy += wy[d];
      }
      for (int b = 0; b < 8; ++b) {
        for (int a = 0; a < 8; ++a) {
          const float* p = m.texel(f, int(std::floor(x)) - 3 + a, int(std::floor(y)) - 3 + b);
          const double w = wx[a] / sx * wy[b] / sy;
          ref[0] += w * p[0];
          ref[1] += w * p[1];
          wsum += w;
        }
      }
      float out[2];
      Sample(m, CubeTexelToDirection(f, s, t), filter, out);
      EXPECT_NEAR(out[0], ref[0], 1e-6) << ToString(filter);
      EXPECT_NEAR(out[1], ref[1], 1e-6) << ToString(filter);
    }
  }
}

TEST(EnvmapSample, TexelCentresReturnTheTexel) {
  const int n = 9;
  const CubeMap m = RandomCube(n, 3, 7, 0.0f, 1.0f);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = glm::normalize(CubeTexelToDirection(f, i, j, n));
        float a[3], b[3], c[3];
        SampleBilinear(m, glm::vec3(d), a);
        SampleBilinear(m, d, b);
        Sample(m, d, Filter::lanczos3, c);
        for (int k = 0; k < 3; ++k) {
          const float want = m.texel(f, i, j)[k];
          EXPECT_NEAR(a[k], want, 1e-5f) << f << " " << i << " " << j;  // float direction
          EXPECT_NEAR(b[k], want, 1e-6f) << f << " " << i << " " << j;
          EXPECT_NEAR(c[k], want, 1e-6f) << f << " " << i << " " << j;
        }
      }
    }
  }
  const LatLongMap ll = SmoothLatLong(20, 10, 2, LatLongConvention::cmft);
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 20; ++c) {
      float o[2];
      SampleBilinear(ll,
                     LatLongToDirection((c + 0.5) / 20, (r + 0.5) / 10, LatLongConvention::cmft), o,
                     LatLongConvention::cmft);
      EXPECT_NEAR(o[0], ll.texel(c, r)[0], 1e-6);
      EXPECT_NEAR(o[1], ll.texel(c, r)[1], 1e-6);
    }
  }
}

TEST(EnvmapSample, ConstantMapsStayConstantEverywhere) {
  // Also tiny cubes, where a Lanczos footprint folds over more than one face.
  std::mt19937 rng(8);
  for (int n : {1, 2, 3, 16}) {
    CubeMap m = MakeCubeMap(n, 5);
    for (auto& f : m.faces) std::fill(f.begin(), f.end(), 5000.0f);
    for (Filter filter :
         {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
      for (int k = 0; k < 300; ++k) {
        glm::dvec3 d = RandomDirection(rng);
        if (k < 8) d = glm::dvec3(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);  // corners
        float out[5];
        Sample(m, d, filter, out);
        for (float v : out) ASSERT_NEAR(v, 5000.0f, 5000.0f * 1e-5f) << n << ToString(filter);
      }
    }
  }
}

// FetchFolded one texel beyond an edge is the texel whose cell holds that texel's direction;
// further beyond, it walks away from the edge on the adjacent face, one texel per step.
TEST(EnvmapSample, DegenerateDirectionsAreHarmless) {
  const CubeMap m = SmoothCube(8, 2);
  const LatLongMap ll = SmoothLatLong(16, 8, 2, LatLongConvention::exr);
  const float inf = INFINITY, nan = NAN;
  for (const glm::vec3 d : {glm::vec3(0), glm::vec3(inf, 0, 0), glm::vec3(nan, 1, 0),
                            glm::vec3(-inf, inf, 2), glm::vec3(1e-38f, 0, 0)}) {
    float out[2];
    SampleBilinear(m, d, out);
    EXPECT_TRUE(std::isfinite(out[0]) && std::isfinite(out[1]));
    Sample(m, glm::dvec3(d), Filter::lanczos3, out);
    EXPECT_TRUE(std::isfinite(out[0]) && std::isfinite(out[1]));
    SampleBilinear(ll, d, out);
    EXPECT_TRUE(std::isfinite(out[0]) && std::isfinite(out[1]));
  }
}

TEST(EnvmapSample, FoldingMatchesTheGeometry) {
  const int n = 8;
  const CubeMap lab = LabelledCube(n);
  for (int f = 0; f < 6; ++f) {
    const FaceFrame& fr = FaceFrames()[f];
    const glm::dvec3 away(-fr.normal[0], -fr.normal[1], -fr.normal[2]);
    for (int along = 0; along < n; ++along) {
      for (int side = 0; side < 4; ++side) {
        auto pos = [&](int k) {  // k = 1: the first texel beyond the edge
          switch (side) {
            case 0:
              return std::pair{-k, along};
            case 1:
              return std::pair{n - 1 + k, along};
            case 2:
              return std::pair{along, -k};
            default:
              return std::pair{along, n - 1 + k};
          }
        };
        const auto [c1, r1] = pos(1);
        const float* t1 = FetchFolded(lab, f, c1, r1);
        ASSERT_NE(t1, nullptr);
        int g, col, row;
        DirectionToCubeTexel(CubeTexelToDirection(f, c1, r1, n), n, &g, &col, &row);
        EXPECT_EQ(t1[0], g);
        EXPECT_EQ(t1[1], col);
        EXPECT_EQ(t1[2], row);
        const glm::dvec3 d1 = CubeTexelToDirection(int(t1[0]), int(t1[1]), int(t1[2]), n);
        for (int k = 2; k <= n; ++k) {
          const auto [ck, rk] = pos(k);
          const float* tk = FetchFolded(lab, f, ck, rk);
          ASSERT_NE(tk, nullptr);
          EXPECT_EQ(tk[0], t1[0]);
          const glm::dvec3 dk = CubeTexelToDirection(int(tk[0]), int(tk[1]), int(tk[2]), n);
          EXPECT_NEAR(glm::length(dk - (d1 + (k - 1) * (2.0 / n) * away)), 0.0, 1e-12);
        }
      }
    }
    // Beyond two edges at once there is no texel.
    EXPECT_EQ(FetchFolded(lab, f, -1, -1), nullptr);
    EXPECT_EQ(FetchFolded(lab, f, n, n + 2), nullptr);
  }
}

// Bilinear continuity: pairs of directions a tiny angle apart straddling each of the 12 edges
// (at several points along it, near the corners too) and around each of the 8 corners differ
// by no more than interior pairs do (3 x the interior's steepest slope, times the angle).
struct PairStats {
  double max_slope = 0.0;  // |difference| / angle
};

float Probe(const CubeMap& m, const glm::dvec3& d, int c) {
  float out[3];
  SampleBilinear(m, glm::vec3(glm::normalize(d)), out);
  return out[c];
}

// A naive lookup that clamps at each face's border (what the seam-aware one must beat).
float ProbeClamped(const CubeMap& m, const glm::dvec3& d, int c) {
  const CubeCoord cc = DirectionToCubeTexel(d);
  const double x = std::clamp(cc.s * m.size - 0.5, 0.0, m.size - 1.0);
  const double y = std::clamp(cc.t * m.size - 0.5, 0.0, m.size - 1.0);
  const int i = std::min(int(x), m.size - 2), j = std::min(int(y), m.size - 2);
  const double fx = x - i, fy = y - j;
  auto v = [&](int a, int b) { return double(m.texel(cc.face, a, b)[c]); };
  return float((1 - fy) * ((1 - fx) * v(i, j) + fx * v(i + 1, j)) +
               fy * ((1 - fx) * v(i, j + 1) + fx * v(i + 1, j + 1)));
}

template <class ProbeFn>
std::vector<std::pair<double, double>> SeamPairs(const CubeMap& m, double delta, ProbeFn probe) {
  // (|difference|, angle) for every straddling pair.
  std::vector<std::pair<double, double>> out;
  auto add = [&](const glm::dvec3& a, const glm::dvec3& b) {
    const double ang =
        std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
    for (int c = 0; c < m.channels; ++c) {
      out.push_back({std::abs(double(probe(m, a, c)) - probe(m, b, c)), ang});
    }
  };
  // 12 edges: two signed axes i, j and the third axis k along the edge.
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const int k = 3 - i - j;
      for (int si : {-1, 1}) {
        for (int sj : {-1, 1}) {
          for (double t : {-0.999, -0.9, -0.5, -0.1, 0.0, 0.3, 0.77, 0.97, 0.999}) {
            glm::dvec3 e(0.0), across(0.0);
            e[i] = si;
            e[j] = sj;
            e[k] = t;
            across[i] = si;
            across[j] = -sj;
            add(e + delta * across, e - delta * across);
          }
        }
      }
    }
  }
  // 8 corners: six directions around each, every pair.
  for (int b = 0; b < 8; ++b) {
    const glm::dvec3 c(b & 1 ? 1 : -1, b & 2 ? 1 : -1, b & 4 ? 1 : -1);
    const glm::dvec3 t1 = glm::normalize(glm::cross(c, glm::dvec3(1, 0, 0)));
    const glm::dvec3 t2 = glm::cross(glm::normalize(c), t1);
    std::vector<glm::dvec3> ring;
    for (int a = 0; a < 6; ++a) {
      const double phi = a * kPi / 3 + 0.1;
      ring.push_back(c + delta * (std::cos(phi) * t1 + std::sin(phi) * t2));
    }
    ring.push_back(c);
    for (std::size_t p = 0; p < ring.size(); ++p) {
      for (std::size_t q = p + 1; q < ring.size(); ++q) add(ring[p], ring[q]);
    }
  }
  return out;
}

TEST(EnvmapSample, BilinearIsContinuousAcrossEveryEdgeAndCorner) {
  const int n = 16;
  const CubeMap m = SmoothCube(n, 3);
  // The interior's steepest slope: random pairs 1e-3 rad apart, away from the edges.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.1, 0.9), ang(0, 2 * kPi);
  double interior_slope = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const glm::dvec3 a = glm::normalize(CubeTexelToDirection(k % 6, u(rng), u(rng)));
    glm::dvec3 t = glm::normalize(glm::cross(a, RandomDirection(rng)));
    const glm::dvec3 b = glm::normalize(a + 1e-3 * t);
    const double angle = std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0));
    for (int c = 0; c < 3; ++c) {
      interior_slope =
          std::max(interior_slope, std::abs(double(Probe(m, a, c)) - Probe(m, b, c)) / angle);
    }
  }
  ASSERT_GT(interior_slope, 0.1);
  const double delta = 1e-4;
  auto bound = [&](double angle) { return 3.0 * interior_slope * angle + 2e-6; };
  double worst = 0.0;
  for (const auto& [diff, angle] : SeamPairs(m, delta, Probe)) {
    EXPECT_LE(diff, bound(angle)) << "angle " << angle;
    worst = std::max(worst, diff / bound(angle));
  }
  // The test has power: a lookup that clamps at the face borders breaks the bound badly.
  double naive_worst = 0.0;
  for (const auto& [diff, angle] : SeamPairs(m, delta, ProbeClamped)) {
    naive_worst = std::max(naive_worst, diff / bound(angle));
  }
  std::printf("[   INFO   ] seams: worst |diff| / bound %.3f (clamping lookup: %.1f)\n", worst,
              naive_worst);
  EXPECT_GT(naive_worst, 10.0);
  EXPECT_LT(worst, 1.0);
}

// LocateBilinear's taps and weights, blended, are SampleBilinear: bit for bit inside faces and
// across edges, to float rounding at the corners (renormalised weights there); weights sum to 1.
TEST(EnvmapSample, LocateBilinearIsTheBilinearFootprint) {
  const int n = 8;
  const CubeMap m = SmoothCube(n, 3);
  std::mt19937 rng(21);
  std::vector<glm::dvec3> dirs = {{1, 1, 1}, {-1, 1, -1}, {1, 0, 1}, {0, -1, 0}, {1, 1e-9, 1}};
  for (int k = 0; k < 5000; ++k) dirs.push_back(RandomDirection(rng));
  int corners = 0;
  for (const glm::dvec3& d : dirs) {
    float ref[3];
    SampleBilinear(m, d, ref);
    const BilinearFootprint f = LocateBilinear(m, d);
    float out[3] = {0, 0, 0}, sum = 0;
    bool hole = false;
    for (int k = 0; k < 4; ++k) {
      sum += f.weight[k];
      if (!f.texel[k]) {
        hole = true;
        EXPECT_EQ(f.weight[k], 0.0f);
        continue;
      }
      for (int c = 0; c < 3; ++c) out[c] += f.weight[k] * f.texel[k][c];
    }
    corners += hole;
    EXPECT_NEAR(sum, 1.0f, 1e-6f);
    for (int c = 0; c < 3; ++c) {
      if (hole) {
        EXPECT_NEAR(out[c], ref[c], 1e-6f * std::abs(ref[c]));
      } else {
        EXPECT_EQ(out[c], ref[c]);
      }
    }
  }
  EXPECT_GT(corners, 0);
}

TEST(EnvmapSample, LatLongWrapsAndCrossesThePoles) {
  const int w = 32, h = 16;
  const LatLongMap m = SmoothLatLong(w, h, 2, LatLongConvention::exr);
  auto probe = [&](const glm::dvec3& d, int c) {
    float out[2];
    SampleBilinear(m, glm::vec3(glm::normalize(d)), out);
    return double(out[c]);
  };
  const double delta = 1e-4;
  // Interior slope.
  std::mt19937 rng(10);
  double slope = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const glm::dvec3 a =
        LatLongToDirection(0.1 + 0.8 * (k % 97) / 97.0, 0.2 + 0.6 * (k % 89) / 89.0);
    const glm::dvec3 b =
        glm::normalize(a + 1e-3 * glm::normalize(glm::cross(a, RandomDirection(rng))));
    const double angle = std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0));
    for (int c = 0; c < 2; ++c)
      slope = std::max(slope, std::abs(probe(a, c) - probe(b, c)) / angle);
  }
  // The seam at u = 0 / 1 (the -Z meridian in EXR), at several latitudes.
  for (double v : {0.05, 0.3, 0.5, 0.8, 0.97}) {
    const glm::dvec3 d = LatLongToDirection(0.0, v);
    const glm::dvec3 a = d + delta * glm::dvec3(1, 0, 0), b = d - delta * glm::dvec3(1, 0, 0);
    const double angle =
        std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
    for (int c = 0; c < 2; ++c)
      EXPECT_LE(std::abs(probe(a, c) - probe(b, c)), 3 * slope * angle + 2e-6);
  }
  // Across each pole along a meridian (any longitude).
  for (double u : {0.0, 0.13, 0.25, 0.61}) {
    for (double pole : {1.0, -1.0}) {
      const glm::dvec3 t = LatLongToDirection(u, 0.5);
      const glm::dvec3 p(0, pole, 0);
      const glm::dvec3 a = p + delta * t, b = p - delta * t;
      const double angle =
          std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
      for (int c = 0; c < 2; ++c) {
        EXPECT_LE(std::abs(probe(a, c) - probe(b, c)), 3 * slope * angle + 2e-6)
            << u << " " << pole;
      }
    }
  }
  // Odd widths cross the poles too (between two columns).
  const LatLongMap odd = SmoothLatLong(31, 16, 1, LatLongConvention::exr);
  for (double u : {0.0, 0.2}) {
    const glm::dvec3 t = LatLongToDirection(u, 0.5);
    float a, b;
    SampleBilinear(odd, glm::vec3(glm::normalize(glm::dvec3(0, 1, 0) + delta * t)), &a);
    SampleBilinear(odd, glm::vec3(glm::normalize(glm::dvec3(0, 1, 0) - delta * t)), &b);
    EXPECT_LE(std::abs(a - b), 3 * slope * 2 * delta + 2e-6);
  }
}

// ---- Symmetries ---------------------------------------------------------------------------------

TEST(EnvmapSymmetry, TheFortyEightAreAGroupAndAreDetected) {
  const auto all = AllCubeSymmetries();
  EXPECT_EQ(all[0], SignedPermutation{});
  std::set<std::pair<std::array<int, 3>, std::array<int, 3>>> distinct;
  for (const auto& p : all) distinct.insert({p.perm, p.sign});
  EXPECT_EQ(distinct.size(), 48u);
  std::mt19937 rng(11);
  for (const auto& p : all) {
    const glm::dmat3 m = p.Matrix();
    EXPECT_NEAR(std::abs(glm::determinant(m)), 1.0, 0.0);
    // Apply and Matrix agree; the inverse is the transpose.
    const glm::dvec3 r = RandomDirection(rng);
    EXPECT_EQ(p.Apply(r), m * r);
    EXPECT_EQ(p.Inverse().Matrix(), glm::transpose(m));
    EXPECT_EQ(Compose(p, p.Inverse()), SignedPermutation{});
    for (const auto& q : all) EXPECT_EQ(Compose(p, q).Matrix(), m * q.Matrix());
    // Detection: exact, within tolerance, and not beyond it.
    EXPECT_EQ(AsCubeSymmetry(m), p);
    glm::dmat3 noisy = m;
    noisy[1][2] += 5e-10;
    noisy[0][0] -= 5e-10;
    EXPECT_EQ(AsCubeSymmetry(noisy), p);
    noisy[2][1] += 1e-6;
    EXPECT_FALSE(AsCubeSymmetry(noisy).has_value());
  }
  EXPECT_FALSE(AsCubeSymmetry(Value(RotationMatrix({0, 1, 0}, 30))).has_value());
  EXPECT_FALSE(AsCubeSymmetry(glm::dmat3(2.0)).has_value());
  glm::dmat3 twice_x(0.0);  // two rows pick the same axis
  twice_x[0][0] = twice_x[0][1] = twice_x[2][2] = 1;
  EXPECT_FALSE(AsCubeSymmetry(twice_x).has_value());
  // Quarter turns and the mirrors of the cube are symmetries.
  EXPECT_TRUE(AsCubeSymmetry(Value(RotationMatrix({0, 1, 0}, 90))).has_value());
  EXPECT_TRUE(AsCubeSymmetry(Value(RotationMatrix({1, 0, 0}, -270))).has_value());
  EXPECT_TRUE(AsCubeSymmetry(Value(RotationMatrix({1, 1, 1}, 120))).has_value());
  EXPECT_TRUE(AsCubeSymmetry(Value(MirrorMatrix({0, 1, 1}))).has_value());
}

TEST(EnvmapSymmetry, AllFortyEightAreBitExactAndInvertible) {
  const CubeMap src = RandomCube(13, 3, 12);  // odd size: a centre row and column
  for (const auto& p : AllCubeSymmetries()) {
    const CubeMap once = ApplySymmetry(src, p);
    const CubeMap back = ApplySymmetry(once, p.Inverse());
    EXPECT_TRUE(SameBytes(back, src));
    if (!(p == SignedPermutation{})) {
      EXPECT_FALSE(SameBytes(once, src));
    }
    // Every texel is copied, none invented: the multiset of values is unchanged.
    std::vector<float> a = AllTexels(src), b = AllTexels(once);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b);
  }
  // In place.
  const auto p = *AsCubeSymmetry(Value(RotationMatrix({1, 1, 1}, 120)));
  CubeMap inplace = src;
  ApplySymmetry(inplace, p, &inplace);
  EXPECT_TRUE(SameBytes(inplace, ApplySymmetry(src, p)));
  // Also with 1, 4 and 7 channels (the unrolled and the generic copies).
  for (int ch : {1, 4, 7}) {
    const CubeMap s = RandomCube(40, ch, 13);
    for (const auto& p : AllCubeSymmetries()) {
      EXPECT_TRUE(SameBytes(ApplySymmetry(ApplySymmetry(s, p), p.Inverse()), s)) << ch;
    }
  }
}

// Each output texel of a labelled map names its source; it must be the texel that the continuous
// mapping of the permuted direction hits (independent of the integer tables).
TEST(EnvmapSymmetry, TexelsLandWhereTheDirectionsSay) {
  const int n = 6;
  const CubeMap lab = LabelledCube(n);
  for (const auto& p : AllCubeSymmetries()) {
    const CubeMap out = ApplySymmetry(lab, p);
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          int g, col, row;
          DirectionToCubeTexel(p.Matrix() * CubeTexelToDirection(f, i, j, n), n, &g, &col, &row);
          const float* t = out.texel(f, i, j);
          ASSERT_EQ(t[0], g);
          ASSERT_EQ(t[1], col);
          ASSERT_EQ(t[2], row);
        }
      }
    }
  }
}

// The exact path equals the filtered path at texel centres (point-sampled) on a smooth map.
TEST(EnvmapSymmetry, MatchesResamplingAtTexelCentres) {
  const CubeMap src = SmoothCube(16, 3);
  for (const auto& p : AllCubeSymmetries()) {
    const CubeMap exact = ApplySymmetry(src, p);
    for (Filter f : {Filter::bilinear, Filter::catmull_rom, Filter::lanczos3}) {
      ResampleOptions o;
      o.filter = f;
      o.supersample = 1;
      const auto resampled = ResampleCube(src, p.Matrix(), 16, o);
      ASSERT_TRUE(resampled.ok());
      EXPECT_LE(MaxAbsDiff(exact, *resampled), 2e-6) << ToString(f);
    }
    // With the default 4 x 4 box the two differ only by the box blur of a smooth map.
    const auto boxed = ResampleCube(src, p.Matrix(), 16);
    EXPECT_LE(MaxAbsDiff(exact, *boxed), 5e-3);
  }
}

TEST(EnvmapSymmetry, MirrorTwiceIsTheIdentityBitExact) {
  const CubeMap src = RandomCube(16, 3, 14);
  // The nine mirror planes of the cube: three axis planes, six diagonal ones.
  const glm::dvec3 normals[] = {{1, 0, 0}, {0, 1, 0},  {0, 0, 1}, {1, 1, 0}, {1, -1, 0},
                                {0, 1, 1}, {0, 1, -1}, {1, 0, 1}, {-1, 0, 1}};
  for (const glm::dvec3& nrm : normals) {
    const glm::dmat3 m = Value(MirrorMatrix(nrm * 3.0));
    bool exact1 = false, exact2 = false;
    const auto once = TransformCube(src, m, 16, Filter::lanczos3, &exact1);
    ASSERT_TRUE(once.ok());
    const auto twice = TransformCube(*once, m, 0, Filter::lanczos3, &exact2);
    ASSERT_TRUE(twice.ok());
    EXPECT_TRUE(exact1);
    EXPECT_TRUE(exact2);
    EXPECT_TRUE(SameBytes(*twice, src));
    EXPECT_FALSE(SameBytes(*once, src));
  }
}

// Fig. 5: the mirror in the horizontal plane (axis up, (0, 1, 0)) swaps +Y and -Y and flips every
// face top to bottom.
TEST(EnvmapSymmetry, PaperFig5MirrorAboutUp) {
  const int n = 8;
  const CubeMap lab = LabelledCube(n);
  const glm::dmat3 m = Value(MirrorMatrix({0, 1, 0}));
  bool exact = false;
  const auto out = TransformCube(lab, m, n, Filter::bilinear, &exact);
  ASSERT_TRUE(out.ok());
  EXPECT_TRUE(exact);
  const int src_face[6] = {0, 1, 3, 2, 4, 5};
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const float* t = out->texel(f, i, j);
        EXPECT_EQ(t[0], src_face[f]);
        EXPECT_EQ(t[1], i);
        EXPECT_EQ(t[2], n - 1 - j);
      }
    }
  }
}

// Fig. 6: the mirror with axis (0, 1, 1)/sqrt 2 maps (x, y, z) -> (x, -z, -y). Worked out from the
// face table by hand: out +X (i, j) <- +X (N-1-j, N-1-i); -X <- -X (j, i); +Y <- -Z (N-1-i, j);
// -Y <- +Z (i, N-1-j); +Z <- -Y (i, N-1-j); -Z <- +Y (N-1-i, j).
TEST(EnvmapSymmetry, PaperFig6DiagonalMirror) {
  const int n = 8;
  const CubeMap lab = LabelledCube(n);
  const glm::dmat3 m = Value(MirrorMatrix(glm::dvec3(0, 1, 1) / std::sqrt(2.0)));
  const glm::dvec3 r(0.3, -0.5, 0.7);
  EXPECT_NEAR(glm::length(m * r - glm::dvec3(0.3, -0.7, 0.5)), 0.0, 1e-15);
  bool exact = false;
  const auto out = TransformCube(lab, m, n, Filter::bilinear, &exact);
  ASSERT_TRUE(out.ok());
  EXPECT_TRUE(exact);
  const int N = n - 1;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const std::array<std::array<int, 3>, 6> want = {{{0, N - j, N - i},
                                                       {1, j, i},
                                                       {5, N - i, j},
                                                       {4, i, N - j},
                                                       {3, i, N - j},
                                                       {2, N - i, j}}};
      for (int f = 0; f < 6; ++f) {
        const float* t = out->texel(f, i, j);
        EXPECT_EQ(t[0], want[f][0]) << "face " << f;
        EXPECT_EQ(t[1], want[f][1]) << "face " << f;
        EXPECT_EQ(t[2], want[f][2]) << "face " << f;
      }
    }
  }
}

TEST(EnvmapTransform, TakesTheExactPathOnlyWhenItCan) {
  const CubeMap src = SmoothCube(12, 3);
  bool exact = true;
  const glm::dmat3 quarter = Value(RotationMatrix({0, 1, 0}, 90));
  ASSERT_TRUE(TransformCube(src, quarter, 12, Filter::bilinear, &exact).ok());
  EXPECT_TRUE(exact);
  ASSERT_TRUE(
      TransformCube(src, Value(RotationMatrix({0, 1, 0}, 30)), 12, Filter::bilinear, &exact).ok());
  EXPECT_FALSE(exact);
  // A symmetry at another size resamples.
  const auto bigger = TransformCube(src, quarter, 24, Filter::bilinear, &exact);
  ASSERT_TRUE(bigger.ok());
  EXPECT_FALSE(exact);
  EXPECT_EQ(bigger->size, 24);
  // Semantics: out(r) = in(M r). A right-handed quarter turn about +Y takes +X to -Z, so the
  // output's +X face shows the input's -Z face.
  const glm::dvec3 mx = quarter * glm::dvec3(1, 0, 0);
  EXPECT_NEAR(glm::length(mx - glm::dvec3(0, 0, -1)), 0.0, 0.0);
  const CubeMap lab = LabelledCube(4);
  EXPECT_EQ(ApplySymmetry(lab, *AsCubeSymmetry(quarter)).texel(0, 1, 1)[0], 5.0f);
}

TEST(EnvmapTransform, MatricesAndErrors) {
  const glm::dmat3 r = Value(RotationMatrix({1, 2, 3}, 37));
  EXPECT_NEAR(glm::determinant(r), 1.0, 1e-14);
  const glm::dmat3 rtr = glm::transpose(r) * r;
  for (int c = 0; c < 3; ++c) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(rtr[c][k], c == k ? 1.0 : 0.0, 1e-15);
  }
  // The axis is fixed; the rotation angle is 37 degrees.
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  EXPECT_NEAR(glm::length(r * axis - axis), 0.0, 1e-15);
  EXPECT_NEAR(std::acos((r[0][0] + r[1][1] + r[2][2] - 1) / 2), 37 * kPi / 180, 1e-12);
  // Right-handed: +X about +Z by 90 degrees goes to +Y.
  EXPECT_EQ(Value(RotationMatrix({0, 0, 5}, 90)) * glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0));
  const glm::dmat3 mir = Value(MirrorMatrix({1, 2, 3}));
  EXPECT_NEAR(glm::determinant(mir), -1.0, 1e-14);
  EXPECT_NEAR(glm::length(mir * axis + axis), 0.0, 1e-15);
  EXPECT_FALSE(MirrorMatrix({0, 0, 0}).ok());
  EXPECT_FALSE(MirrorMatrix({NAN, 0, 1}).ok());
  EXPECT_FALSE(RotationMatrix({0, 0, 0}, 10).ok());
  const CubeMap src = SmoothCube(4, 1);
  EXPECT_FALSE(ResampleCube(src, glm::dmat3(0.0), 4).ok());
  EXPECT_FALSE(ResampleCube(src, glm::dmat3(1.0), 0).ok());
  ResampleOptions bad;
  bad.supersample = 65;
  EXPECT_FALSE(ResampleCube(src, glm::dmat3(1.0), 4, bad).ok());
  CubeMap broken = src;
  broken.faces[3].pop_back();
  const auto err = TransformCube(broken, glm::dmat3(1.0), 4);
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.error().message.find("face 3"), std::string::npos);
  EXPECT_FALSE(CubeToLatLong(src, 0, 4).ok());
  EXPECT_FALSE(LatLongToCube(LatLongMap{}, 4).ok());
  EXPECT_FALSE(
      ResampleLatLong(SmoothLatLong(8, 4, 1, LatLongConvention::exr), glm::dmat3(1.0), 8, -1).ok());
}

// ---- Resampling ---------------------------------------------------------------------------------

// An arbitrary rotation (37 degrees about (1, 2, 3)), then its inverse, on a smooth 64^2 map:
// PSNR >= 75 dB bilinear, >= 82 dB Catmull-Rom, >= 70 dB B-spline (it smooths), >= 80 dB
// Lanczos 3 (measured 80.9, 88.6, 76.7, 86.2). One rotation alone matches the analytic map within
// 2e-3 (bilinear; measured 1.2e-3, largest next to face edges, where a folded bilinear footprint
// is sheared).
TEST(EnvmapResample, RotationThenInverse) {
  const int n = 64;
  const CubeMap src = SmoothCube(n, 3);
  const glm::dmat3 r = Value(RotationMatrix({1, 2, 3}, 37));
  for (Filter f : {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
    bool exact = true;
    const auto once = TransformCube(src, r, n, f, &exact);
    ASSERT_TRUE(once.ok());
    EXPECT_FALSE(exact);
    const auto back = TransformCube(*once, glm::transpose(r), n, f, &exact);
    ASSERT_TRUE(back.ok());
    const double psnr = Psnr(AllTexels(src), AllTexels(*back));
    std::printf("[   INFO   ] rotate + inverse, %s: PSNR %.1f dB\n", ToString(f).data(), psnr);
    const double want = f == Filter::bilinear      ? 75.0
                        : f == Filter::catmull_rom ? 82.0
                        : f == Filter::bspline     ? 70.0
                                                   : 80.0;
    EXPECT_GE(psnr, want) << ToString(f);
    if (f == Filter::bilinear) {
      double err = 0.0;
      for (int face = 0; face < 6; ++face) {
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            const glm::dvec3 d = r * CubeTexelToDirection(face, i, j, n);
            for (int c = 0; c < 3; ++c) {
              err = std::max(err, std::abs(once->texel(face, i, j)[c] - Smooth(d, c)));
            }
          }
        }
      }
      std::printf("[   INFO   ] one rotation vs analytic: max error %.2e\n", err);
      EXPECT_LE(err, 2e-3);
    }
  }
}

// Lat-long 256 x 128 -> cube 64 -> lat-long 256 x 128 on a smooth map: PSNR >= 72 dB (measured
// 78.6), and the cube matches the analytic map within 5e-4 (measured 2.3e-4). A lat-long rotation
// (71 degrees) and back: PSNR >= 72 dB (measured 79.0).
TEST(EnvmapResample, LatLongToCubeToLatLong) {
  const LatLongMap ll = SmoothLatLong(256, 128, 3, LatLongConvention::exr);
  const auto cube = LatLongToCube(ll, 64);
  ASSERT_TRUE(cube.ok());
  double err = 0.0;
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < 64; ++j) {
      for (int i = 0; i < 64; ++i) {
        for (int c = 0; c < 3; ++c) {
          err = std::max(err, std::abs(cube->texel(f, i, j)[c] -
                                       Smooth(CubeTexelToDirection(f, i, j, 64), c)));
        }
      }
    }
  }
  EXPECT_LE(err, 5e-4);
  const auto back = CubeToLatLong(*cube, 256, 128);
  ASSERT_TRUE(back.ok());
  const double psnr = Psnr(ll.pixels, back->pixels);
  std::printf("[   INFO   ] lat-long -> cube: max error %.2e; -> lat-long: PSNR %.1f dB\n", err,
              psnr);
  EXPECT_GE(psnr, 72.0);
  // Lat-long -> lat-long through a rotation and back.
  const glm::dmat3 r = Value(RotationMatrix({0.3, -1, 0.2}, 71));
  const auto rot = ResampleLatLong(ll, r, 256, 128);
  ASSERT_TRUE(rot.ok());
  const auto unrot = ResampleLatLong(*rot, glm::transpose(r), 256, 128);
  ASSERT_TRUE(unrot.ok());
  const double psnr_rot = Psnr(ll.pixels, unrot->pixels);
  std::printf("[   INFO   ] lat-long rotate + inverse: PSNR %.1f dB\n", psnr_rot);
  EXPECT_GE(psnr_rot, 72.0);
}

// Converting EXR -> cmft mirrors the longitude: cmft column c is EXR column W-1-c.
TEST(EnvmapResample, ConvertsBetweenConventions) {
  const LatLongMap exr = SmoothLatLong(64, 32, 2, LatLongConvention::exr);
  ResampleOptions point;
  point.supersample = 1;
  const auto cmft = ResampleLatLong(exr, glm::dmat3(1.0), 64, 32, point, LatLongConvention::exr,
                                    LatLongConvention::cmft);
  ASSERT_TRUE(cmft.ok());
  for (int r = 0; r < 32; ++r) {
    for (int c = 0; c < 64; ++c) {
      for (int k = 0; k < 2; ++k) {
        EXPECT_NEAR(cmft->texel(c, r)[k], exr.texel(63 - c, r)[k], 1e-5);
      }
    }
  }
  // And a cube read as Blender lat-long: the map's centre column looks at +X.
  const CubeMap lab = LabelledCube(8);
  const auto bl = CubeToLatLong(lab, 64, 32, glm::dmat3(1.0), point, LatLongConvention::blender);
  ASSERT_TRUE(bl.ok());
  EXPECT_NEAR(bl->texel(32, 16)[0], 0.0f, 1e-6);  // +X
  EXPECT_NEAR(bl->texel(16, 16)[0], 2.0f, 1e-6);  // +Y at a quarter width
  EXPECT_NEAR(bl->texel(5, 0)[0], 4.0f, 1e-6);    // +Z on top
}

TEST(EnvmapResample, HdrValuesSurviveUnclamped) {
  // A constant 5000 map stays 5000 under every kernel and conversion.
  CubeMap hot = MakeCubeMap(16, 3);
  for (auto& f : hot.faces) std::fill(f.begin(), f.end(), 5000.0f);
  const glm::dmat3 r = Value(RotationMatrix({1, 1, 0}, 20));
  for (Filter f : {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
    ResampleOptions o;
    o.filter = f;
    const auto a = ResampleCube(hot, r, 16, o);
    ASSERT_TRUE(a.ok());
    for (const auto& face : a->faces) {
      for (float v : face) ASSERT_NEAR(v, 5000.0f, 0.05f) << ToString(f);
    }
    const auto ll = CubeToLatLong(hot, 64, 32, r, o);
    for (float v : ll->pixels) ASSERT_NEAR(v, 5000.0f, 0.05f) << ToString(f);
  }
  // A 5000 spot on a dark map stays far above 1 and its energy is kept.
  CubeMap spot = MakeCubeMap(32, 1);
  for (auto& f : spot.faces) std::fill(f.begin(), f.end(), 0.01f);
  for (int j = 14; j < 18; ++j) {
    for (int i = 14; i < 18; ++i) spot.texel(4, i, j)[0] = 5000.0f;
  }
  auto energy = [](const CubeMap& m) {
    double e = 0.0;
    const int n = m.size;
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          e += m.texel(f, i, j)[0] *
               CubeSolidAngle(double(i) / n, double(j) / n, double(i + 1) / n, double(j + 1) / n);
        }
      }
    }
    return e;
  };
  for (Filter f : {Filter::bilinear, Filter::catmull_rom, Filter::bspline, Filter::lanczos3}) {
    ResampleOptions o;
    o.filter = f;
    long long clamped = -1;
    o.negative_clamped = &clamped;
    const auto a = ResampleCube(spot, r, 32, o);
    // Only the kernels with negative lobes ring below 0, and each value set to 0 is counted.
    if (HasNegativeLobes(f)) {
      EXPECT_GT(clamped, 0) << ToString(f);
    } else {
      EXPECT_EQ(clamped, 0) << ToString(f);
    }
    float peak = 0.0f, low = 1e30f;
    for (const auto& face : a->faces) {
      for (float v : face) {
        peak = std::max(peak, v);
        low = std::min(low, v);
      }
    }
    EXPECT_GT(peak, 2000.0f) << ToString(f);
    EXPECT_GE(low, 0.0f) << ToString(f);  // negative ringing clamped at 0 (the default)
    EXPECT_NEAR(energy(*a) / energy(spot), 1.0, 0.05) << ToString(f);
  }
  // Without the clamp, Lanczos rings below 0 next to the spot: the clamp did something.
  ResampleOptions ring;
  ring.filter = Filter::lanczos3;
  ring.clamp_negative = false;
  long long clamped = -1;
  ring.negative_clamped = &clamped;
  const auto rung = ResampleCube(spot, r, 32, ring);
  float low = 1e30f;
  long long negative = 0;
  for (const auto& face : rung->faces) {
    for (float v : face) {
      low = std::min(low, v);
      negative += v < 0.0f;
    }
  }
  EXPECT_LT(low, -1.0f);
  EXPECT_EQ(clamped, 0);  // nothing clamped
  // With the clamp (the default), exactly those values are set to 0 and counted.
  ring.clamp_negative = true;
  ASSERT_TRUE(ResampleCube(spot, r, 32, ring));
  EXPECT_EQ(clamped, negative);
}

// Downsampling 64 -> 2 with 32 x 32 sub-samples (exactly the source texel centres) gives each
// output texel the solid-angle weighted mean of the 32 x 32 source texels it covers; the source
// holds 1 + a^2 + b^2, which an unweighted mean would overestimate by 10%.
TEST(EnvmapResample, DownsamplingIsSolidAngleWeighted) {
  const int n = 64, out_n = 2, per = n / out_n;
  CubeMap src = MakeCubeMap(n, 1);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double a = (2.0 * i + 1 - n) / n, b = (2.0 * j + 1 - n) / n;
        src.texel(f, i, j)[0] = static_cast<float>(1 + a * a + b * b);
      }
    }
  }
  ResampleOptions o;
  o.supersample = per;
  const auto out = ResampleCube(src, glm::dmat3(1.0), out_n, o);
  ASSERT_TRUE(out.ok());
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < out_n; ++j) {
      for (int i = 0; i < out_n; ++i) {
        double sum = 0.0, wsum = 0.0, plain = 0.0;
        for (int y = j * per; y < (j + 1) * per; ++y) {
          for (int x = i * per; x < (i + 1) * per; ++x) {
            const double w =
                CubeSolidAngle(double(x) / n, double(y) / n, double(x + 1) / n, double(y + 1) / n);
            sum += w * src.texel(f, x, y)[0];
            wsum += w;
            plain += src.texel(f, x, y)[0];
          }
        }
        const double want = sum / wsum;
        EXPECT_NEAR(out->texel(f, i, j)[0], want, 2e-4 * want);
        EXPECT_GT(std::abs(plain / (per * per) - want), 0.05 * want);  // the weighting matters
      }
    }
  }
}

TEST(EnvmapResample, DeterministicForAnyThreadCount) {
  const CubeMap src = SmoothCube(32, 3);
  const glm::dmat3 r = Value(RotationMatrix({1, -2, 0.5}, 11));
  ResampleOptions o;
  o.filter = Filter::lanczos3;
  CubeMap one, many;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = *ResampleCube(src, r, 40, o);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 8);
    many = *ResampleCube(src, r, 40, o);
  }
  EXPECT_TRUE(SameBytes(one, many));
}

}  // namespace
}  // namespace lensmap::envmap

namespace lensmap {
namespace {

TEST(FastMath, Atan2WithinItsStatedError) {
  // Against the library's atan2 in long double on the same float inputs: random directions,
  // the octant boundaries, axes, tiny and huge magnitudes.
  std::uint64_t s = 11;
  auto rnd = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) * 0x1.0p-53 * 2 - 1;
  };
  double worst = 0;
  auto check = [&](float y, float x) {
    const long double want = std::atan2((long double)y, (long double)x);
    const double e = std::abs(double((long double)FastAtan2(y, x) - want));
    worst = std::max(worst, e);
  };
  for (int i = 0; i < 2000000; ++i) check(float(rnd()), float(rnd()));
  for (float m : {1e-30f, 1e-6f, 1.0f, 1e6f, 1e30f})
    for (float a : {0.0f, 1.0f, -1.0f})
      for (float b : {0.0f, 1.0f, -1.0f, 0.999999f, 1.000001f}) {
        check(a * m, b * m);
        check(b * m, a * m);
      }
  EXPECT_LT(worst, 3.5e-7);  // measured 2.97e-7: near pi, float spacing is 2.4e-7
  EXPECT_EQ(FastAtan2(0.0f, 0.0f), 0.0f);
  EXPECT_EQ(FastAtan2(0.0f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(FastAtan2(1.0f, 0.0f), float(M_PI / 2));
  EXPECT_FLOAT_EQ(FastAtan2(0.0f, -1.0f), float(M_PI));
  EXPECT_TRUE(std::isnan(FastAtan2(NAN, 1.0f)));
}

}  // namespace
}  // namespace lensmap
