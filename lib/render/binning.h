// lensmap render — screen triangles binned to the tiles they overlap.
#pragma once

#include <cstdint>
#include <vector>

#include "render/pipeline.h"
#include "render/screen.h"

namespace lensmap::render {

// Triangles binned to tiles: per tile, the indices into Geometry::tris, in scene order.
using Bins = std::vector<std::vector<std::uint32_t>>;

// Bins in parallel (tile-local order = global order): chunks of triangles count their entries
// per tile, prefix sums over the chunks give each chunk its slots in every bin, then the chunks
// fill them. (Counts are capped at 2^26 entries: with very many tiles the chunks grow, down to
// one.)
Bins BinTriangles(const Geometry& geo, const TileGrid& grid);

}  // namespace lensmap::render
