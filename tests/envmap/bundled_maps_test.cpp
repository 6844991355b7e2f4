// The environment maps shipped in data/envmaps: every value finite and non-negative (radiance),
// so that no render of a bundled scene inherits negative light from its map.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "io/image.h"
#include "test_paths.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;

TEST(BundledMaps, EveryMapIsFiniteAndNonNegative) {
  const fs::path dir = fs::path(LENSMAP_SOURCE_DIR) / "data" / "envmaps";
  std::vector<fs::path> maps;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".exr") maps.push_back(e.path());
  ASSERT_GE(maps.size(), 3u) << dir;  // courtyard_512, night, studio
  for (const fs::path& path : maps) {
    auto img = io::ReadImage(path.string());
    ASSERT_TRUE(img) << img.error().message;
    ASSERT_FALSE(img->pixels.empty()) << path;
    long long non_finite = 0, negative = 0;
    float lowest = 0.0f;
    for (const float v : img->pixels) {
      if (!std::isfinite(v)) {
        ++non_finite;
      } else if (v < 0.0f) {
        ++negative;
        lowest = std::min(lowest, v);
      }
    }
    EXPECT_EQ(non_finite, 0) << path.filename();
    EXPECT_EQ(negative, 0) << path.filename() << ": lowest " << lowest;
  }
}

}  // namespace
}  // namespace lensmap
