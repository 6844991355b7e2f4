// lensmap — fast float approximations for per-sample lookups (GLM-free, header only).
#pragma once

#include <cmath>
#include <numbers>

namespace lensmap {

// atan2(y, x) in float without a library call: the octant reduction to a = min / max in
// [0, 1] and Abramowitz & Stegun's 4.4.49 polynomial for atan(a) / a (absolute error 2e-8 on
// [0, 1]), then the octant's symmetries. Error against the exact atan2 of the float inputs:
// at most 3.5e-7 rad (tests/envmap/envmap_test.cpp, FastMath.Atan2WithinItsStatedError,
// measures 3.0e-7), under 1.5 float steps at
// pi. atan2(0, 0) = 0 and NaN inputs give NaN. Signed zeros: y = -0 counts as
// +0 (atan2(-0, -1) = +pi, where the library gives -pi).
inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay, lo = ax > ay ? ay : ax;
  const float a = lo / (hi == 0.0f ? 1.0f : hi), s = a * a;  // 0 / 1: atan2(0, 0) = 0, branch-free
  float p = 0.0028662257f;
  p = p * s - 0.0161657367f;
  p = p * s + 0.0429096138f;
  p = p * s - 0.0752896400f;
  p = p * s + 0.1065626393f;
  p = p * s - 0.1420889944f;
  p = p * s + 0.1999355085f;
  p = p * s - 0.3333314528f;
  float r = a + a * s * p;
  if (ay > ax) r = std::numbers::pi_v<float> / 2 - r;
  if (x < 0.0f) r = std::numbers::pi_v<float> - r;
  return y < 0.0f ? -r : r;
}

}  // namespace lensmap
