// lensmap render — a glass sample through its one lens: the lens chosen (the object's own, the
// lattice of lenses, an astigmatic lens, the quadrics or a thin shell), traced now or with its
// row (RowTracer), its outcome applied, its lookups made now or by the row.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "optics/interface.h"
#include "render/object_setup.h"
#include "render/quadric_lenses.h"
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

// A channel's ray through the glass: where its lookup starts and along which direction, the
// direction recorded for the sample (the refracted s', even where the lookup uses r: Procedure
// 11), and the object's pre-mirrored map when the lookup is in it.
// (Left uninitialised: every use assigns all four.)
struct ChannelRay {
  glm::dvec3 from, dir, recorded;
  const std::shared_ptr<const scene::Environment>* mirrored;
};

// What a sample's channels leave for its lookups, in every path (ShadeGlass's straight ray,
// ShadeGlassAlone, FinishRowLens): the fallback counted, the transmitted directions and their maps,
// the recorded direction (the d line's with dispersion), Fresnel's factor and Beer-Lambert over
// `thickness` (scene::Absorption, as the reference's).
[[gnu::always_inline]] inline void SettleGlass(const ChannelRay* rays, int channels,
                                               std::optional<Fallback> failed, double thickness,
                                               double F, const ObjectSetup& setup,
                                               const scene::Environment* scene_map,
                                               DeferredGlass& dg, Shaded& s,
                                               TileCounters& counters) {
  if (failed) {
    counters.Count(*failed);
    s.fell_back = true;
  }
  dg.channels = channels;
  for (int ch = 0; ch < channels; ++ch) {
    dg.transmitted[ch] = glm::vec3(rays[ch].dir);
    dg.transmitted_in[ch] = rays[ch].mirrored ? rays[ch].mirrored->get() : scene_map;
  }
  s.direction = glm::vec3(rays[channels == 3 ? 1 : 0].recorded);
  dg.F = F;
  dg.absorbs = setup.absorption.absorbs;
  if (dg.absorbs) dg.transmittance = setup.absorption.Transmittance(thickness);
}

// ShadeGlass of a sample that the row does not trace whole, `s` started (out of line: the lens
// chosen, traced and looked up here).
GlassPending ShadeGlassAlone(const scene::Scene& scene, const scene::Object& obj,
                             const ObjectSetup& setup, const SurfacePoint& in,
                             const SurfacePoint* out, const glm::dvec3& view, const glm::dvec3& eye,
                             TileCounters& counters, Shaded& s, const RowGlass* row);

// Whether the lattice's lens for entry `in` and exit `out` is its lens of spheres at once, with
// nothing else traced: no solid part of a hollow object, no astigmatic lens, no quadrics under
// exact.
inline bool SpheresAlone(const ObjectSetup& setup, const SurfacePoint& in,
                         const SurfacePoint& out) {
  const bool shell = setup.hollow() && in.curvature >= 0 && out.curvature >= 0;
  return !shell && !UsesAstigmaticLens(setup.model, in, out) &&
         !(setup.model == scene::RenderModel::exact && in.principal && out.principal &&
           (Astigmatic(in) || Astigmatic(out)));
}

// Shades a glass sample into `s`: Fresnel at the entry with the true normal, mixed with the
// refracted lookup through the sample's lens (per channel with dispersion), Beer-Lambert over
// the lens thickness. A sample whose lens or ray does not exist falls back to the straight ray
// and is counted. With a near-field probe both lookups start from a point: the reflected one
// from the entry, the refracted one from the exit point A' of the model (exact: on the second
// sphere; paraxial: Eq. 12's A' on the exit vertex plane; thin and mirror: A on that plane;
// none and fallbacks: the exit surface point, or the entry without one). With `row` (the scene
// has an environment), where every lookup is in a map at infinity (no probe), the row makes
// them, and traces the lens of spheres without dispersion; the result says which. (Inlined:
// the samples the row traces whole, the object's lens or the lattice's lens of spheres, are
// shaded here, the rest by ShadeGlassAlone.)
[[gnu::always_inline]] inline GlassPending ShadeGlass(
    const scene::Scene& scene, const scene::Object& obj, const ObjectSetup& setup,
    const SurfacePoint& in, const SurfacePoint* out, const glm::dvec3& view, const glm::dvec3& eye,
    TileCounters& counters, Shaded& s, const RowGlass* row) {
  const scene::Glass& g = *setup.glass;
  const scene::RenderModel model = setup.model;
  s = Shaded{};
  s.glass = true;
  s.layers = out ? 2 : 1;
  s.depth = float(in.depth);
  s.normal = glm::vec3(in.normal);
  counters.samples++;
  // The row makes and traces the lens of a sample whose every lookup is at infinity, without
  // dispersion, where it is the object's lens or the lattice's lens of spheres alone; under
  // `none` the row makes its lookups of the straight ray.
  if (row && !obj.probe && !(g.abbe > 0)) {
    const double cos_i = -glm::dot(view, in.normal);
    const glm::dvec3 refl = optics::Reflect(view, in.normal);
    const double nu = double(g.ior);
    const double thickness = g.lens != scene::LensSource::local ? g.object_lens.d
                             : out ? glm::length(out->position - in.position)
                                   : 0.0;
    if (model == scene::RenderModel::none) {
      const ChannelRay ray{out ? out->position : in.position, view, view, nullptr};
      row->lookups.reflected = glm::vec3(refl);
      const double F = g.fresnel ? optics::FresnelDielectric(cos_i, double(g.ior)) : 0.0;
      SettleGlass(&ray, 1, std::nullopt, thickness, F, setup, scene.environment.get(), row->lookups,
                  s, counters);
      return GlassPending::lookups;
    }
    if (g.lens != scene::LensSource::local) {
      // The object's lens, the same for its every sample (RowTracer::PutShared).
      const scene::ObjectLens& ol = g.object_lens;
      const bool mirrored = model == scene::RenderModel::mirror && obj.mirrored_environment;
      row->tracer.PutShared(&setup, {ol.rho1, ol.rho2, ol.d, nu, 1.0}, setup.object_frame, eye,
                            view,
                            {row->sample, OpticsModel(model), mirrored,
                             model == scene::RenderModel::exact, thickness, g.fresnel},
                            cos_i, double(g.ior));
      row->lookups.reflected = glm::vec3(refl);
      return GlassPending::trace;
    }
    if (out && SpheresAlone(setup, in, *out)) {
      // The lens of spheres made with the row (RowTracer::PutLattice): ChooseLocalLens's LocalLens.
      row->tracer.PutLattice(in.position, in.normal, in.curvature, out->position, out->normal,
                             out->curvature, nu, eye, view,
                             {row->sample, OpticsModel(model), false, false, thickness, g.fresnel},
                             cos_i, double(g.ior));
      row->lookups.reflected = glm::vec3(refl);
      return GlassPending::trace;
    }
  }
  return ShadeGlassAlone(scene, obj, setup, in, out, view, eye, counters, s, row);
}

// Applies the outcome of row lens i (RowTracer::Trace) to its sample, as ShadeGlass does to a
// lens it traces: `lookups` and `s` as ShadeGlass would have left them with GlassPending::lookups.
// (`eye`: the camera, where a lattice lens's total internal reflection is walked on.)
void FinishRowLens(const RowTracer& tracer, std::size_t i, const scene::Scene& scene,
                   const ObjectSetup& setup, const glm::dvec3& eye, DeferredGlass& lookups,
                   Shaded& s, TileCounters& counters);

}  // namespace lensmap::render
