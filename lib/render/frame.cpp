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

double ToUnit(std::uint64_t bits) { return double(bits >> 11) * 0x1.0p-53; }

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
  return {((s % gx) + ToUnit(h1)) / gx, ((s / gx) + ToUnit(h2)) / gy};
}

void SamplePositions(int x0, int y0, int x1, int y1, int spp, std::int64_t* fx,
                     std::int64_t* fy) {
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
  std::vector<std::uint64_t> of_s(static_cast<std::size_t>(spp));
  for (int s = 0; s < spp; ++s) of_s[s] = Mix(0x9E3779B97F4A7C15ull * std::uint64_t(s + 1));
  for (int py = y0; py < y1; ++py)
    for (int px = x0; px < x1; ++px) {
      const std::uint64_t of_pixel =
          Mix((std::uint64_t(std::uint32_t(px)) << 32) ^ std::uint32_t(py));
      for (int s = 0; s < spp; ++s, ++k) {
        const std::uint64_t key = of_pixel ^ of_s[s];
        const std::uint64_t h1 = Mix(key), h2 = Mix(key ^ 0xD1B54A32D192ED03ull);
        fx[k] = ToFixed(px + ((s % gx) + ToUnit(h1)) / gx);
        fy[k] = ToFixed(py + ((s / gx) + ToUnit(h2)) / gy);
      }
    }
}

std::string_view ToString(Fallback f) {
  static constexpr std::string_view kNames[kFallbackCount] = {
      "tir", "miss", "outside_domain", "flat", "concentric", "no_exit", "inside",
      "negative_thickness", "thin_shell", "quadric"};
  return kNames[int(f)];
}

namespace {

float Finite(float v) { return std::isfinite(v) ? v : 0.0f; }

}  // namespace

std::vector<std::string> FrameChannels(const RenderSettings& settings) {
  std::vector<std::string> names = {"R", "G", "B", "A"};
  if (settings.aov_depth) names.push_back("Z");
  if (settings.aov_normal) names.insert(names.end(), {"N.X", "N.Y", "N.Z"});
  if (settings.aov_id) names.push_back("id");
  if (settings.aov_uv) names.insert(names.end(), {"uv.U", "uv.V"});
  if (settings.aov_lens)
    names.insert(names.end(),
                 {"lens.d", "lens.rho1", "lens.rho2", "lens.status", "lens.layers"});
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
