#include "render/tir_walk.h"

#include <glm/geometric.hpp>

namespace lensmap::render {

// optics::TraceQuadrics's path with an extent, the reflections followed further, and each
// crossing moved to the surface's own quadric (Extent::surface) kept as that side's quadric for
// the crossings after it: a walk wanders along the glass away from both peeled points, where
// their quadrics no longer stand for it.
[[gnu::noinline]] optics::QuadricTraced<double> WalkTir(const SurfacePoint& in,
                                                        const SurfacePoint& out, double nu_before,
                                                        double nu, double nu_after,
                                                        const glm::dvec3& o, const glm::dvec3& dir,
                                                        const optics::Extent<double>& extent,
                                                        TileCounters* counters) {
  using optics::Status;
  optics::OsculatingQuadric<double> q[2] = {OsculatingAt(in), OsculatingAt(out)};
  const glm::dvec3 unit = dir / glm::length(dir);
  auto done = [&](const optics::QuadricTraced<double>& t) {
    if (counters) {
      if (t.status == Status::ok) {
        counters->tir_walks++;
        counters->tir_reflections += t.reflections;
      } else if (t.status == Status::total_internal_reflection) {
        counters->tir_exhausted++;
      }
    }
    return t;
  };
  // The surface's own quadric at a crossing of q[side] far from its point, kept for that side.
  auto settle = [&](int side, optics::QuadricHit<double>& h, const glm::dvec3& from,
                    const glm::dvec3& along, bool leaving) {
    if (!extent.surface || h.status != Status::ok) return;
    if (const auto s = extent.surface(q[side], h.point, h.normal))
      if (const optics::QuadricHit<double> r = optics::Intersect(*s, from, along, leaving);
          r.status == Status::ok) {
        h = r;
        q[side] = *s;
      }
  };
  optics::QuadricHit<double> h1 = optics::Intersect(q[0], o, unit, false);
  if (h1.status != Status::ok) return done({Status::miss, o, unit, o});
  settle(0, h1, o, unit, false);
  const optics::Interaction<double> r1 =
      optics::Refract(unit * nu_before, h1.normal, nu_before, nu);
  if (r1.status != Status::ok) return done({r1.status, o, unit, o});
  glm::dvec3 p = h1.point, d = r1.s;  // |d| = nu inside
  double path = 0;
  for (int k = 0;; ++k) {
    // To the far surface (even k: the exit's; odd: the entry's), or the nearer within the box.
    int side = k % 2 == 0 ? 1 : 0;
    optics::QuadricHit<double> h = optics::Intersect(q[side], p, d, true);
    const bool valid = h.status == Status::ok && extent.Contains(h.point);
    const optics::QuadricHit<double> other = optics::Intersect(q[1 - side], p, d, true);
    const bool other_valid = other.status == Status::ok && extent.Contains(other.point);
    if (other_valid &&
        (!valid || glm::length(other.point - p) < 0.999 * glm::length(h.point - p))) {
      h = other;
      side = 1 - side;
    }
    settle(side, h, p, d, true);
    if (h.status != Status::ok) return done({Status::miss, o, unit, o});
    path += glm::length(h.point - p);
    const optics::Interaction<double> r =
        optics::Refract(d, h.normal, nu, side == 1 ? nu_after : nu_before);
    if (r.status == Status::ok)
      return done({Status::ok, h.point, r.s / glm::length(r.s), h1.point, path, side == 0, k});
    if (k >= kTirWalkDepth - 2) return done({r.status, o, unit, o});
    d = d - 2.0 * glm::dot(d, h.normal) * h.normal;  // Property 1's mirror
    p = h.point;
  }
}

}  // namespace lensmap::render
