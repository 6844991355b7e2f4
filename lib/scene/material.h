// lensmap scene — materials: what a surface is made of, and how an opaque one looks.
//
// Meanings follow glTF 2.0 where it has them (baseColor and emissive textures,
// KHR_materials_ior, _volume, _dispersion, _emissive_strength).
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <variant>

#include "scene/model.h"
#include "scene/texture.h"

namespace lensmap::scene {

struct Scene;

// A texture as a material reads it (glTF's baseColorTexture and emissiveTexture: the texture
// multiplies the material's factor). Null: none.
struct MaterialTexture {
  std::shared_ptr<const Texture> texture;
  TextureSampler sampler;
  explicit operator bool() const { return texture != nullptr; }
};

// Lambertian, lit by the environment's irradiance (or the scene's ambient term): albedo =
// color * texture(uv).
struct Diffuse {
  glm::vec3 color{0.8f};
  MaterialTexture texture;
};
struct Mirror {
  glm::vec3 tint{1.0f};
};
// Radiance color * strength * texture(uv).
struct Emissive {
  glm::vec3 color{1.0f};
  float strength = 1;
  MaterialTexture texture;
};

// Where a glass object's lens comes from (the paper's Section 2).
enum class LensSource : std::uint8_t {
  local,  // the lattice of lenses: per pixel, the osculating spheres at the entry and exit
  fit,    // one lens per object, from the mesh (lensmap fit)
  user,   // one lens per object, given in the scene
};

// A per-object lens in world space: rho1, rho2, d as in docs/lens-model.md, the optical axis
// (light travels along +axis) and the first vertex.
struct ObjectLens {
  double rho1 = 0, rho2 = 0, d = 0;
  glm::dvec3 axis{0, 0, 1};
  glm::dvec3 vertex{0, 0, 0};
};

// A translucent object (glTF KHR_materials_ior, _volume, _dispersion meanings).
struct Glass {
  float ior = 1.5f;
  float abbe = 0;  // Abbe number V_d; 0 = no dispersion
  glm::vec3 attenuation_color{1.0f};
  float attenuation_distance = 0;  // 0 = no absorption (glTF: +infinity)
  bool fresnel = true;             // Fresnel at the entry, with the true surface normal
  LensSource lens = LensSource::local;
  ObjectLens object_lens;            // for fit and user
  std::optional<RenderModel> model;  // per object; else the render's model
};

using Material = std::variant<Diffuse, Mirror, Emissive, Glass>;

// Beer-Lambert absorption inside a glass (KHR_materials_volume), the one meaning both
// renderers use: over a length L, T = exp(-sigma L) per channel with
// sigma = -ln(attenuation_color) / attenuation_distance. The colour is clamped to [0, 1]: a
// channel at 1 or above absorbs nothing, a channel at 0 (or below) absorbs everything over any
// L > 0; a NaN channel absorbs nothing. attenuation_distance <= 0 or not finite (glTF: +inf)
// means no absorption. L <= 0 (or NaN) transmits everything; L = +inf nothing that absorbs.
struct Absorption {
  glm::dvec3 sigma{0};   // per channel, >= 0, +inf for a zero channel
  bool absorbs = false;  // some channel has sigma > 0

  static Absorption Of(const Glass& glass);
  glm::vec3 Transmittance(double length) const;
};

// The material's texture (diffuse or emissive), or null.
const MaterialTexture* TextureOf(const Material& material);

// Texture coordinates at a surface point and their derivatives with respect to the sample's
// screen position, in units of the sample spacing (1 / sqrt(spp) pixels): the footprint a
// texture lookup filters over.
struct TexCoord {
  glm::dvec2 uv{0.0};
  glm::dvec2 duv_dx{0.0};
  glm::dvec2 duv_dy{0.0};
};

// The colour of an opaque surface (Diffuse, Mirror, Emissive; black for Glass) seen along the
// unit direction `view`, with `n` the unit shading normal facing the viewer, and the texture
// coordinates when the material has a texture (null: the texture is not applied). The
// rasterizer and the reference renderer both shade with this.
glm::vec3 ShadeOpaqueColor(const Scene& scene, const Material& material, const glm::dvec3& view,
                           const glm::dvec3& n, const TexCoord* tc);

}  // namespace lensmap::scene
