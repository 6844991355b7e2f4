#include "scene/texture.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace lensmap::scene {

Expected<TextureWrap> ParseTextureWrap(std::string_view name) {
  if (name == "repeat") return TextureWrap::repeat;
  if (name == "clamp") return TextureWrap::clamp;
  if (name == "mirror") return TextureWrap::mirror;
  return Error{"unknown wrap mode \"" + std::string(name) +
               "\" (expected repeat, clamp or mirror)"};
}

Expected<TextureFilter> ParseTextureFilter(std::string_view name) {
  if (name == "nearest") return TextureFilter::nearest;
  if (name == "bilinear") return TextureFilter::bilinear;
  if (name == "trilinear") return TextureFilter::trilinear;
  if (name == "anisotropic") return TextureFilter::anisotropic;
  return Error{"unknown texture filter \"" + std::string(name) +
               "\" (expected nearest, bilinear, trilinear or anisotropic)"};
}

namespace {

// The texel index for the integer-valued coordinate `i` (a floor, in double so that huge
// coordinates cannot overflow) of a level `n` texels wide.
int WrapIndex(double i, int n, TextureWrap wrap) {
  if (!std::isfinite(i)) return 0;
  switch (wrap) {
    case TextureWrap::clamp:
      return int(std::clamp(i, 0.0, double(n - 1)));
    case TextureWrap::mirror: {
      const double period = 2.0 * n;
      const int m = int(i - period * std::floor(i / period));  // in [0, 2n)
      return std::min(m < n ? m : 2 * n - 1 - m, n - 1);
    }
    case TextureWrap::repeat:
      break;
  }
  return std::min(int(i - n * std::floor(i / n)), n - 1);
}

// The two texels a bilinear lookup reads along one axis from the floor `f0` of its position.
// Inside the level (the common case) no wrapping is needed: every mode agrees there.
void TexelPair(double f0, int n, TextureWrap wrap, int& a, int& b) {
  if (f0 >= 0 && f0 + 1 < n) {
    a = int(f0);
    b = a + 1;
  } else {
    a = WrapIndex(f0, n, wrap);
    b = WrapIndex(f0 + 1, n, wrap);
  }
}

// The weights of an area-weighted reduction of n texels to m = max(1, n / 2): output texel i
// covers input [i s, (i + 1) s) with s = n / m; input texel j contributes its overlap / s.
struct Tap {
  int first = 0;
  std::vector<double> weights;
};
std::vector<Tap> ReductionTaps(int n, int m) {
  const double s = double(n) / double(m);
  std::vector<Tap> taps(m);
  for (int i = 0; i < m; ++i) {
    const double lo = i * s, hi = (i + 1) * s;
    const int j0 = int(std::floor(lo)), j1 = std::min(n, int(std::ceil(hi)));
    taps[i].first = j0;
    for (int j = j0; j < j1; ++j) {
      const double overlap = std::min(double(j + 1), hi) - std::max(double(j), lo);
      taps[i].weights.push_back(std::max(overlap, 0.0) / s);
    }
  }
  return taps;
}

}  // namespace

Expected<std::shared_ptr<const Texture>> Texture::Make(int width, int height, int channels,
                                                       const std::vector<float>& pixels,
                                                       int alpha_channel) {
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide)
    return Error{"texture: the size " + std::to_string(width) + "x" + std::to_string(height) +
                 " is outside 1.." + std::to_string(kMaxSide)};
  if (channels < 1 || channels > 64) return Error{"texture: expected 1 to 64 channels"};
  const std::size_t count = std::size_t(width) * height;
  if (pixels.size() < count * channels)
    return Error{"texture: " + std::to_string(pixels.size()) + " floats for " +
                 std::to_string(width) + "x" + std::to_string(height) + "x" +
                 std::to_string(channels)};
  // Which channels are R, G, B.
  int rgb[3] = {0, 0, 0};
  {
    int found = 0;
    for (int c = 0; c < channels && found < 3; ++c)
      if (c != alpha_channel) rgb[found++] = c;
    if (found == 0) return Error{"texture: no colour channel (only alpha)"};
    if (found < 3) rgb[1] = rgb[2] = rgb[0];  // grey
  }
  auto tex = std::shared_ptr<Texture>(new Texture());
  Level base;
  base.width = width;
  base.height = height;
  base.texels.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const float* p = pixels.data() + i * channels;
    const glm::vec3 t(p[rgb[0]], p[rgb[1]], p[rgb[2]]);
    if (!std::isfinite(t.r) || !std::isfinite(t.g) || !std::isfinite(t.b))
      return Error{"texture: texel (" + std::to_string(i % width) + ", " +
                   std::to_string(i / width) + ") is not finite"};
    base.texels[i] = t;
  }
  tex->levels_.push_back(std::move(base));
  // The pyramid: separable area-weighted reductions, accumulated in double.
  while (tex->levels_.back().width > 1 || tex->levels_.back().height > 1) {
    const Level& src = tex->levels_.back();
    const int w = std::max(1, src.width / 2), h = std::max(1, src.height / 2);
    const std::vector<Tap> tx = ReductionTaps(src.width, w), ty = ReductionTaps(src.height, h);
    std::vector<glm::dvec3> rows(std::size_t(w) * src.height);
    for (int y = 0; y < src.height; ++y)
      for (int x = 0; x < w; ++x) {
        glm::dvec3 acc(0);
        const Tap& t = tx[x];
        for (std::size_t k = 0; k < t.weights.size(); ++k)
          acc += t.weights[k] * glm::dvec3(src.texels[std::size_t(y) * src.width + t.first + k]);
        rows[std::size_t(y) * w + x] = acc;
      }
    Level dst;
    dst.width = w;
    dst.height = h;
    dst.texels.resize(std::size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        glm::dvec3 acc(0);
        const Tap& t = ty[y];
        for (std::size_t k = 0; k < t.weights.size(); ++k)
          acc += t.weights[k] * rows[std::size_t(t.first + k) * w + x];
        dst.texels[std::size_t(y) * w + x] = glm::vec3(acc);
      }
    tex->levels_.push_back(std::move(dst));
  }
  return std::shared_ptr<const Texture>(std::move(tex));
}

