#include "render/frame_image.h"

#include <utility>

namespace lensmap::render {

io::Image FrameToImage(Frame frame, const FrameInfo& info) {
  io::Image img;
  img.width = frame.region.width();
  img.height = frame.region.height();
  img.channels = frame.channels();
  img.channel_names = frame.channel_names;
  img.alpha_channel = 3;
  img.pixels = std::move(frame.pixels);
  img.x = frame.region.x0;
  img.y = frame.region.y0;
  img.full_width = frame.full_width;
  img.full_height = frame.full_height;
  img.source_type = io::PixelType::float32;
  img.SetMeta("Software", std::string("lensmap ") + LENSMAP_VERSION);
  img.SetMeta("lensmap:version", LENSMAP_VERSION);
  img.SetMeta("lensmap:scene", info.scene);
  img.SetMeta("lensmap:model", info.model);
  img.SetMeta("lensmap:spp", std::to_string(info.spp));
  img.SetMeta("lensmap:render_seconds", std::to_string(info.seconds));
  return img;
}

}  // namespace lensmap::render
