#include "scene/material.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "optics/interface.h"
#include "scene/scene.h"

namespace lensmap::scene {

Absorption Absorption::Of(const Glass& glass) {
  Absorption a;
  const double distance = glass.attenuation_distance;
  if (!(distance > 0) || !std::isfinite(distance)) return a;
  for (int k = 0; k < 3; ++k) {
    const double c = glass.attenuation_color[k];
    if (!(c < 1)) continue;  // 1 and above, or NaN: nothing absorbed
    a.sigma[k] = c > 0 ? -std::log(c) / distance : std::numeric_limits<double>::infinity();
    a.absorbs = a.absorbs || a.sigma[k] > 0;
  }
  return a;
}

glm::vec3 Absorption::Transmittance(double length) const {
  if (!absorbs || !(length > 0)) return glm::vec3(1);
  glm::vec3 t;
  for (int k = 0; k < 3; ++k) t[k] = sigma[k] > 0 ? float(std::exp(-sigma[k] * length)) : 1.0f;
  return t;
}

const MaterialTexture* TextureOf(const Material& material) {
  if (const auto* d = std::get_if<Diffuse>(&material)) return d->texture ? &d->texture : nullptr;
  if (const auto* e = std::get_if<Emissive>(&material)) return e->texture ? &e->texture : nullptr;
  return nullptr;
}

glm::vec3 ShadeOpaqueColor(const Scene& scene, const Material& material, const glm::dvec3& view,
                           const glm::dvec3& n, const TexCoord* tc) {
  auto textured = [&](const MaterialTexture& t) {
    return t && tc ? t.texture->Sample(tc->uv, tc->duv_dx, tc->duv_dy, t.sampler) : glm::vec3(1.0f);
  };
  if (const auto* d = std::get_if<Diffuse>(&material)) {
    const glm::vec3 e_over_pi =
        scene.environment ? scene.environment->irradiance.Irradiance(glm::vec3(n)) / float(M_PI)
                          : scene.ambient;
    return d->color * textured(d->texture) * glm::max(e_over_pi, glm::vec3(0));
  }
  if (const auto* m = std::get_if<Mirror>(&material)) {
    return m->tint * EnvironmentRadiance(scene, optics::Reflect(view, n));  // Property 1, Eq. 3
  }
  if (const auto* em = std::get_if<Emissive>(&material))
    return em->color * em->strength * textured(em->texture);
  return glm::vec3(0);
}

}  // namespace lensmap::scene
