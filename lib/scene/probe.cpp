// lensmap scene — the near field's lookup: a ray against a distance probe by the method of
// distance impostors (probe.h), seen from the probe point o.
//
// The ray q(alpha) = p + t s - o is parametrised by the angle alpha it has swept as seen from o:
// e0 = q0 / |q0|, e1 the unit component of s orthogonal to e0, theta = angle(e0, s),
// dir(alpha) = cos(alpha) e0 + sin(alpha) e1 and, by the law of sines,
// |q(alpha)| = |q0| sin(theta) / sin(theta - alpha), alpha in [0, theta] (theta: the point at
// infinity). Everything is in inverse distances scaled by |q0|, so the point at infinity is 0:
// i(alpha) = |q0| / |q(alpha)| = cos(alpha) - cot(theta) sin(alpha), and
// g(alpha) = i(alpha) - |q0| / D(dir(alpha)), D the stored radial distance (1/D bilinear on the
// cube, 0 where the environment was seen). g > 0: the ray point is in front of the stored
// surface; the first + -> - change of sign is the hit.
//
// A ray point is kept as the homogeneous pair (dir, i): the point o + |q0| dir / i. Any positive
// combination of two such pairs of the same ray is again a point of the ray between them, so the
// secant refinement combines the bracket's ends with the secant weights (no trigonometry, and
// exact next to the point at infinity, where 1 - lambda would cancel).
#include "scene/probe.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/fastmath.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"

namespace lensmap::scene {

namespace {

// Linear search: about one step per texel angle ((pi/2)/N) swept, at most kMaxLinearSteps.
// See TraceProbe's comment for the choice.
constexpr int kMaxLinearSteps = 16;
// Secant (Illinois) iterations after the bracket is found.
constexpr int kMaxSecantSteps = 8;
// Converged when |g| <= kTolerance * i: the ray point's distance from o is within a relative
// 1e-5 of the stored distance in its direction.
constexpr double kTolerance = 1e-5;
// A bracket narrower than this fraction of a texel angle with the residual still above the
// tolerance straddles a jump of the stored distance: unconverged.
constexpr double kMinBracketTexels = 1e-6;
// Rays within this sine of radial (through o or straight away from it) are looked up radially.
constexpr double kRadialSine = 1e-12;
// |q0| / D is clamped here so that g stays finite (the secant weights are ratios of g's).
constexpr double kMaxScaledInverse = 1e300;
// Stored distances below this (but positive) count as this: 1/Z stays finite.
constexpr float kMinDistance = 1e-30f;

inline float Finite(float v) { return std::isfinite(v) ? v : 0.0f; }

// 1/Z of a stored distance: 0 for +inf (the environment) and for what is not a positive number
// (NaN, 0, negative: nothing seen); a positive Z below kMinDistance counts as kMinDistance, so
// 1/Z stays finite.
inline double InverseDistance(float z) {
  return z > 0.0f && z < std::numeric_limits<float>::infinity()
             ? 1.0 / static_cast<double>(std::max(z, kMinDistance))
             : 0.0;
}

// The tap beyond a cube corner (no texel there): weight 0, nothing seen.
constexpr float kNoTexel[4] = {0.0f, 0.0f, 0.0f, std::numeric_limits<float>::infinity()};

// The seamless bilinear footprint of a direction (envmap::LocateBilinear: the texels and
// weights of envmap::SampleBilinear), the tap beyond a cube corner replaced by kNoTexel.
struct Footprint : envmap::BilinearFootprint {
  void Locate(const envmap::CubeMap& map, const glm::dvec3& dir) {
    static_cast<envmap::BilinearFootprint&>(*this) = envmap::LocateBilinear(map, dir);
    for (const float*& t : texel) {
      if (!t) t = kNoTexel;
    }
  }

