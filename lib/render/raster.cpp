#include "render/raster.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace lensmap::render {

namespace {

// Eight samples a step with AVX-512's 64-bit multiplies (vpmullq), the tail masked: the same
// integers, so the same bits.
__attribute__((target("avx512f,avx512dq"))) std::uint64_t CoverageMaskAvx512(const EdgeSetup& s,
                                                                             const std::int64_t* x,
                                                                             const std::int64_t* y,
                                                                             int n) {
  __m512i a[3], b[3], c[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = _mm512_set1_epi64(s.a[k]);
    b[k] = _mm512_set1_epi64(s.b[k]);
    c[k] = _mm512_set1_epi64(s.c[k] - !s.top_left[k]);
  }
  std::uint64_t mask = 0;
  for (int i = 0; i < n; i += 8) {
    const __mmask8 lanes = n - i >= 8 ? __mmask8(0xFF) : __mmask8((1u << (n - i)) - 1);
    const __m512i X = _mm512_maskz_loadu_epi64(lanes, x + i);
    const __m512i Y = _mm512_maskz_loadu_epi64(lanes, y + i);
    __m512i e = _mm512_setzero_si512();
    for (int k = 0; k < 3; ++k)
      e = _mm512_or_si512(
          e, _mm512_add_epi64(
                 _mm512_add_epi64(_mm512_mullo_epi64(a[k], X), _mm512_mullo_epi64(b[k], Y)), c[k]));
    mask |= std::uint64_t(_mm512_mask_cmpge_epi64_mask(lanes, e, _mm512_setzero_si512())) << i;
  }
  return mask;
}

using CoverageFn = std::uint64_t (*)(const EdgeSetup&, const std::int64_t*, const std::int64_t*,
                                     int);
CoverageFn PickCoverage() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")
             ? CoverageMaskAvx512
             : CoverageMaskPortable;
}

}  // namespace

std::uint64_t CoverageMaskWide(const EdgeSetup& s, const std::int64_t* x, const std::int64_t* y,
                               int n) {
  static const CoverageFn fn = PickCoverage();
  return fn(s, x, y, n);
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
