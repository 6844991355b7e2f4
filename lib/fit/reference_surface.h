// lensmap — a known surface to measure a curvature fit against: an ellipsoid (a sphere in
// particular) given by the user or recognised in the mesh itself, its exact principal
// curvatures at any point, and the error of a CurvatureField against them.
//
// The surface is the quadric f(x) = x^T A x + b.x + c = 0 with A positive definite (f < 0
// inside). Its curvature at a point is that of the implicit surface (Goldman, "Curvature
// formulas for implicit curves and surfaces", CAGD 22, 2005): with the outward normal
// n = grad f / |grad f|, the shape operator is P (Hess f) P / |grad f| on the tangent plane
// (P = I - n n^T), whose eigenvalues are the principal curvatures, positive where convex (the
// sign convention of fit/curvature.h): a sphere of radius r gives 1/r and 1/r everywhere.
//
// Recognition (RecogniseEllipsoid): the algebraic quadric fit of all the mesh's vertices (the
// least-squares null vector of the 10 monomials x^2, y^2, z^2, xy, xz, yz, x, y, z, 1 in
// centred, scaled coordinates) is accepted when it is an ellipsoid, its null space is one
// vector (a flat or degenerate mesh has more and is not recognised) and every vertex lies
// within `tolerance` (relative to the ellipsoid's largest radius) of it, to first order
// |f| / |grad f|. A sphere is an ellipsoid whose three radii agree within the tolerance.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <cstddef>
#include <optional>
#include <string>

#include "core/expected.h"
#include "fit/curvature.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

struct ReferenceSurface {
  std::string kind = "ellipsoid";  // "sphere" or "ellipsoid": what it was made or recognised as
  glm::dmat3 A{1.0};               // symmetric positive definite
  glm::dvec3 b{0};
  double c = -1;
  glm::dvec3 center{0};  // -A^-1 b / 2
  glm::dvec3 radii{1};   // semi-axes, ascending
};

// The sphere |x - center| = radius (radius > 0).
ReferenceSurface ReferenceSphere(const glm::dvec3& center, double radius);
// The ellipsoid sum_i ((x_i - center_i) / radii_i)^2 = 1 with axes along x, y, z (radii > 0).
ReferenceSurface ReferenceEllipsoid(const glm::dvec3& center, const glm::dvec3& radii);

// The user's text: "sphere:CX,CY,CZ,R" or "ellipsoid:CX,CY,CZ,A,B,C" (finite numbers, radii >
// 0). The error says what is wrong with it.
Expected<ReferenceSurface> ParseReferenceSurface(const std::string& text);

// Relative distance of vertices from a recognised surface: about 10 float ulps, so that meshes
// written with 7 significant digits are recognised and anything visibly off is not.
inline constexpr double kRecogniseTolerance = 1e-5;

// The ellipsoid (or sphere) through every vertex of the faces of `mesh`, when there is one
// (see above); nullopt otherwise, and for fewer than 9 used vertices.
std::optional<ReferenceSurface> RecogniseEllipsoid(const mesh::TriangleMesh& mesh,
                                                   double tolerance = kRecogniseTolerance);

// The exact curvature of the surface at the point of it nearest `p` (to first order: p moved
// along the gradient onto f = 0), in fit/curvature.h's conventions: the outward normal, k1 >=
// k2 with their directions, H, flags 0.
VertexCurvature CurvatureAt(const ReferenceSurface& s, const glm::dvec3& p);

// How far a fit is from the reference, over the usable vertices (flags & kUnusableMask == 0):
// the median and largest relative error |H - H_ref| / |H_ref| and of each principal curvature
// against its reference (|k - k_ref| / max(|k1_ref|, |k2_ref|)).
struct CurvatureError {
  std::size_t vertices = 0;
  double median_H = 0, max_H = 0;
  double median_k = 0, max_k = 0;  // over k1 and k2 together
};
CurvatureError MeasureCurvatureError(const mesh::TriangleMesh& mesh, const CurvatureField& field,
                                     const ReferenceSurface& reference);

}  // namespace lensmap::fit
