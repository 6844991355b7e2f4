#include "optics/stability.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace lensmap::optics {
namespace {

using LD = long double;
using V3 = Vec3<LD>;

// SplitMix64: a small, portable, seeded generator (the sweep must be the same everywhere).
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  LD uniform(LD lo, LD hi) { return lo + (hi - lo) * LD(next() >> 11) * LD(0x1.0p-53); }
};

// A ray in the lens frame at height h in direction angle theta from the axis, azimuth phi,
// starting on the plane z = 0 at azimuth psi.
Ray<LD> polar_ray(LD h, LD psi, LD theta, LD phi) {
  return {V3(h * std::cos(psi), h * std::sin(psi), 0),
          V3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta))};
}

// A bundle of random rays within height h_max and angle theta_max of the axis.
std::vector<Ray<LD>> bundle(std::uint64_t seed, int n, LD h_max, LD theta_max) {
  Rng rng{seed};
  std::vector<Ray<LD>> rays;
  rays.reserve(n);
  for (int i = 0; i < n; ++i) {
    const LD h = h_max * std::sqrt(rng.uniform(0, 1));
    rays.push_back(polar_ray(h, rng.uniform(0, 2 * LD(M_PI)), rng.uniform(0, theta_max),
                             rng.uniform(0, 2 * LD(M_PI))));
  }
  return rays;
}

std::string fmt(LD x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", double(x));
  return buf;
}

}  // namespace

