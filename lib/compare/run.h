// lensmap compare — a comparison run: every refraction model under test against the exact
// reference, timed, on one scene.
//
// The orchestration only: the renders and the numbers. Writing the images and the report's
// files is the caller's (lensmap compare).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "compare/report.h"
#include "core/expected.h"
#include "render/frame.h"
#include "scene/model.h"
#include "scene/scene.h"

namespace lensmap::compare {

struct RunOptions {
  std::vector<scene::RenderModel> models;  // under test, in report order; not raytrace
  int runs = 5;                            // timed renders per model (and of the mirror scene)
  int spp = 4;
  int tile = 32;
  int threads = 0;  // 0: all cores
};

// Called after each render: (renders done, renders in all).
using RunProgress = std::function<void(int, int)>;

struct Comparison {
  Report report;                  // every field but `scene`, the caller's name for it
  render::Frame reference;        // the reference's frame (raytrace)
  std::vector<render::Frame> frames;  // per model: its first run, with the lens channels
  // Per model, per pixel: the angle in degrees between its refracted direction and the
  // reference's exit direction (0 where either has none).
  std::vector<std::vector<float>> angle_maps;
  std::vector<std::uint8_t> glass_mask;  // per pixel: 1 where the reference's exit direction exists
};

// Every glass object is rendered with each model under test: its own model is dropped
// (builder::OverrideObjectModels) and the scene prepared for the models (builder::Prepare; a
// scene already prepared for them, as `lensmap compare` prepares it for located messages, is
// kept as it is). Then, before anything is compared: the reference once; the scene with every
// glass material replaced by a mirror `runs` times (the cost of one reflection lookup); each
// model `runs` times. Errors: no glass object; a render's error, prefixed by what was rendered
// ("reference: ", "mirror material: ", "<model>: ").
Expected<Comparison> RunComparison(scene::Scene& scene, const RunOptions& options,
                                   const RunProgress& progress = {});

}  // namespace lensmap::compare
