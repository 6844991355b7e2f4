#include "mesh/cavity.h"

#include "mesh/measure.h"

#include <algorithm>
#include <numeric>

namespace lensmap::mesh {

SurfaceSamples CavitySurface(const TriangleMesh& mesh, std::span<const float> curvature) {
  const auto& P = mesh.positions;
  const Bounds bounds = ComputeBounds(mesh);
  const double diag = bounds.empty() ? 0.0 : glm::length(bounds.hi - bounds.lo);
  if (curvature.size() != P.size() || mesh.normals.size() != P.size() || !(diag > 0)) return {};
  std::vector<std::uint32_t> concave;
  for (std::uint32_t v = 0; v < P.size(); ++v)
    if (curvature[v] * diag < -1.0) concave.push_back(v);
  if (concave.empty() || concave.size() * 10 < P.size()) return {};
  const std::size_t probes = std::min<std::size_t>(64, concave.size());
  std::size_t across = 0;
  // (Decided once a quarter of the probes have met the mesh again, or can no longer.)
  for (std::size_t k = 0; k < probes && across * 4 < probes && (across + probes - k) * 4 >= probes;
       ++k) {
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
  // The cavity's triangles: those with a concave corner, and the ones joined to them whose
  // corners are neither convex nor shared with a convex vertex (a tumbler's flat floor, not
  // its rim, which meets the convex outside), met across shared positions (a crease's split
  // vertices).
  const std::vector<std::uint32_t> weld = CoincidentVertices(mesh);
  std::vector<std::uint32_t> first(P.size() + 1, 0), incident;
  for (const auto& f : mesh.faces)
    for (std::uint32_t v : f) ++first[weld[v] + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  incident.resize(first.back());
  {
    std::vector<std::uint32_t> next(first.begin(), first.end() - 1);
    for (std::uint32_t fi = 0; fi < mesh.faces.size(); ++fi)
      for (std::uint32_t v : mesh.faces[fi]) incident[next[weld[v]]++] = fi;
  }
  std::vector<bool> convex_at(P.size(), false);  // by welded vertex
  for (std::uint32_t v = 0; v < P.size(); ++v)
    if (curvature[v] * diag > 1.0) convex_at[weld[v]] = true;
  auto convex = [&](std::uint32_t v) { return bool(convex_at[weld[v]]); };
  std::vector<bool> in_cavity(mesh.faces.size(), false);
  std::vector<std::uint32_t> queue;
  for (std::uint32_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    if (is_concave[f[0]] || is_concave[f[1]] || is_concave[f[2]]) {
      in_cavity[fi] = true;
      queue.push_back(fi);
    }
  }
  while (!queue.empty()) {
    const std::uint32_t fi = queue.back();
    queue.pop_back();
    for (std::uint32_t v : mesh.faces[fi])
      for (std::uint32_t k = first[weld[v]]; k < first[weld[v] + 1]; ++k) {
        const std::uint32_t g = incident[k];
        const auto& f = mesh.faces[g];
        if (in_cavity[g] || convex(f[0]) || convex(f[1]) || convex(f[2])) continue;
        in_cavity[g] = true;
        queue.push_back(g);
      }
  }
  SurfaceSamples samples;
  std::vector<glm::dvec3>& points = samples.points;
  const double spacing = CavitySpacing(diag);
  constexpr std::size_t kMaxPoints = std::size_t(1) << 21;
  // The samples per side of each cavity triangle (0: none), then the points, reserved at once.
  std::vector<int> sides(mesh.faces.size(), 0);
  std::size_t count = 0;
  for (std::uint32_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    if (!in_cavity[fi]) continue;
    const double edge = std::max({glm::length(P[f[1]] - P[f[0]]), glm::length(P[f[2]] - P[f[1]]),
                                  glm::length(P[f[0]] - P[f[2]])});
    sides[fi] = std::clamp(int(std::ceil(edge / spacing)), 1, 64);
    count += std::size_t(sides[fi] + 1) * (sides[fi] + 2) / 2;
  }
  // (A triangle's row may run up to 65 points past kMaxPoints.)
  points.reserve(std::min(count, kMaxPoints + 65));
  samples.normals.reserve(std::min(count, kMaxPoints + 65));
  for (std::uint32_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    if (!in_cavity[fi]) continue;
    const int n = sides[fi];
    // The triangle's normal, turned to the side of its vertex normals (outward).
    glm::dvec3 normal = glm::cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]]);
    const double len = glm::length(normal);
    if (!(len > 0)) continue;
    normal /= len;
    const glm::dvec3 shading = mesh.normals[f[0]] + mesh.normals[f[1]] + mesh.normals[f[2]];
    if (glm::dot(normal, shading) < 0) normal = -normal;
    for (int i = 0; i <= n && points.size() < kMaxPoints; ++i)
      for (int j = 0; i + j <= n; ++j) {
        points.push_back(P[f[0]] + (double(i) / n) * (P[f[1]] - P[f[0]]) +
                         (double(j) / n) * (P[f[2]] - P[f[0]]));
        samples.normals.push_back(normal);
      }
  }
  return samples;
}

}  // namespace lensmap::mesh