std::vector<StabilityCase> stability_cases() {
  std::vector<StabilityCase> cases;
  const LD pi = LD(M_PI);
  const Lens<LD> biconvex{LD(0.5), LD(-0.5), LD(0.4), LD(1.5), LD(1)};

  // Grazing incidence on a plate, 0 to 90 degrees (90 exactly cannot enter).
  {
    StabilityCase c{"grazing_plate", {0, 0, 1, 1.5, 1}, {}, 1};
    for (int i = 0; i <= 180; ++i) {
      const LD theta = (pi / 2) * LD(i) / 180;
      c.rays.push_back(polar_ray(0.3L, 0, theta, 0));
    }
    for (int k = 1; k <= 12; ++k) c.rays.push_back(polar_ray(0.3L, 0, pi / 2 - std::pow(10.0L, -k), 0));
    cases.push_back(std::move(c));
  }
  // Grazing incidence on a sphere: axis-parallel rays approaching the rim (incidence -> 90).
  {
    StabilityCase c{"grazing_sphere", {1, -1, 1.5, 1.5, 1}, {}, 1};
    for (int k = 0; k <= 14; ++k) {
      const LD h = 1 - std::pow(10.0L, -k) * 0.5L;
      c.rays.push_back(polar_ray(h, 0.3L, 0, 0));
      c.rays.push_back(polar_ray(h, 1.1L, 1e-3L, 0.2L));
    }
    cases.push_back(std::move(c));
  }
  // Critical angle at the entry of a low-index lens (an air bubble in glass: the lens index is
  // 1, the outside 1.5): rays at and within 1e-12 (relative) of the critical angle.
  for (const LD rho : {LD(0), LD(0.2)}) {
    StabilityCase c{"critical_angle_" + std::string(rho == 0 ? "plate" : "sphere"),
                    {rho, -rho, 0.5, 1, 1.5}, {}, 1};
    const LD theta_c = std::asin(LD(1) / LD(1.5));
    for (int k = 4; k <= 13; ++k) {
      for (const LD sgn : {LD(-1), LD(1)}) {
        c.rays.push_back(polar_ray(0, 0, theta_c * (1 + sgn * std::pow(10.0L, -k)), 0.4L));
      }
    }
    c.rays.push_back(polar_ray(0, 0, theta_c, 0.4L));
    cases.push_back(std::move(c));
  }
  // Indices, including nu = 1 (no interface) and just above it, and below 1.
  for (const LD nu : {LD(1), LD(1) + LD(1e-9), LD(1.0001), LD(1.5), LD(2.42), LD(4), LD(0.75)}) {
    Lens<LD> lens = biconvex;
    lens.nu = nu;
    cases.push_back({"index_" + fmt(nu), lens, bundle(11, 200, 0.8L, 0.35L), 1});
  }
  // Curvature relative to the ray height h = 1: rho h from 0 and +-1e-12 to +-1e6.
  for (const LD rh : {LD(0), LD(1e-12), LD(1e-6), LD(1e-3), LD(0.5), LD(1), LD(1e3), LD(1e6)}) {
    for (const LD sgn : {LD(1), LD(-1)}) {
      if (rh == 0 && sgn < 0) continue;
      const LD rho = sgn * rh;
      cases.push_back({"curvature_" + fmt(rho), {rho, -rho, 0.2, 1.5, 1},
                       bundle(23, 120, 1, 0.2L), 1});
    }
  }
  // Thickness from 0 to 1e6 (h ~ 1).
  for (const LD d : {LD(0), LD(1e-6), LD(1), LD(1e3), LD(1e6)}) {
    cases.push_back({"thickness_" + fmt(d), {0.1, -0.05, d, 1.5, 1},
                     bundle(37, 120, 1, 0.1L), std::max(LD(1), d)});
  }
  // Rays tangent to the first sphere (R = 1) and beyond its rim.
  {
    StabilityCase c{"tangent_and_rim", {1, -1, 2, 1.5, 1}, {}, 1};
    for (const LD h : {LD(1) - LD(1e-12), LD(1), LD(1) + LD(1e-12), LD(1.5), LD(10)}) {
      c.rays.push_back(polar_ray(h, 0.7L, 0, 0));
    }
    // Oblique rays grazing the sphere's silhouette.
    for (int k = 0; k <= 10; ++k) c.rays.push_back(polar_ray(0.9L, 0, 0.3L + 0.05L * k, pi));
    cases.push_back(std::move(c));
  }
  // Concentric surfaces: a ball lens (both centres at z = 1) and a concentric meniscus.
  cases.push_back({"concentric_ball", {1, -1, 2, 1.5, 1}, bundle(41, 200, 0.9L, 0.3L), 1});
  cases.push_back({"concentric_meniscus", {1, LD(1) / LD(0.8), 0.2, 1.5, 1},
                   bundle(43, 200, 0.6L, 0.2L), 1});
  // Every length scaled by 1e-6 and by 1e6.
  for (const LD s : {LD(1e-6), LD(1e6)}) {
    Lens<LD> lens = biconvex;
    lens.rho1 /= s;
    lens.rho2 /= s;
    lens.d *= s;
    std::vector<Ray<LD>> rays = bundle(53, 200, 0.8L, 0.35L);
    for (Ray<LD>& r : rays) r.origin *= s;
    cases.push_back({"scaled_" + fmt(s), lens, std::move(rays), s});
  }
  // World-frame rays about random axes and vertices (Procedure 3 round trips).
  {
    Rng rng{61};
    for (int k = 0; k < 3; ++k) {
      StabilityCase c{"world_frame_" + std::to_string(k), biconvex, {}, 1};
      c.world = true;
      c.axis = V3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      c.vertex = V3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
      const auto frame = LensFrame<LD>::make(c.axis, c.vertex);
      for (const Ray<LD>& r : bundle(71 + k, 100, 0.8L, 0.35L)) {
        c.rays.push_back({frame->to_world_point(r.origin), frame->to_world_direction(r.direction)});
      }
      c.scale = 5;
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

namespace {

template <class T>
bool finite3(const Vec3<T>& v) {
  return std::isfinite(double(v.x)) && std::isfinite(double(v.y)) && std::isfinite(double(v.z));
}

template <class T>
Traced<T> run_one(const StabilityCase& c, Model model, const Ray<T>& ray) {
  const Lens<T> lens = c.lens.as<T>();
  if (!c.world) return trace(lens, model, ray);
  const auto frame = LensFrame<T>::make(Vec3<T>(c.axis), Vec3<T>(c.vertex));
  return trace_world(lens, model, *frame, ray);
}

// The conditioning of an exact trace of this ray: kappa = max(1, max over the two
// refractions of 1/cos^2(theta_t)), theta_t the angle of the refracted ray to the normal. Near
// the critical angle the outgoing ray (and, inside, the transfer to the next vertex plane)
// changes by O(kappa) for an O(1) relative change of an intermediate, so no algorithm in
// precision eps can do better than about eps * kappa.
LD exact_condition(const StabilityCase& c, const Ray<LD>& ray) {
  Ray<LD> local = ray;
  if (c.world) {
    const auto frame = LensFrame<LD>::make(c.axis, c.vertex);
    local = {frame->to_lens_point(ray.origin), frame->to_lens_direction(ray.direction)};
  }
  const detail::Incident<LD> in = detail::incident(local, c.lens.nu_out);
  if (!in.valid) return 1;
  LD kappa = 1;
  const auto surfaces = lens_surfaces(c.lens);
  Vec2<LD> A = in.A, S = in.S;
  LD zeta = in.zeta, nu = c.lens.nu_out;
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    const SurfaceHit<LD> h = trace_surface(surfaces[i].rho, A, S, zeta, nu, surfaces[i].nu_after);
    if (h.status != Status::ok) break;
    // q' = o.s' with the inner normal o = (-rho P, 1 - rho z).
    const LD rho = surfaces[i].rho;
    const LD qp = -rho * dot(h.P, h.S) + (1 - rho * h.z) * h.zeta;
    const LD cos_t = qp / surfaces[i].nu_after;
    kappa = std::max(kappa, cos_t > 0 ? 1 / (cos_t * cos_t) : LD(1e30));
    if (!(h.zeta > 0)) break;
    A = h.P + ((surfaces[i].gap_after - h.z) / h.zeta) * h.S;
    S = h.S;
    zeta = h.zeta;
    nu = surfaces[i].nu_after;
  }
  return kappa;
}

template <class T>
StabilityRow run_case(const StabilityCase& c, Model model, const char* precision) {
  StabilityRow row;
  row.name = c.name;
  row.model = model;
  row.precision = precision;
  row.rays = int(c.rays.size());
  std::vector<double> errors;
  for (const Ray<LD>& r : c.rays) {
    // The same inputs for both: the rays rounded to T.
    const Ray<T> rt{Vec3<T>(r.origin), Vec3<T>(r.direction)};
    const Ray<LD> rl{V3(rt.origin), V3(rt.direction)};
    const Traced<T> t = run_one<T>(c, model, rt);
    const Traced<LD> ref = run_one<LD>(c, model, rl);
    row.status_counts[int(t.status)]++;
    if (!finite3(t.origin) || !finite3(t.direction) || !finite3(ref.origin) ||
        !finite3(ref.direction)) {
      row.non_finite++;
      continue;
    }
    if (t.status != ref.status) {
      row.status_mismatches++;
      continue;
    }
    if (t.status != Status::ok) continue;
    const LD dir_err = length(V3(t.direction) - ref.direction);
    const LD scale = std::max(c.scale, length(ref.origin));
    const LD org_err = length(V3(t.origin) - ref.origin) / scale;
    const double err = double(std::max(dir_err, org_err));
    errors.push_back(err);
    if (model == Model::exact) {
      const double kappa = double(exact_condition(c, rl));
      row.max_condition = std::max(row.max_condition, kappa);
      row.max_scaled_error = std::max(row.max_scaled_error, err / kappa);
    }
  }
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    row.max_error = errors.back();
    const std::size_t n = errors.size();
    row.median_error = n % 2 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  }
  if (model == Model::exact && std::string(precision) == "double") row.bound = kExactDoubleBound;
  row.passed = row.non_finite == 0 && (row.bound == 0 || row.max_scaled_error <= row.bound);
  return row;
}

}  // namespace

StabilityReport run_stability(const std::vector<StabilityCase>& cases) {
  StabilityReport report;
  for (const StabilityCase& c : cases) {
    for (Model m : kAllModels) {
      for (int p = 0; p < 2; ++p) {
        StabilityRow row = p == 0 ? run_case<float>(c, m, "float") : run_case<double>(c, m, "double");
        report.non_finite += row.non_finite;
        report.passed = report.passed && row.passed;
        report.rows.push_back(std::move(row));
      }
    }
  }
  return report;
}

}  // namespace lensmap::optics
