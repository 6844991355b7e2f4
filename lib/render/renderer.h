// lensmap render — the tiled scan-line (z-buffer) renderer.
//
// Tiles are rendered in parallel; triangles are binned to tiles in scene order; every sample
// keeps the nearest surface, ties going to the earlier triangle. Sample positions are
// stratified and jittered from a hash of the pixel and the sample index alone, so an image is
// bit-identical for any thread count, tile size or region split.
#pragma once

#include "core/expected.h"
#include "render/frame.h"
#include "scenefile/scene_file.h"

namespace lensmap::render {

// Renders the scene. Errors: those of CheckSettings (render/pipeline.h: settings out of range,
// over the limits of render/frame.h, a bad camera, a textured material on a mesh without texture
// coordinates), a per-object lens axis that is zero or not finite, the raytrace model (the
// reference's). Every output value is finite.
Expected<Frame> Render(const scene::Scene& scene, const RenderSettings& settings,
                       RenderStats* stats = nullptr);

}  // namespace lensmap::render