  // 1/D, bilinear in the inverse distance (never in Z, which is +inf at the environment), over
  // a common denominator (one division). A Z that is not a positive number (NaN, 0, negative)
  // counts as nothing seen, as +inf does; a positive Z below kMinDistance as kMinDistance, so
  // 1/D stays finite. In double: the product of 4 floats in [1e-30, 3.4e38] is in range.
  double Inverse() const {
    double z[4], w[4];
    for (int k = 0; k < 4; ++k) {
      const float zk = texel[k][3];
      const bool seen = zk > 0.0f && zk < std::numeric_limits<float>::infinity();
      z[k] = !seen ? 1.0 : (zk < kMinDistance ? kMinDistance : zk);
      w[k] = seen ? weight[k] : 0.0;
    }
    const double z01 = z[0] * z[1], z23 = z[2] * z[3];
    return ((w[0] * z[1] + w[1] * z[0]) * z23 + (w[2] * z[3] + w[3] * z[2]) * z01) / (z01 * z23);
  }

  // Non-finite texel values count as 0.
  glm::vec3 Radiance() const {
    glm::vec3 rgb(0.0f);
    for (int k = 0; k < 4; ++k) {
      rgb += weight[k] * glm::vec3(Finite(texel[k][0]), Finite(texel[k][1]), Finite(texel[k][2]));
    }
    return {Finite(rgb.x), Finite(rgb.y), Finite(rgb.z)};
  }
};

// v / |v| and |v| without overflow or underflow; false for a zero vector.
inline bool Normalize(const glm::dvec3& v, glm::dvec3* unit, double* length) {
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m > 0.0)) return false;
  const glm::dvec3 u = v * (1.0 / m);
  const double l = glm::length(u);
  *unit = u * (1.0 / l);
  *length = m * l;
  return true;
}

inline bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

ProbeLookup Surface(ProbeHit hit, const Footprint& f, const glm::dvec3& point) {
  ProbeLookup r;
  r.hit = hit;
  r.radiance = f.Radiance();
  r.point = point;
  return r;
}

// The stored surface point in direction dir (unit) with inverse distance w > 0; o if that is not
// finite.
glm::dvec3 StoredPoint(const glm::dvec3& o, const glm::dvec3& dir, double w) {
  const glm::dvec3 x = o + dir * (1.0 / w);
  return Finite(x) ? x : o;
}

// The plain lookup in direction dir (unit), as from o itself.
ProbeLookup Plain(const DistanceProbe& probe, const glm::dvec3& dir) {
  Footprint f;
  f.Locate(probe.map, dir);
  const double w = f.Inverse();
  if (!(w > 0.0)) return {};
  return Surface(ProbeHit::surface, f, StoredPoint(probe.center, dir, w));
}

// sin and cos of x in [0, pi/2] (Taylor to x^13 / x^12: within 1e-8, then renormalised so the
// pair is a rotation; the step's exact size does not matter, only that it is one).
inline void SinCos(double x, double* s, double* c) {
  const double m = -x * x;
  double sn = 1.0 / 6227020800.0, cs = 1.0 / 479001600.0;
  for (const double k : {1.0 / 39916800.0, 1.0 / 362880.0, 1.0 / 5040.0, 1.0 / 120.0, 1.0 / 6.0})
    sn = sn * m + k;
  for (const double k : {1.0 / 3628800.0, 1.0 / 40320.0, 1.0 / 720.0, 1.0 / 24.0, 0.5})
    cs = cs * m + k;
  sn = (sn * m + 1.0) * x;
  cs = cs * m + 1.0;
  const double r = 1.0 / std::sqrt(sn * sn + cs * cs);
  *s = sn * r;
  *c = cs * r;
}

// The stored Z of the texel whose cell contains direction d (envmap::DirectionToCubeTexel's
// texel; s, t >= 0, so truncation is floor).
inline const float* NearestZ(const envmap::CubeMap& map, const glm::dvec3& d) {
  const envmap::CubeCoord c = envmap::DirectionToCubeTexel(d);
  const int n = map.size;
  const int col = std::min(static_cast<int>(c.s * n), n - 1);
  const int row = std::min(static_cast<int>(c.t * n), n - 1);
  return map.texel(c.face, col, row) + 3;
}

// A ray point (dir unit, i = |q0| / |q|) and g there.
struct RayPoint {
  glm::dvec3 dir;
  double i;
  double g;
};

}  // namespace

