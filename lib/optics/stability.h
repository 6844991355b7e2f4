// lensmap optics — the stability sweep: stiff and extreme cases, every model, float and
// double, measured against the same model evaluated in long double on the same inputs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "optics/frame.h"

namespace lensmap::optics {

// One ray of the sweep with its own lens: a length scale for origin errors, and whether the ray
// is given in world space (then `axis` and `vertex` place the lens).
struct StabilitySample {
  Lens<long double> lens;
  Ray<long double> ray;
  long double scale = 1;  // origin errors are divided by max(scale, |reference origin|)
  bool world = false;
  Vec3<long double> axis{0, 0, 1};
  Vec3<long double> vertex{0, 0, 0};
};

// One case of the sweep: a lens and a bundle of rays, or (when `draw` is set) `count` random
// samples, sample i being draw(i), each with its own lens.
struct StabilityCase {
  std::string name;
  Lens<long double> lens;
  std::vector<Ray<long double>> rays;
  long double scale = 1;  // origin errors are divided by max(scale, |reference origin|)
  bool world = false;
  Vec3<long double> axis{0, 0, 1};
  Vec3<long double> vertex{0, 0, 0};
  std::size_t count = 0;
  std::function<StabilitySample(std::size_t)> draw{};

  std::size_t size() const { return draw ? count : rays.size(); }
  StabilitySample Sample(std::size_t i) const {
    return draw ? draw(i) : StabilitySample{lens, rays[i], scale, world, axis, vertex};
  }
};

// The built-in sweep (deterministic): grazing incidence up to 90 degrees, rays at and within
// 1e-12 of the critical angle, indices 1, 1 + 1e-9, 1.0001, 1.5, 2.42, 4 and below 1, curvature
// from 0 and +-1e-12 to +-1e6 relative to the ray height, thickness from 0 to 1e6, rays
// tangent to a sphere and beyond its rim, concentric surfaces, lengths scaled by 1e-6 and 1e6,
// and world-frame rays about random axes.
std::vector<StabilityCase> StabilityCases();

// The random sweep: seeded, the same on every run and machine for a seed. Each family below
// draws `rays_per_case` rays, each with its own lens: overall length scale L = 10^U(-9, 9); ray
// height h in (0, L], sometimes 0; curvatures +-10^U(-12, 12) / L and thickness 10^U(-12, 12) L,
// each exactly 0 sometimes; relative index nu / nu_out near 1 (1 +- 10^U(-12, -1)), below 1
// (0.5..1) and above (1..4), nu_out 1, 1.333, 1.5 or 1..2.5. The cases:
//   RandomLens            all of the above, angles 0..90 degrees to the axis;
//   random_near_one        nu / nu_out = 1 +- 10^U(-12, -1) or exactly 1;
//   random_grazing         rays at pi/2 - 10^U(-12, -1) rad to the normal at their entry
//                          point on surface 1;
//   random_critical_entry  nu < nu_out, rays at the critical angle to the entry normal times
//                          1 +- 10^U(-13, -2) (or exactly);
//   random_critical_exit   nu > nu_out, rays whose inside path meets the exit surface at the
//                          critical angle times 1 +- 10^U(-13, -2) (traced back in long double);
//   random_world           the RandomLens rays about random world axes (uniform, near +-z,
//                          in the plane z = 0) and vertices.
inline constexpr std::uint64_t kStabilitySeed = 1;
inline constexpr std::size_t kStabilityRandomRays = 170000;
std::vector<StabilityCase> RandomStabilityCases(std::uint64_t seed = kStabilitySeed,
                                                std::size_t rays_per_case = kStabilityRandomRays);

// The result of one case under one model in one precision.
struct StabilityRow {
  std::string name;
  Model model;
  std::string precision;  // "float" or "double"
  int rays = 0;
  double max_error = 0;                           // max over rays where both statuses are ok
  double median_error = 0;                        // median of the same
  std::array<int, kStatusCount> status_counts{};  // statuses of the tested precision
  int status_mismatches = 0;                      // rays whose status differs from the reference's
  int non_finite = 0;  // NaN or Inf in any output, tested precision or reference
  // Exact model only: the largest conditioning kappa of a ray in the case (see
  // kExactDoubleBound) and the largest error / kappa.
  double max_condition = 0;
  double max_scaled_error = 0;
  long long worst_ray = -1;  // index in the case of the ray with the largest (scaled) error
  double bound = 0;          // the bound max_scaled_error must meet; 0 = reported only
  bool passed = true;
};

struct StabilityReport {
  std::vector<StabilityRow> rows;
  long long rays = 0;  // distinct rays over the cases (each checked under every row)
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

// Runs every case under every model in float and double, on `threads` threads (0 = all cores;
// the report does not depend on it). The report fails when any output is non-finite or the
// exact model in double exceeds kExactDoubleBound. `progress`, when given, is called after each
// case (cases done, cases in all).
StabilityReport RunStability(const std::vector<StabilityCase>& cases, int threads = 0,
                             const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace lensmap::optics
