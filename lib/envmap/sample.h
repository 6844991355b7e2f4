// lensmap — environment maps: lookups (the renderer's hot path) and reconstruction filters.
//
// All lookups are thread-safe (they only read the map), allocate nothing, and write
// `map.channels` floats to `out`. Directions need not be normalised but should be non-zero and
// finite; zero, infinite or NaN directions give a finite value from somewhere in the map (never
// undefined behaviour).
//
// Cube lookups are seamless: a filter footprint that crosses a face edge takes the texels beyond
// the edge from the adjacent face, by folding the face's texel grid over the edge (the texel k
// rows beyond an edge is the adjacent face's texel k rows in from it, at the same position along
// the edge; this is the texel whose cell contains that texel's direction). Within the three-face
// corners no texel exists beyond both edges: those taps are dropped and the remaining weights
// renormalised (for bilinear at the very corner: the mean of the three corner texels). The result
// is continuous across every edge and corner. Accuracy: away from an edge's midpoint the folded
// footprint is sheared on the sphere, so next to edges a lookup is continuous but only first-order
// accurate (as GPU seamless filtering): on a smooth map at N = 64, errors up to ~2e-3 of a unit
// gradient next to edges against ~2e-4 inside faces.
//
// Lat-long lookups wrap around in longitude and cross over the poles: the row above row 0 is
// row 0 half a turn away in longitude (for an odd width, the mean of the two nearest columns).
#pragma once

#include <string_view>

#include <glm/glm.hpp>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "envmap/mapping.h"

namespace lensmap::envmap {

// Reconstruction kernels, separable, applied on the source texel grid.
//   bilinear     tent, 2 x 2 taps, interpolating.
//   catmull_rom  cubic Catmull-Rom (Mitchell-Netravali B = 0, C = 1/2), 4 x 4 taps,
//                interpolating, sharp; small negative lobes.
//   bspline      cubic B-spline (B = 1, C = 0), 4 x 4 taps, positive, smoothing (not
//                interpolating).
//   lanczos3     sinc windowed by sinc(x/3), 6 x 6 taps, weights normalised to sum 1 (tabulated
//                at 1024 fractions and interpolated, within 1e-6 of the exact kernel); the
//                sharpest, with negative lobes (ringing at HDR edges).
// Catmull-Rom and Lanczos can produce values below the source's minimum (and above its maximum)
// near strong edges; lookups return them as they are. Resampling (transform.h) clamps negative
// results to 0 by default and counts them; nothing ever clamps from above.
enum class Filter { bilinear, catmull_rom, bspline, lanczos3 };

// Parses a filter name (case-insensitive): "bilinear", "bicubic" / "catmull-rom", "bspline" /
// "b-spline", "lanczos3" / "lanczos". Unknown names give an Error listing the accepted ones.
Expected<Filter> ParseFilter(std::string_view name);
// The canonical name: "bilinear", "catmull-rom", "bspline", "lanczos3".
std::string_view ToString(Filter filter);
// Taps per axis: 2, 4, 4, 6.
int FilterTaps(Filter filter);
// True for kernels with negative lobes (Catmull-Rom, Lanczos 3).
bool HasNegativeLobes(Filter filter);
// The kernel's weight for a tap at signed distance x (texels) from the sample point, before
// Lanczos's normalisation: tent max(0, 1 - |x|), the cubics, and sinc(x) sinc(x/3) for |x| < 3.
double FilterWeight(Filter filter, double x);

// ---- Cube maps --------------------------------------------------------------------------------

// Seamless bilinear lookup of `map` in direction `dir`. Preconditions: Validate(map) holds.
void SampleBilinear(const CubeMap& map, const glm::vec3& dir, float* out);
void SampleBilinear(const CubeMap& map, const glm::dvec3& dir, float* out);

// Seamless lookup with any filter (the same as SampleBilinear for Filter::bilinear).
void Sample(const CubeMap& map, const glm::dvec3& dir, Filter filter, float* out);

// Float lookups of `count` directions with any filter (the resampler's call: the filter and
// channel dispatch happen once): out + i * map.channels gets dirs[i]'s value. Float texel
// coordinates: within ~1e-7 N texels of Sample's.
void SampleMany(const CubeMap& map, const glm::vec3* dirs, int count, Filter filter, float* out);

// The seamless bilinear footprint of `dir`: the 4 texels SampleBilinear blends, (col, row),
// (col + 1, row), (col, row + 1), (col + 1, row + 1) in that order, and their weights (summing
// to 1). Beyond a three-face corner a tap is nullptr with weight 0, the others renormalised.
// For lookups that combine the channels themselves (the near field's inverse distances).
struct BilinearFootprint {
  const float* texel[4];
  float weight[4];
};
BilinearFootprint LocateBilinear(const CubeMap& map, const glm::dvec3& dir);

// The texel (col, row) of `face`, where col and row may lie up to any distance outside
// [0, size): beyond an edge the grid is folded onto the adjacent face (see above). Returns
// nullptr when the position lies beyond two edges of a corner (no texel there).
const float* FetchFolded(const CubeMap& map, int face, int col, int row);

// ---- Lat-long maps ------------------------------------------------------------------------------

// Bilinear lookup of `map` in direction `dir`, wrapping in longitude, crossing over the poles.
// The float overload (the renderer's) computes the angles with FastAtan2 (core/fastmath.h,
// within 3.5e-7 rad); the double one with the library's atan2.
void SampleBilinear(const LatLongMap& map, const glm::vec3& dir, float* out,
                    LatLongConvention convention = LatLongConvention::exr);
void SampleBilinear(const LatLongMap& map, const glm::dvec3& dir, float* out,
                    LatLongConvention convention = LatLongConvention::exr);

// Lookup with any filter.
void Sample(const LatLongMap& map, const glm::dvec3& dir, Filter filter, float* out,
            LatLongConvention convention = LatLongConvention::exr);

// Float lookups of `count` directions with any filter, as SampleMany for cube maps; the angles
// with FastAtan2 (as the float SampleBilinear).
void SampleMany(const LatLongMap& map, const glm::vec3* dirs, int count, Filter filter, float* out,
                LatLongConvention convention = LatLongConvention::exr);

}  // namespace lensmap::envmap
