// lensmap scene — the near field's search machinery, shared by the lookups of one layer
// (probe.cpp) and of several (probe_layers.cpp): the texel reads (with and without the
// acceleration data), the linear search's samples and the secant refinement. Internal to
// lib/scene; the method is described in probe.cpp.
#pragma once

#include <glm/geometric.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <utility>

#include "core/fastmath.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"

#include "scene/probe.h"

namespace lensmap::scene::probe_search {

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

// The coarse level (probe.h): its blocks' bounds cover the texels one beyond them (the bilinear
// taps reach one texel beyond the cell a direction is in); a block marks the grid cells within
// kGridSlack of its directions (the search locates its samples in float, within 1e-5 of the
// exact directions). Bounds are raised by a relative kBoundMargin: a bilinear 1/D is a convex
// combination of its taps' 1/Z, but over float weights whose sum may exceed 1 by a few float
// roundings (renormalised at cube corners).
constexpr int kBlockRing = 1;
constexpr double kGridSlack = 3e-5;
constexpr double kBoundMargin = 1e-6;

inline float Finite(float v) {
  return std::isfinite(v) ? v : 0.0f;
}

// A stored distance that saw a surface: a positive number below +inf (+inf is the environment;
// NaN, 0 and negatives count as nothing seen).
inline bool Seen(float z) {
  return z > 0.0f && z < std::numeric_limits<float>::infinity();
}

// 1/Z of a stored distance: 0 where nothing was seen; a positive Z below kMinDistance counts as
// kMinDistance, so 1/Z stays finite.
inline double InverseDistance(float z) {
  return Seen(z) ? 1.0 / static_cast<double>(std::max(z, kMinDistance)) : 0.0;
}

// The distance as the lookups use it: max(Z, kMinDistance) where seen, else 0.
inline float UsableDistance(float z) {
  return Seen(z) ? std::max(z, kMinDistance) : 0.0f;
}

// The tap beyond a cube corner (no texel there): weight 0, nothing seen.
constexpr float kNoTexel[4] = {0.0f, 0.0f, 0.0f, std::numeric_limits<float>::infinity()};

// The seamless bilinear footprint of a direction: the texels and weights of
// envmap::SampleBilinear (envmap::LocateBilinear's), the tap beyond a cube corner replaced by
// kNoTexel, and the 4 texels' UsableDistance (of the map's Z, or the acceleration data's).
struct Footprint : envmap::BilinearFootprint {
  float z[4];

  // From envmap::LocateBilinear, Z from the texels.
  void Locate(const envmap::CubeMap& map, const glm::dvec3& dir) {
    static_cast<envmap::BilinearFootprint&>(*this) = envmap::LocateBilinear(map, dir);
    for (int k = 0; k < 4; ++k) {
      if (!texel[k]) texel[k] = kNoTexel;
      z[k] = UsableDistance(texel[k][3]);
    }
  }

  // 1/D, bilinear in the inverse distance (never in Z, which is +inf at the environment), over
  // a common denominator (one division). What was not seen (Z +inf, NaN, 0, negative) has
  // weight 0; a positive Z below kMinDistance counts as kMinDistance, so 1/D stays finite. In
  // double: the product of 4 floats in [1e-30, 3.4e38] is in range.
  double Inverse() const {
    double zs[4], w[4];
    for (int k = 0; k < 4; ++k) {
      const bool seen = z[k] > 0.0f;
      zs[k] = seen ? z[k] : 1.0;
      w[k] = seen ? weight[k] : 0.0;
    }
    const double z01 = zs[0] * zs[1], z23 = zs[2] * zs[3];
    return ((w[0] * zs[1] + w[1] * zs[0]) * z23 + (w[2] * zs[3] + w[3] * zs[2]) * z01) /
           (z01 * z23);
  }

