// lensmap — smooth per-vertex shading normals.
#include "mesh/normals.h"

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>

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

FileNormalReport UseFileNormals(TriangleMesh& mesh) {
  FileNormalReport report;
  if (!mesh.has_file_normals() || mesh.file_normal_faces.size() != mesh.faces.size()) {
    return report;
  }
  // Each vertex's file normal, by the first corner that uses it; the vertex is split when a
  // later corner carries another value.
  constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  const std::size_t n = mesh.positions.size();
  std::vector<std::uint32_t> first(n, kNone);
  std::vector<std::uint8_t> split(n, 0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.faces[f][k], t = mesh.file_normal_faces[f][k];
      if (first[v] == kNone) {
        first[v] = t;
      } else if (first[v] != t && mesh.file_normals[first[v]] != mesh.file_normals[t]) {
        split[v] = 1;
      }
    }
  }
  for (std::uint8_t s : split) report.split_vertices += s;
  if (report.split_vertices > 0) return report;
  report.used = true;
  report.taken.assign(n, 0);
  if (mesh.normals.size() != n) mesh.normals.assign(n, glm::dvec3(0.0, 0.0, 1.0));
  for (std::size_t v = 0; v < n; ++v) {
    if (first[v] == kNone) continue;
    const glm::dvec3& given = mesh.file_normals[first[v]];
    const double len2 = glm::dot(given, given);
    // Unit to rounding (|len^2 - 1| a few ulps): as written.
    if (std::abs(len2 - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()) {
      mesh.normals[v] = given;
      report.taken[v] = 1;
      continue;
    }
    const double len = std::sqrt(len2);
    const glm::dvec3 unit = given / len;
    if (len > 0.0 && std::isfinite(len) && std::isfinite(unit.x) && std::isfinite(unit.y) &&
        std::isfinite(unit.z)) {
      mesh.normals[v] = unit;
      report.taken[v] = 1;
    } else {
      ++report.zero_vertices;
    }
  }
  return report;
}

}  // namespace lensmap::mesh
