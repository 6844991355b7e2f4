// lensmap tests — the shipped config's views computed from their definitions, in double,
// independently of OpenColorIO and of data/ocio/filmic.spi1d (docs/display.md,
// scripts/make_filmic_lut.py).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace lensmap::test {

inline double SrgbEncodeD(double v) {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

// The Filmic tone curve: scene-linear to display-linear, c x^k / (x^k + m^k), 1 at white (64)
// and above 1 past it.
inline double FilmicCurveD(double x) {
  const double k = 1.35, white = 64.0, grey = 0.18;
  if (x <= 0) return 0;
  const double wk = std::pow(white, k), gk = std::pow(grey, k);
  const double mk = gk * wk * (1 - grey) / (grey * wk - gk), c = (wk + mk) / wk;
  const double xk = std::pow(x, k);
  return c * xk / (xk + mk);
}

// The Filmic view of a scene-linear colour (negative values taken as 0): the inset 15% toward
// the luminance, the curve per channel, the sRGB encoding; `clip`: to [0, 1], as a file stores it.
inline std::array<double, 3> FilmicD(std::array<double, 3> rgb, bool clip = true) {
  for (double& v : rgb) v = std::max(0.0, v);
  const double y = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
  std::array<double, 3> out;
  for (int c = 0; c < 3; ++c) {
    out[c] = SrgbEncodeD(FilmicCurveD(0.85 * rgb[c] + 0.15 * y));
    if (clip) out[c] = std::min(out[c], 1.0);
  }
  return out;
}

// The Standard view: the sRGB encoding, clipped to [0, 1].
inline std::array<double, 3> StandardD(std::array<double, 3> rgb) {
  for (double& v : rgb) v = std::clamp(SrgbEncodeD(std::max(0.0, v)), 0.0, 1.0);
  return rgb;
}

}  // namespace lensmap::test
