#include "test_paths.h"

namespace lensmap::test {
extern const char kSourceDir[] = LENSMAP_TEST_SOURCE_DIR;
extern const char kExe[] = LENSMAP_TEST_EXE;
}  // namespace lensmap::test
