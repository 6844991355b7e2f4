// lensmap tests — frame sequences: a small camera-path scene and reading its frames back.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::test {

// A glass ball and a fitted icosphere over a floor (so the near field is baked and curvature
// fitted), in the courtyard, the camera moving over `path` (camera.path's JSON text, empty: a
// static camera), `width` x `height` pixels, `spp` samples.
inline std::string FramesSceneText(const std::string& path, int width = 32, int height = 24,
                                   int spp = 1, const std::string& interpolation = "catmull-rom") {
  const std::string data = std::string(LENSMAP_SOURCE_DIR) + "/data";
  std::string camera = R"("position": [0, 1.2, 4], "look_at": [0, 0.4, 0], "vfov_deg": 40, )"
                       R"("width": )" +
                       std::to_string(width) + R"(, "height": )" + std::to_string(height);
  if (!path.empty()) camera += R"(, "interpolation": ")" + interpolation + R"(", "path": )" + path;
  return R"({"camera": {)" + camera + R"(},
  "environment": {"image": ")" +
         data + R"(/envmaps/courtyard_512.exr", "layout": "latlong"},
  "objects": [
    {"name": "ball", "mesh": {"sphere": {"radius": 0.5, "subdivisions": 3}},
     "transform": {"translate": [-0.5, 0.5, 0]}, "material": {"glass": {"ior": 1.5}}},
    {"name": "mesh", "mesh": {"file": ")" +
         data + R"(/meshes/icosphere.obj"},
     "transform": {"translate": [0.6, 0.4, 0.3], "scale": 0.4},
     "material": {"glass": {"ior": 1.33, "lens": "local"}}},
    {"name": "floor", "mesh": {"box": {"size": [4, 0.05, 4]}},
     "transform": {"translate": [0, -0.025, 0]},
     "material": {"diffuse": {"color": [0.6, 0.6, 0.55]}}}],
  "render": {"spp": )" +
         std::to_string(spp) + R"(, "tile": 16, "near_field": {"face_size": 32}}})";
}

// A path around the objects: keys at frames 1, 4 and 8.
inline const std::string kFramesPath =
    R"([{"frame": 1, "position": [0, 1.2, 4]}, {"frame": 4, "position": [3, 1.4, 2.5]},)"
    R"( {"frame": 8, "position": [4, 1.0, -1], "vfov_deg": 35}])";

// The pixels of an image file (empty when it cannot be read).
inline std::vector<float> Pixels(const std::filesystem::path& p) {
  auto im = io::ReadImage(p.string());
  EXPECT_TRUE(im.ok()) << p << ": " << (im.ok() ? "" : im.error().message);
  return im.ok() ? im->pixels : std::vector<float>{};
}

// Every line of `text` that is a JSON object.
inline std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.is_object()) out.push_back(j);
  }
  return out;
}

}  // namespace lensmap::test
