#include "render/renderer.h"

#include <chrono>
#include <vector>

#include "core/clock.h"
#include "render/binning.h"
#include "render/object_setup.h"
#include "render/pipeline.h"
#include "render/screen.h"
#include "render/tile_counters.h"
#include "render/tile_rasterizer.h"

namespace lensmap::render {

using scene::Glass;
using scene::LensSource;
using scene::Object;
using scene::Scene;

bool PeelsGlass(const Scene& scene) {
  for (const Object& o : scene.objects)
    if (const auto* g = std::get_if<Glass>(&o.material); g && g->lens == LensSource::local)
      return true;
  return false;
}

Expected<Frame> Render(const Scene& scene, const RenderSettings& settings, RenderStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  Expected<View> view = CheckSettings(scene, settings);
  if (!view) return view.error();
  Expected<std::vector<ObjectSetup>> objects = SetupObjects(scene, settings);
  if (!objects) return objects.error();
  bool counted = false, any_exit = false;  // counted: some object counts glass or probe work
  for (std::size_t o = 0; o < objects->size(); ++o) {
    counted = counted || (*objects)[o].glass || scene.objects[o].probe;
    any_exit = any_exit || (*objects)[o].needs_exit;
  }

  Frame frame = MakeFrame(*view, settings);
  if (settings.record_directions)
    frame.directions.assign(std::size_t(view->region.width()) * view->region.height(),
                            glm::vec3(0));
  const TileGrid grid(view->region, settings.tile);
  std::vector<TileCounters> tile_counters(counted ? grid.count() : 0);
  Geometry geo;
  Bins bins;
  const TileRasterizer rasterizer{
      scene, settings, view->camera, *objects,
      geo,   bins,     any_exit,     settings.layers > 0 ? settings.layers : kMaxLayers,
      frame};
  const int threads = RunTiles(
      settings, grid,
      [&] {
        geo = BuildScreenTriangles(
            scene, settings, view->camera, view->region,
            CullBackFaces(scene, *objects, view->camera),
            any_exit ? ExitLater(scene, *objects, view->camera) : std::vector<std::uint8_t>());
        bins = BinTriangles(geo, grid);
      },
      [&](int tile, const Region& b) {
        rasterizer(tile, b, counted ? &tile_counters[tile] : nullptr);
      });

  if (stats) {
    RenderStats st;
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.cpu_seconds = ProcessCpuSeconds() - cpu0;
    st.triangles = geo.scene_triangles;
    st.rasterized = (long long)geo.tris.size();
    st.threads = threads;
    st.tiles = grid.count();
    for (const TileCounters& c : tile_counters) c.AddTo(st);
    *stats = st;
  }
  return frame;
}

}  // namespace lensmap::render
