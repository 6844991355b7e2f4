// lensmap render — a glass sample through its one lens: the lens chosen (the object's own, the
// lattice of lenses, an astigmatic lens, the quadrics or a thin shell), traced now or with its
// row (RowTracer), its outcome applied, its lookups made now or by the row.
#pragma once

#include <cstddef>
#include <cstdint>

#include <glm/vec3.hpp>

#include "render/object_setup.h"
#include "render/row_batch.h"
#include "render/shading.h"
#include "render/surface.h"
#include "render/tile_counters.h"
#include "scene/scene.h"

namespace lensmap::render {

// What a glass sample still waits for after ShadeGlass.
enum class GlassPending : std::uint8_t {
  none,     // nothing: its colour is final (looked up by ShadeGlass)
  lookups,  // its lookups (RowGlass::lookups), made in the row's batch, then Resolve
  trace,    // its lens of spheres, traced with the row (RowGlass::tracer), then FinishRowLens
};

// Where a row takes over a glass sample's work: its lookups in maps at infinity, and its lens
// of spheres (put in `tracer` for row sample `sample`).
struct RowGlass {
  DeferredGlass& lookups;
  RowTracer& tracer;
  std::uint32_t sample = 0;
};

// Shades a glass sample into `s`: Fresnel at the entry with the true normal, mixed with the
// refracted lookup through the sample's lens (per channel with dispersion), Beer-Lambert over
// the lens thickness. A sample whose lens or ray does not exist falls back to the straight ray
// and is counted. With a near-field probe both lookups start from a point: the reflected one
// from the entry, the refracted one from the exit point A' of the model (exact: on the second
// sphere; paraxial: Eq. 12's A' on the exit vertex plane; thin and mirror: A on that plane;
// none and fallbacks: the exit surface point, or the entry without one). With `row` (the scene
// has an environment), where every lookup is in a map at infinity (no probe), the row makes
// them, and traces the lens of spheres without dispersion; the result says which.
GlassPending ShadeGlass(const scene::Scene& scene, const scene::Object& obj,
                        const ObjectSetup& setup, const SurfacePoint& in, const SurfacePoint* out,
                        const glm::dvec3& view, const glm::dvec3& eye, TileCounters& counters,
                        Shaded& s, const RowGlass* row);

// Applies the outcome of row lens i (RowTracer::Trace) to its sample, as ShadeGlass does to a
// lens it traces: `lookups` and `s` as ShadeGlass would have left them with GlassPending::lookups.
void FinishRowLens(const RowTracer& tracer, std::size_t i, const scene::Scene& scene,
                   const ObjectSetup& setup, DeferredGlass& lookups, Shaded& s,
                   TileCounters& counters);

}  // namespace lensmap::render
