#include "render/raster.h"

#include <algorithm>
#include <cmath>

namespace lensmap::render {

// (With AVX-512's 64-bit multiplies, eight samples a step; AVX2 emulates them.)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) std::uint64_t CoverageMask(
    const EdgeSetup& s, const std::int64_t* x, const std::int64_t* y, int n) {
  const std::int64_t a0 = s.a[0], a1 = s.a[1], a2 = s.a[2];
  const std::int64_t b0 = s.b[0], b1 = s.b[1], b2 = s.b[2];
  const std::int64_t c0 = s.c[0] - !s.top_left[0], c1 = s.c[1] - !s.top_left[1],
                     c2 = s.c[2] - !s.top_left[2];
  std::uint64_t mask = 0;
  for (int i = 0; i < n; ++i) {
    const std::int64_t e = (a0 * x[i] + b0 * y[i] + c0) | (a1 * x[i] + b1 * y[i] + c1) |
                           (a2 * x[i] + b2 * y[i] + c2);
    mask |= std::uint64_t(e >= 0) << i;
  }
  return mask;
}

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
