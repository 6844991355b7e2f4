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
//
// The acceleration data (probe.h) changes which texels are read, never what is computed from
// them: a sample the coarse level clears is one whose texel test would have passed, and the
// inline lookups reproduce envmap's texels and weights bit for bit, so a lookup returns the same
// with and without it (tests/probe_test.cpp checks it).
#include "scene/probe.h"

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

// The coarse level: kProbeBlock = 2^kBlockShift; a block's bound covers the texels up to
// kBlockRing beyond it (the bilinear taps reach one texel beyond the cell a direction is in, and
// the search locates its samples in float, which may put a direction in the next cell: within
// 2e-3 of a texel at N = 8192). Bounds are raised by a relative kBoundMargin: a bilinear 1/D is
// a convex combination of its taps' 1/Z, over float weights whose sum may exceed 1 by a few
// float roundings (renormalised at cube corners).
constexpr int kBlockShift = 3;
static_assert(kProbeBlock == 1 << kBlockShift);
constexpr int kBlockRing = 2;
constexpr double kBoundMargin = 1e-6;

inline float Finite(float v) { return std::isfinite(v) ? v : 0.0f; }

// A stored distance that saw a surface: a positive number below +inf (+inf is the environment;
// NaN, 0 and negatives count as nothing seen).
inline bool Seen(float z) { return z > 0.0f && z < std::numeric_limits<float>::infinity(); }

// 1/Z of a stored distance: 0 where nothing was seen; a positive Z below kMinDistance counts as
// kMinDistance, so 1/Z stays finite.
inline double InverseDistance(float z) {
  return Seen(z) ? 1.0 / static_cast<double>(std::max(z, kMinDistance)) : 0.0;
}

// The tap beyond a cube corner (no texel there): weight 0, nothing seen.
constexpr float kNoTexel[4] = {0.0f, 0.0f, 0.0f, std::numeric_limits<float>::infinity()};

// The seamless bilinear footprint of a direction: the texels and weights of
// envmap::SampleBilinear (envmap::LocateBilinear's), the tap beyond a cube corner replaced by
// kNoTexel, and the 4 texels' Z (read from the map, or from the acceleration data's copy).
struct Footprint : envmap::BilinearFootprint {
  float z[4];

  // From envmap::LocateBilinear, Z from the texels.
  void Locate(const envmap::CubeMap& map, const glm::dvec3& dir) {
    static_cast<envmap::BilinearFootprint&>(*this) = envmap::LocateBilinear(map, dir);
    for (int k = 0; k < 4; ++k) {
      if (!texel[k]) texel[k] = kNoTexel;
      z[k] = texel[k][3];
    }
  }

