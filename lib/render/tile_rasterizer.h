// lensmap render — one render's tiles: every sample keeps its nearest surface (and, behind
// glass that reads them, the glass surfaces behind it), then a pixel row at a time its samples
// are shaded, their lens traces and lookups made in batches, and their sums stored.
#pragma once

#include <cstdint>
#include <vector>

#include "render/binning.h"
#include "render/frame.h"
#include "render/object_setup.h"
#include "render/screen.h"
#include "render/tile_counters.h"
#include "scene/scene.h"

namespace lensmap::render {

struct TileRasterizer {
  const scene::Scene& scene;
  const RenderSettings& settings;
  const scene::CameraFrame& cam;
  const std::vector<ObjectSetup>& objects;
  const Geometry& geo;
  const Bins& bins;
  bool any_exit = false;  // some object reads glass layers behind its entry (peeling)
  int layers = 2;         // peeled glass surfaces kept per sample (with any_exit)
  Frame& frame;

  // Renders tile `tile` (pixels `b`) into the frame, counting into `counters` unless null.
  void operator()(int tile, const Region& b, TileCounters* counters) const;
};

}  // namespace lensmap::render
