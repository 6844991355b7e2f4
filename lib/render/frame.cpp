#include "render/frame.h"

#include <cmath>
#include <vector>

#include "render/raster.h"

namespace lensmap::render {

namespace {

std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// (Through int64: bits >> 11 < 2^53, exactly; its conversion has a packed instruction.)
double ToUnit(std::uint64_t bits) {
  return double(std::int64_t(bits >> 11)) * 0x1.0p-53;
}

int GridColumns(int spp) {
  int gx = 1;
  for (int d = 1; d * d <= spp; ++d)
    if (spp % d == 0) gx = d;
  return gx;
}

}  // namespace

glm::dvec2 SamplePosition(int px, int py, int s, int spp) {
  if (spp <= 1) return {0.5, 0.5};
  const int gx = GridColumns(spp), gy = spp / gx;
  const std::uint64_t key = Mix((std::uint64_t(std::uint32_t(px)) << 32) ^ std::uint32_t(py)) ^
                            Mix(0x9E3779B97F4A7C15ull * std::uint64_t(s + 1));
  const std::uint64_t h1 = Mix(key), h2 = Mix(key ^ 0xD1B54A32D192ED03ull);
  // Wider strata along x when gy > gx: the grid is gx columns by gy rows.
  const int column = s % gx, row = s / gx;  // the sample's stratum
  return {(column + ToUnit(h1)) / gx, (row + ToUnit(h2)) / gy};
}

// (Eight lanes wide where the CPU has AVX-512, whose 64-bit multiplies and conversions the
// hashes and fixed-point positions need; an AVX2 clone and the default beside it. The same
// positions on
// every machine: the integer hashes are exact, and the only products in floating point are by
// powers of two, exact, so that a fused multiply-add rounds as the separate operations do.)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void SamplePositions(
    int x0, int y0, int x1, int y1, int spp, std::int64_t* fx, std::int64_t* fy) {
  std::size_t k = 0;
  if (spp <= 1) {
    for (int py = y0; py < y1; ++py)
      for (int px = x0; px < x1; ++px, ++k) {
        fx[k] = ToFixed(px + 0.5);
        fy[k] = ToFixed(py + 0.5);
      }
    return;
  }
  const int gx = GridColumns(spp), gy = spp / gx;
  const double dgx = gx, dgy = gy;
  const int w = std::max(0, x1 - x0);
  // A row at a time: every pixel's hash, then one sample index across the row (loops the
  // vectoriser takes), then the row's positions interleaved in sample order.
  std::vector<std::uint64_t> of_pixel(static_cast<std::size_t>(w));
  std::vector<std::int64_t> rx(static_cast<std::size_t>(w)), ry(static_cast<std::size_t>(w));
  for (int py = y0; py < y1; ++py) {
    for (int i = 0; i < w; ++i)
      of_pixel[i] = Mix((std::uint64_t(std::uint32_t(x0 + i)) << 32) ^ std::uint32_t(py));
    for (int s = 0; s < spp; ++s) {
      const std::uint64_t of_s = Mix(0x9E3779B97F4A7C15ull * std::uint64_t(s + 1));
      const int stratum_column = s % gx, stratum_row = s / gx;
      const double column = stratum_column, row = stratum_row;
      for (int i = 0; i < w; ++i) {
        const std::uint64_t key = of_pixel[i] ^ of_s;
        const std::uint64_t h1 = Mix(key), h2 = Mix(key ^ 0xD1B54A32D192ED03ull);
        rx[i] = ToFixed(double(x0 + i) + (column + ToUnit(h1)) / dgx);
        ry[i] = ToFixed(py + (row + ToUnit(h2)) / dgy);
      }
      for (int i = 0; i < w; ++i) {
        fx[k + std::size_t(i) * spp + s] = rx[i];
        fy[k + std::size_t(i) * spp + s] = ry[i];
      }
    }
    k += std::size_t(w) * spp;
  }
}

std::string_view ToString(Fallback f) {
  static constexpr std::string_view kNames[kFallbackCount] = {
      "tir", "miss", "outside_domain", "no_exit", "inside", "negative_thickness"};
  return kNames[int(f)];
}

std::string_view ToString(LensPath p) {
  static constexpr std::string_view kNames[kLensPathCount] = {"flat", "concentric", "thin_shell",
                                                              "quadric"};
  return kNames[int(p)];
}

namespace {

float Finite(float v) {
  return std::isfinite(v) ? v : 0.0f;
}

}  // namespace

std::vector<std::string> FrameChannels(const RenderSettings& settings) {
  std::vector<std::string> names = {"R", "G", "B", "A"};
  if (settings.aov_depth) names.push_back("Z");
  if (settings.aov_normal) names.insert(names.end(), {"N.X", "N.Y", "N.Z"});
  if (settings.aov_id) names.push_back("id");
  if (settings.aov_uv) names.insert(names.end(), {"uv.U", "uv.V"});
  if (settings.aov_lens)
    names.insert(names.end(), {"lens.d", "lens.rho1", "lens.rho2", "lens.status", "lens.layers"});
  return names;
}

void StorePixel(const RenderSettings& settings, const PixelSums& p, float* out) {
  const float inv_spp = 1.0f / float(settings.spp);
  int c = 0;
  out[c++] = Finite(p.color.r * inv_spp);
  out[c++] = Finite(p.color.g * inv_spp);
  out[c++] = Finite(p.color.b * inv_spp);
  out[c++] = p.coverage * inv_spp;
  if (settings.aov_depth) out[c++] = Finite(p.depth);
  if (settings.aov_normal) {
    const glm::vec3 nm = p.coverage > 0 ? p.normal / p.coverage : glm::vec3(0);
    out[c++] = Finite(nm.x);
    out[c++] = Finite(nm.y);
    out[c++] = Finite(nm.z);
  }
  if (settings.aov_id) out[c++] = float(p.id);
  if (settings.aov_uv) {
    const glm::dvec2 uv = p.uv_samples > 0 ? p.uv / double(p.uv_samples) : glm::dvec2(0);
    out[c++] = Finite(float(uv.x));
    out[c++] = Finite(float(uv.y));
  }
  if (settings.aov_lens) {
    const glm::vec3 l = p.glass > 0 ? p.lens / p.glass : glm::vec3(0);
    out[c++] = Finite(l.x);
    out[c++] = Finite(l.y);
    out[c++] = Finite(l.z);
    out[c++] = p.glass > 0 ? p.fell_back / p.glass : 0.0f;
    out[c++] = p.glass > 0 ? p.layers / p.glass : 0.0f;
  }
}

}  // namespace lensmap::render
