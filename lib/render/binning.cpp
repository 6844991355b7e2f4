#include "render/binning.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace lensmap::render {

Bins BinTriangles(const Geometry& geo, const TileGrid& grid) {
  const int tile_count = grid.count(), ts = grid.size;
  const Region& region = grid.region;
  Bins bins(tile_count);
  const std::size_t nt = geo.tris.size();
  std::size_t chunk = 16384;
  while (chunk < nt && ((nt + chunk - 1) / chunk) * std::size_t(tile_count) > (1u << 26))
    chunk *= 2;
  const std::size_t chunks = std::max<std::size_t>(1, (nt + chunk - 1) / chunk);
  std::vector<std::uint32_t> slot(chunks * std::size_t(tile_count), 0);
  // The tile column of every pixel column of the region, and the tile row's first tile of every
  // pixel row (no division per triangle).
  std::vector<int> column(region.width()), row_first(region.height());
  for (int x = 0; x < region.width(); ++x) column[x] = x / ts;
  for (int y = 0; y < region.height(); ++y) row_first[y] = (y / ts) * grid.columns;
  // Visits the tiles triangle i overlaps.
  auto for_tiles = [&](std::size_t i, auto&& visit) {
    const PixelBox& e = geo.boxes[i];
    const int x0 = std::max(e.min_x, region.x0), x1 = std::min(e.max_x, region.x1 - 1);
    const int y0 = std::max(e.min_y, region.y0), y1 = std::min(e.max_y, region.y1 - 1);
    if (x0 > x1 || y0 > y1) return;
    const int c0 = column[x0 - region.x0], c1 = column[x1 - region.x0];
    const int r1 = row_first[y1 - region.y0];
    for (int r = row_first[y0 - region.y0]; r <= r1; r += grid.columns)
      for (int c = c0; c <= c1; ++c) visit(r + c);
  };
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* count = slot.data() + c * tile_count;
    for (std::size_t i = c * chunk; i < std::min(nt, (c + 1) * chunk); ++i)
      for_tiles(i, [&](int tile) { ++count[tile]; });
  });
  tbb::parallel_for(0, tile_count, [&](int tile) {
    std::uint32_t total = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::uint32_t n = slot[c * tile_count + tile];
      slot[c * tile_count + tile] = total;  // the chunk's first slot in this bin
      total += n;
    }
    bins[tile].resize(total);
  });
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* next = slot.data() + c * tile_count;
    for (std::size_t i = c * chunk; i < std::min(nt, (c + 1) * chunk); ++i) {
      const std::uint32_t entry = std::uint32_t(i) | (geo.boxes[i].exit_later ? kExitEntry : 0);
      for_tiles(i, [&](int tile) { bins[tile][next[tile]++] = entry; });
    }
  });
  return bins;
}

}  // namespace lensmap::render
