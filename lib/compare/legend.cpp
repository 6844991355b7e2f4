#include "compare/legend.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>

#include "compare/metrics.h"

namespace lensmap::compare {

namespace {

constexpr int kGlyphW = 5, kGlyphH = 7;

// 5 x 7 glyphs, one byte a row, bit 4 the leftmost pixel.
struct Glyph {
  char key;
  std::array<std::uint8_t, kGlyphH> rows;
};
constexpr char kDegree = 'o';  // the degree sign's key (the text spells it "deg")
constexpr Glyph kGlyphs[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}},
    {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}},
    {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}},
    {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}},
    {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}},
    {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
    {'e', {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}},
    {kDegree, {0x0C, 0x12, 0x12, 0x0C, 0x00, 0x00, 0x00}},
};

const Glyph* Find(char c) {
  for (const Glyph& g : kGlyphs)
    if (g.key == c) return &g;
  return nullptr;
}

// The text as glyph keys ("deg" becomes the degree sign), or "" with ok = false when a
// character has no glyph.
std::string Keys(std::string_view text, bool& ok) {
  std::string keys;
  ok = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.substr(i, 3) == "deg") {
      keys += kDegree;
      i += 2;
    } else if (text[i] != kDegree && Find(text[i])) {
      keys += text[i];
    } else {
      ok = false;
      return {};
    }
  }
  return keys;
}

std::string Label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return std::string(buf) + "deg";
}

}  // namespace

int TextWidth(std::string_view text) {
  bool ok;
  const std::string keys = Keys(text, ok);
  if (!ok || keys.empty()) return 0;
  return int(keys.size()) * (kGlyphW + 1) - 1;
}

bool DrawText(RgbCanvas& canvas, int x, int y, std::string_view text, const glm::vec3& color) {
  bool ok;
  const std::string keys = Keys(text, ok);
  if (!ok) return false;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const Glyph& g = *Find(keys[k]);
    const int gx = x + int(k) * (kGlyphW + 1);
    for (int r = 0; r < kGlyphH; ++r)
      for (int c = 0; c < kGlyphW; ++c) {
        if (!((g.rows[r] >> (kGlyphW - 1 - c)) & 1)) continue;
        const int px = gx + c, py = y + r;
        if (px >= 0 && py >= 0 && px < canvas.width && py < canvas.height)
          canvas.at(px, py) = color;
      }
  }
  return true;
}

RgbCanvas WithLegend(const RgbCanvas& image, double scale_deg) {
  RgbCanvas out;
  out.width = image.width;
  out.height = image.height + kLegendHeight;
  out.pixels = image.pixels;
  out.pixels.resize(std::size_t(out.width) * out.height, glm::vec3(0.12f));
  if (out.width <= 0) return out;
  const glm::vec3 ink(0.9f);
  const int top = image.height;
  // The ramp: rows 3..12 of the band, from x0 to x1 inclusive.
  const int x0 = std::min(3, out.width - 1), x1 = std::max(x0, out.width - 4);
  for (int x = x0; x <= x1; ++x) {
    const double t = x1 > x0 ? double(x - x0) / double(x1 - x0) : 0.0;
    const glm::vec3 c = RampSrgb(t);
    for (int y = top + 3; y < top + 13; ++y) out.at(x, y) = c;
  }
  // Ticks (rows 13..15) and labels (rows 18..24): 0 left-aligned, the full scale right-aligned,
  // the half centred, each only if it fits without touching its neighbours.
  const std::string full = Label(scale_deg), half = Label(0.5 * scale_deg);
  const int xm = (x0 + x1) / 2;
  const int w0 = TextWidth("0"), wf = TextWidth(full), wh = TextWidth(half);
  const bool show_ends = x0 + w0 + 4 + wf <= x1 + 1;
  const bool show_half =
      show_ends && x0 + w0 + 4 <= xm - wh / 2 && xm - wh / 2 + wh + 4 <= x1 + 1 - wf;
  for (int x : {x0, xm, x1})
    for (int y = top + 13; y < top + 16; ++y) out.at(x, y) = ink;
  if (show_ends) {
    DrawText(out, x0, top + 18, "0", ink);
    DrawText(out, x1 + 1 - wf, top + 18, full, ink);
  }
  if (show_half) DrawText(out, xm - wh / 2, top + 18, half, ink);
  return out;
}

}  // namespace lensmap::compare
