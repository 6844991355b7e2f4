// lensmap scene — the refraction models a scene is rendered with, and their names.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "core/expected.h"
#include "optics/lens.h"

namespace lensmap::scene {

// The refraction models: the optics core's (lib/optics, optics::Model: each has its value),
// plus `raytrace`, the exact reference through the actual triangle mesh (lib/reference).
enum class RenderModel : std::uint8_t {
  none = std::uint8_t(optics::Model::none),
  plate = std::uint8_t(optics::Model::plate),
  thin = std::uint8_t(optics::Model::thin),
  paraxial = std::uint8_t(optics::Model::paraxial),
  exact = std::uint8_t(optics::Model::exact),
  mirror = std::uint8_t(optics::Model::mirror),
  raytrace,  // after the optics' models
};
inline constexpr int kRenderModelCount = 7;
static_assert(int(RenderModel::raytrace) == int(optics::kAllModels.size()) &&
                  kRenderModelCount == int(optics::kAllModels.size()) + 1,
              "RenderModel holds the optics' models, then raytrace");

// The optics model a rasterizer model traces (the same value); raytrace has none (the
// reference renders it), so a caller never passes it.
constexpr optics::Model OpticsModel(RenderModel m) {
  return optics::Model(std::uint8_t(m));
}

// "none", "plate", "thin", "paraxial", "exact", "mirror", "raytrace", in enum order.
std::span<const std::string_view> ModelNames();
std::string_view ModelName(RenderModel model);
// Error: `unknown model "X" (expected none, plate, ... or raytrace)`.
Expected<RenderModel> ParseModelName(std::string_view name);

}  // namespace lensmap::scene
