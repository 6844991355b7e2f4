#include "render/run_estimate.h"

#include <algorithm>
#include <cstdint>
#include <thread>

namespace lensmap::render {

double PerSampleSeconds(scene::RenderModel model, bool fresnel_split) {
  switch (model) {
    case scene::RenderModel::exact:
      return 650e-9;
    case scene::RenderModel::raytrace:
      return fresnel_split ? 2e-6 : 1e-6;
    default:
      return 400e-9;
  }
}

RunEstimate EstimateRun(const RenderSettings& settings, const scene::Camera& camera,
                        long long frames, bool fresnel_split) {
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  RunEstimate e;
  e.samples = double(std::max<std::int64_t>(0, region.Width64())) *
              double(std::max<std::int64_t>(0, region.Height64())) *
              double(std::max(1, settings.spp)) * double(std::max(0ll, frames));
  e.threads = settings.threads > 0 ? settings.threads
                                   : int(std::max(1u, std::thread::hardware_concurrency()));
  e.seconds = e.samples * PerSampleSeconds(settings.model, fresnel_split) / e.threads;
  return e;
}

}  // namespace lensmap::render
