// lensmap — environment maps: cube maps and lat-long maps, their data layout.
//
// Conventions (see ../shared/docs/cubemaps.md):
// - Cube faces in OpenGL order and orientation: +X 0, -X 1, +Y 2, -Y 3, +Z 4, -Z 5; texel
//   centres at (i + 0.5)/N; row 0 is the top row of the stored face image.
// - Lat-long default: OpenEXR's convention, dir = (sin(lon) cos(lat), sin(lat), cos(lon) cos(lat)),
//   lon = -2 pi (u - 0.5), lat = pi (0.5 - v): the image centre looks at +Z, +X is at a quarter
//   width, +Y is up.
// - Pixels are float, interleaved, `channels` per texel, row-major.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace lensmap::envmap {

enum class CubeFace : int { px = 0, nx = 1, py = 2, ny = 3, pz = 4, nz = 5 };

struct CubeMap {
  int size = 0;      // N: every face is N x N texels
  int channels = 0;  // any count (alpha included)
  std::array<std::vector<float>, 6> faces;  // each size * size * channels floats

  float* texel(int face, int col, int row) {
    return faces[face].data() + (static_cast<std::size_t>(row) * size + col) * channels;
  }
  const float* texel(int face, int col, int row) const {
    return faces[face].data() + (static_cast<std::size_t>(row) * size + col) * channels;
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

}  // namespace lensmap::envmap
