// lensmap render — a shaded sample, the radiance along a ray (near field or environment), and
// opaque surfaces (diffuse, mirror, emissive).
#pragma once

#include <glm/vec3.hpp>

#include "render/pipeline.h"
#include "render/surface.h"
#include "render/tile_counters.h"
#include "scene/scene.h"

namespace lensmap::render {

// A shaded sample: what every surface adds to its pixel, and a glass sample's lens.
struct Shaded : SurfaceSample {
  // Glass samples only.
  bool glass = false;
  bool fell_back = false;
  glm::vec3 lens{0};       // d, rho1, rho2 of the lens used
  glm::vec3 direction{0};  // the refracted direction (the d line's with dispersion)
  int layers = 1;          // glass surfaces along the view ray (the lens.layers AOV)
};

// The radiance arriving along the ray from `p` in direction `dir` (need not be unit): the
// object's near-field probe when it has one (counted), else the environment at infinity.
glm::vec3 NearFieldRadiance(const scene::Scene& scene, const scene::Object& obj,
                            const glm::dvec3& p, const glm::dvec3& dir, TileCounters& counters);

// Shades an opaque surface (diffuse, mirror, emissive) seen along unit `view`.
Shaded ShadeOpaque(const scene::Scene& scene, const scene::Object& obj, const SurfacePoint& sp,
                   const glm::dvec3& view, bool back_facing, TileCounters& counters);

}  // namespace lensmap::render
