// lensmap render — what a tile's samples count (glass samples, fallbacks and lens paths, probe
// lookups, series), summed over the tiles into RenderStats.
#pragma once

#include <array>

#include "render/frame.h"

namespace lensmap::render {

// Per-tile counters, summed after the tiles (integers: the sum does not depend on the order).
struct TileCounters {
  long long samples = 0;
  std::array<long long, kFallbackCount> fallbacks{};
  std::array<long long, kLensPathCount> lens_paths{};
  long long probe_lookups = 0, probe_hits = 0, probe_unconverged = 0;
  long long series_samples = 0, series_cut = 0;
  long long tir_walks = 0, tir_reflections = 0, tir_exhausted = 0;
  void Count(Fallback f) { fallbacks[int(f)]++; }
  void Count(LensPath p) { lens_paths[int(p)]++; }
  // Adds these counts to `stats`.
  void AddTo(RenderStats& stats) const;
};

}  // namespace lensmap::render
