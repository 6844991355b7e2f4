// lensmap render — glass at osculating quadrics, where one sphere misrepresents a surface: the
// exact model at two quadrics, the astigmatic lens of the paraxial and thin models, and thin
// shells (a hollow object's wall met near its silhouette).
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include <glm/vec3.hpp>

#include "optics/lens.h"
#include "optics/quadric.h"
#include "render/frame.h"
#include "render/object_setup.h"
#include "render/surface.h"

namespace lensmap::render {

// A surface point whose principal curvatures differ by more than a quarter of the larger
// magnitude: one sphere misrepresents it (a cylinder's mean-curvature sphere bends too little
// around it and too much along it), so the exact model refracts at its osculating quadric.
inline bool Astigmatic(const SurfacePoint& sp) {
  return sp.principal &&
         std::abs(sp.k1 - sp.k2) > 0.25 * std::max(std::abs(sp.k1), std::abs(sp.k2));
}

// Whether any vertex of the object is astigmatic (decided once per render).
bool AnyAstigmatic(const scene::Object& obj);

inline optics::OsculatingQuadric<double> QuadricAt(const SurfacePoint& sp) {
  return optics::OsculatingQuadric<double>::Make(sp.position, sp.normal, sp.k1, sp.k2, sp.d1);
}

// Total internal reflections followed inside one lens under the exact model at quadrics (a
// thin wall guides light; the count chosen in docs/design-measurements.md).
constexpr int kGuidedBounces = 3;

// A series element under the exact model, where both peeled points have principal
// curvatures: at their osculating quadrics (optics/quadric.h), each met anywhere in the right
// sense (the bent ray meets glass behind glass away from where the straight view ray did),
// where the lens of two spheres is traced near its vertices (docs/design-measurements.md).
// nullopt: the spheres' lens.
std::optional<optics::QuadricTraced<double>> TraceSeriesQuadrics(
    const SurfacePoint& in, const SurfacePoint& out, scene::RenderModel model, double nu_before,
    double nu, double nu_after, const glm::dvec3& o, const glm::dvec3& dir,
    const optics::Extent<double>* extent);

// The paraxial and thin models where a surface is astigmatic: the lens of the two points'
// osculating quadrics, each one's curvature tensor in the lens frame's transverse axes, traced
// with the 4x4 matrix (optics/astigmatic.h; counted `quadric`). Its axis generalises the
// lattice of lenses' line through the two centres to a common normal of the quadrics: from a
// first line, kAxisSteps times the line along the mean of the quadrics' normals where it meets
// them, through the middle of those normal lines' closest points (for two spheres, their
// centres' line after one step; for a cylinder, a line across its axis). The first line: the
// ray; with `radial`, the first quadric's normal line where the ray meets it (the ray enters at
// the vertex; the better for paraxial at a cylinder and at a hollow object's walls in a series:
// docs/design-measurements.md). The vertices: where the last line meets the
// quadrics. nullopt where the normals there still differ by more than about 8 degrees (no
// common normal near: a lens's flat face and its cylindrical rim), for the spheres' lens.
// `lens`: the lens AOV's d and the tensors' mean curvatures.
struct AstigmaticTraced {
  std::optional<Fallback> failed;
  optics::Traced<double> t;
  double d = 0;
  glm::vec3 lens{0};
};
std::optional<AstigmaticTraced> TraceAstigmatic(const SurfacePoint& in, const SurfacePoint& out,
                                                scene::RenderModel model, double nu_before,
                                                double nu, double nu_after, const glm::dvec3& o,
                                                const glm::dvec3& dir, bool radial);

// Whether the paraxial or thin model takes the astigmatic lens for these two points.
inline bool UsesAstigmaticLens(scene::RenderModel model, const SurfacePoint& a,
                               const SurfacePoint& b) {
  return (model == scene::RenderModel::paraxial || model == scene::RenderModel::thin) &&
         a.principal && b.principal && (Astigmatic(a) || Astigmatic(b));
}

// The osculating quadric of a wall's inner surface, parallel to the outer surface at `sp` at
// the depth w (principal radii shortened by w, seen from the glass: concave), its outward normal
// into the cavity. nullopt where w is not finite or reaches a centre of curvature.
std::optional<optics::OsculatingQuadric<double>> InnerWall(const SurfacePoint& sp, double w);

// A thin shell's chord under exact (a hollow object's wall met near its silhouette): the wall's
// inner surface taken parallel to the entry's quadric at the wall's thickness there (the
// distance to the cavity's surface, marched inward along the normal to where cavity points
// are near, up to `path`). Where it reflects the refracted ray totally, the ray leaves
// through the outer surface again: that ray; nullopt where the ray enters the cavity (a thin
// shell indeed) or no inner surface is found (docs/design-measurements.md).
std::optional<optics::QuadricTraced<double>> GuidedThroughWall(const ObjectSetup& setup,
                                                               const SurfacePoint& in, double path,
                                                               double nu, const glm::dvec3& eye,
                                                               const glm::dvec3& view);

}  // namespace lensmap::render
