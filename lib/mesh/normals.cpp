// lensmap — smooth per-vertex shading normals.
#include "mesh/normals.h"

#include <glm/geometric.hpp>

#include <cmath>

namespace lensmap::mesh {

NormalReport ComputeVertexNormals(TriangleMesh& mesh, NormalWeighting weighting,
                                  double cancellation) {
  const std::size_t n = mesh.positions.size();
  std::vector<glm::dvec3> sum(n, glm::dvec3(0.0));
  std::vector<double> weight(n, 0.0);  // total weight, to judge cancellation

  // Accumulate each face's unit normal at its three corners.
  for (const auto& f : mesh.faces) {
    if (f[0] >= n || f[1] >= n || f[2] >= n) continue;
    const glm::dvec3 p[3] = {mesh.positions[f[0]], mesh.positions[f[1]], mesh.positions[f[2]]};
    const glm::dvec3 cross = glm::cross(p[1] - p[0], p[2] - p[0]);
    const double len = glm::length(cross);
    if (!(len > 0.0) || !std::isfinite(len)) continue;  // zero-area or broken face
    if (weighting == NormalWeighting::area) {
      // The cross product is the unit normal times twice the area (one rounding fewer).
      for (int k = 0; k < 3; ++k) {
        sum[f[k]] += cross;
        weight[f[k]] += len;
      }
      continue;
    }
    const glm::dvec3 unit = cross / len;
    for (int k = 0; k < 3; ++k) {
      // Corner angle by atan2(|u x v|, u.v): accurate for tiny and obtuse angles alike.
      const glm::dvec3 u = p[(k + 1) % 3] - p[k];
      const glm::dvec3 v = p[(k + 2) % 3] - p[k];
      const double w = std::atan2(glm::length(glm::cross(u, v)), glm::dot(u, v));
      sum[f[k]] += w * unit;
      weight[f[k]] += w;
    }
  }

  // Normalise, falling back where nothing (or only cancelling normals) arrived.
  NormalReport report;
  report.fallback.assign(n, 0);
  mesh.normals.assign(n, glm::dvec3(0.0, 0.0, 1.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double len = glm::length(sum[i]);
    if (weight[i] > 0.0 && len > cancellation * weight[i] && std::isfinite(len)) {
      mesh.normals[i] = sum[i] / len;
    } else {
      ++report.fallback_vertices;
      report.fallback[i] = 1;
    }
  }
  return report;
}

}  // namespace lensmap::mesh
