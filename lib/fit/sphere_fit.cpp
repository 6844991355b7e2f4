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

using Matrix4 = Eigen::Matrix<double, 4, 4>;
using Vector4 = Eigen::Matrix<double, 4, 1>;
using Vector5 = Eigen::Matrix<double, 5, 1>;

// The second smallest eigenvalue of the moment matrix below this fraction of its largest: the
// points do not determine a sphere (collinear).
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
  // With the points centred, the best u0 for any (u, u4) is -u4 m2 (m2 the mean |x|^2): the
  // residuals are u.x + u4 (|x|^2 - m2), and the constraint |u|^2 - 4 u0 u4 becomes |u|^2 +
  // 4 m2 u4^2 (Taubin's mean squared gradient too): positive definite, so the fit is the
  // smallest eigenvector of the 4x4 moment matrix scaled by it.
  double m2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 x = (points[i] - centre) / scale;
    m2 += glm::dot(x, x);
  }
  m2 /= static_cast<double>(n);
  const double w4 = 1.0 / std::sqrt(4.0 * m2);  // u4 = w4 * (scaled unknown)
  Matrix4 m = Matrix4::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 x = (points[i] - centre) / scale;
    const Vector4 q(x.x, x.y, x.z, (glm::dot(x, x) - m2) * w4);
    m.selfadjointView<Eigen::Lower>().rankUpdate(q);
  }
  m.triangularView<Eigen::StrictlyUpper>() = m.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix4> moments(m);
  if (moments.info() != Eigen::Success) return fit;
  const Vector4& lambda = moments.eigenvalues();  // ascending
  if (!(lambda(3) > 0) || !(lambda(1) > kDegenerate * lambda(3))) return fit;
  const Vector4 w = moments.eigenvectors().col(0);
  Vector5 u;
  u << -w(3) * w4 * m2, w(0), w(1), w(2), w(3) * w4;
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
