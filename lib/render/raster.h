// lensmap render — the rasterizer's pure arithmetic: clipping, fixed-point setup, edge tests.
//
// Screen space: x to the right, y down, pixel (i, j) covers [i, i+1) x [j, j+1). Vertices are
// snapped to 1/kSubpixel of a pixel and edge functions are evaluated exactly in 64-bit
// integers, with the top-left fill rule: a sample exactly on an edge belongs to the triangle
// for which that edge is a top or a left edge. Two triangles sharing an edge therefore cover
// every sample on either side of it exactly once (no cracks, no double coverage).
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace lensmap::render {

inline constexpr int kSubpixelBits = 8;
inline constexpr std::int64_t kSubpixel = std::int64_t(1) << kSubpixelBits;
// Clipped triangles stay within this many pixels of the image centre (a guard band), so that
// fixed-point coordinates stay below 2^30 and edge-function products below 2^62.
inline constexpr double kGuardBand = 1 << 21;

// A clip-space vertex with the index of the mesh vertex (or the blend of two) it came from:
// attributes are interpolated from the original triangle's corners with `bary`.
struct ClipVertex {
  glm::dvec4 clip;  // homogeneous clip coordinates (x, y, z, w), w = view depth > 0 in front
  glm::dvec3 bary;  // barycentric coordinates in the original triangle
};

// A clipped polygon: at most 3 + number of planes vertices.
struct ClipPolygon {
  std::array<ClipVertex, 9> v;
  int count = 0;
};

// Signed distance of a clip vertex to plane p: p = 0 near (w - near), 1..4 the guard band.
inline double PlaneDistance(const glm::dvec4& c, int plane, double near, double guard) {
  switch (plane) {
    case 0:
      return c.w - near;
    case 1:
      return guard * c.w - c.x;
    case 2:
      return guard * c.w + c.x;
    case 3:
      return guard * c.w - c.y;
    default:
      return guard * c.w + c.y;
  }
}

// Whether a clip-space point lies inside every plane ClipTriangle clips against.
inline bool InsideClip(const glm::dvec4& clip, double near, double guard) {
  for (int plane = 0; plane < 5; ++plane)
    if (PlaneDistance(clip, plane, near, guard) < 0) return false;
  return true;
}

// Clips a triangle against the near plane w >= near and the guard band |x|, |y| <= g w (g in
// clip units), with Sutherland-Hodgman. Intersection points are computed from the edge's two
// endpoints in a canonical order, so an edge shared by two triangles is cut at bit-identical
// points in both.
ClipPolygon ClipTriangle(const std::array<glm::dvec4, 3>& clip, double near, double guard);

// A triangle set up for exact edge tests. (The edges are left unset until SetupTriangle, which
// culls most triangles before it computes them.)
struct EdgeSetup {
  std::array<std::int64_t, 3> a, b, c;  // edge k: E_k(p) = a_k px + b_k py + c_k, opposite v_k
  std::array<bool, 3> top_left{};       // edge k is a top or left edge
  std::int64_t area2 = 0;               // twice the signed area (> 0 after setup)
  int min_x = 0, min_y = 0, max_x = -1, max_y = -1;  // covered pixel bounding box (inclusive)
};

// Snaps a pixel coordinate to fixed point.
inline std::int64_t ToFixed(double pixels) {
  return static_cast<std::int64_t>(pixels * double(kSubpixel) + (pixels >= 0 ? 0.5 : -0.5));
}

// A vertex snapped to fixed point.
struct FixedPoint {
  std::int64_t x = 0, y = 0;
};
inline FixedPoint ToFixed(const glm::dvec2& pixels) {
  return {ToFixed(pixels.x), ToFixed(pixels.y)};
}

// Where samples can lie: the pixels [x0, x1) x [y0, y1), each pixel's samples at fixed-point
// offsets in [lo, hi] from its corner on both axes (the default: anywhere, every pixel).
struct SampleWindow {
  int x0 = -(1 << 30), y0 = -(1 << 30), x1 = 1 << 30, y1 = 1 << 30;
  std::int64_t lo = 0, hi = kSubpixel;
};

// Exact coverage test of a fixed-point sample position; on success writes the three edge
// values (E_k is the weight of vertex k, sum = area2).
inline bool Covers(const EdgeSetup& s, std::int64_t px, std::int64_t py,
                   std::array<std::int64_t, 3>& e) {
  for (int k = 0; k < 3; ++k) {
    e[k] = s.a[k] * px + s.b[k] * py + s.c[k];
    if (e[k] < 0 || (e[k] == 0 && !s.top_left[k])) return false;
  }
  return true;
}

// Covers at n <= 64 consecutive sample positions (x[i], y[i]): bit i set where sample i is
// covered. The test of each sample is Covers's, without its branches: E_k >= 0 on a top or
// left edge, E_k >= 1 elsewhere (exact integers), so that several samples are tested side by
// side. This form takes them a sample at a time, on any machine.
inline std::uint64_t CoverageMaskPortable(const EdgeSetup& s, const std::int64_t* x,
                                          const std::int64_t* y, int n) {
  const std::int64_t c0 = s.c[0] - !s.top_left[0], c1 = s.c[1] - !s.top_left[1],
                     c2 = s.c[2] - !s.top_left[2];
  std::uint64_t mask = 0;
  for (int i = 0; i < n; ++i) {
    const std::int64_t e = (s.a[0] * x[i] + s.b[0] * y[i] + c0) |
                           (s.a[1] * x[i] + s.b[1] * y[i] + c1) |
                           (s.a[2] * x[i] + s.b[2] * y[i] + c2);
    mask |= std::uint64_t(e >= 0) << i;
  }
  return mask;
}
// The same, eight samples a step with AVX-512 where the machine has it (chosen at run time),
// else CoverageMaskPortable.
std::uint64_t CoverageMaskWide(const EdgeSetup& s, const std::int64_t* x, const std::int64_t* y,
                               int n);
// The same: a run of 8 or fewer inline (sub-pixel triangles, where the dispatched call
// outweighs its lanes), longer runs wide.
inline std::uint64_t CoverageMask(const EdgeSetup& s, const std::int64_t* x, const std::int64_t* y,
                                  int n) {
  return n <= 8 ? CoverageMaskPortable(s, x, y, n) : CoverageMaskWide(s, x, y, n);
}

// CoverageMask for the samples near a small triangle, as 32-bit integers: the samples given as
// 16-bit offsets from a tile's corner (PackOffsets), the edge functions from a corner O of the
// samples' box, E_k(O + d) = E_k(O) + a_k dx + b_k dy, each product in 16 bits times 16 bits
// (SSE2's multiply-add pmaddwd, four samples a step). The same integers as Covers' where they
// fit (MakeSmallEdges says where), so the same bits.
struct SmallEdges {
  std::array<std::int32_t, 3> ab;  // (a_k, b_k), packed as PackOffsets packs (x, y)
  std::array<std::int32_t, 3> e0;  // E_k(O), less 1 off the top and left edges
  std::int32_t origin = 0;         // O, packed as the samples are
};
// Offsets (x, y) in [0, 32767] packed into one integer: x in the low 16 bits.
inline std::int32_t PackOffsets(std::int64_t x, std::int64_t y) {
  return std::int32_t(std::uint32_t(std::uint16_t(x)) | (std::uint32_t(std::uint16_t(y)) << 16));
}
// Sets `out` up for samples at O + d, O = (ox, oy) in fixed point (`origin` packed in the
// samples' offsets), 0 <= dx <= max_dx and 0 <= dy <= max_dy. False where that might not be
// exact. It is where the box spans at most 2^13 (32 pixels) each way and a_k, b_k fit 16 bits,
// so that |a_k dx + b_k dy| <= 2^29, and |E_k(O)| <= 2^30: every edge value lies within 2^31.
inline bool MakeSmallEdges(const EdgeSetup& s, std::int64_t ox, std::int64_t oy,
                           std::int64_t max_dx, std::int64_t max_dy, std::int32_t origin,
                           SmallEdges& out) {
  constexpr std::int64_t kMax16 = 32767, kMaxE0 = std::int64_t(1) << 30;
  if (max_dx > 8192 || max_dy > 8192) return false;
  for (int k = 0; k < 3; ++k) {
    const std::int64_t a = s.a[k], b = s.b[k];
    if (std::uint64_t(a + kMax16) > std::uint64_t(2 * kMax16) ||
        std::uint64_t(b + kMax16) > std::uint64_t(2 * kMax16))
      return false;
    const std::int64_t e0 = a * ox + b * oy + s.c[k] - !s.top_left[k];
    if (std::uint64_t(e0 + kMaxE0) > std::uint64_t(2 * kMaxE0)) return false;
    out.ab[k] = PackOffsets(a, b);
    out.e0[k] = std::int32_t(e0);
  }
  out.origin = origin;
  return true;
}
#if defined(__SSE2__)
inline constexpr bool kSmallCoverage = true;
// Bit i set where sample i of `packed` (n <= 64 of them; up to 3 past the n-th are read) is
// covered. (The differences d = p - O in 16 bits are exact: both lie in the box.)
inline std::uint64_t CoverageMaskSmall(const SmallEdges& s, const std::int32_t* packed, int n) {
  const __m128i origin = _mm_set1_epi32(s.origin);
  const __m128i ab0 = _mm_set1_epi32(s.ab[0]), ab1 = _mm_set1_epi32(s.ab[1]),
                ab2 = _mm_set1_epi32(s.ab[2]);
  const __m128i e00 = _mm_set1_epi32(s.e0[0]), e01 = _mm_set1_epi32(s.e0[1]),
                e02 = _mm_set1_epi32(s.e0[2]);
  std::uint64_t mask = 0;
  for (int i = 0; i < n; i += 4) {
    const __m128i d =
        _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(packed + i)), origin);
    const __m128i e = _mm_or_si128(_mm_or_si128(_mm_add_epi32(_mm_madd_epi16(d, ab0), e00),
                                                _mm_add_epi32(_mm_madd_epi16(d, ab1), e01)),
                                   _mm_add_epi32(_mm_madd_epi16(d, ab2), e02));
    mask |= std::uint64_t(~_mm_movemask_ps(_mm_castsi128_ps(e)) & 0xF) << i;
  }
  return n < 64 ? mask & ((std::uint64_t(1) << n) - 1) : mask;
}
#else
inline constexpr bool kSmallCoverage = false;
// (Without SSE2 the same integers a sample at a time.)
inline std::uint64_t CoverageMaskSmall(const SmallEdges& s, const std::int32_t* packed, int n) {
  std::uint64_t mask = 0;
  for (int i = 0; i < n; ++i) {
    const std::int32_t dx = std::int16_t(packed[i] & 0xFFFF) - std::int16_t(s.origin & 0xFFFF);
    const std::int32_t dy = std::int16_t(packed[i] >> 16) - std::int16_t(s.origin >> 16);
    std::int32_t e = 0;
    for (int k = 0; k < 3; ++k)
      e |= std::int16_t(s.ab[k] & 0xFFFF) * dx + std::int16_t(s.ab[k] >> 16) * dy + s.e0[k];
    mask |= std::uint64_t(e >= 0) << i;
  }
  return mask;
}
#endif

