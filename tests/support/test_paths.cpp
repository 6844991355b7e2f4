#include "test_paths.h"

#include <cstdlib>
#include <string>

namespace lensmap::test {
extern const char kSourceDir[] = LENSMAP_TEST_SOURCE_DIR;
extern const char kExe[] = LENSMAP_TEST_EXE;

namespace {
// The fit and probe caches of every test (and of the lensmap runs they start, which inherit the
// environment) go under $LENSMAP_TEST_TMP (ctest sets it to the build tree), never the user's
// ~/.cache; the tests of the cache's own folder rule set XDG_CACHE_HOME themselves.
const bool kCacheInBuildTree = [] {
  if (const char* tmp = std::getenv("LENSMAP_TEST_TMP"); tmp && *tmp)
    setenv("XDG_CACHE_HOME", (std::string(tmp) + "/cache").c_str(), 1);
  return true;
}();
}  // namespace
}  // namespace lensmap::test