  // Non-finite texel values count as 0 (a sum that is finite had only finite terms).
  glm::vec3 Radiance() const {
    glm::vec3 rgb(0.0f);
    for (int k = 0; k < 4; ++k) rgb += weight[k] * glm::vec3(texel[k][0], texel[k][1], texel[k][2]);
    if (std::isfinite(rgb.x + rgb.y + rgb.z)) return rgb;
    rgb = glm::vec3(0.0f);
    for (int k = 0; k < 4; ++k) {
      rgb += weight[k] * glm::vec3(Finite(texel[k][0]), Finite(texel[k][1]), Finite(texel[k][2]));
    }
    return {Finite(rgb.x), Finite(rgb.y), Finite(rgb.z)};
  }
};

// A direction's place on the cube: its face and x = s N, y = t N (s, t of envmap/mapping.h),
// with the face choice (ties: X before Y before Z) and the roundings of
// envmap::DirectionToCubeTexel and of envmap's bilinear lookup, so the same texels and weights
// bit for bit.
struct CubePosition {
  int face;
  double x, y;
};

inline CubePosition Position(const glm::dvec3& d, double half_n) {  // half_n = N / 2
  const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  int face;
  double sc, tc, ma;
  if (ax >= ay && ax >= az) {
    ma = ax, face = d.x >= 0 ? 0 : 1, sc = d.x >= 0 ? -d.z : d.z, tc = -d.y;
  } else if (ay >= az) {
    ma = ay, face = d.y >= 0 ? 2 : 3, sc = d.x, tc = d.y >= 0 ? d.z : -d.z;
  } else {
    ma = az, face = d.z >= 0 ? 4 : 5, sc = d.z >= 0 ? d.x : -d.x, tc = -d.y;
  }
  if (!(ma > 0.0)) return {0, half_n, half_n};
  const double inv = 1.0 / ma;
  return {face, (sc * inv + 1.0) * half_n, (tc * inv + 1.0) * half_n};
}

// The cell (column or row) a position lies in: x >= 0 up to rounding, so truncation is floor.
inline int Cell(double x, int n) {
  return std::min(static_cast<int>(x), n - 1);
}

// Four floats or ints (GCC's vector extensions: SSE2 on x86-64), for the coarse
// level's lookups of the search's samples.
typedef float Float4 __attribute__((vector_size(16)));
typedef int Int4 __attribute__((vector_size(16)));
inline Float4 Broadcast(float v) {
  return Float4{v, v, v, v};
}
inline Int4 Broadcast(int v) {
  return Int4{v, v, v, v};
}

// The linear search's samples 0..steps: sample k at the rotation R(k) of the ray's plane by k
// steps from e0 toward s. The coarse stage takes them four at a time in kSlots slots; their
// bits fit a 32-bit word.
constexpr int kSlots = kMaxLinearSteps;
static_assert(kSlots % 4 == 0 && kSlots < 31);

// A rotation of the ray's plane: (cos, sin) of its angle.
struct Rotation {
  double c, s;
};
inline Rotation operator*(Rotation a, Rotation b) {
  return {a.c * b.c - a.s * b.s, a.s * b.c + a.c * b.s};
}

// The texel reads of a lookup: through envmap's functions from the map alone, or inline from
// the acceleration data when the probe has data of its map's size (the same values).
class Texels {
 public:
  explicit Texels(const DistanceProbe& probe) : map_(probe.map) {
    const ProbeAcceleration& a = probe.acceleration;
    const std::size_t n = static_cast<std::size_t>(map_.size), g = a.grid;
    if (a.size == map_.size && a.size > 0 && a.grid == GridSize(a.size) &&
        a.z.size() == 6 * n * n && a.max_inverse.size() == g * g * g) {
      acc_ = &a;
    }
  }

  // The coarse level's cells per axis for face size n: about as wide as a block (kProbeBlock
  // texels; 3.6 degrees at n = 256), at least 16, at most 64 (1 MB); a power of 2.
  static int GridSize(int n) {
    const unsigned blocks = static_cast<unsigned>(n + kProbeBlock - 1) / kProbeBlock;
    return static_cast<int>(std::clamp(std::bit_ceil(blocks), 16u, 64u));
  }

  bool accelerated() const { return acc_ != nullptr; }

  // The coarse level's cells: a coordinate v of a direction lies in cell
  // floor((v + 1) CellScale(g)); the scale is a little under g / 2, so that the cells of
  // |v| <= 1 + 5e-5 are in [0, g - 1] (the search's float directions are within 1e-5 of unit
  // length, and it does not clamp).
  static double CellScale(int g) { return 0.5 * g * (1.0 - 1e-4); }

