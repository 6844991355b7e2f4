#include "render/surface.h"

#include <variant>

namespace lensmap::render {

using scene::Object;
using scene::Scene;

void SetupPlanes(const Scene& scene, const ScreenTri& t, TrianglePlanes& p) {
  const Object& obj = scene.objects[t.object];
  const auto& f = obj.mesh.faces[t.face];
  const auto& P = obj.mesh.positions;
  const auto& N = obj.mesh.normals;
  const auto& C = obj.curvature;
  p.smooth = N.size() == P.size();
  p.located = std::holds_alternative<scene::Glass>(obj.material) || obj.probe != nullptr;
  const bool curved = C.size() == P.size();
  const double inv_area = 1.0 / double(t.edges.area2);
  if (p.located) {
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3& b = t.bary[k];
      const double w = inv_area * t.inv_w[k];
      p.w[k] = w;
      p.position[k] = w * (b.x * P[f[0]] + b.y * P[f[1]] + b.z * P[f[2]]);
      p.normal[k] = p.smooth ? w * (b.x * N[f[0]] + b.y * N[f[1]] + b.z * N[f[2]]) : glm::dvec3(0);
      p.curvature[k] = curved ? w * (b.x * C[f[0]] + b.y * C[f[1]] + b.z * C[f[2]]) : 0.0;
    }
    return;
  }
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& b = t.bary[k];
    const double w = inv_area * t.inv_w[k];
    p.w[k] = w;
    p.normal[k] = p.smooth ? w * (b.x * N[f[0]] + b.y * N[f[1]] + b.z * N[f[2]]) : glm::dvec3(0);
  }
}

}  // namespace lensmap::render
