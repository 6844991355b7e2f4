// The README's quick start: its first command renders a scene where glass is the subject.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using test::Q;

// The first `build/lensmap render` command line of the README's "## Quick start" section, or "".
std::string QuickStartRenderLine(const std::string& readme) {
  const std::size_t section = readme.find("\n## Quick start");
  if (section == std::string::npos) return {};
  const std::size_t end = readme.find("\n## ", section + 1);
  std::istringstream lines(readme.substr(section, end - section));
  for (std::string line; std::getline(lines, line);) {
    if (line.find("build/lensmap render ") != std::string::npos) return line;
  }
  return {};
}

TEST(Readme, TheQuickStartRendersASceneWithGlass) {
  const fs::path root = LENSMAP_SOURCE_DIR;
  const std::string line = QuickStartRenderLine(test::ReadFile(root / "README.md"));
  ASSERT_FALSE(line.empty()) << "no 'build/lensmap render' line in README.md's Quick start";
  // The scene: the word after `render`.
  std::istringstream words(line.substr(line.find("build/lensmap render ")));
  std::string exe, command, scene;
  words >> exe >> command >> scene;
  ASSERT_FALSE(scene.empty()) << line;
  const fs::path scene_path = root / scene;
  ASSERT_TRUE(fs::exists(scene_path)) << scene << " (from: " << line << ")";
  // Rendered small, its glass is sampled.
  test::TempDir dir;
  const test::RunResult r = test::RunLensmap("render " + Q(scene_path) + " -o " + Q(dir / "q.exr") +
                                             " --size 96x54 --spp 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["glass_samples"].is_number_integer()) << r.out;
  EXPECT_GT(j["glass_samples"].get<long long>(), 0) << scene << " shows no glass";
}

}  // namespace
}  // namespace lensmap
