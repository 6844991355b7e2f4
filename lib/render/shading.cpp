#include "render/shading.h"

#include "optics/interface.h"
#include "scene/probe.h"

namespace lensmap::render {

using scene::Object;
using scene::Scene;

glm::vec3 NearFieldRadiance(const Scene& scene, const Object& obj, const glm::dvec3& p,
                            const glm::dvec3& dir, TileCounters& counters) {
  if (!obj.probe) return scene::EnvironmentRadiance(scene, dir);
  counters.probe_lookups++;
  const scene::ProbeLookup l = scene::TraceProbe(*obj.probe, p, dir);
  switch (l.hit) {
    case scene::ProbeHit::surface:
      counters.probe_hits++;
      return l.radiance;
    case scene::ProbeHit::unconverged:
      counters.probe_unconverged++;
      return l.radiance;
    case scene::ProbeHit::environment:
      break;
  }
  return scene::EnvironmentRadiance(scene, dir);
}

Shaded ShadeOpaque(const Scene& scene, const Object& obj, const SurfacePoint& sp,
                   const glm::dvec3& view, bool back_facing, TileCounters& counters) {
  // Seen from behind: shade the side that faces the camera.
  const glm::dvec3 n = back_facing ? -sp.normal : sp.normal;
  Shaded s;
  s.depth = float(sp.depth);
  s.normal = glm::vec3(n);
  const auto* mirror = std::get_if<scene::Mirror>(&obj.material);
  if (mirror && obj.probe) {
    // Property 1 (Eq. 3), looked up from the surface point in the near field.
    s.color = mirror->tint *
              NearFieldRadiance(scene, obj, sp.position, optics::Reflect(view, n), counters);
  } else {
    s.color = ShadeOpaqueObject(scene, obj, view, n, sp.tex);
  }
  return s;
}

}  // namespace lensmap::render
