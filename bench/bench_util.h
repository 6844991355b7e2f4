// lensmap benchmarks — shared inputs.
#pragma once

#include <glm/mat3x3.hpp>

#include <memory>
#include <string>

#include "envmap/layout.h"
#include "scene/environment.h"

namespace lensmap::bench {

// data/envmaps/courtyard_512.exr as the scene's environment, read once.
inline std::shared_ptr<const scene::Environment> Courtyard() {
  static std::shared_ptr<const scene::Environment> env = [] {
    auto e = envmap::ReadEnvironment(std::string(LENSMAP_DATA_DIR) + "/envmaps/courtyard_512.exr",
                                     envmap::Layout::latlong);
    return std::shared_ptr<const scene::Environment>(
        *scene::MakeEnvironment(std::move(e->latlong), glm::dmat3(1.0), 1.0f));
  }();
  return env;
}

}  // namespace lensmap::bench