  // The coarse level's bound in direction d: its cell's (the bound of every 1/D read in a
  // direction within kGridSlack of d). Any d: the cells are clamped.
  float Bound(const glm::vec3& d) const {
    const int g = acc_->grid, shift = std::countr_zero(static_cast<unsigned>(g));
    const auto scale = static_cast<float>(CellScale(g));
    auto cell = [&](float v) {
      const float x = (v + 1.0f) * scale;  // NaN: cell 0
      return x >= 0.0f ? std::min(static_cast<int>(std::min(x, 1e6f)), g - 1) : 0;
    };
    return acc_->max_inverse[(cell(d.x) << 2 * shift) | (cell(d.y) << shift) | cell(d.z)];
  }

  // With the acceleration data: bit k for each sample k = 0..steps the texels must decide; the
  // others are cleared by the coarse level. Sample k < steps is cleared where i > |q0| bound
  // (then neither its nearest nor its bilinear g can be <= 0), sample `steps` (s, i = 0) where
  // the bound is 0 (only the environment around s). Four samples at a time, in float: R(k)
  // from R(1) = (fc1, fs1), R(2) = R(1)^2, R(3), R(4) = R(2)^2, then R(k) = R(k - 4) R(4),
  // within 3e-6 of TraceProbe's double R(k) (1.05e-6 measured), so the directions within 7e-6
  // of the exact ones and of unit length (the grid's slack covers it) and i within
  // 3.2e-6 (1 + |cot(theta)|), less than the 1e-5 (1 + |cot(theta)|) the limit is lowered by.
  std::uint32_t OpenSamples(float fc1, float fs1, double cot_t, const glm::dvec3& e0,
                            const glm::dvec3& e1, const glm::dvec3& s, int steps, double r0) const {
    const std::uint32_t end_open = Bound(glm::vec3(s)) > 0.0f;
    // Below this |q0| the limit inv / |q0| leaves float range: no sample is cleared.
    if (!(r0 > 1e-30)) return ((1u << steps) - 1) | end_open << steps;
    const int shift = std::countr_zero(static_cast<unsigned>(acc_->grid));
    const Float4 one = Broadcast(1.0f);
    const Float4 scale = Broadcast(static_cast<float>(CellScale(acc_->grid)));
    const glm::vec3 f0(e0), f1(e1);
    const Float4 e0x = Broadcast(f0.x), e0y = Broadcast(f0.y), e0z = Broadcast(f0.z);
    const Float4 e1x = Broadcast(f1.x), e1y = Broadcast(f1.y), e1z = Broadcast(f1.z);
    auto cell = [&](Float4 v) { return __builtin_convertvector((v + one) * scale, Int4); };
    // Cleared where the bound is below (i - margin) / |q0|, that lowered by a relative 3e-6
    // (more than the float roundings of the limit and the double one of |q0| bound): then
    // i > |q0| bound in double.
    const Float4 cot = Broadcast(static_cast<float>(cot_t));
    const Float4 margin = Broadcast(static_cast<float>(1e-5 * (1.0 + std::abs(cot_t))));
    const Float4 per_r0 = Broadcast(static_cast<float>((1.0 - 3e-6) / r0));
    const float fc2 = fc1 * fc1 - fs1 * fs1, fs2 = fs1 * fc1 + fc1 * fs1;
    const Float4 c4 = Broadcast(fc2 * fc2 - fs2 * fs2), s4 = Broadcast(fs2 * fc2 + fc2 * fs2);
    Float4 c = {1.0f, fc1, fc2, fc2 * fc1 - fs2 * fs1};  // R(k), R(k + 1), ...
    Float4 sn = {0.0f, fs1, fs2, fs2 * fc1 + fc2 * fs1};
    const float* bound = acc_->max_inverse.data();
    Int4 cleared = Broadcast(0);  // bit k in lane k % 4
    for (int k = 0; k < kSlots; k += 4) {
      const Int4 index = cell(c * e0x + sn * e1x) << 2 * shift | cell(c * e0y + sn * e1y) << shift |
                         cell(c * e0z + sn * e1z);
      int at[4];
      std::memcpy(at, &index, sizeof at);
      const Float4 b = {bound[at[0]], bound[at[1]], bound[at[2]], bound[at[3]]};
      cleared |= (b < (c - cot * sn - margin) * per_r0) & (Int4{1, 2, 4, 8} << k);
      const Float4 next_c = c * c4 - sn * s4;
      sn = sn * c4 + c * s4;
      c = next_c;
    }
    const auto bits = static_cast<std::uint32_t>(cleared[0] | cleared[1] | cleared[2] | cleared[3]);
    return (~bits & ((1u << steps) - 1)) | end_open << steps;
  }

