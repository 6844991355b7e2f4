#include "scene/object_geometry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace lensmap::scene {

ObjectGeometry MakeObjectGeometry(const mesh::TriangleMesh& mesh, bool vertex_grid) {
  ObjectGeometry g;
  g.bounds = mesh::ComputeBounds(mesh);
  g.finite = std::all_of(mesh.positions.begin(), mesh.positions.end(), [](const glm::dvec3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  });
  if (!vertex_grid) return g;
  g.vertices = std::make_shared<mesh::PointGrid>(mesh.positions);
  double shortest = 0, longest = 0;
  for (const auto& f : mesh.faces) {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = glm::length(mesh.positions[f[(k + 1) % 3]] - mesh.positions[f[k]]);
      lo = std::min(lo, e);
      hi = std::max(hi, e);
    }
    shortest += lo;
    longest += hi;
  }
  const double nf = std::max<double>(1, double(mesh.faces.size()));
  g.edge = shortest / nf;
  g.reach = 1.5 * longest / nf;
  return g;
}

}  // namespace lensmap::scene
