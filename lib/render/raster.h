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
