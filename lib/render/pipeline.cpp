#include "render/pipeline.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <string>

namespace lensmap::render {

Status CheckTriangles(const scene::Scene& scene) {
  long long triangles = 0;
  for (const scene::Object& o : scene.objects) triangles += (long long)o.mesh.faces.size();
  if (triangles > kMaxTriangles)
    return Error{"the scene has " + std::to_string(triangles) + " triangles, more than " +
                 std::to_string(kMaxTriangles)};
  return OkStatus();
}

Expected<View> CheckSettings(const scene::Scene& scene, const RenderSettings& settings) {
  Expected<scene::CameraFrame> cam = scene::MakeCameraFrame(settings.camera.value_or(scene.camera));
  if (!cam) return cam.error();
  if (settings.spp < 1 || settings.spp > kMaxSpp)
    return Error{"spp: must lie in 1.." + std::to_string(kMaxSpp)};
  if (settings.tile < 1 || settings.tile > 4096) return Error{"tile: must lie in 1..4096"};
  if (settings.threads < 0) return Error{"threads: must be >= 0"};
  if (settings.layers < 0 || settings.layers > kMaxLayers)
    return Error{"layers: must lie in 0.." + std::to_string(kMaxLayers) + " (0: as needed)"};
  if (settings.layers == 1) return Error{"layers: 1 keeps no exit surface; use 2 or more"};
  const Region region = settings.region.value_or(Region{0, 0, cam->width, cam->height});
  if (region.x0 < 0 || region.y0 < 0 || region.x1 > cam->width || region.y1 > cam->height ||
      region.Width64() <= 0 || region.Height64() <= 0)
    return Error{"region: " + std::to_string(region.x0) + "," + std::to_string(region.y0) + "," +
                 std::to_string(region.x1) + "," + std::to_string(region.y1) +
                 " is empty or outside the image " + std::to_string(cam->width) + "x" +
                 std::to_string(cam->height)};
  if ((long long)region.width() * region.height() * settings.spp > kMaxSamples)
    return Error{"width x height x spp exceeds " + std::to_string(kMaxSamples) + " samples"};
  if (!settings.peel_depth.empty() &&
      settings.peel_depth.size() != std::size_t(region.width()) * region.height())
    return Error{"peel_depth: " + std::to_string(settings.peel_depth.size()) +
                 " depths for a region of " + std::to_string(region.width()) + "x" +
                 std::to_string(region.height()) + " pixels"};
  if (Status st = CheckTriangles(scene); !st) return st.error();
  for (const scene::Object& o : scene.objects)
    if (scene::TextureOf(o.material) && !o.mesh.has_uvs())
      return Error{"object \"" + o.name +
                   "\": its material has a texture but its mesh has no texture coordinates"};
  return View{*cam, region};
}

Frame MakeFrame(const View& view, const RenderSettings& settings) {
  Frame frame;
  frame.full_width = view.camera.width;
  frame.full_height = view.camera.height;
  frame.region = view.region;
  frame.channel_names = FrameChannels(settings);
  frame.pixels.assign(std::size_t(view.region.width()) * view.region.height() * frame.channels(),
                      0.0f);
  return frame;
}

TileGrid::TileGrid(const Region& r, int tile_size)
    : region(r),
      size(tile_size),
      columns((r.width() + tile_size - 1) / tile_size),
      rows((r.height() + tile_size - 1) / tile_size) {}

Region TileGrid::Bounds(int tile) const {
  const int x0 = region.x0 + (tile % columns) * size, y0 = region.y0 + (tile / columns) * size;
  return {x0, y0, std::min(x0 + size, region.x1), std::min(y0 + size, region.y1)};
}

int RunTiles(const RenderSettings& settings, const TileGrid& grid,
             const std::function<void()>& prepare,
             const std::function<void(int, const Region&)>& tile) {
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  int threads = 0;
  arena.execute([&] {
    threads = tbb::this_task_arena::max_concurrency();
    if (prepare) prepare();
    std::atomic<int> done{0};
    const int count = grid.count();
    tbb::parallel_for(0, count, [&](int i) {
      tile(i, grid.Bounds(i));
      const int d = ++done;
      if (settings.progress) settings.progress(d, count);
    });
  });
  return threads;
}

// (8 lanes wide where the CPU has AVX-512, 4 with AVX2; no fused multiply-adds, as everywhere
// here (-ffp-contract=off): the same operations, rounded the same.)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void ViewRays(
    const scene::CameraFrame& cam, const std::int64_t* fx, const std::int64_t* fy, std::size_t n,
    double* x, double* y, double* z) {
  const glm::dvec3 f = cam.forward, r = cam.right, u = cam.up;
  const double w = cam.width, h = cam.height, tx = cam.tan_half_x, ty = cam.tan_half_y;
  for (std::size_t k = 0; k < n; ++k) {
    // (Sample positions are inside the image, below 2^23 in fixed point: through int32, whose
    // conversion to double has a packed instruction, where int64's has none before AVX-512.)
    const double sx = double(std::int32_t(fx[k])) / double(kSubpixel),
                 sy = double(std::int32_t(fy[k])) / double(kSubpixel);
    const double nx = 2 * sx / w - 1, ny = 1 - 2 * sy / h;
    const double a = nx * tx, b = ny * ty;
    const double vx = f.x + a * r.x + b * u.x, vy = f.y + a * r.y + b * u.y,
                 vz = f.z + a * r.z + b * u.z;
    const double inv = 1.0 / std::sqrt(vx * vx + vy * vy + vz * vz);
    x[k] = vx * inv;
    y[k] = vy * inv;
    z[k] = vz * inv;
  }
}

glm::vec3 ShadeOpaqueObject(const scene::Scene& scene, const scene::Object& obj,
                            const glm::dvec3& view, const glm::dvec3& n,
                            const scene::TexCoord& tc) {
  return scene::ShadeOpaqueColor(scene, obj.material, view, n, obj.mesh.has_uvs() ? &tc : nullptr);
}

}  // namespace lensmap::render
