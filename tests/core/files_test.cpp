// Tests of lib/core/files (what may be read, size caps, bounded lines) and of the readers that
// use it (images, meshes, scene files): no case is a crash or an exception.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/files.h"
#include "core/json_read.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "scenefile/scene_file.h"

#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
const fs::path kData = fs::path(LENSMAP_SOURCE_DIR) / "data";
using test::TempDir;
using test::WriteFile;

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(InputFiles, WhatCannotBeReadIsNamed) {
  TempDir dir;
  WriteFile(dir / "ok.txt", "x");
  EXPECT_TRUE(CheckInputFile(dir / "ok.txt", "scene file"));
  auto error = [](const fs::path& p, InputKind kind = InputKind::file) {
    Status st = CheckInputFile(p, "scene file", kind);
    return st ? std::string() : st.error().message;
  };
  EXPECT_EQ(error(dir / "missing.json"),
            "scene file not found: '" + (dir / "missing.json").string() + "' (no such file)");
  EXPECT_EQ(error(dir / "ok.txt" / "sub"),
            "scene file not found: '" + (dir / "ok.txt" / "sub").string() + "' (no such file)");
  EXPECT_EQ(error(dir.path()), "scene file '" + dir.path().string() + "' is a folder, not a file");
  EXPECT_EQ(error("/dev/zero"), "scene file '/dev/zero' is a device, not a file");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  EXPECT_TRUE(Contains(error(dir / "fifo"), "is a FIFO (named pipe), not a file"));
  EXPECT_EQ(error(dir / "fifo", InputKind::file_or_pipe), "");
  EXPECT_TRUE(Contains(error("/dev/zero", InputKind::file_or_pipe), "is a device"));
  fs::create_symlink(dir / "loop_b", dir / "loop_a");
  fs::create_symlink(dir / "loop_a", dir / "loop_b");
  EXPECT_EQ(error(dir / "loop_a"), "scene file '" + (dir / "loop_a").string() +
                                       "': a symlink loop (too many levels of symbolic links)");
  fs::create_symlink(dir / "ok.txt", dir / "link");
  EXPECT_EQ(error(dir / "link"), "");
  EXPECT_TRUE(
      Contains(error(std::string("ok.txt\0x", 8)), "'ok.txt\\u0000x': the name holds a NUL"));
}

TEST(InputFiles, ReadsAndLinesAreBounded) {
  {
    TempDir dir;
    WriteFile(dir / "a.json", std::string(100, ' '));
    Expected<std::string> ok = ReadInputFile(dir / "a.json", "scene file", 100);
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->size(), 100u);
    Expected<std::string> big = ReadInputFile(dir / "a.json", "scene file", 99);
    ASSERT_FALSE(big);
    EXPECT_TRUE(Contains(big.error().message, "is 100 bytes, over the limit of 99 bytes"));
    // A sparse file over the scene limit: refused from its size alone.
    { std::ofstream(dir / "huge.json").put(' '); }
    fs::resize_file(dir / "huge.json", kMaxJsonFileBytes + 1);
    Expected<nlohmann::json> huge = ReadJsonFile(dir / "huge.json", "scene file");
    ASSERT_FALSE(huge);
    EXPECT_TRUE(Contains(huge.error().message, "over the limit of 64 MiB")) << huge.error().message;
  }
  {  // lines
    std::istringstream in("abc\n\n" + std::string(20, 'x') + "\nlast");
    std::string line;
    EXPECT_EQ(ReadBoundedLine(in, line, 10), LineRead::line);
    EXPECT_EQ(line, "abc");
    EXPECT_EQ(ReadBoundedLine(in, line, 10), LineRead::line);
    EXPECT_EQ(line, "");
    EXPECT_EQ(ReadBoundedLine(in, line, 10), LineRead::too_long);
    EXPECT_EQ(line.size(), 10u);
    std::istringstream tail("0123456789\nlast");
    EXPECT_EQ(ReadBoundedLine(tail, line, 10), LineRead::line);  // exactly the bound
    EXPECT_EQ(ReadBoundedLine(tail, line, 10), LineRead::line);
    EXPECT_EQ(line, "last");
    EXPECT_EQ(ReadBoundedLine(tail, line, 10), LineRead::end);
  }
}

TEST(InputFiles, ReadersRefuseDevicesAndLoops) {
  TempDir dir;
  // An image reader given /dev/zero answers at once (it used to read forever).
  for (const std::string& path : {std::string("/dev/zero"), dir.path().string()}) {
    Expected<io::Image> img = io::ReadImage(path);
    ASSERT_FALSE(img);
    EXPECT_TRUE(Contains(img.error().message, "'" + path + "' is a")) << img.error().message;
    EXPECT_FALSE(io::ProbeImage(path));
  }
  fs::create_symlink("/dev/zero", dir / "zero.obj");
  Expected<mesh::TriangleMesh> m = mesh::ReadMesh(dir / "zero.obj");
  ASSERT_FALSE(m);
  EXPECT_TRUE(Contains(m.error().message, "zero.obj' is a device")) << m.error().message;
  fs::create_symlink(dir / "b.obj", dir / "a.obj");
  fs::create_symlink(dir / "a.obj", dir / "b.obj");
  m = mesh::ReadMesh(dir / "a.obj");
  ASSERT_FALSE(m);
  EXPECT_TRUE(Contains(m.error().message, "a symlink loop")) << m.error().message;
}

}  // namespace
}  // namespace lensmap