// The three edge values at a fixed-point position, inside or not.
inline std::array<std::int64_t, 3> EdgeValues(const EdgeSetup& s, std::int64_t px,
                                              std::int64_t py) {
  return {s.a[0] * px + s.b[0] * py + s.c[0], s.a[1] * px + s.b[1] * py + s.c[1],
          s.a[2] * px + s.b[2] * py + s.c[2]};
}

// Sets up a screen triangle of fixed-point vertices (x right, y down in pixels). Returns false
// for degenerate (zero-area) triangles, for those whose bounding box holds no sample of
// `window` (culled before the edge setup) and for those whose box holds a single sample at a
// known place (lo = hi) that they do not cover. The pixel box is that of the pixels whose
// samples can lie in the triangle's bounding box. Either winding is accepted; `back_facing`
// tells which one it was (counter-clockwise in a y-up view is front-facing).
inline bool SetupTriangle(const std::array<FixedPoint, 3>& v, const SampleWindow& w, EdgeSetup& s,
                          bool& back_facing) {
  const std::int64_t x0 = std::min({v[0].x, v[1].x, v[2].x});
  const std::int64_t x1 = std::max({v[0].x, v[1].x, v[2].x});
  const std::int64_t y0 = std::min({v[0].y, v[1].y, v[2].y});
  const std::int64_t y1 = std::max({v[0].y, v[1].y, v[2].y});
  // The pixels whose samples (at offsets lo..hi) can fall in [x0, x1] x [y0, y1], and those of
  // the box itself (floor division: an arithmetic shift floors for negatives too).
  auto first = [&](std::int64_t lo_edge, int pixel0) {
    return int(std::max({lo_edge >> kSubpixelBits,
                         (lo_edge - w.hi + kSubpixel - 1) >> kSubpixelBits, std::int64_t(pixel0)}));
  };
  auto last = [&](std::int64_t hi_edge, int pixel1) {
    return int(std::min(
        {hi_edge >> kSubpixelBits, (hi_edge - w.lo) >> kSubpixelBits, std::int64_t(pixel1) - 1}));
  };
  s.min_x = first(x0, w.x0);
  s.max_x = last(x1, w.x1);
  s.min_y = first(y0, w.y0);
  s.max_y = last(y1, w.y1);
  if (s.min_x > s.max_x || s.min_y > s.max_y) return false;
  // Twice the signed area in y-down coordinates; a triangle counter-clockwise in the y-up view
  // is clockwise here, with a negative cross product.
  const std::int64_t cross =
      (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[1].y - v[0].y) * (v[2].x - v[0].x);
  if (cross == 0) return false;
  back_facing = cross > 0;
  const std::int64_t sign = cross > 0 ? 1 : -1;
  s.area2 = cross * sign;
  for (int k = 0; k < 3; ++k) {
    const FixedPoint &p = v[(k + 1) % 3], &q = v[(k + 2) % 3];
    // E_k(p) = (x_j - x_i)(p_y - y_i) - (y_j - y_i)(p_x - x_i), E_k(v_k) = cross.
    s.a[k] = -(q.y - p.y) * sign;
    s.b[k] = (q.x - p.x) * sign;
    s.c[k] = (-(q.x - p.x) * p.y + (q.y - p.y) * p.x) * sign;
    // Inside is positive: a left edge has E growing with x, a top edge (horizontal, y down)
    // has E growing with y.
    s.top_left[k] = s.a[k] > 0 || (s.a[k] == 0 && s.b[k] > 0);
  }
  // A box around one sample at a known place: kept only if the triangle covers it.
  if (w.lo == w.hi && s.min_x == s.max_x && s.min_y == s.max_y) {
    std::array<std::int64_t, 3> e;
    return Covers(s, std::int64_t(s.min_x) * kSubpixel + w.lo,
                  std::int64_t(s.min_y) * kSubpixel + w.lo, e);
  }
  return true;
}

// The same for a triangle given in pixels, samples anywhere.
inline bool SetupTriangle(const std::array<glm::dvec2, 3>& screen, EdgeSetup& s,
                          bool& back_facing) {
  return SetupTriangle({ToFixed(screen[0]), ToFixed(screen[1]), ToFixed(screen[2])}, SampleWindow{},
                       s, back_facing);
}

}  // namespace lensmap::render
