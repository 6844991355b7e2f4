// lensmap — the algebraic sphere fit of a point neighbourhood (the positions estimator's mean
// curvature; lib/fit/sphere_fit.cpp). Not part of the API: used by lib/fit/curvature.cpp.
#pragma once

#include <glm/vec3.hpp>

#include <cstddef>

namespace lensmap::fit::detail {

// The signed curvature 1/r of the sphere (or plane: 0) through `n` points, > 0 when the points
// bend away from `outward` (convex, the convention of fit/curvature.h). `ok` is false with
// fewer than 5 points or a degenerate neighbourhood (collinear points, no solution).
struct SphereFit {
  bool ok = false;
  double curvature = 0;
  // The sphere u0 + u.x + u4 |x|^2 = 0 in x = (p - centre) / scale, Pratt-normalised and
  // oriented (its gradient points outward at `at`).
  glm::dvec3 centre{0};
  double scale = 1;
  double u[5] = {0, 0, 0, 0, 0};
  // The algebraic distance of p, in length units: its signed distance from the sphere to first
  // order (> 0 outward; the gradient has unit length on the sphere).
  double Offset(const glm::dvec3& p) const {
    const glm::dvec3 x = (p - centre) / scale;
    return (u[0] + u[1] * x.x + u[2] * x.y + u[3] * x.z +
            u[4] * (x.x * x.x + x.y * x.y + x.z * x.z)) *
           scale;
  }
};

// Guennebaud & Gross 2007 (algebraic point set surfaces), without normals: the algebraic
// sphere u0 + u.x + u4 |x|^2 = 0 that minimises sum_i (u0 + u.x_i + u4 |x_i|^2)^2 under the
// normalisation |u|^2 - 4 u0 u4 = 1 (Pratt 1987's, equal to Taubin 1991's mean squared gradient
// at the optimal u0 of centred points; Chernov 2010, "Circular and linear regression", ch. 5-7):
// the smallest eigenvector of a 4x4 symmetric matrix, exact (to rounding) on points of a
// sphere. `at` is the point whose side decides the orientation (the vertex).
SphereFit FitAlgebraicSphere(const glm::dvec3* points, std::size_t n, const glm::dvec3& at,
                             const glm::dvec3& outward);

}  // namespace lensmap::fit::detail
