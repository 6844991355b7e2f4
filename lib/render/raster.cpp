#include "render/raster.h"

#include <algorithm>
#include <cmath>

namespace lensmap::render {
namespace {

// Signed distance of a clip vertex to plane p: p = 0 near (w - near), 1..4 the guard band.
double PlaneDistance(const glm::dvec4& c, int plane, double near, double guard) {
  switch (plane) {
    case 0: return c.w - near;
    case 1: return guard * c.w - c.x;
    case 2: return guard * c.w + c.x;
    case 3: return guard * c.w - c.y;
    default: return guard * c.w + c.y;
  }
}

bool LexLess(const glm::dvec4& a, const glm::dvec4& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  if (a.z != b.z) return a.z < b.z;
  return a.w < b.w;
}

// The point where edge (p, q) crosses the plane, computed from the lexicographically smaller
// endpoint so that both triangles sharing the edge get the same bits.
ClipVertex Intersect(const ClipVertex& p, double dp, const ClipVertex& q, double dq) {
  const bool swap = LexLess(q.clip, p.clip);
  const ClipVertex& a = swap ? q : p;
  const ClipVertex& b = swap ? p : q;
  const double da = swap ? dq : dp, db = swap ? dp : dq;
  const double t = da / (da - db);
  return {a.clip + t * (b.clip - a.clip), a.bary + t * (b.bary - a.bary)};
}

}  // namespace

ClipPolygon ClipTriangle(const std::array<glm::dvec4, 3>& clip, double near, double guard) {
  ClipPolygon poly;
  poly.count = 3;
  for (int k = 0; k < 3; ++k) {
    poly.v[k].clip = clip[k];
    poly.v[k].bary = glm::dvec3(k == 0, k == 1, k == 2);
  }
  // Trivial accept: every vertex inside every plane.
  bool all_inside = true;
  for (int plane = 0; plane < 5 && all_inside; ++plane)
    for (int k = 0; k < 3; ++k)
      if (PlaneDistance(clip[k], plane, near, guard) < 0) all_inside = false;
  if (all_inside) return poly;

  for (int plane = 0; plane < 5 && poly.count > 0; ++plane) {
    ClipPolygon out;
    for (int k = 0; k < poly.count; ++k) {
      const ClipVertex& p = poly.v[k];
      const ClipVertex& q = poly.v[(k + 1) % poly.count];
      const double dp = PlaneDistance(p.clip, plane, near, guard);
      const double dq = PlaneDistance(q.clip, plane, near, guard);
      if (dp >= 0) out.v[out.count++] = p;
      if ((dp >= 0) != (dq >= 0)) out.v[out.count++] = Intersect(p, dp, q, dq);
    }
    poly = out;
  }
  if (poly.count < 3) poly.count = 0;
  return poly;
}

bool SetupTriangle(const std::array<glm::dvec2, 3>& screen, EdgeSetup& s, bool& back_facing) {
  struct {
    std::int64_t x[3], y[3];
  } v;  // the fixed-point vertices (not kept: the edges say it all)
  for (int k = 0; k < 3; ++k) {
    v.x[k] = ToFixed(screen[k].x);
    v.y[k] = ToFixed(screen[k].y);
  }
  // Twice the signed area in y-down coordinates; a triangle counter-clockwise in the y-up view
  // is clockwise here, with a negative cross product.
  const std::int64_t cross =
      (v.x[1] - v.x[0]) * (v.y[2] - v.y[0]) - (v.y[1] - v.y[0]) * (v.x[2] - v.x[0]);
  if (cross == 0) return false;
  back_facing = cross > 0;
  const std::int64_t sign = cross > 0 ? 1 : -1;
  s.area2 = cross * sign;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    // E_k(p) = (x_j - x_i)(p_y - y_i) - (y_j - y_i)(p_x - x_i), E_k(v_k) = cross.
    s.a[k] = -(v.y[j] - v.y[i]) * sign;
    s.b[k] = (v.x[j] - v.x[i]) * sign;
    s.c[k] = (-(v.x[j] - v.x[i]) * v.y[i] + (v.y[j] - v.y[i]) * v.x[i]) * sign;
    // Inside is positive: a left edge has E growing with x, a top edge (horizontal, y down)
    // has E growing with y.
    s.top_left[k] = s.a[k] > 0 || (s.a[k] == 0 && s.b[k] > 0);
  }
  const std::int64_t x0 = std::min({v.x[0], v.x[1], v.x[2]});
  const std::int64_t x1 = std::max({v.x[0], v.x[1], v.x[2]});
  const std::int64_t y0 = std::min({v.y[0], v.y[1], v.y[2]});
  const std::int64_t y1 = std::max({v.y[0], v.y[1], v.y[2]});
  // Floor division by kSubpixel (arithmetic shift floors for negatives too).
  s.min_x = int(x0 >> kSubpixelBits);
  s.max_x = int(x1 >> kSubpixelBits);
  s.min_y = int(y0 >> kSubpixelBits);
  s.max_y = int(y1 >> kSubpixelBits);
  return true;
}

}  // namespace lensmap::render
