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

bool InsideClip(const glm::dvec4& clip, double near, double guard) {
  for (int plane = 0; plane < 5; ++plane)
    if (PlaneDistance(clip, plane, near, guard) < 0) return false;
  return true;
}

ClipPolygon ClipTriangle(const std::array<glm::dvec4, 3>& clip, double near, double guard) {
  ClipPolygon poly;
  poly.count = 3;
  for (int k = 0; k < 3; ++k) {
    poly.v[k].clip = clip[k];
    poly.v[k].bary = glm::dvec3(k == 0, k == 1, k == 2);
  }
  // Trivial accept: every vertex inside every plane.
  if (InsideClip(clip[0], near, guard) && InsideClip(clip[1], near, guard) &&
      InsideClip(clip[2], near, guard))
    return poly;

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

bool SetupTriangle(const std::array<FixedPoint, 3>& v, const SampleWindow& w, EdgeSetup& s,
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
    return int(std::min({hi_edge >> kSubpixelBits, (hi_edge - w.lo) >> kSubpixelBits,
                         std::int64_t(pixel1) - 1}));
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

}  // namespace lensmap::render
