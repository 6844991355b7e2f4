// lensmap builder — the glass preparation pass: what the models a scene will be rendered with
// need, computed once every object is in the scene.
//
// Which models those are is the caller's choice (an object's own model, the render block's,
// the command line's, every model a comparison measures), so the pass runs after loading, for
// the models actually used: a scene file loads unprepared.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/expected.h"
#include "fit/curvature.h"
#include "fit/reference_surface.h"
#include "scene/model.h"
#include "scene/scene.h"

namespace lensmap::builder {

// The model a glass object is rendered with when the render's model is `render_model`: its own
// model if it names one, else the render's; `raytrace` renders the whole scene through the
// reference, which follows the actual mesh whatever an object names.
scene::RenderModel ModelOf(const scene::Glass& glass, scene::RenderModel render_model);

// Every glass object to the render's model: drops the objects' own models (a model chosen on
// the command line, or every model a comparison measures, overrides them).
void OverrideObjectModels(scene::Scene& scene);

// For every glass object and every render model in `models` (each object under ModelOf), what
// that model needs: the per-vertex mean and principal curvatures for the lattice of lenses
// (the builder's closed-form values of a primitive when it has them, Object::
// analytic_principal; else fitted on the world-space mesh, so any transform is accounted
// for), the lens fitted to the object for
// "lens": "fit" (as `lensmap fit`: the thinnest principal axis through the centroid, oriented
// from the camera along the light), and for the mirror model with a per-object lens the
// environment mirrored once about its axis (Procedure 11). `none` and `raytrace` need nothing.
// What is already there is kept, so running the pass again (for more models) adds only what
// is missing. Errors name the object; `*failed_object` (when given) receives its index.
//
// Fitted curvature is cached in `options.cache_dir` when it is not empty (fit/cache.h: keyed
// by the world-space mesh's positions and faces and the fit settings, so an entry serves any
// scene that places the same mesh the same way); `stats`, when given, counts what was fitted,
// read from the cache or taken in closed form, and collects warnings (an entry not written).
struct PrepareOptions {
  std::filesystem::path cache_dir;
  // Measure each fitted field against the ellipsoid (or sphere) the world-space mesh is, when
  // it is one (fit::RecogniseEllipsoid): PrepareStats::objects[].error. Costs one pass over
  // the vertices per fitted object.
  bool measure_curvature = false;
};
// The curvature of one glass object the pass fitted or read from the cache.
struct ObjectCurvature {
  std::string name;
  bool cached = false;
  std::string estimator;  // fit::EstimatorName of what ran
  fit::CurvatureReport report;
  std::string reference;  // "sphere" or "ellipsoid" when the mesh is one (measure_curvature)
  fit::CurvatureError error;
};
struct PrepareStats {
  int fitted = 0, cached = 0, closed_form = 0;
  std::vector<ObjectCurvature> objects;  // one per fit or cache read, in object order
  std::vector<std::string> warnings;
};
// What of a prepared scene depends on the camera, for each camera position of `cameras`: per
// object, the side of the camera from a glass object whose lens the pass fits ("lens": "fit",
// its axis oriented from the camera), +1 or -1; 0 for the other objects. A scene prepared
// with one camera is the scene prepared with any other camera of the same sides, bit for bit.
std::vector<std::vector<int>> CameraSides(const scene::Scene& scene,
                                          std::span<const glm::dvec3> cameras);

Status Prepare(scene::Scene& scene, std::span<const scene::RenderModel> models,
               std::size_t* failed_object = nullptr, const PrepareOptions& options = {},
               PrepareStats* stats = nullptr);

}  // namespace lensmap::builder
