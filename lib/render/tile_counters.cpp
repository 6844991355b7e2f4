#include "render/tile_counters.h"

namespace lensmap::render {

void TileCounters::AddTo(RenderStats& st) const {
  st.glass_samples += samples;
  for (int f = 0; f < kFallbackCount; ++f) st.fallbacks[f] += fallbacks[f];
  for (int p = 0; p < kLensPathCount; ++p) st.lens_paths[p] += lens_paths[p];
  st.probe_lookups += probe_lookups;
  st.probe_hits += probe_hits;
  st.probe_unconverged += probe_unconverged;
  st.series_samples += series_samples;
  st.series_cut += series_cut;
  st.tir_walks += tir_walks;
  st.tir_reflections += tir_reflections;
  st.tir_exhausted += tir_exhausted;
}

}  // namespace lensmap::render
