// lensmap — the algebraic sphere fit (Pratt-normalised least squares) of lib/fit/sphere_fit.h.
#include "fit/sphere_fit.h"

#include <glm/geometric.hpp>

#include <cmath>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Eigenvalues>
#pragma GCC diagnostic pop

namespace lensmap::fit::detail {
namespace {

using Matrix5 = Eigen::Matrix<double, 5, 5>;
using Vector5 = Eigen::Matrix<double, 5, 1>;

// The smallest eigenvalue of the moment matrix below this fraction of its largest: the points
// lie on a sphere (or plane) to rounding, and its eigenvector is the fit.
constexpr double kExactFit = 1e-13;
// The second smallest below this fraction: the points do not determine a sphere (collinear).
constexpr double kDegenerate = 1e-20;

}  // namespace

SphereFit FitAlgebraicSphere(const glm::dvec3* points, std::size_t n, const glm::dvec3& at,
                             const glm::dvec3& outward) {
  SphereFit fit;
  if (n < 5) return fit;
  // Centred on the centroid and scaled to unit rms distance: the moments are O(1).
  glm::dvec3 centre(0);
  for (std::size_t i = 0; i < n; ++i) centre += points[i];
  centre /= static_cast<double>(n);
  double spread = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 d = points[i] - centre;
    spread += glm::dot(d, d);
  }
  const double scale = std::sqrt(spread / static_cast<double>(n));
  if (!(scale > 0) || !std::isfinite(scale)) return fit;
  Matrix5 m = Matrix5::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 x = (points[i] - centre) / scale;
    const Vector5 q(1.0, x.x, x.y, x.z, glm::dot(x, x));
    m.selfadjointView<Eigen::Lower>().rankUpdate(q);
  }
  m.triangularView<Eigen::StrictlyUpper>() = m.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix5> moments(m);
  if (moments.info() != Eigen::Success) return fit;
  const Vector5 lambda = moments.eigenvalues();  // ascending
  const Matrix5& v = moments.eigenvectors();
  if (!(lambda(4) > 0) || !(lambda(1) > kDegenerate * lambda(4))) return fit;
  Vector5 u;
  if (lambda(0) <= kExactFit * lambda(4)) {
    u = v.col(0);
  } else {
    // With Y = M^(1/2), w = Y u: the stationary points of u'Mu / u'Bu (B the Pratt constraint)
    // are the eigenvectors of Y B^-1 Y; the fit is the one of the smallest positive eigenvalue.
    const Vector5 root = lambda.cwiseSqrt();
    const Matrix5 y = v * root.asDiagonal() * v.transpose();
    Matrix5 b_inv = Matrix5::Zero();
    b_inv(1, 1) = b_inv(2, 2) = b_inv(3, 3) = 1.0;
    b_inv(0, 4) = b_inv(4, 0) = -0.5;
    const Eigen::SelfAdjointEigenSolver<Matrix5> pratt(y * b_inv * y);
    if (pratt.info() != Eigen::Success) return fit;
    int best = -1;
    for (int k = 0; k < 5; ++k)
      if (pratt.eigenvalues()(k) > 0) {
        best = k;  // ascending: the first positive one
        break;
      }
    if (best < 0) return fit;
    u = v * root.cwiseInverse().asDiagonal() * v.transpose() * pratt.eigenvectors().col(best);
  }
  const double norm2 = u(1) * u(1) + u(2) * u(2) + u(3) * u(3) - 4.0 * u(0) * u(4);
  if (!(norm2 > 0) || !std::isfinite(norm2)) return fit;
  // The gradient of the algebraic distance at `at` points outward: then 2 u4 / sqrt(norm2) is
  // the signed curvature (a sphere |x - c|^2 - r^2 scaled to norm 1 has u4 = 1 / 2r).
  const glm::dvec3 x0 = (at - centre) / scale;
  const glm::dvec3 grad = glm::dvec3(u(1), u(2), u(3)) + 2.0 * u(4) * x0;
  const double side = glm::dot(grad, outward) < 0 ? -1.0 : 1.0;
  const double norm = side / std::sqrt(norm2);
  for (int k = 0; k < 5; ++k) fit.u[k] = u(k) * norm;
  fit.centre = centre;
  fit.scale = scale;
  fit.curvature = 2.0 * fit.u[4] / scale;
  fit.ok = std::isfinite(fit.curvature);
  return fit;
}

}  // namespace lensmap::fit::detail
