// lensmap scene — surface textures: a MIP pyramid and filtered lookups by texture coordinates.
//
// Conventions:
// - Texture coordinates follow OpenGL and OBJ (mesh/mesh.h): u to the right, v up; (0, 0) is
//   the bottom-left corner of the image, (1, 1) its top-right. Texel (i, j) of a level of
//   w x h texels, row j = 0 at the top, has its centre at u = (i + 0.5) / w,
//   v = 1 - (j + 0.5) / h.
// - Texels are scene-linear RGB floats; the caller converts colour spaces before Make (the
//   scene loader reads images through io::ReadImage and OCIO). Values above 1 are kept.
// - The pyramid halves each side (floor, at least 1) until 1 x 1. Every texel of a level is
//   the area-weighted mean of the texels of the level below that its footprint covers, so odd
//   sizes are filtered exactly (no texel dropped or counted twice) and every level has the
//   mean of level 0.
// - The footprint of a lookup is the Jacobian of (u, v) with respect to the sample's screen
//   position (the renderer scales it by the sample spacing, 1 / sqrt(spp) pixels). Filters:
//   nearest and bilinear read level 0 only; trilinear blends the two levels around
//   log2(longest footprint axis in texels); anisotropic (the default) takes up to
//   max_anisotropy trilinear probes along the longer axis at the level of
//   log2(longer / probes), the footprint approximation of OpenGL's
//   EXT_texture_filter_anisotropic, so that grazing views stay sharp along the shorter axis.
// - Lookups are pure functions of their arguments: the same inputs give the same bits on any
//   thread.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "core/expected.h"

namespace lensmap::scene {

// What happens outside [0, 1]: repeat (tile), clamp (to the edge texels), mirror (tile with
// every other copy flipped, so the texture is continuous across its borders).
enum class TextureWrap : std::uint8_t { repeat, clamp, mirror };
enum class TextureFilter : std::uint8_t { nearest, bilinear, trilinear, anisotropic };

// "repeat", "clamp", "mirror"; "nearest", "bilinear", "trilinear", "anisotropic".
Expected<TextureWrap> ParseTextureWrap(std::string_view name);
Expected<TextureFilter> ParseTextureFilter(std::string_view name);

// How one material reads a texture: uv' = uv * scale + offset (glTF KHR_texture_transform's
// scale and offset, in this file's v-up convention), then the wrap modes and the filter.
struct TextureSampler {
  TextureWrap wrap_u = TextureWrap::repeat;
  TextureWrap wrap_v = TextureWrap::repeat;
  TextureFilter filter = TextureFilter::anisotropic;
  int max_anisotropy = 16;  // probes along the longer footprint axis, 1..64
  glm::dvec2 scale{1.0, 1.0};
  glm::dvec2 offset{0.0, 0.0};
};

class Texture {
 public:
  // Limits checked before any allocation.
  static constexpr int kMaxSide = 32768;

  // Builds the pyramid from `pixels`: width * height * channels floats, interleaved, row 0 at
  // the top (io::Image's layout). 1 channel (or 2 with alpha_channel = 1) is grey; otherwise
  // the first three channels other than `alpha_channel` are R, G, B. Alpha is not used.
  // Errors: a size outside 1..kMaxSide, too few pixels, a non-finite texel.
  static Expected<std::shared_ptr<const Texture>> Make(int width, int height, int channels,
                                                       const std::vector<float>& pixels,
                                                       int alpha_channel = -1);

  int levels() const { return int(levels_.size()); }
  int width(int level = 0) const { return levels_[level].width; }
  int height(int level = 0) const { return levels_[level].height; }
  // Texel (x, y) of a level, row 0 at the top; no wrapping (indices must be in range).
  const glm::vec3& Texel(int level, int x, int y) const {
    const Level& l = levels_[level];
    return l.texels[std::size_t(y) * l.width + x];
  }

  // Bilinear lookup in one level at texture coordinates (u, v) (after the sampler's
  // transform), with the sampler's wrap modes.
  glm::vec3 Bilinear(int level, glm::dvec2 uv, const TextureSampler& sampler) const;
  // The filtered lookup: uv and its screen derivatives (before the sampler's transform).
  glm::vec3 Sample(glm::dvec2 uv, glm::dvec2 duv_dx, glm::dvec2 duv_dy,
                   const TextureSampler& sampler) const;

 private:
  struct Level {
    int width = 0, height = 0;
    std::vector<glm::vec3> texels;
  };
  glm::vec3 Trilinear(double lod, glm::dvec2 uv, const TextureSampler& sampler) const;
  std::vector<Level> levels_;
};

}  // namespace lensmap::scene
