// lensmap compare — error and cost metrics of a refraction model against the reference.
//
// Pure functions on plain arrays (no image I/O): the image error over a mask of pixels, the
// angular error of refracted directions, nearest-rank percentiles, the Pareto front of
// (run time, error) points and the colour ramp of the heat maps.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace lensmap::compare {

// The error of an image against a reference over the masked pixels, in linear RGB (the first
// three channels of each image).
struct ImageError {
  long long pixels = 0;  // masked pixels
  double rmse = 0;       // sqrt(sum of squared channel differences / (3 pixels))
  double mae = 0;        // sum of absolute channel differences / (3 pixels)
  double peak = 0;       // the largest reference channel value over the masked pixels
  // 20 log10(peak / rmse); +infinity when rmse = 0 (identical), 0 when there is no pixel.
  double psnr_db = 0;
};

// `test` and `ref` hold `mask.size()` pixels of `test_channels` / `ref_channels` floats each
// (at least 3); a pixel counts where mask[i] != 0. Non-finite test values count as an error
// of the reference value itself (the difference is taken against 0).
ImageError ComputeImageError(std::span<const float> test, int test_channels,
                             std::span<const float> ref, int ref_channels,
                             std::span<const std::uint8_t> mask);

// The angle in degrees between two non-zero vectors (need not be unit), computed as
// atan2(|a x b|, a . b): accurate for tiny and for near-opposite angles.
double AngleDeg(const glm::dvec3& a, const glm::dvec3& b);

// Statistics of a set of values (angles, in the units given).
struct Stats {
  long long count = 0;
  double mean = 0;
  double p95 = 0;  // the nearest-rank 95th percentile: sorted[ceil(0.95 count) - 1]
  double max = 0;
};

// The nearest-rank percentile p in (0, 100] of `values`: the smallest value with at least p%
// of the values at or below it, sorted[ceil(p / 100 * n) - 1]; 0 for no values.
double NearestRankPercentile(std::vector<double> values, double p);

// Mean, nearest-rank p95 and max; all zero for no values.
Stats ComputeStats(const std::vector<double>& values);

// The angle between `test[i]` and `ref[i]` for every pixel where both are non-zero.
// `per_pixel` (optional) receives one value per pixel: the angle there, 0 elsewhere.
// `valid` (optional) receives 1 where an angle was taken, 0 elsewhere.
Stats AngleErrors(std::span<const glm::vec3> test, std::span<const glm::vec3> ref,
                  std::vector<float>* per_pixel = nullptr,
                  std::vector<std::uint8_t>* valid = nullptr);

// Counts the non-finite values.
long long CountNonFinite(std::span<const float> values);

// A point of the cost-error plane.
struct CostError {
  double seconds = 0;
  double error = 0;
};

// The indices of the Pareto-optimal points (minimising both time and error), in order of
// increasing time (hence decreasing error). A point is dropped when another is no slower and
// no worse, and better in one; of identical points the first is kept. Points with a
// non-finite coordinate are never on the front.
std::vector<int> ParetoFront(std::span<const CostError> points);

// The median of the values (the mean of the two middle ones for an even count); 0 for none.
double Median(std::vector<double> values);

// A perceptual colour ramp (viridis, 9 control points, linearly interpolated) at t in [0, 1]
// (clamped), as sRGB-encoded values in [0, 1].
glm::vec3 RampSrgb(double t);
// The sRGB transfer function's inverse: sRGB-encoded [0, 1] to linear.
float SrgbToLinear(float v);
// The sRGB transfer function: linear [0, 1] to sRGB-encoded.
float LinearToSrgb(float v);

}  // namespace lensmap::compare