// The linear search takes one step per texel angle (pi/2)/N swept where theta is small (a ray
// nearly radial from o crosses few texels), else kMaxLinearSteps = 16 steps of theta / 16
// (under 11.25 degrees). A part of the stored surface narrower than a step, as swept along the
// ray from o, can be stepped over (the search then finds a later crossing, or none); a surface
// further from o than |q0| / sin(theta / 16) is found whatever its extent, since all of it lies
// in the last step. Measured on a floor and a box 0.6 from o at N = 256, rays from points
// within 0.4 of o (tests/probe_test.cpp, bench/probe_bench.cpp): of the hits visible from o,
// 8 steps miss 0.72% (near the box's corners), 12 steps 0.42%, 16 steps 0.32%, 32 steps 0.15%,
// for 0.70, 0.85, 1 and 1.6 times the instructions of 16 steps. A lookup reads at most 15
// single texels, 17 bilinear footprints (typically 3) and 8 more in the refinement.
ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  const envmap::CubeMap& map = probe.map;
  if (map.size < 1 || map.channels != 4) return {};
  for (const auto& face : map.faces) {
    if (face.size() != map.face_floats()) return {};
  }
  const glm::dvec3& o = probe.center;
  if (!Finite(p) || !Finite(s) || !Finite(o)) return {};
  glm::dvec3 sd, e0;
  double s_len, r0;
  if (!Normalize(s, &sd, &s_len)) return {};
  const glm::dvec3 q0 = p - o;
  if (!Finite(q0)) return {};
  if (!Normalize(q0, &e0, &r0) || r0 < 1e-300) return Plain(probe, sd);
  if (!std::isfinite(r0)) return {};

  const double cos_t = std::clamp(glm::dot(sd, e0), -1.0, 1.0);
  const glm::dvec3 perp = sd - cos_t * e0;
  const double sin_t = glm::length(perp);
  // p behind the stored surface as seen from o (g(0) = 1 - |q0| / D(e0) <= 0): no crossing to
  // look for; the radiance of the stored surface in direction e0, unconverged.
  auto behind = [&](const Footprint& f0, double w0) {
    return Surface(ProbeHit::unconverged, f0, StoredPoint(o, e0, w0));
  };
  if (sin_t <= kRadialSine) {
    // Radially away from o: the stored surface in direction e0 = s, if beyond p. Through o:
    // nothing in front of p along e0 (if nothing is behind it), then the plain lookup along s.
    Footprint f0;
    f0.Locate(map, e0);
    const double w0 = f0.Inverse();
    if (r0 * w0 >= 1.0) return behind(f0, w0);
    if (cos_t < 0.0) return Plain(probe, sd);
    if (!(w0 > 0.0)) return {};
    return Surface(ProbeHit::surface, f0, StoredPoint(o, e0, w0));
  }
  const double inv_sin_t = 1.0 / sin_t;
  const glm::dvec3 e1 = perp * inv_sin_t;
  const double cot_t = cos_t * inv_sin_t;
  // theta within 4e-7 rad (FastAtan2 in float) is enough: the samples need only lie in
  // [0, theta), i(alpha) and dir(alpha) are exact for whatever alpha they are at.
  const double theta = FastAtan2(static_cast<float>(sin_t), static_cast<float>(cos_t));
  const double texels = theta * (map.size * (2.0 / std::numbers::pi));
  const int steps =
      texels < kMaxLinearSteps ? std::max(1, static_cast<int>(texels) + 1) : kMaxLinearSteps;

  // The linear search's points, uniform in alpha from e0 (alpha = 0, i = 1) to s (alpha =
  // theta, i = 0), by rotations of one step.
  glm::dvec3 dirs[kMaxLinearSteps + 1];
  double inv[kMaxLinearSteps + 1];
  dirs[0] = e0, inv[0] = 1.0;
  dirs[steps] = sd, inv[steps] = 0.0;
  double sin_step, cos_step;
  SinCos(theta / steps, &sin_step, &cos_step);
  double ca = 1.0, sa = 0.0;
  for (int k = 1; k < steps; ++k) {
    const double c = ca * cos_step - sa * sin_step;
    sa = sa * cos_step + ca * sin_step;
    ca = c;
    dirs[k] = ca * e0 + sa * e1;
    inv[k] = ca - cot_t * sa;
  }
  auto g_of = [&](const Footprint& f, double i) {
    return i - std::min(r0 * f.Inverse(), kMaxScaledInverse);
  };
  // The search proper reads one texel per sample (the nearest, prefetched: the reads overlap);
  // where it finds g <= 0 the bilinear g decides, and the bracket's ends are bilinear, so the
  // refinement runs on the bilinear surface (a sample's nearest and bilinear g differ only
  // within a texel of the crossing or of a jump of the stored distance).
  const float* nearest[kMaxLinearSteps + 1];
  for (int k = 1; k < steps; ++k) {
    nearest[k] = NearestZ(map, dirs[k]);
    __builtin_prefetch(nearest[k]);
  }
  // The bilinear g at sample j, located on demand.
  Footprint fp[kMaxLinearSteps + 1];
  double gb[kMaxLinearSteps + 1];
  bool have[kMaxLinearSteps + 1] = {};
  auto bilinear = [&](int j) {
    if (!have[j]) {
      fp[j].Locate(map, dirs[j]);
      gb[j] = g_of(fp[j], inv[j]);
      have[j] = true;
    }
    return gb[j];
  };
  if (bilinear(0) <= 0.0) return behind(fp[0], fp[0].Inverse());
  int hit = -1;
  for (int k = 1; k < steps && hit < 0; ++k) {
    const double w = InverseDistance(*nearest[k]);
    if (inv[k] - std::min(r0 * w, kMaxScaledInverse) <= 0.0 && bilinear(k) <= 0.0) hit = k;
  }
  if (hit < 0) {
    // At alpha = theta, g = -|q0| / D(s): 0 (no crossing) where s sees the environment.
    bilinear(steps);
    if (!(fp[steps].Inverse() > 0.0)) return {};
    hit = steps;
  }
  // The last sample in front (bilinear); g(0) > 0 ends the walk.
  int before = hit - 1;
  while (bilinear(before) <= 0.0) hit = before--;
  RayPoint a{dirs[before], inv[before], gb[before]}, b{dirs[hit], inv[hit], gb[hit]};

  // Illinois (regula falsi, the retained end's g halved when the same end is kept twice) in the
  // bracket g(a) > 0 >= g(b), on the homogeneous ray points.
  Footprint f = fp[hit];
  RayPoint x = b;
  bool converged = b.g == 0.0;
  int side = 0;
  const double min_bracket = kMinBracketTexels * 0.5 * std::numbers::pi / map.size;
  for (int it = 0; it < kMaxSecantSteps && !converged; ++it) {
    const double inv_den = 1.0 / (a.g - b.g);
    const double wa = -b.g * inv_den, wb = a.g * inv_den;
    const glm::dvec3 d = wa * a.dir + wb * b.dir;
    const double inv_len = 1.0 / glm::length(d);
    x.dir = d * inv_len;
    x.i = (wa * a.i + wb * b.i) * inv_len;
    f.Locate(map, x.dir);
    x.g = g_of(f, x.i);
    if (std::abs(x.g) <= kTolerance * x.i) {
      converged = true;
      break;
    }
    if (x.g < 0.0) {
      b = x;
      if (side < 0) a.g *= 0.5;
      side = -1;
    } else {
      a = x;
      if (side > 0) b.g *= 0.5;
      side = 1;
    }
    if (glm::length(a.dir - b.dir) < min_bracket) break;
  }
  // The ray point o + |q0| dir / i; at i = 0 (r0 / D below double range, only for p at o to
  // within 1e-300 of the scene's scale) the stored point.
  glm::dvec3 point = x.i > 0.0 ? o + x.dir * (r0 / x.i) : o;
  if (!(x.i > 0.0) || !Finite(point)) {
    const double w = f.Inverse();
    point = w > 0.0 ? StoredPoint(o, x.dir, w) : o;
  }
  return Surface(converged ? ProbeHit::surface : ProbeHit::unconverged, f, point);
}

}  // namespace lensmap::scene
