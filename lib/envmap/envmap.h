// lensmap — environment maps: cube maps and lat-long maps, their data layout.
//
// Conventions (see docs/cubemaps.md):
// - Cube faces in OpenGL order and orientation: +X 0, -X 1, +Y 2, -Y 3, +Z 4, -Z 5; texel
//   centres at (i + 0.5)/N; row 0 is the top row of the stored face image.
// - Lat-long default: OpenEXR's convention, dir = (sin(lon) cos(lat), sin(lat), cos(lon) cos(lat)),
//   lon = -2 pi (u - 0.5), lat = pi (0.5 - v): the image centre looks at +Z, +X is at a quarter
//   width, +Y is up. Row 0 is the top row (v = 0). Other conventions: mapping.h.
// - Pixels are float, interleaved, `channels` per texel, row-major.
//
// The module: envmap.h (data), mapping.h (direction <-> texel), sample.h (lookups, filters),
// transform.h (cube symmetries, resampling, conversions).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/expected.h"

namespace lensmap::envmap {

enum class CubeFace : int { px = 0, nx = 1, py = 2, ny = 3, pz = 4, nz = 5 };

struct CubeMap {
  int size = 0;                             // N: every face is N x N texels
  int channels = 0;                         // any count (alpha included)
  std::array<std::vector<float>, 6> faces;  // each size * size * channels floats

  float* texel(int face, int col, int row) {
    return faces[face].data() + (static_cast<std::size_t>(row) * size + col) * channels;
  }
  const float* texel(int face, int col, int row) const {
    return faces[face].data() + (static_cast<std::size_t>(row) * size + col) * channels;
  }
  // Floats per face: size * size * channels.
  std::size_t face_floats() const {
    return static_cast<std::size_t>(size) * size * static_cast<std::size_t>(channels);
  }
};

struct LatLongMap {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;  // width * height * channels floats

  float* texel(int col, int row) {
    return pixels.data() + (static_cast<std::size_t>(row) * width + col) * channels;
  }
  const float* texel(int col, int row) const {
    return pixels.data() + (static_cast<std::size_t>(row) * width + col) * channels;
  }
};

// A cube map of `size` x `size` faces with `channels` floats per texel, all zero.
// Preconditions: size >= 1, channels >= 1 (not checked; use Validate on untrusted data).
CubeMap MakeCubeMap(int size, int channels);
// A width x height lat-long map with `channels` floats per texel, all zero. Same preconditions.
LatLongMap MakeLatLongMap(int width, int height, int channels);

// Ok when size >= 1, channels >= 1 and every face holds size * size * channels floats;
// otherwise an Error naming `what` (e.g. the file name) and the inconsistency.
Status Validate(const CubeMap& map, const std::string& what = "cube map");
// Ok when width, height, channels >= 1 and pixels holds width * height * channels floats.
Status Validate(const LatLongMap& map, const std::string& what = "lat-long map");

}  // namespace lensmap::envmap
