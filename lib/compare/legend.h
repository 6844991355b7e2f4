// lensmap compare — the heat maps' colour scale drawn into the PNG itself: a band under the
// image with the colour ramp from 0 to the scale and its labels, so that a heat map read
// on its own (in an image viewer, a pull request) still says what its colours mean.
#pragma once

#include <glm/vec3.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace lensmap::compare {

// An sRGB-encoded RGB picture, values in [0, 1], row 0 at the top.
struct RgbCanvas {
  int width = 0, height = 0;
  std::vector<glm::vec3> pixels;
  glm::vec3& at(int x, int y) { return pixels[std::size_t(y) * width + x]; }
  const glm::vec3& at(int x, int y) const { return pixels[std::size_t(y) * width + x]; }
};

// Height of the legend band (pixels): a margin, the ramp, its ticks, one line of text.
inline constexpr int kLegendHeight = 30;

// Width in pixels of `text` in the built-in 5 x 7 font (one pixel between glyphs), and whether
// every character has a glyph: digits, '.', '-', '+', 'e', and "deg" drawn as a degree sign.
int TextWidth(std::string_view text);

// Draws `text` with its top-left corner at (x, y) in `color`, clipped to the canvas. Returns
// false (drawing nothing) when a character has no glyph.
bool DrawText(RgbCanvas& canvas, int x, int y, std::string_view text, const glm::vec3& color);

// The image with the legend band appended below it: the colour ramp RampSrgb(t) across the
// width (t = 0 at the left margin, 1 at the right), ticks at 0, half and full scale, and the
// labels "0", the half and the full scale in degrees ("0.25deg" is drawn 0.25 and a degree
// sign). Labels that would not fit the width are left out (narrow images keep the ramp).
RgbCanvas WithLegend(const RgbCanvas& image, double scale_deg);

}  // namespace lensmap::compare
