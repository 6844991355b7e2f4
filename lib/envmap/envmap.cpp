// lensmap — environment maps: construction and validation of the data types.
#include "envmap/envmap.h"

#include <string>

namespace lensmap::envmap {

CubeMap MakeCubeMap(int size, int channels) {
  CubeMap m;
  m.size = size;
  m.channels = channels;
  for (auto& f : m.faces) f.assign(m.face_floats(), 0.0f);
  return m;
}

LatLongMap MakeLatLongMap(int width, int height, int channels) {
  LatLongMap m;
  m.width = width;
  m.height = height;
  m.channels = channels;
  m.pixels.assign(static_cast<std::size_t>(width) * height * channels, 0.0f);
  return m;
}

Status Validate(const CubeMap& map, const std::string& what) {
  if (map.size < 1 || map.channels < 1) {
    return Error{what + ": invalid cube map of size " + std::to_string(map.size) + " with " +
                 std::to_string(map.channels) + " channels (both must be >= 1)"};
  }
  for (int f = 0; f < 6; ++f) {
    if (map.faces[f].size() != map.face_floats()) {
      return Error{what + ": face " + std::to_string(f) + " holds " +
                   std::to_string(map.faces[f].size()) + " floats, expected " +
                   std::to_string(map.face_floats())};
    }
  }
  return OkStatus();
}

Status Validate(const LatLongMap& map, const std::string& what) {
  if (map.width < 1 || map.height < 1 || map.channels < 1) {
    return Error{what + ": invalid lat-long map " + std::to_string(map.width) + "x" +
                 std::to_string(map.height) + " with " + std::to_string(map.channels) +
                 " channels (all must be >= 1)"};
  }
  const std::size_t want = static_cast<std::size_t>(map.width) * map.height * map.channels;
  if (map.pixels.size() != want) {
    return Error{what + ": holds " + std::to_string(map.pixels.size()) + " floats, expected " +
                 std::to_string(want)};
  }
  return OkStatus();
}

}  // namespace lensmap::envmap
