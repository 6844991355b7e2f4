// The source tree and the lensmap executable the tests run, set at configure time in
// test_paths.cpp alone (so that the other tests' object files do not depend on where the tree
// or the build lies).
#pragma once

namespace lensmap::test {
extern const char kSourceDir[];  // the repository's root
extern const char kExe[];        // the lensmap executable under test
}  // namespace lensmap::test

#define LENSMAP_SOURCE_DIR ::lensmap::test::kSourceDir
#define LENSMAP_EXE ::lensmap::test::kExe
