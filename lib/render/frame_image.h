// lensmap render — a rendered frame as an image to write: its channels, its place in the full
// image (the EXR data window inside the display window) and lensmap's metadata.
#pragma once

#include <string>

#include "io/image.h"
#include "render/frame.h"

namespace lensmap::render {

// What the image's metadata says about the render.
struct FrameInfo {
  std::string scene;   // the scene file (lensmap:scene)
  std::string model;   // the render's model (lensmap:model)
  int spp = 0;         // lensmap:spp
  double seconds = 0;  // lensmap:render_seconds
};

// The frame's pixels and channel names (alpha: channel 3), at (region.x0, region.y0) of
// full_width x full_height, float, with the metadata Software, lensmap:version, lensmap:scene,
// lensmap:model, lensmap:spp and lensmap:render_seconds. The frame is taken by value: move a
// frame that is not needed afterwards (its pixels can be most of memory) and none is copied.
io::Image FrameToImage(Frame frame, const FrameInfo& info);

}  // namespace lensmap::render
