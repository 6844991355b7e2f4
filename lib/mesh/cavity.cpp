#include "mesh/cavity.h"

#include "mesh/measure.h"

namespace lensmap::mesh {

std::vector<glm::dvec3> CavitySurface(const TriangleMesh& mesh, std::span<const float> curvature) {
  const auto& P = mesh.positions;
  const Bounds bounds = ComputeBounds(mesh);
  const double diag = bounds.empty() ? 0.0 : glm::length(bounds.hi - bounds.lo);
  if (curvature.size() != P.size() || mesh.normals.size() != P.size() || !(diag > 0))
    return {};
  std::vector<std::uint32_t> concave;
  for (std::uint32_t v = 0; v < P.size(); ++v)
    if (curvature[v] * diag < -1.0) concave.push_back(v);
  if (concave.empty() || concave.size() * 10 < P.size()) return {};
  const std::size_t probes = std::min<std::size_t>(64, concave.size());
  std::size_t across = 0;
  for (std::size_t k = 0; k < probes; ++k) {
    const std::uint32_t v = concave[k * concave.size() / probes];
    const glm::dvec3 n = mesh.normals[v], o = P[v] + 1e-6 * diag * n;
    for (const auto& f : mesh.faces) {
      // Moller-Trumbore, hits in front of the origin only.
      const glm::dvec3 e1 = P[f[1]] - P[f[0]], e2 = P[f[2]] - P[f[0]];
      const glm::dvec3 q = glm::cross(n, e2);
      const double det = glm::dot(e1, q);
      if (std::abs(det) < 1e-300) continue;
      const glm::dvec3 t = o - P[f[0]];
      const double u = glm::dot(t, q) / det;
      if (u < 0 || u > 1) continue;
      const glm::dvec3 r = glm::cross(t, e1);
      const double w = glm::dot(n, r) / det;
      if (w < 0 || u + w > 1) continue;
      if (glm::dot(e2, r) / det > 1e-6 * diag) {
        ++across;
        break;
      }
    }
  }
  if (across * 4 < probes) return {};
  std::vector<bool> is_concave(P.size(), false);
  for (std::uint32_t v : concave) is_concave[v] = true;
  std::vector<glm::dvec3> points;
  const double spacing = CavitySpacing(diag);
  constexpr std::size_t kMaxPoints = std::size_t(1) << 21;
  for (const auto& f : mesh.faces) {
    if (!(is_concave[f[0]] || is_concave[f[1]] || is_concave[f[2]])) continue;
    const double edge = std::max({glm::length(P[f[1]] - P[f[0]]), glm::length(P[f[2]] - P[f[1]]),
                                  glm::length(P[f[0]] - P[f[2]])});
    const int n = std::clamp(int(std::ceil(edge / spacing)), 1, 64);
    for (int i = 0; i <= n && points.size() < kMaxPoints; ++i)
      for (int j = 0; i + j <= n; ++j)
        points.push_back(P[f[0]] + (double(i) / n) * (P[f[1]] - P[f[0]]) +
                         (double(j) / n) * (P[f[2]] - P[f[0]]));
  }
  return points;
}

}  // namespace lensmap::mesh
