// lensmap render — a series of lenses (Fig. 9): glass samples whose view ray crosses more than
// one object, or more than two surfaces, traced lens after lens through the media between.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "render/object_setup.h"
#include "render/screen.h"
#include "render/shading.h"
#include "render/surface.h"
#include "render/tile_counters.h"
#include "scene/scene.h"

namespace lensmap::render {

// A peeled glass surface along the view ray: its point, its object, and whether the ray leaves
// the object there (a back face).
struct Layer {
  SurfacePoint sp;
  std::uint32_t object = 0;
  bool back = false;
};

// Shades a glass sample whose view ray crosses a series of glass surfaces (hollow, nested or
// stacked glass; Fig. 9, "approximation as a series of lenses"): the surfaces taken two by two
// as lenses (the lattice of lenses' osculating spheres at the peeled points, the axis through
// their centres, d between the vertices along it), each between the media on its two sides,
// traced with its object's model (TraceElementWorld), the outgoing ray of one the incident ray
// of the next; an odd last surface refracts on its own (Snell at the peeled point). Fresnel at
// the entry, as for one lens; Beer-Lambert over each lens's d and the chords of the gaps; the
// last exit point is where the near-field lookup starts. A lens after the first whose
// object the bent ray misses altogether is passed by. A lens that does not exist or does not
// trace falls the whole sample back to the straight ray, counted (better than falling back
// lens by lens: docs/design-measurements.md).
Shaded ShadeSeries(const scene::Scene& scene, const std::vector<ObjectSetup>& setup,
                   std::span<const Layer> layers, const glm::dvec3& view, const glm::dvec3& eye,
                   TileCounters& counters);

// How many of a sample's peeled layers form one series: up to where the ray is back in the
// open and the next surface belongs to another object whose bounding box does not meet the
// last one's, unless both are exact at quadrics (ObjectSetup::quadrics). Glass standing apart
// (two balls in a row) is otherwise not a series: the bent ray leaving the first need not meet
// the second where the straight view ray does, the lens of the second's spheres is traced
// near its vertices, and what lies beyond the first is the near field's (its probe): a series
// is worse there (docs/design-measurements.md). Nested glass (water in a glass) stays one
// series.
int ContiguousLayers(const Geometry& geo, const std::vector<ObjectSetup>& setup,
                     const std::int32_t* layer, int count);

}  // namespace lensmap::render
