#include "compare/metrics.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace lensmap::compare {

ImageError ComputeImageError(std::span<const float> test, int test_channels,
                             std::span<const float> ref, int ref_channels,
                             std::span<const std::uint8_t> mask) {
  ImageError e;
  double sq = 0, ab = 0;
  const std::size_t n = mask.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    ++e.pixels;
    for (int c = 0; c < 3; ++c) {
      const double r = ref[i * ref_channels + c];
      double t = test[i * test_channels + c];
      if (!std::isfinite(t)) t = 0;
      const double d = t - r;
      sq += d * d;
      ab += std::abs(d);
      if (std::isfinite(r)) e.peak = std::max(e.peak, r);
    }
  }
  if (e.pixels == 0) return e;
  const double count = 3.0 * double(e.pixels);
  e.rmse = std::sqrt(sq / count);
  e.mae = ab / count;
  e.psnr_db =
      e.rmse > 0 ? 20.0 * std::log10(e.peak / e.rmse) : std::numeric_limits<double>::infinity();
  return e;
}

double AngleDeg(const glm::dvec3& a, const glm::dvec3& b) {
  const double s = glm::length(glm::cross(a, b));
  const double c = glm::dot(a, b);
  return std::atan2(s, c) * (180.0 / 3.14159265358979323846);
}

double NearestRankPercentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  const std::size_t n = values.size();
  std::size_t rank = std::size_t(std::ceil(p / 100.0 * double(n) - 1e-9));
  rank = std::clamp<std::size_t>(rank, 1, n);
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(rank - 1), values.end());
  return values[rank - 1];
}

Stats ComputeStats(const std::vector<double>& values) {
  Stats s;
  s.count = (long long)values.size();
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / double(values.size());
  s.max = *std::max_element(values.begin(), values.end());
  s.p95 = NearestRankPercentile(values, 95);
  return s;
}

Stats AngleErrors(std::span<const glm::vec3> test, std::span<const glm::vec3> ref,
                  std::vector<float>* per_pixel, std::vector<std::uint8_t>* valid) {
  const std::size_t n = std::min(test.size(), ref.size());
  if (per_pixel) per_pixel->assign(ref.size(), 0.0f);
  if (valid) valid->assign(ref.size(), 0);
  std::vector<double> angles;
  angles.reserve(n);
  const glm::vec3 zero(0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    if (test[i] == zero || ref[i] == zero) continue;
    const double a = AngleDeg(glm::dvec3(test[i]), glm::dvec3(ref[i]));
    if (!std::isfinite(a)) continue;
    angles.push_back(a);
    if (per_pixel) (*per_pixel)[i] = float(a);
    if (valid) (*valid)[i] = 1;
  }
  return ComputeStats(angles);
}

long long CountNonFinite(std::span<const float> values) {
  long long n = 0;
  for (float v : values) n += !std::isfinite(v);
  return n;
}

std::vector<int> ParetoFront(std::span<const CostError> points) {
  std::vector<int> order;
  for (int i = 0; i < int(points.size()); ++i)
    if (std::isfinite(points[i].seconds) && std::isfinite(points[i].error)) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (points[a].seconds != points[b].seconds) return points[a].seconds < points[b].seconds;
    return points[a].error < points[b].error;
  });
  std::vector<int> front;
  double best = std::numeric_limits<double>::infinity();
  for (int i : order) {
    if (points[i].error < best) {
      front.push_back(i);
      best = points[i].error;
    }
  }
  return front;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

glm::vec3 RampSrgb(double t) {
  static const glm::vec3 kStops[9] = {{68, 1, 84},    {72, 40, 120},  {62, 73, 137},
                                      {49, 104, 142}, {38, 130, 142}, {31, 158, 137},
                                      {53, 183, 121}, {110, 206, 88}, {253, 231, 37}};
  if (!std::isfinite(t)) t = 1;
  t = std::clamp(t, 0.0, 1.0) * 8.0;
  const int i = std::min(int(t), 7);
  const float f = float(t - i);
  return ((1.0f - f) * kStops[i] + f * kStops[i + 1]) / 255.0f;
}

float SrgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float v) {
  return v <= 0.0031308f ? v * 12.92f : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
}

}  // namespace lensmap::compare