  // 1/D, bilinear in the inverse distance (never in Z, which is +inf at the environment), over
  // a common denominator (one division). A Z that is not a positive number (NaN, 0, negative)
  // counts as nothing seen, as +inf does; a positive Z below kMinDistance as kMinDistance, so
  // 1/D stays finite. In double: the product of 4 floats in [1e-30, 3.4e38] is in range.
  double Inverse() const {
    double zs[4], w[4];
    for (int k = 0; k < 4; ++k) {
      const float zk = z[k];
      const bool seen = Seen(zk);
      zs[k] = !seen ? 1.0 : (zk < kMinDistance ? kMinDistance : zk);
      w[k] = seen ? weight[k] : 0.0;
    }
    const double z01 = zs[0] * zs[1], z23 = zs[2] * zs[3];
    return ((w[0] * zs[1] + w[1] * zs[0]) * z23 + (w[2] * zs[3] + w[3] * zs[2]) * z01) /
           (z01 * z23);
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

// A direction's place on the cube: its face and x = s N, y = t N (s, t of envmap/mapping.h).
// In double: the face choice (ties: X before Y before Z) and the roundings of
// envmap::DirectionToCubeTexel and of envmap's bilinear lookup, so the same texels and weights
// bit for bit. In float (the coarse level's): within 2e-7 N of that.
template <class T>
struct CubePosition {
  int face;
  T x, y;
};

template <class T>
inline CubePosition<T> Position(T dx, T dy, T dz, int n) {
  const T ax = std::abs(dx), ay = std::abs(dy), az = std::abs(dz);
  int face;
  T sc, tc, ma;
  if (ax >= ay && ax >= az) {
    ma = ax, face = dx >= 0 ? 0 : 1, sc = dx >= 0 ? -dz : dz, tc = -dy;
  } else if (ay >= az) {
    ma = ay, face = dy >= 0 ? 2 : 3, sc = dx, tc = dy >= 0 ? dz : -dz;
  } else {
    ma = az, face = dz >= 0 ? 4 : 5, sc = dz >= 0 ? dx : -dx, tc = -dy;
  }
  const T half_n = T(0.5) * T(n);
  if (!(ma > T(0))) return {0, half_n, half_n};
  const T inv = T(1) / ma;
  return {face, (sc * inv + T(1)) * half_n, (tc * inv + T(1)) * half_n};
}

// The cell (column or row) a position lies in: x >= 0 up to rounding, so truncation is floor.
template <class T>
inline int Cell(T x, int n) {
  return std::min(static_cast<int>(x), n - 1);
}

// Four floats, ints or doubles (GCC's vector extensions: SSE2 on x86-64), for the coarse
// level's lookups of the search's samples.
typedef float Float4 __attribute__((vector_size(16)));
typedef int Int4 __attribute__((vector_size(16)));
typedef double Double4 __attribute__((vector_size(32)));
inline Float4 Broadcast(float v) { return Float4{v, v, v, v}; }
inline Int4 Broadcast(int v) { return Int4{v, v, v, v}; }
// p[0..3] * scale in float.
inline Float4 ToFloat4(const double* p, double scale = 1.0) {
  Double4 v;
  std::memcpy(&v, p, sizeof v);
  return __builtin_convertvector(v * scale, Float4);
}
inline Int4 Bits(Float4 v) {
  Int4 bits;
  std::memcpy(&bits, &v, sizeof v);
  return bits;
}
inline Float4 FromBits(Int4 bits) {
  Float4 v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// The linear search's samples 0..kSlots - 1: sample k at the rotation (ca[k], sa[k]) = R(k) of
// the ray's plane (k steps from e0 toward s), i = inv[k] there. Computed whole, whatever the
// count of steps (loops of a fixed length, which the compiler vectorises); the samples the
// search does not use are not read. Sample `steps` is s itself (i = 0), outside the arrays when
// steps = kMaxLinearSteps.
constexpr int kSlots = kMaxLinearSteps;
struct Samples {
  double ca[kSlots], sa[kSlots], inv[kSlots];
};

// The texel reads of a lookup: through envmap's functions from the map alone, or inline from
// the acceleration data when the probe has data of its map's size (the same values).
class Texels {
 public:
  explicit Texels(const DistanceProbe& probe) : map_(probe.map) {
    const ProbeAcceleration& a = probe.acceleration;
    const std::size_t n = static_cast<std::size_t>(map_.size);
    if (a.size == map_.size && a.size > 0 && a.block_shift == BlockShift(a.size) &&
        a.z.size() == 6 * n * n && a.max_inverse.size() == std::size_t{6} << 2 * a.block_shift) {
      acc_ = &a;
    }
  }

  // The coarse level's rows and faces are 2^BlockShift(n) blocks apart: the smallest power of
  // 2 no less than its ceil(n / kProbeBlock) blocks per side.
  static int BlockShift(int n) {
    const unsigned blocks = static_cast<unsigned>(n + kProbeBlock - 1) / kProbeBlock;
    return std::bit_width(blocks - 1);
  }

  bool accelerated() const { return acc_ != nullptr; }

  // With the acceleration data: bit k for each sample k = 0..steps the texels must decide; the
  // others are cleared by the coarse level. Sample k < steps is cleared where i > |q0| bound
  // (then neither its nearest nor its bilinear g can be <= 0), sample `steps` (s, i = 0) where
  // the bound is 0 (only the environment around s). The directions are located in float
  // (within 5e-7 rad of the exact ones, so within 5e-7 N texels, which the blocks' ring
  // covers), four at a time.
  std::uint32_t OpenSamples(const Samples& smp, const glm::dvec3& e0, const glm::dvec3& e1,
                            const glm::dvec3& s, int steps, double r0) const {
    const Float4 e0x = Broadcast(static_cast<float>(e0.x)), e1x = Broadcast(static_cast<float>(e1.x));
    const Float4 e0y = Broadcast(static_cast<float>(e0.y)), e1y = Broadcast(static_cast<float>(e1.y));
    const Float4 e0z = Broadcast(static_cast<float>(e0.z)), e1z = Broadcast(static_cast<float>(e1.z));
    // Cleared where the bound is below inv / |q0|, lowered by a relative 1e-6 (more than the
    // roundings of the limit and of |q0| bound: then i > |q0| bound in double as well).
    const double scale = (1.0 - 1e-6) / r0;
    Int4 cleared = Broadcast(0);  // bit k in lane k % 4
    for (int k = 0; k < kSlots; k += 4) {
      const Float4 c = ToFloat4(smp.ca + k), sn = ToFloat4(smp.sa + k);
      const Float4 limit = ToFloat4(smp.inv + k, scale);
      int index[4];
      const Int4 block = BlockIndex(c * e0x + sn * e1x, c * e0y + sn * e1y, c * e0z + sn * e1z);
      std::memcpy(index, &block, sizeof index);
      const float* bound = acc_->max_inverse.data();
      const Float4 b = {bound[index[0]], bound[index[1]], bound[index[2]], bound[index[3]]};
      cleared |= (b < limit) & (Int4{1, 2, 4, 8} << k);
    }
    const CubePosition<float> end = Position(static_cast<float>(s.x), static_cast<float>(s.y),
                                             static_cast<float>(s.z), map_.size);
    const bool end_open = acc_->max_inverse[Index(end.face, Cell(end.y, map_.size),
                                                  Cell(end.x, map_.size))] > 0.0f;
    const auto bits = static_cast<std::uint32_t>(cleared[0] | cleared[1] | cleared[2] | cleared[3]);
    return (~bits & ((1u << steps) - 1)) | static_cast<std::uint32_t>(end_open) << steps;
  }

  // The Z of the texel whose cell contains direction d (envmap::DirectionToCubeTexel's).
  float NearestZ(const glm::dvec3& d) const {
    const int n = map_.size;
    if (!acc_) {
      const envmap::CubeCoord c = envmap::DirectionToCubeTexel(d);
      return map_.texel(c.face, Cell(c.s * n, n), Cell(c.t * n, n))[3];
    }
    const CubePosition<double> p = Position(d.x, d.y, d.z, n);
    return acc_->z[(static_cast<std::size_t>(p.face) * n + Cell(p.y, n)) * n + Cell(p.x, n)];
  }

  // The bilinear footprint of direction d (envmap::LocateBilinear's), its texels prefetched
  // (the lookup's radiance reads them).
  Footprint Bilinear(const glm::dvec3& d) const {
    Footprint f;
    const int n = map_.size;
    if (acc_) {
      // envmap's bilinear lookup inside a face: x = s N - 0.5, clamped to [-0.5, N - 0.5].
      const CubePosition<double> p = Position(d.x, d.y, d.z, n);
      const double x = Clamp(p.x - 0.5, n), y = Clamp(p.y - 0.5, n);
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
          f.texel[k] = t + 4 * (dy * n + dx);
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
  // The coarse level's index of the block holding texel (col, row) of `face`.
  int Index(int face, int row, int col) const {
    const int shift = acc_->block_shift;
    return (face << 2 * shift) | (row >> kBlockShift) << shift | col >> kBlockShift;
  }

  // Index() of four float directions, as Position<float> locates them: the major axis (ties to
  // X before Y before Z), its face and (sc, tc) from the table of envmap/mapping.h (+X: -z, -y;
  // -X: z, -y; +Y: x, z; -Y: x, -z; +Z: x, -y; -Z: -x, -y), the signs as bits.
  Int4 BlockIndex(Float4 fx, Float4 fy, Float4 fz) const {
    const int n = map_.size, shift = acc_->block_shift;
    const Int4 sign = Broadcast(std::numeric_limits<int>::min()), last = Broadcast(n - 1);
    const Float4 one = Broadcast(1.0f), half_n = Broadcast(0.5f * static_cast<float>(n));
    const Int4 x = Bits(fx), y = Bits(fy), z = Bits(fz);
    const Int4 sx = x & sign, sy = y & sign, sz = z & sign;
    const Float4 ax = FromBits(x ^ sx), ay = FromBits(y ^ sy), az = FromBits(z ^ sz);
    const Int4 on_x = (ax >= ay) & (ax >= az), on_y = ~on_x & (ay >= az);
    const Float4 inv = one / (on_x ? ax : on_y ? ay : az);
    const Float4 sc = FromBits(on_x ? z ^ sx ^ sign : on_y ? x : x ^ sz);
    const Float4 tc = FromBits(on_y ? z ^ sy : y ^ sign);
    const Int4 negative = (on_x ? sx : on_y ? sy : sz) >> 31;  // -1 on the axis' - face
    const Int4 face = (on_x ? Broadcast(0) : on_y ? Broadcast(2) : Broadcast(4)) - negative;
    Int4 col = __builtin_convertvector((sc * inv + one) * half_n, Int4);
    Int4 row = __builtin_convertvector((tc * inv + one) * half_n, Int4);
    col = col < last ? col : last;
    row = row < last ? row : last;
    return face << 2 * shift | (row >> kBlockShift) << shift | col >> kBlockShift;
  }

  static double Clamp(double x, int n) {
    if (!(x >= -0.5)) x = -0.5;
    if (!(x <= n - 0.5)) x = n - 0.5;
    return x;
  }
  static int Floor(double x) {
    const int i = static_cast<int>(x);
    return i - (x < static_cast<double>(i));
  }

  const envmap::CubeMap& map_;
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
ProbeLookup Plain(const Texels& texels, const glm::dvec3& o, const glm::dvec3& dir) {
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

// R(1) = (c1, s1); i = cos - cot(theta) sin (the file's comment).
[[gnu::noinline]] void MakeSamples(double c1, double s1, double cot_t, Samples* out) {
  Samples& p = *out;
  p.ca[0] = 1.0, p.sa[0] = 0.0, p.ca[1] = c1, p.sa[1] = s1;
  auto rotate = [&](int k, int a, int b) {
    p.ca[k] = p.ca[a] * p.ca[b] - p.sa[a] * p.sa[b];
    p.sa[k] = p.sa[a] * p.ca[b] + p.ca[a] * p.sa[b];
  };
  rotate(2, 1, 1);
  rotate(3, 2, 1);
  rotate(4, 2, 2);
  for (int k = 5; k < kSlots; ++k) rotate(k, k - 4, 4);
  for (int k = 0; k < kSlots; ++k) p.inv[k] = p.ca[k] - cot_t * p.sa[k];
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
// for 0.70, 0.85, 1 and 1.6 times the instructions of 16 steps (before the coarse level). With
// the acceleration data a sample costs a float cube location and one read of the coarse level
// (24 KB at N = 256), and only the samples it does not clear read a texel: on those rays 0.4
// texels, 1.9 bilinear footprints and 0.8 secant steps per lookup (without it: 14.4 texels,
// 3.3 footprints). A lookup reads at most 15 single texels, 17 bilinear footprints and 8 more
// in the refinement.
ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  const envmap::CubeMap& map = probe.map;
  if (map.size < 1 || map.channels != 4) return {};
  for (const auto& face : map.faces) {
    if (face.size() != map.face_floats()) return {};
  }
  const Texels texels(probe);
  const glm::dvec3& o = probe.center;
  if (!Finite(p) || !Finite(s) || !Finite(o)) return {};
  glm::dvec3 sd, e0;
  double s_len, r0;
  if (!Normalize(s, &sd, &s_len)) return {};
  const glm::dvec3 q0 = p - o;
  if (!Finite(q0)) return {};
  if (!Normalize(q0, &e0, &r0) || r0 < 1e-300) return Plain(texels, o, sd);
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
    const Footprint f0 = texels.Bilinear(e0);
    const double w0 = f0.Inverse();
    if (r0 * w0 >= 1.0) return behind(f0, w0);
    if (cos_t < 0.0) return Plain(texels, o, sd);
    if (!(w0 > 0.0)) return {};
    return Surface(ProbeHit::surface, f0, StoredPoint(o, e0, w0));
  }
  const double inv_sin_t = 1.0 / sin_t;
  const glm::dvec3 e1 = perp * inv_sin_t;
  const double cot_t = cos_t * inv_sin_t;
  // theta within 4e-7 rad (FastAtan2 in float) is enough: the samples need only lie in
  // [0, theta), i(alpha) and dir(alpha) are exact for whatever alpha they are at.
  const double theta = FastAtan2(static_cast<float>(sin_t), static_cast<float>(cos_t));
  const double swept = theta * (map.size * (2.0 / std::numbers::pi));  // in texel angles
  const int steps =
      swept < kMaxLinearSteps ? std::max(1, static_cast<int>(swept) + 1) : kMaxLinearSteps;

  // The linear search's points, uniform in alpha from e0 (alpha = 0, i = 1) to s (alpha =
  // theta, i = 0).
  Samples smp;
  double sin_step, cos_step;
  SinCos(theta / steps, &sin_step, &cos_step);
  MakeSamples(cos_step, sin_step, cot_t, &smp);
  const double* ca = smp.ca;
  const double* sa = smp.sa;
  smp.inv[0] = 1.0;
  auto inv = [&](int k) { return k == steps ? 0.0 : smp.inv[k]; };
  auto dir = [&](int k) { return k == 0 ? e0 : k == steps ? sd : ca[k] * e0 + sa[k] * e1; };
  auto g_of = [&](double w, double i) { return i - std::min(r0 * w, kMaxScaledInverse); };
  // The bilinear 1/D and g at sample j, located on demand.
  double wb[kMaxLinearSteps + 1], gb[kMaxLinearSteps + 1];
  std::uint32_t have = 0;
  auto bilinear = [&](int j) {
    if (!(have >> j & 1u)) {
      wb[j] = texels.Bilinear(dir(j)).Inverse();
      gb[j] = g_of(wb[j], inv(j));
      have |= 1u << j;
    }
    return gb[j];
  };
  // The search proper reads one texel per sample (the nearest); where it finds g <= 0 the
  // bilinear g decides, and the bracket's ends are bilinear, so the refinement runs on the
  // bilinear surface (a sample's nearest and bilinear g differ only within a texel of the
  // crossing or of a jump of the stored distance). With the acceleration data the coarse level
  // comes first: where i > |q0| bound, neither the nearest nor the bilinear g can be <= 0, and
  // the sample is cleared without reading its texel (most samples of most rays; every sample
  // of a ray whose surroundings see only the environment).
  // Bit k: sample k's texels must decide (all of them without the acceleration data).
  const std::uint32_t open = texels.accelerated() ? texels.OpenSamples(smp, e0, e1, sd, steps, r0)
                                                  : (2u << steps) - 1;
  // g(0) = 1 - |q0| / D(e0).
  if ((open & 1u) && bilinear(0) <= 0.0) return behind(texels.Bilinear(e0), wb[0]);
  int hit = -1;
  for (std::uint32_t rest = open & ((1u << steps) - 2); rest && hit < 0; rest &= rest - 1) {
    const int k = std::countr_zero(rest);  // the next open sample
    if (g_of(InverseDistance(texels.NearestZ(dir(k))), inv(k)) <= 0.0 && bilinear(k) <= 0.0) {
      hit = k;
    }
  }
  if (hit < 0) {
    // At alpha = theta, g = -|q0| / D(s): 0 (no crossing) where s sees the environment.
    if (!(open >> steps & 1u)) return {};
    bilinear(steps);
    if (!(wb[steps] > 0.0)) return {};
    hit = steps;
  }
  // The last sample in front (bilinear); g(0) > 0 ends the walk.
  int before = hit - 1;
  while (bilinear(before) <= 0.0) hit = before--;
  RayPoint a{dir(before), inv(before), gb[before]}, b{dir(hit), inv(hit), gb[hit]};

  // Illinois (regula falsi, the retained end's g halved when the same end is kept twice) in the
  // bracket g(a) > 0 >= g(b), on the homogeneous ray points.
  RayPoint x = b;
  bool converged = b.g == 0.0;
  Footprint f;  // x's
  if (converged) f = texels.Bilinear(x.dir);
  int side = 0;
  const double min_bracket = kMinBracketTexels * 0.5 * std::numbers::pi / map.size;
  for (int it = 0; it < kMaxSecantSteps && !converged; ++it) {
    const double inv_den = 1.0 / (a.g - b.g);
    const double wa = -b.g * inv_den, wb = a.g * inv_den;
    const glm::dvec3 d = wa * a.dir + wb * b.dir;
    const double inv_len = 1.0 / glm::length(d);
    x.dir = d * inv_len;
    x.i = (wa * a.i + wb * b.i) * inv_len;
    f = texels.Bilinear(x.dir);
    x.g = g_of(f.Inverse(), x.i);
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

namespace {

// The smallest float >= x (x >= 0, at most 1 / kMinDistance).
float FloatAtLeast(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) >= x ? f
                                     : std::nextafter(f, std::numeric_limits<float>::infinity());
}

ProbeAcceleration MakeAcceleration(const envmap::CubeMap& map) {
  ProbeAcceleration a;
  const int n = map.size;
  if (n < 1 || map.channels != 4) return a;
  for (const auto& face : map.faces) {
    if (face.size() != map.face_floats()) return a;
  }
  a.size = n;
  a.block_shift = Texels::BlockShift(n);
  const int blocks = (n + kProbeBlock - 1) / kProbeBlock, stride = 1 << a.block_shift;
  const std::size_t texels = static_cast<std::size_t>(n) * n;
  a.z.resize(6 * texels);
  for (int f = 0; f < 6; ++f) {
    for (std::size_t k = 0; k < texels; ++k) a.z[f * texels + k] = map.faces[f][4 * k + 3];
  }
  // Per block the largest 1/Z, i.e. 1/Z of the nearest texel seen, over the block and
  // kBlockRing texels beyond it (folded across face edges; none beyond a corner).
  a.max_inverse.assign(std::size_t{6} << 2 * a.block_shift, 0.0f);
  for (int f = 0; f < 6; ++f) {
    for (int bj = 0; bj < blocks; ++bj) {
      for (int bi = 0; bi < blocks; ++bi) {
        const int row0 = bj * kProbeBlock - kBlockRing, col0 = bi * kProbeBlock - kBlockRing;
        const int row1 = std::min((bj + 1) * kProbeBlock, n) + kBlockRing;
        const int col1 = std::min((bi + 1) * kProbeBlock, n) + kBlockRing;
        float nearest = std::numeric_limits<float>::infinity();  // the smallest Z seen
        bool seen = false;
        for (int row = row0; row < row1; ++row) {
          const bool inside = row >= 0 && row < n;
          for (int col = col0; col < col1; ++col) {
            const float* t = inside && col >= 0 && col < n ? map.texel(f, col, row)
                                                           : envmap::FetchFolded(map, f, col, row);
            if (t && Seen(t[3])) {
              nearest = std::min(nearest, t[3]);
              seen = true;
            }
          }
        }
        a.max_inverse[(static_cast<std::size_t>(f) * stride + bj) * stride + bi] =
            FloatAtLeast((seen ? InverseDistance(nearest) : 0.0) * (1.0 + kBoundMargin));
      }
    }
  }
  return a;
}

}  // namespace

DistanceProbe MakeDistanceProbe(const glm::dvec3& center, envmap::CubeMap map) {
  DistanceProbe probe;
  probe.center = center;
  probe.acceleration = MakeAcceleration(map);
  probe.map = std::move(map);
  return probe;
}

}  // namespace lensmap::scene
