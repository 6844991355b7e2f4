#include <algorithm>
#include <cstdint>
#include <string>
#include <thread>

#include "core/text.h"
#include "render/renderer.h"
#include "scene/probe.h"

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

std::uint64_t EstimateProbeBytes(int face_size, int layers) {
  const std::uint64_t n2 =
      std::uint64_t(std::max(face_size, 0)) * std::uint64_t(std::max(face_size, 0));
  // The probe, and while it bakes one face's frame (R G B A Z, with layers N.X N.Y N.Z id) and
  // the peel depths of its six faces.
  return scene::ProbeBytes(face_size, layers) + n2 * (layers > 1 ? 9 : 5) * sizeof(float) +
         (layers > 1 ? 6 * n2 * sizeof(float) : 0);
}

Status CheckMemoryBudget(const RenderSettings& settings, const scene::Camera& camera,
                         std::uint64_t budget, bool peels, std::uint64_t probe_bytes) {
  const std::uint64_t frame = EstimateFrameBytes(settings, camera, peels);
  const std::uint64_t need = frame + probe_bytes;
  if (budget == 0 || need <= budget) return OkStatus();
  if (probe_bytes > 0 && frame <= budget)
    return Error{"the near-field probes need about " + ByteSizeText(probe_bytes) +
                 " (EstimateProbeBytes: their maps, layers and surfaces) beside the frame's " +
                 ByteSizeText(frame) + ", over the memory budget of " + ByteSizeText(budget)};
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  return Error{"the frame needs about " + ByteSizeText(need) + " (" +
               std::to_string(region.width()) + "x" + std::to_string(region.height()) +
               " pixels x " + std::to_string(FrameChannels(settings).size()) +
               " channels x 4 bytes, and tile buffers), over the memory budget of " +
               ByteSizeText(budget)};
}

}  // namespace lensmap::render
