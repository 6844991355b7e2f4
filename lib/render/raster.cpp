#include "render/raster.h"

#include <algorithm>
#include <cmath>

namespace lensmap::render {
namespace {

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

}  // namespace lensmap::render
