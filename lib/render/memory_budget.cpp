#include <algorithm>
#include <cstdint>
#include <string>
#include <thread>

#include "core/text.h"
#include "render/renderer.h"

namespace lensmap::render {

std::uint64_t EstimateFrameBytes(const RenderSettings& settings, const scene::Camera& camera,
                                 bool peels) {
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  const std::uint64_t w = std::uint64_t(std::max<std::int64_t>(0, region.Width64()));
  const std::uint64_t h = std::uint64_t(std::max<std::int64_t>(0, region.Height64()));
  const std::uint64_t pixels = w * h;
  std::uint64_t bytes = pixels * FrameChannels(settings).size() * sizeof(float);
  if (settings.record_directions) bytes += pixels * sizeof(glm::vec3);
  // Per sample of a tile: fixed-point x and y, the nearest 1/w and triangle, the same for each
  // peeled glass layer and its counts (TileRasterizer's buffers).
  const std::uint64_t layers =
      peels ? std::uint64_t(settings.layers > 0 ? settings.layers : kMaxLayers) : 1;
  const std::uint64_t kSampleBytes =
      2 * sizeof(std::int64_t) + (1 + layers) * (sizeof(double) + 4) + (peels ? 2 : 0);
  const std::uint64_t ts = std::uint64_t(std::clamp(settings.tile, 1, 4096));
  const std::uint64_t tiles = ((w + ts - 1) / ts) * ((h + ts - 1) / ts);
  const std::uint64_t threads =
      settings.threads > 0 ? std::uint64_t(settings.threads)
                           : std::uint64_t(std::max(1u, std::thread::hardware_concurrency()));
  const std::uint64_t tile_pixels = std::min(ts * ts, pixels);
  bytes += std::min(threads, tiles) * tile_pixels * std::uint64_t(std::max(1, settings.spp)) *
           kSampleBytes;
  return bytes;
}

Status CheckMemoryBudget(const RenderSettings& settings, const scene::Camera& camera,
                         std::uint64_t budget, bool peels) {
  const std::uint64_t need = EstimateFrameBytes(settings, camera, peels);
  if (budget == 0 || need <= budget) return OkStatus();
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  return Error{"the frame needs about " + ByteSizeText(need) + " (" +
               std::to_string(region.width()) + "x" + std::to_string(region.height()) +
               " pixels x " + std::to_string(FrameChannels(settings).size()) +
               " channels x 4 bytes, and tile buffers), over the memory budget of " +
               ByteSizeText(budget)};
}

}  // namespace lensmap::render
