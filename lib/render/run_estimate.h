// lensmap render — what a render will cost, estimated before it starts (for a warning before
// long work): its samples times a CPU cost per sample of its model, over its threads.
#pragma once

#include "render/frame.h"
#include "scene/camera.h"
#include "scene/model.h"

namespace lensmap::render {

// The CPU seconds one sample costs under `model`: the rasterizer's models about 400 ns (exact
// 650 ns), the ray-traced reference about 1 us (2 us with `fresnel_split`). Measured with
// render --json's cpu_seconds on one thread at 64 spp (data/scenes/glass.json:
// paraxial 358 ns, exact 362 ns, raytrace 953 ns; compare_wine_glass.json: 423, 631, 748 ns),
// rounded up; the scene's glass, triangles and near field move it within a factor of about 2.
double PerSampleSeconds(scene::RenderModel model, bool fresnel_split = false);

struct RunEstimate {
  double samples = 0;  // the window's pixels x spp x frames
  int threads = 1;     // the threads the render uses
  double seconds = 0;  // wall time: samples x PerSampleSeconds / threads
};

// The estimate of `frames` renders of `camera` with `settings` (its region, spp, threads and
// model; a near field's baking is not counted).
RunEstimate EstimateRun(const RenderSettings& settings, const scene::Camera& camera,
                        long long frames = 1, bool fresnel_split = false);

}  // namespace lensmap::render