glm::vec3 Texture::Bilinear(int level, glm::dvec2 uv, const TextureSampler& s) const {
  const Level& l = levels_[level];
  // Repeat: into [0, 1) first, so that only the border texels need wrapping below.
  if (s.wrap_u == TextureWrap::repeat) uv.x -= std::floor(uv.x);
  if (s.wrap_v == TextureWrap::repeat) uv.y -= std::floor(uv.y);
  const double x = uv.x * l.width - 0.5, y = (1.0 - uv.y) * l.height - 0.5;
  const double fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = std::isfinite(x) ? float(x - fx0) : 0.0f;
  const float ay = std::isfinite(y) ? float(y - fy0) : 0.0f;
  int x0, x1, y0, y1;
  TexelPair(fx0, l.width, s.wrap_u, x0, x1);
  TexelPair(fy0, l.height, s.wrap_v, y0, y1);
  const glm::vec3* row0 = l.texels.data() + std::size_t(y0) * l.width;
  const glm::vec3* row1 = l.texels.data() + std::size_t(y1) * l.width;
  const glm::vec3 top = row0[x0] + ax * (row0[x1] - row0[x0]);
  const glm::vec3 bottom = row1[x0] + ax * (row1[x1] - row1[x0]);
  return top + ay * (bottom - top);
}

glm::vec3 Texture::Trilinear(double lod, glm::dvec2 uv, const TextureSampler& s) const {
  const int top = levels() - 1;
  if (!(lod > 0)) return Bilinear(0, uv, s);  // magnification, or a NaN footprint
  if (lod >= top) return Bilinear(top, uv, s);
  const int l0 = int(lod);
  const float t = float(lod - l0);
  const glm::vec3 a = Bilinear(l0, uv, s);
  if (t == 0) return a;
  return a + t * (Bilinear(l0 + 1, uv, s) - a);
}

glm::vec3 Texture::Sample(glm::dvec2 uv, glm::dvec2 duv_dx, glm::dvec2 duv_dy,
                          const TextureSampler& s) const {
  uv = uv * s.scale + s.offset;
  duv_dx *= s.scale;
  duv_dy *= s.scale;
  const Level& base = levels_[0];
  switch (s.filter) {
    case TextureFilter::nearest: {
      const int x = WrapIndex(std::floor(uv.x * base.width), base.width, s.wrap_u);
      const int y = WrapIndex(std::floor((1.0 - uv.y) * base.height), base.height, s.wrap_v);
      return Texel(0, x, y);
    }
    case TextureFilter::bilinear:
      return Bilinear(0, uv, s);
    case TextureFilter::trilinear:
    case TextureFilter::anisotropic:
      break;
  }
  // The footprint's axes in level-0 texels.
  const glm::dvec2 size(base.width, base.height);
  const double lx = glm::length(duv_dx * size), ly = glm::length(duv_dy * size);
  if (s.filter == TextureFilter::trilinear || s.max_anisotropy <= 1) {
    return Trilinear(std::log2(std::max(lx, ly)), uv, s);
  }
  const bool x_major = lx >= ly;
  const double major = x_major ? lx : ly, minor = x_major ? ly : lx;
  if (!(major > 0)) return Bilinear(0, uv, s);  // no footprint (or a NaN one): level 0
  const glm::dvec2 axis = x_major ? duv_dx : duv_dy;
  // Probes: enough to cover the longer axis with footprints as wide as the shorter one.
  const double ratio = minor > 0 ? major / minor : double(s.max_anisotropy);
  const int probes = int(std::clamp(std::ceil(ratio), 1.0, double(s.max_anisotropy)));
  if (probes == 1 || !std::isfinite(major)) return Trilinear(std::log2(major), uv, s);
  const double lod = std::log2(major / probes);
  glm::vec3 sum(0);
  for (int i = 0; i < probes; ++i) {
    const double t = (i + 0.5) / probes - 0.5;
    sum += Trilinear(lod, uv + t * axis, s);
  }
  return sum / float(probes);
}

}  // namespace lensmap::scene
