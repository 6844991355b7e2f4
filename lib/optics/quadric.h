// lensmap optics — astigmatic surfaces: refraction at osculating quadrics (Procedure 4 with
// the two principal curvatures instead of one sphere).
//
// A lens of two spheres bends a ray the same way in every direction around its axis; a
// cylinder (a stem, a tumbler's wall) bends it one way only, and its mean-curvature sphere is
// wrong in both. At a surface point p with outward unit normal n, principal curvatures
// k1 >= k2 and the unit tangent d1 of k1 (d2 = n x d1), the osculating quadric is, in the
// frame (d1, d2, n) at p,
//     F(x, y, z) = k1 x^2 + k2 y^2 + k3 z^2 + 2 z = 0,   k3 = whichever of k1, k2 is larger
//                                                        in magnitude,
// a surface with the principal curvatures at p (curvature > 0 bends away from n, as a convex
// surface's), which is the sphere of radius 1/k for k1 = k2 = k, the circular cylinder of
// radius 1/k1 for k2 = 0 and the tangent plane for k1 = k2 = 0. grad F = 2 (k1 x, k2 y,
// k3 z + 1) is the outward normal (n at p).
#pragma once

#include <cmath>
#include <functional>
#include <optional>

#include "optics/interface.h"

namespace lensmap::optics {

template <class T>
Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

template <class T>
struct OsculatingQuadric {
  Vec3<T> p{}, n{0, 0, 1}, d1{1, 0, 0}, d2{0, 1, 0};
  T k1 = 0, k2 = 0, k3 = 0;

  // From a point, its outward normal (unit), k1 >= k2 and a tangent direction of k1 (any
  // length; projected on the tangent plane; any tangent when it has none).
  static OsculatingQuadric Make(const Vec3<T>& p, const Vec3<T>& n, T k1, T k2, const Vec3<T>& d1) {
    using std::abs;
    OsculatingQuadric q;
    q.p = p;
    q.n = n;
    Vec3<T> t = d1 - dot(d1, n) * n;
    if (!(length(t) > T(1e-6) * (length(d1) + T(1e-30)))) {
      t = abs(n.x) < T(0.9) ? Vec3<T>(1, 0, 0) : Vec3<T>(0, 1, 0);
      t = t - dot(t, n) * n;
    }
    q.d1 = t / length(t);
    q.d2 = cross(n, q.d1);
    q.k1 = k1;
    q.k2 = k2;
    q.k3 = abs(k1) >= abs(k2) ? k1 : k2;
    return q;
  }

