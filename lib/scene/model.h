// lensmap scene — the refraction models, and the one table of their names.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "core/expected.h"

namespace lensmap::scene {

// The refraction models: the optics core's (lib/optics, in the same order as optics::Model),
// plus `raytrace`, the exact reference through the actual triangle mesh (lib/reference).
enum class RenderModel : std::uint8_t { none, plate, thin, paraxial, exact, mirror, raytrace };
inline constexpr int kRenderModelCount = 7;

// "none", "plate", "thin", "paraxial", "exact", "mirror", "raytrace", in enum order.
std::span<const std::string_view> ModelNames();
std::string_view ModelName(RenderModel model);
// Error: `unknown model "X" (expected none, plate, ... or raytrace)`.
Expected<RenderModel> ParseModelName(std::string_view name);

}  // namespace lensmap::scene
