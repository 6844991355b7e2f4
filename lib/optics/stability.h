// lensmap optics — the stability sweep: stiff and extreme cases, every model, float and
// double, measured against the same model evaluated in long double on the same inputs.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "optics/frame.h"

namespace lensmap::optics {

// One case of the sweep: a lens, a bundle of rays, a length scale for origin errors, and
// whether the rays are given in world space (then `axis` and `vertex` place the lens).
struct StabilityCase {
  std::string name;
  Lens<long double> lens;
  std::vector<Ray<long double>> rays;
  long double scale = 1;  // origin errors are divided by max(scale, |reference origin|)
  bool world = false;
  Vec3<long double> axis{0, 0, 1};
  Vec3<long double> vertex{0, 0, 0};
};

// The built-in sweep (deterministic): grazing incidence up to 90 degrees, rays at and within
// 1e-12 of the critical angle, indices 1, 1 + 1e-9, 1.0001, 1.5, 2.42, 4 and below 1, curvature
// from 0 and +-1e-12 to +-1e6 relative to the ray height, thickness from 0 to 1e6, rays
// tangent to a sphere and beyond its rim, concentric surfaces, lengths scaled by 1e-6 and 1e6,
// and world-frame rays about random axes.
std::vector<StabilityCase> stability_cases();

// The result of one case under one model in one precision.
struct StabilityRow {
  std::string name;
  Model model;
  std::string precision;  // "float" or "double"
  int rays = 0;
  double max_error = 0;     // max over rays where both statuses are ok
  double median_error = 0;  // median of the same
  std::array<int, kStatusCount> status_counts{};  // statuses of the tested precision
  int status_mismatches = 0;  // rays whose status differs from the reference's
  int non_finite = 0;         // NaN or Inf in any output, tested precision or reference
  // Exact model only: the largest conditioning kappa of a ray in the case (see
  // kExactDoubleBound) and the largest error / kappa.
  double max_condition = 0;
  double max_scaled_error = 0;
  double bound = 0;  // the bound max_scaled_error must meet; 0 = reported only
  bool passed = true;
};

struct StabilityReport {
  std::vector<StabilityRow> rows;
  int non_finite = 0;
  bool passed = true;
};

// The bound the exact model meets in double. The error of a ray is
//   err = max(|dir - dir_ref|, |origin - origin_ref| / max(scale, |origin_ref|)),
// over rays that are ok in both precisions. Its conditioning is
//   kappa = max(1, max over the two refractions of 1 / cos^2(theta_t)),
// which grows without bound at the critical angle (where no algorithm in double can be
// accurate). The exact model in double meets err <= kExactDoubleBound * kappa on every ray.
inline constexpr double kExactDoubleBound = 1e-13;

// Runs every case under every model in float and double. The report fails when any output is
// non-finite or the exact model in double exceeds kExactDoubleBound.
StabilityReport run_stability(const std::vector<StabilityCase>& cases);

}  // namespace lensmap::optics
