#include "scene/model.h"

#include <array>

namespace lensmap::scene {

std::span<const std::string_view> ModelNames() {
  static constexpr std::array<std::string_view, kRenderModelCount> kNames = {
      "none", "plate", "thin", "paraxial", "exact", "mirror", "raytrace"};
  return kNames;
}

std::string_view ModelName(RenderModel model) {
  return ModelNames()[int(model)];
}

Expected<RenderModel> ParseModelName(std::string_view name) {
  const auto names = ModelNames();
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return RenderModel(i);
    expected += i == 0 ? "" : i + 1 == names.size() ? " or " : ", ";
    expected += names[i];
  }
  return Error{"unknown model \"" + std::string(name) + "\" (expected " + expected + ")"};
}

}  // namespace lensmap::scene
