#include "scene/scene.h"

namespace lensmap::scene {

glm::vec3 EnvironmentRadiance(const Scene& scene, const glm::dvec3& dir) {
  return scene.environment ? scene.environment->Lookup(glm::vec3(dir)) : glm::vec3(0);
}

}  // namespace lensmap::scene
