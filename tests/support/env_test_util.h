// lensmap tests — environments built from a function of direction (smooth, no seams).
#pragma once

#include <glm/vec3.hpp>

#include <memory>

#include "envmap/mapping.h"
#include "render/renderer.h"

namespace lensmap::test {

// A width x height RGB lat-long environment (OpenEXR convention) whose texel centres hold
// f(direction), unrotated, intensity 1.
template <class F>
std::shared_ptr<const scene::Environment> LatLongEnvironment(int width, int height, F f) {
  envmap::LatLongMap m;
  m.width = width;
  m.height = height;
  m.channels = 3;
  m.pixels.resize(std::size_t(width) * height * 3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const glm::vec3 v = f(envmap::LatLongToDirection((c + 0.5) / width, (r + 0.5) / height));
      float* p = m.texel(c, r);
      p[0] = v.r, p[1] = v.g, p[2] = v.b;
    }
  return *scene::MakeEnvironment(std::move(m), glm::dmat3(1.0), 1.0f);
}

}  // namespace lensmap::test
