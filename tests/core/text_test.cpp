// Tests of lib/core/text: byte sizes parsed and printed.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/text.h"

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;

TEST(ByteSizes, ParseAndPrint) {
  EXPECT_EQ(ParseByteSize("16G"), std::uint64_t(16) << 30);
  EXPECT_EQ(ParseByteSize("512MiB"), std::uint64_t(512) << 20);
  EXPECT_EQ(ParseByteSize("1.5k"), 1536u);
  EXPECT_EQ(ParseByteSize("4096"), 4096u);
  EXPECT_EQ(ParseByteSize("0"), 0u);
  for (const char* bad : {"", "G", "16X", "-1G", "1..5G", "99999999999T"})
    EXPECT_FALSE(ParseByteSize(bad)) << bad;
  EXPECT_EQ(ByteSizeText(512), "512 bytes");
  EXPECT_EQ(ByteSizeText(std::uint64_t(64) << 20), "64 MiB");
  EXPECT_EQ(ByteSizeText((std::uint64_t(33) << 29)), "16.5 GiB");
}

}  // namespace
}  // namespace lensmap