  Vec3<T> Local(const Vec3<T>& w) const { return {dot(w, d1), dot(w, d2), dot(w, n)}; }
  Vec3<T> World(const Vec3<T>& l) const { return l.x * d1 + l.y * d2 + l.z * n; }
};

// Where a ray (origin o, direction s of any length) meets the quadric: of the crossings
// ahead of o (t > 0) in the given sense (`leaving`: along the outward normal, out of the glass;
// otherwise against it, into the glass), the one nearest the quadric's point p (the osculating
// surface stands for the true one only near p). The sense keeps a ray that starts on a surface
// from meeting it again where it starts. Returns the point and the unit outward normal there;
// miss when the line does not meet it ahead in that sense.
template <class T>
struct QuadricHit {
  Status status = Status::miss;
  Vec3<T> point{};
  Vec3<T> normal{};
};

template <class T>
QuadricHit<T> Intersect(const OsculatingQuadric<T>& q, const Vec3<T>& o, const Vec3<T>& s,
                        bool leaving) {
  using std::abs;
  using std::sqrt;
  const Vec3<T> a = q.Local(o - q.p), d = q.Local(s);
  // F(a + t d) = A t^2 + 2 B t + C.
  const T A = q.k1 * d.x * d.x + q.k2 * d.y * d.y + q.k3 * d.z * d.z;
  const T B = q.k1 * a.x * d.x + q.k2 * a.y * d.y + q.k3 * a.z * d.z + d.z;
  const T C = q.k1 * a.x * a.x + q.k2 * a.y * a.y + q.k3 * a.z * a.z + T(2) * a.z;
  T roots[2];
  int count = 0;
  const T scale = abs(B) + sqrt(abs(A * C)) + T(1e-300);
  if (abs(A) <= T(1e-12) * scale) {
    // (Nearly) linear: one crossing, -C / 2B.
    if (B != T(0)) roots[count++] = -C / (T(2) * B);
  } else {
    const T disc = B * B - A * C;
    if (disc < T(0)) return {};
    // The stable pair: q = -(B + sign(B) sqrt(disc)), t = q / A and C / q.
    const T root = sqrt(disc);
    const T qq = -(B + (B >= T(0) ? root : -root));
    roots[count++] = qq / A;
    if (qq != T(0)) roots[count++] = C / qq;
  }
  QuadricHit<T> best;
  T best_dist = T(0);
  const T eps = T(1e-12) * (length(a) + T(1));
  for (int i = 0; i < count; ++i) {
    const T t = roots[i];
    if (!(t > eps) || !std::isfinite(static_cast<double>(t))) continue;
    const Vec3<T> l = a + t * d;
    const T dist = dot(l, l);
    if (best.status == Status::ok && !(dist < best_dist)) continue;
    const Vec3<T> g(q.k1 * l.x, q.k2 * l.y, q.k3 * l.z + T(1));
    const T glen = length(g);
    if (!(glen > T(0)) || (dot(g, d) > T(0)) != leaving) continue;
    best = {Status::ok, q.p + q.World(l), q.World(g / glen)};
    best_dist = dist;
  }
  return best;
}

// A ray through two osculating quadrics (Procedure 4 surface after surface): from index
// nu_before into nu at the first, from nu into nu_after at the second. `s` need not be unit;
// the result's direction is unit. Where the second reflects totally, the ray is followed
// inside (a thin wall guides light that way): reflected, to the first quadric, out through it
// into nu_before (`back`), or reflected again, up to `bounces` reflections.
// An osculating quadric stands for its surface only near its point; the bent ray meets the
// glass's surfaces elsewhere. With an `extent` (the object's bounding box and its surface):
// - inside, the ray leaves through whichever quadric it meets first within the box, the far
//   one of the two preferred unless the other comes clearly (0.1%) sooner: a flat floor's
//   plane runs on past the object's far wall, where the first quadric closes around the ray
//   (a ball's far side, a solid of revolution's far wall; `back` when it leaves there);
// - every crossing far from its quadric's point is moved to the surface's own quadric there
//   (Extent::surface; the entry too, for a wall's far side). (Once: moving it again where it
//   lands changed no figure of the bundled scenes, at twice the searches.)
// Statuses: miss (a quadric not met ahead), total internal reflection (beyond the bounces); on
// failure the input origin and unit direction.
template <class T>
struct QuadricTraced {
  Status status = Status::ok;
  Vec3<T> origin{};     // where the ray leaves: on the second quadric, or the first (`back`)
  Vec3<T> direction{};  // unit
  Vec3<T> entry{};      // the entry point on the first
  T path = 0;           // the length travelled inside
  bool back = false;    // left through the first surface, after total internal reflection
  int reflections = 0;  // the total internal reflections followed inside (at most `bounces`)
};

// An object's extent: its bounding box and, where known, its surface's osculating quadric near
// a point (`surface(met, at, normal)`: the quadric `met`, crossed at `at` with the outward
// normal `normal` there, far from its point, is replaced by the surface's own there; nullopt
// keeps it).
template <class T>
struct Extent {
  Vec3<T> lo{}, hi{};
  std::function<std::optional<OsculatingQuadric<T>>(const OsculatingQuadric<T>&, const Vec3<T>&,
                                                    const Vec3<T>&)>
      surface;
  bool Contains(const Vec3<T>& p) const {
    const T tol = T(1e-6) * length(hi - lo);
    return p.x >= lo.x - tol && p.y >= lo.y - tol && p.z >= lo.z - tol && p.x <= hi.x + tol &&
           p.y <= hi.y + tol && p.z <= hi.z + tol;
  }
};

template <class T>
QuadricTraced<T> TraceQuadrics(const OsculatingQuadric<T>& q1, const OsculatingQuadric<T>& q2,
                               T nu_before, T nu, T nu_after, const Vec3<T>& o, const Vec3<T>& s,
                               int bounces = 0, const Extent<T>* extent = nullptr) {
  const Vec3<T> unit = s / length(s);
  QuadricHit<T> h1 = Intersect(q1, o, unit, false);
  if (h1.status != Status::ok) return {Status::miss, o, unit, o};
  if (extent && extent->surface)
    if (const auto q = extent->surface(q1, h1.point, h1.normal))
      if (const QuadricHit<T> r = Intersect(*q, o, unit, false); r.status == Status::ok) h1 = r;
  const Interaction<T> r1 = Refract(unit * nu_before, h1.normal, nu_before, nu);
  if (r1.status != Status::ok) return {r1.status, o, unit, o};
  Vec3<T> p = h1.point, d = r1.s;  // |d| = nu inside
  T path = 0;
  for (int k = 0;; ++k) {
    // To the far surface (even k: the second; odd: back to the first), or with an extent the
    // nearer.
    bool far = k % 2 == 0;
    QuadricHit<T> h = Intersect(far ? q2 : q1, p, d, true);
    if (extent) {
      const bool valid = h.status == Status::ok && extent->Contains(h.point);
      const QuadricHit<T> other = Intersect(far ? q1 : q2, p, d, true);
      const bool other_valid = other.status == Status::ok && extent->Contains(other.point);
      if (other_valid && (!valid || length(other.point - p) < T(0.999) * length(h.point - p))) {
        h = other;
        far = !far;
      }
      // Where the crossing lies far from its quadric's point, the surface's own quadric there.
      if (extent->surface && h.status == Status::ok)
        if (const auto q = extent->surface(far ? q2 : q1, h.point, h.normal))
          if (const QuadricHit<T> r = Intersect(*q, p, d, true); r.status == Status::ok) h = r;
    }
    if (h.status != Status::ok) return {Status::miss, o, unit, o};
    path += length(h.point - p);
    const T nu_out = far ? nu_after : nu_before;
    const Interaction<T> r = Refract(d, h.normal, nu, nu_out);
    if (r.status == Status::ok)
      return {Status::ok, h.point, r.s / length(r.s), h1.point, path, !far, k};
    if (k >= bounces) return {r.status, o, unit, o};
    // Property 1's mirror: s' = s - 2 (s . o) o.
    d = d - T(2) * dot(d, h.normal) * h.normal;
    p = h.point;
  }
}

}  // namespace lensmap::optics
