// lensmap render — total internal reflection walked on: where a lens's exit reflects totally
// under the exact model, the ray is reflected inside the glass and followed to the next crossing
// of the object's surfaces, refracted out there or reflected again, as the reference follows it.
#pragma once

#include <glm/vec3.hpp>

#include "optics/quadric.h"
#include "render/surface.h"
#include "render/tile_counters.h"

namespace lensmap::render {

// Specular events a walk follows, the entry and the exit included (so kTirWalkDepth - 2
// reflections): the reference's default max_depth (reference::RaytraceOptions).
inline constexpr int kTirWalkDepth = 16;

// The surface the walk meets at a peeled point: its osculating quadric where it has principal
// curvatures, else its osculating sphere (the lattice of lenses' sphere, centre at
// position - normal / curvature; the tangent plane where flat).
inline optics::OsculatingQuadric<double> OsculatingAt(const SurfacePoint& sp) {
  if (sp.principal)
    return optics::OsculatingQuadric<double>::Make(sp.position, sp.normal, sp.k1, sp.k2, sp.d1);
  return optics::OsculatingQuadric<double>::Make(sp.position, sp.normal, sp.curvature, sp.curvature,
                                                 glm::dvec3(0));
}

// The walk of the ray (o, dir) whose lens between entry `in` and exit `out` (media nu_before |
// nu | nu_after) reflected totally: traced again through the two points' surfaces (OsculatingAt;
// the entry refracted, every total internal reflection followed) within `extent` (the
// object's box; the nearer crossing, as optics::TraceQuadrics), up to kTirWalkDepth specular
// events. Where the extent knows the surface, a crossing far from its quadric's point moves to
// the surface's own quadric there, which stands for that side from then on. Counts in
// `counters` (unless null) a walk that leaves the glass (tir_walks, and its reflections) or
// one that uses up the depth (tir_exhausted). The crossings are the ray's own, so a walk can
// leave with no reflection where the lens it stands for (its spheres placed on the lattice's
// axis) reflected totally. Status ok: the ray out (`back` when it left
// through the entry's surface); otherwise total internal reflection (the depth used up) or a
// miss, the sample to fall back. (Out of line: rare, and kept off the lens's path.)
optics::QuadricTraced<double> WalkTir(const SurfacePoint& in, const SurfacePoint& out,
                                      double nu_before, double nu, double nu_after,
                                      const glm::dvec3& o, const glm::dvec3& dir,
                                      const optics::Extent<double>& extent, TileCounters* counters);

}  // namespace lensmap::render