  // The Z of the texel whose cell contains direction d (envmap::DirectionToCubeTexel's): in
  // the acceleration data, or in the map.
  const float* NearestZ(const glm::dvec3& d) const {
    const int n = map_.size;
    if (!acc_) {
      const envmap::CubeCoord c = envmap::DirectionToCubeTexel(d);
      return map_.texel(c.face, Cell(c.s * n, n), Cell(c.t * n, n)) + 3;
    }
    const CubePosition p = Position(d, half_n_);
    return &acc_->z[(static_cast<std::size_t>(p.face) * n + Cell(p.y, n)) * n + Cell(p.x, n)];
  }

  // The bilinear footprint of direction d (envmap::LocateBilinear's), its texels prefetched
  // (the lookup's radiance reads them).
  Footprint Bilinear(const glm::dvec3& d) const {
    Footprint f;
    const int n = map_.size;
    if (acc_) {
      // envmap's bilinear lookup inside a face: x = s N - 0.5, clamped to [-0.5, N - 0.5].
      const CubePosition p = Position(d, half_n_);
      const double x = Clamp(p.x - 0.5, last_), y = Clamp(p.y - 0.5, last_);
      const int ix = Floor(x), iy = Floor(y);
      if (ix >= 0 && iy >= 0 && ix + 1 < n && iy + 1 < n) {
        const double fx = x - ix, fy = y - iy;
        const double wx[2] = {1.0 - fx, fx}, wy[2] = {1.0 - fy, fy};
        const std::size_t first = static_cast<std::size_t>(iy) * n + ix;
        const float* z = acc_->z.data() + static_cast<std::size_t>(p.face) * n * n + first;
        const float* t = map_.faces[p.face].data() + 4 * first;
        for (int k = 0; k < 4; ++k) {
          const int dx = k & 1, dy = k >> 1;
          f.weight[k] = static_cast<float>(wx[dx] * wy[dy]);
          f.texel[k] = t + 4 * std::ptrdiff_t(dy * n + dx);
          f.z[k] = z[dy * n + dx];
        }
        __builtin_prefetch(f.texel[0]);
        __builtin_prefetch(f.texel[2]);
        return f;
      }
    }
    f.Locate(map_, d);  // across an edge: folded
    return f;
  }

 private:
  static double Clamp(double x, double last) {
    if (!(x >= -0.5)) x = -0.5;
    if (!(x <= last)) x = last;
    return x;
  }
  static int Floor(double x) {
    const int i = static_cast<int>(x);
    return i - (x < static_cast<double>(i));
  }

