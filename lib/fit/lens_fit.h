// lensmap — the lens of a whole object (the paper's Section 2): an optical axis through the
// object, the points where it enters and leaves the surface, and the signed curvatures there.
//
// Conventions (docs/lens-model.md): light travels along +axis; rho = 1/R is signed, rho > 0
// when the centre of curvature lies on the +axis side of the vertex (convex toward the
// incoming light). From the fitted mean curvature H (> 0 convex, see curvature.h) at the
// entry point rho1 = +H, at the exit point rho2 = -H: a convex object is a biconvex lens
// (rho1 > 0, rho2 < 0), a hollow one biconcave. The osculating sphere at a crossing has
// radius 1/|H|; a flat surface gives rho = 0 (the parallel-plate model when both are flat).
//
// The axis is a line: the given direction (or the object's principal axis) through a given
// point (or the centroid of the surface). Every crossing of the line with the surface is
// found (exactly, on the triangles); each entry (the surface's outward normal against the
// light) is paired with the next exit. One pair is a lens; more pairs, when the axis crosses
// the surface more than twice (a hollow or concave object), are a lens system, front to back.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/expected.h"
#include "fit/curvature.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

// The principal axes of a surface: centroid and covariance of the triangles (area-weighted,
// exact second moments of each triangle; unused vertices play no part), axes sorted by
// increasing variance, unit length, each with its largest-magnitude component positive (so the
// result is deterministic).
struct PrincipalFrame {
  glm::dvec3 centroid{0};
  glm::dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double variances[3] = {0, 0, 0};  // length^2, ascending
  double area = 0;                  // total area of the faces
};
PrincipalFrame SurfacePrincipalFrame(const mesh::TriangleMesh& mesh);

struct LensFitSettings {
  // Direction of the light (the optical axis, +z of the lens frame); any length > 0. Empty:
  // automatic, the object's thinnest principal axis (PrincipalFrame::axes[0]), which is the
  // symmetry axis of a lens.
  std::optional<glm::dvec3> axis;
  // A point the axis passes through. Empty: the centroid of the surface.
  std::optional<glm::dvec3> through;
  double nu = 1.5;  // index of refraction of the object, > 0 (given by the user, not fitted)
};

// One lens of the system: an entry and the following exit along the axis.
struct LensElement {
  glm::dvec3 vertex1{0}, vertex2{0};   // where the axis enters and leaves the surface
  double rho1 = 0, rho2 = 0;           // signed curvatures there, 1/length
  double d = 0;                        // thickness |vertex2 - vertex1|, >= 0
  double gap = 0;                      // from the previous element's vertex2 (0 for the first)
  std::uint32_t face1 = 0, face2 = 0;  // the triangles crossed
  // OR of the VertexCurvature flags of the crossed triangles' corners.
  std::uint32_t flags1 = 0, flags2 = 0;
};

struct FittedLens {
  glm::dvec3 axis{0, 0, 1};     // unit, the light's direction
  glm::dvec3 through{0};        // the point the axis line was drawn through
  bool automatic_axis = false;  // the axis was chosen by SurfacePrincipalFrame
  double nu = 1.5;
  std::size_t crossings = 0;          // distinct crossings of the axis with the surface
  std::vector<LensElement> elements;  // front to back, at least one
  std::vector<std::string> warnings;  // one sentence each

  // The first lens (what a single-lens consumer uses).
  const LensElement& front() const { return elements.front(); }
};

// Fits the lens of `mesh` from its curvature (`field` from ComputeCurvature on the same
// mesh: one entry per vertex). Errors (naming `what`): a field of another size, a zero or
// non-finite axis or point, nu <= 0, a mesh without area (no automatic axis), and an axis that
// misses the object or never enters and leaves it. Messages never show a NaN or an infinity.
Expected<FittedLens> FitLens(const mesh::TriangleMesh& mesh, const CurvatureField& field,
                             const LensFitSettings& settings = {},
                             const std::string& what = "mesh");

}  // namespace lensmap::fit
