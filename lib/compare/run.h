// lensmap compare — a comparison run: every refraction model under test against the exact
// reference, timed, on one scene.
//
// The orchestration only: the renders and the numbers. Writing the images and the report's
// files is the caller's (lensmap compare).
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "compare/report.h"
#include "core/expected.h"
#include "nearfield/bake.h"
#include "render/frame.h"
#include "scene/model.h"
#include "scene/scene.h"

namespace lensmap::compare {

// A part of the image, reported apart (Report::parts): the glass pixels whose first glass hit
// (reference::RaytraceStats::first_glass_hit: the same for every model) lies in the box
// [min, max], world space, faces included, on one of `objects` when given.
struct Part {
  std::string name;  // letters, digits, '_' and '-' (a CSV column's name is made of it)
  glm::dvec3 min{0}, max{0};
  std::vector<std::size_t> objects;  // indices into the scene's objects; empty: any
};

// Errors: an empty name or one with other characters, a name twice, a non-finite corner or
// min > max on an axis; each names the part.
Status CheckParts(const std::vector<Part>& parts);

// Per pixel: the index of the first part holding the pixel's first glass hit (`hits`, on object
// `objects`), -1 where none does or `glass` is 0.
std::vector<int> AssignParts(const std::vector<Part>& parts, std::span<const glm::vec3> hits,
                             std::span<const int> objects, std::span<const std::uint8_t> glass);

struct RunOptions {
  std::vector<scene::RenderModel> models;  // under test, in report order; not raytrace
  int runs = 5;                            // timed renders per model (and of the mirror scene)
  int spp = 4;
  int tile = 32;
  int threads = 0;  // 0: all cores
  // The near field: the probes the scene needs under this request (nearfield::PlanProbes),
  // baked once with `bake_model` for glass seen in them. None when unset.
  std::optional<nearfield::NearFieldRequest> near_field;
  scene::RenderModel bake_model = scene::RenderModel::paraxial;
  std::vector<Part> parts;  // none: no Report::parts
  // The reference's interfaces followed per path (reference::RaytraceOptions::max_depth; the
  // command's default is 256, render's 16: paths trapped by total internal reflection in a
  // wine glass's lip need more than 16, as
  // CliCompare.TheReferenceFinishesTrappedPathsAndCountsTheRest checks).
  int reference_max_depth = 16;
};

// Called after each render: (renders done, renders in all).
using RunProgress = std::function<void(int, int)>;

struct Comparison {
  Report report;            // every field but `scene`, the caller's name for it
  render::Frame reference;  // the reference's frame (raytrace)
  // Per row of the report: its first run, with the lens channels.
  std::vector<render::Frame> frames;
  // Per row, per pixel: the angle in degrees between its refracted direction and the
  // reference's exit direction (0 where either has none).
  std::vector<std::vector<float>> angle_maps;
  std::vector<std::uint8_t> glass_mask;  // per pixel: 1 where the reference's exit direction exists
  // Per pixel, with probes (Report::near_field): 1 where the reference's nearest object (its id
  // channel) is a mirror.
  std::vector<std::uint8_t> mirror_mask;
  std::vector<std::uint8_t> series_mask;  // glass pixels crossing 4+ surfaces (Report)
  // Per PixelGroup, with probes: 1 on its pixels, from the reference's paths
  // (second_specular: RaytraceStats::specular_events >= 2; glass_behind_glass: glass_objects
  // >= 2).
  std::vector<std::uint8_t> group_masks[kPixelGroupCount];
  std::vector<int> part_of;  // with parts, per pixel: AssignParts over the glass pixels
};

// Every glass object is rendered with each model under test: its own model is dropped
// (builder::OverrideObjectModels) and the scene prepared for the models and the bake model
// (builder::Prepare; a scene already prepared for them, as `lensmap compare` prepares it for
// located messages, is kept as it is). Then, before anything is compared: the reference once
// (it traces the scene itself, with an id channel when there are probes); the probes, once
// (Report::bake_seconds, apart from every render's time), when the request plans any; the scene
// with every glass material replaced by a mirror `runs` times, without probes (the cost of one
// reflection lookup); each model `runs` times without probes, then, with probes, `runs` times
// with them (the row after it, near_field = true). The scene keeps its probes afterwards.
// With probes, the pixel groups (Report::groups) are measured apart in every row.
// With parts, each row also reports them (ModelRow::parts). Errors: CheckParts's, a part's
// object index out of range; no glass object (nor a mirror with a probe); the bake's error
// ("near field: ..."); a render's error, prefixed by what was rendered ("reference: ",
// "mirror material: ", "<model>: ", "<model>+nf: ").
Expected<Comparison> RunComparison(scene::Scene& scene, const RunOptions& options,
                                   const RunProgress& progress = {});

}  // namespace lensmap::compare