  const envmap::CubeMap& map_;
  const double half_n_ = 0.5 * map_.size, last_ = map_.size - 0.5;  // N / 2, N - 1/2
  const ProbeAcceleration* acc_ = nullptr;
};

// v / |v| and |v| without overflow or underflow; false for a zero vector.
inline bool Normalize(const glm::dvec3& v, glm::dvec3* unit, double* length) {
  const double d2 = glm::dot(v, v);
  if (d2 > 1e-280 && d2 < 1e280) {  // the squares neither overflow nor matter below 1e-300
    const double l = std::sqrt(d2);
    *unit = v * (1.0 / l);
    *length = l;
    return true;
  }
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

inline ProbeLookup Surface(ProbeHit hit, const Footprint& f, const glm::dvec3& point) {
  ProbeLookup r;
  r.hit = hit;
  r.radiance = f.Radiance();
  r.point = point;
  return r;
}

// The stored surface point in direction dir (unit) with inverse distance w > 0; o if that is not
// finite.
inline glm::dvec3 StoredPoint(const glm::dvec3& o, const glm::dvec3& dir, double w) {
  const glm::dvec3 x = o + dir * (1.0 / w);
  return Finite(x) ? x : o;
}

// The plain lookup in direction dir (unit), as from o itself.
inline ProbeLookup Plain(const Texels& texels, const glm::dvec3& o, const glm::dvec3& dir) {
  const Footprint f = texels.Bilinear(dir);
  const double w = f.Inverse();
  if (!(w > 0.0)) return {};
  return Surface(ProbeHit::surface, f, StoredPoint(o, dir, w));
}

// sin and cos of x in [0, pi/2] (Taylor to x^13 / x^12: within 1e-8; for x <= 0.2, the search's
// steps but on maps under 8 texels a side, within 1e-22, else renormalised so the pair is a
// rotation; the step's exact size does not matter, only that it is one).
inline void SinCos(double x, double* s, double* c) {
  const double m = -x * x;
  double sn = 1.0 / 6227020800.0, cs = 1.0 / 479001600.0;
  for (const double k : {1.0 / 39916800.0, 1.0 / 362880.0, 1.0 / 5040.0, 1.0 / 120.0, 1.0 / 6.0})
    sn = sn * m + k;
  for (const double k : {1.0 / 3628800.0, 1.0 / 40320.0, 1.0 / 720.0, 1.0 / 24.0, 0.5})
    cs = cs * m + k;
  sn = (sn * m + 1.0) * x;
  cs = cs * m + 1.0;
  if (x > 0.2) {
    const double r = 1.0 / std::sqrt(sn * sn + cs * cs);
    sn *= r;
    cs *= r;
  }
  *s = sn;
  *c = cs;
}

// A ray point (dir unit, i = |q0| / |q|) and g there.
struct RayPoint {
  glm::dvec3 dir;
  double i;
  double g;
};

// g at a ray point of inverse distance i (scaled by |q0| = r0) where the stored surface's
// inverse distance is w.
inline double GOf(double r0, double w, double i) {
  return i - std::min(r0 * w, kMaxScaledInverse);
}

// The linear search's points, uniform in alpha from e0 (sample 0: alpha = 0, i = 1) to s (sample
// `steps`: alpha = theta, i = 0). Sample k: i and direction, computed when the texels must
// decide it (rays the coarse level clears whole need none). R(k) is the product of R(1), R(2),
// R(4), R(8) over k's bits. The bilinear 1/D and g at sample j are located on demand.
class Samples {
 public:
  Samples(const Texels& texels, const glm::dvec3& e0, const glm::dvec3& e1, const glm::dvec3& sd,
          double cot_t, double r0, double step, int steps)
      : texels_(texels), e0_(e0), e1_(e1), cot_t_(cot_t), r0_(r0), step_(step) {
    invs_[0] = 1.0, dirs_[0] = e0, invs_[steps] = 0.0, dirs_[steps] = sd;
    have_sample_ = 1u | 1u << steps;
  }

  double inv(int k) { return Sample(k), invs_[k]; }
  const glm::dvec3& dir(int k) { return Sample(k), dirs_[k]; }
  double g_of(double w, double i) const { return GOf(r0_, w, i); }
  // g at sample j on the bilinear surface.
  double bilinear(int j) {
    if (!(have_ >> j & 1u)) {
      w_at_[j] = texels_.Bilinear(dir(j)).Inverse();
      g_at_[j] = g_of(w_at_[j], inv(j));
      have_ |= 1u << j;
    }
    return g_at_[j];
  }
  // The bilinear 1/D and g at sample j, once bilinear(j) has located them.
  double w_at(int j) const { return w_at_[j]; }
  double g_at(int j) const { return g_at_[j]; }

 private:
  void Sample(int k) {
    if (!(have_sample_ >> k & 1u)) {
      if (!(have_sample_ >> 31)) {
        SinCos(step_, &powers_[0].s, &powers_[0].c);
        for (int j = 1; j < 4; ++j) powers_[j] = powers_[j - 1] * powers_[j - 1];
        have_sample_ |= 1u << 31;
      }
      Rotation r{1.0, 0.0};  // times a rotation: exactly that rotation
      for (int j = 0; j < 4; ++j) {
        if (k >> j & 1) r = r * powers_[j];
      }
      invs_[k] = r.c - cot_t_ * r.s;
      dirs_[k] = r.c * e0_ + r.s * e1_;
      have_sample_ |= 1u << k;
    }
  }

  const Texels& texels_;
  const glm::dvec3& e0_;
  const glm::dvec3& e1_;
  const double cot_t_, r0_, step_;
  Rotation powers_[4];  // R(1), R(2), R(4), R(8)
  double invs_[kMaxLinearSteps + 1];
  glm::dvec3 dirs_[kMaxLinearSteps + 1];
  std::uint32_t have_sample_;
  double w_at_[kMaxLinearSteps + 1], g_at_[kMaxLinearSteps + 1];
  std::uint32_t have_ = 0;
};

// The samples whose texels must decide (bit k for sample k), from the coarse level: R(1) in
// float for it: up to 0.2 rad (at least 8 texels a side) Taylor to x^7 / x^8, within 1e-12
// before the float rounding.
inline std::uint32_t CoarseOpenSamples(const Texels& texels, double step, double cot_t,
                                       const glm::dvec3& e0, const glm::dvec3& e1,
                                       const glm::dvec3& sd, int steps, double r0) {
  float fs1, fc1;
  if (step <= 0.2) {
    const auto x = static_cast<float>(step), m = -x * x;
    fs1 = x * (1.0f + m * (1.0f / 6 + m * (1.0f / 120 + m * (1.0f / 5040))));
    fc1 = 1.0f + m * (0.5f + m * (1.0f / 24 + m * (1.0f / 720 + m * (1.0f / 40320))));
  } else {
    double s1, c1;
    SinCos(step, &s1, &c1);
    fs1 = static_cast<float>(s1), fc1 = static_cast<float>(c1);
  }
  return texels.OpenSamples(fc1, fs1, cot_t, e0, e1, sd, steps, r0);
}

// Illinois (regula falsi, the retained end's g halved when the same end is kept twice) in the
// bracket g(a) > 0 >= g(b), on the homogeneous ray points; then the ray point found, or the
// stored point where it is not finite.
inline ProbeLookup Refine(const Texels& texels, const glm::dvec3& o, double r0, int map_size,
                          RayPoint a, RayPoint b) {
  RayPoint x = b;
  bool converged = b.g == 0.0;
  Footprint f;  // x's
  if (converged) f = texels.Bilinear(x.dir);
  int side = 0;
  const double min_bracket = kMinBracketTexels * 0.5 * std::numbers::pi / map_size;
  for (int it = 0; it < kMaxSecantSteps && !converged; ++it) {
    const double inv_den = 1.0 / (a.g - b.g);
    const double wa = -b.g * inv_den, wb = a.g * inv_den;
    const glm::dvec3 d = wa * a.dir + wb * b.dir;
    f = texels.Bilinear(d);  // d's direction (the lookup need not wait for |d|)
    const double inv_len = 1.0 / glm::length(d);
    x.dir = d * inv_len;
    x.i = (wa * a.i + wb * b.i) * inv_len;
    x.g = GOf(r0, f.Inverse(), x.i);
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

// The surface of texel `index` (face * N^2 + row * N + col) of `layer` into r's object, kind and
// normal, where the probe recorded surfaces.
void Annotate(const DistanceProbe& probe, int layer, std::size_t index, ProbeLookup* r);

// Whether the probe's layered data is whole: deeper layers, and their interleaved distances.
inline bool Layered(const DistanceProbe& probe) {
  const std::size_t n = static_cast<std::size_t>(probe.map.size);
  return !probe.layers.deeper.empty() &&
         probe.layers.z.size() == 6 * n * n * static_cast<std::size_t>(probe.layer_count());
}

// TraceProbe for a probe with deeper layers (probe_layers.cpp); the map is a valid probe's.
ProbeLookup TraceLayers(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s);

}  // namespace lensmap::scene::probe_search
