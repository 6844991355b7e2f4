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
  glm::dvec4 clip;   // homogeneous clip coordinates (x, y, z, w), w = view depth > 0 in front
  glm::dvec3 bary;   // barycentric coordinates in the original triangle
};

// A clipped polygon: at most 3 + number of planes vertices.
struct ClipPolygon {
  std::array<ClipVertex, 9> v;
  int count = 0;
};

// Whether a clip-space point lies inside every plane ClipTriangle clips against.
bool InsideClip(const glm::dvec4& clip, double near, double guard);

// Clips a triangle against the near plane w >= near and the guard band |x|, |y| <= g w (g in
// clip units), with Sutherland-Hodgman. Intersection points are computed from the edge's two
// endpoints in a canonical order, so an edge shared by two triangles is cut at bit-identical
// points in both.
ClipPolygon ClipTriangle(const std::array<glm::dvec4, 3>& clip, double near, double guard);

// A triangle set up for exact edge tests.
struct EdgeSetup {
  std::array<std::int64_t, 3> a{}, b{}, c{};  // edge k: E_k(p) = a_k px + b_k py + c_k, opposite v_k
  std::array<bool, 3> top_left{};             // edge k is a top or left edge
  std::int64_t area2 = 0;                     // twice the signed area (> 0 after setup)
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

// Sets up a screen triangle of fixed-point vertices (x right, y down in pixels). Returns false
// for degenerate (zero-area) triangles, for those whose bounding box holds no sample of
// `window` (culled before the edge setup) and for those whose box holds a single sample at a
// known place (lo = hi) that they do not cover. The pixel box is that of the pixels whose
// samples can lie in the triangle's bounding box. Either winding is accepted; `back_facing`
// tells which one it was (counter-clockwise in a y-up view is front-facing).
bool SetupTriangle(const std::array<FixedPoint, 3>& v, const SampleWindow& window, EdgeSetup& s,
                   bool& back_facing);
// The same for a triangle given in pixels, samples anywhere.
inline bool SetupTriangle(const std::array<glm::dvec2, 3>& screen, EdgeSetup& s,
                          bool& back_facing) {
  return SetupTriangle({ToFixed(screen[0]), ToFixed(screen[1]), ToFixed(screen[2])},
                       SampleWindow{}, s, back_facing);
}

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

// The three edge values at a fixed-point position, inside or not.
inline std::array<std::int64_t, 3> EdgeValues(const EdgeSetup& s, std::int64_t px,
                                              std::int64_t py) {
  return {s.a[0] * px + s.b[0] * py + s.c[0], s.a[1] * px + s.b[1] * py + s.c[1],
          s.a[2] * px + s.b[2] * py + s.c[2]};
}

}  // namespace lensmap::render
