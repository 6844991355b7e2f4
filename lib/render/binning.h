// lensmap render — screen triangles binned to the tiles they overlap.
#pragma once

#include <cstdint>
#include <vector>

#include "render/pipeline.h"
#include "render/screen.h"

namespace lensmap::render {

// Triangles binned to tiles: per tile, the indices into Geometry::tris, in scene order, those
// of the exit layer's back faces (PixelBox::exit_later) with kExitEntry added.
using Bins = std::vector<std::vector<std::uint32_t>>;

// A bin entry's top bit: the triangle is a back face of the exit layer, left out of the depth
// pass. (Screen triangles, at most 7 fan pieces of each scene triangle, stay below it.)
inline constexpr std::uint32_t kExitEntry = 1u << 31;
static_assert(7 * kMaxTriangles < kExitEntry);

// Bins in parallel (tile-local order = global order): chunks of triangles count their entries
// per tile, prefix sums over the chunks give each chunk its slots in every bin, then the chunks
// fill them. (Counts are capped at 2^26 entries: with very many tiles the chunks grow, down to
// one.)
Bins BinTriangles(const Geometry& geo, const TileGrid& grid);

}  // namespace lensmap::render
