// io::OutputTransaction and io::CheckOutputs: temporaries and renames, devices in place, no
// output over an input; the image writer's cleaning of what a pixel type cannot hold.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "io/image.h"
#include "io/output.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using test::Fifo;
using test::TempDir;

int CountEntries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(OutputTransaction, FailureLeavesNothingBehind) {
  TempDir dir;
  test::WriteFile(dir / "b.txt", "old");
  io::OutputTransaction tx;
  tx.AddBytes(dir / "a.txt", "new a");
  tx.AddBytes(dir / "b.txt", "new b");
  tx.AddFile(dir / "c.txt", [](const std::string& temp) -> Status {
    test::WriteFile(temp, "half");
    return Error{"c.txt: the writer failed"};
  });
  const Status st = tx.Commit();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("the writer failed"), std::string::npos);
  EXPECT_EQ(CountEntries(dir.path()), 1);  // b.txt alone, no temporaries
  EXPECT_EQ(test::ReadFile(dir / "b.txt"), "old");
}

TEST(OutputTransaction, RefusesFoldersDuplicatesAndMissingFolders) {
  TempDir dir;
  fs::create_directory(dir / "sub");
  for (const auto& [paths, expect] : std::vector<std::pair<std::vector<fs::path>, std::string>>{
           {{dir / "sub"}, "it is a folder"},
           {{dir / "x.txt", dir / "sub" / ".." / "x.txt"}, "it is also the output"},
           {{dir / "none" / "x.txt"}, "does not exist"}}) {
    io::OutputTransaction tx;
    for (const fs::path& p : paths) tx.AddBytes(p, "data");
    const Status st = tx.Commit();
    ASSERT_FALSE(st.ok()) << expect;
    EXPECT_NE(st.error().message.find(expect), std::string::npos) << st.error().message;
    ASSERT_FALSE(io::CheckOutputs(paths, {}).ok()) << expect;
  }
  EXPECT_EQ(CountEntries(dir.path()), 1);
  EXPECT_TRUE(fs::is_directory(dir / "sub"));
}

TEST(OutputTransaction, ReplacesSymlinkTargetsAndKeepsTheMode) {
  TempDir dir;
  test::WriteFile(dir / "target.txt", "old");
  fs::permissions(dir / "target.txt",
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::create_symlink("target.txt", dir / "link.txt");
  ASSERT_TRUE(io::WriteFileAtomic(dir / "link.txt", "new").ok());
  EXPECT_TRUE(fs::is_symlink(dir / "link.txt"));
  EXPECT_EQ(test::ReadFile(dir / "target.txt"), "new");
  EXPECT_EQ(fs::status(dir / "target.txt").permissions(),
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  EXPECT_EQ(CountEntries(dir.path()), 2);
}

TEST(OutputTransaction, WritesDevicesInPlaceWithCheckedWrites) {
  TempDir dir;
  Fifo fifo(dir / "pipe");
  io::OutputTransaction tx;
  tx.AddBytes(fifo.path, "through the pipe");
  tx.AddBytes(dir / "file.txt", "a file");
  ASSERT_TRUE(tx.Commit().ok());
  EXPECT_TRUE(fs::is_fifo(fifo.path));
  EXPECT_EQ(fifo.Drain(), "through the pipe");
  EXPECT_EQ(test::ReadFile(dir / "file.txt"), "a file");

  // A full device: the error names it, it stays a device, and the file beside is not written.
  const Status st = io::WriteFileAtomic("/dev/full", "x");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("/dev/full"), std::string::npos);
  EXPECT_NE(st.error().message.find("No space left on device"), std::string::npos);
  io::OutputTransaction tx2;
  tx2.AddBytes(dir / "other.txt", "never");
  tx2.AddBytes("/dev/full", "x");
  EXPECT_FALSE(tx2.Commit().ok());
  EXPECT_FALSE(fs::exists(dir / "other.txt"));
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST(CheckOutputs, ComparesFilesByIdentity) {
  TempDir dir;
  const fs::path in = dir / "in.obj";
  test::WriteFile(in, "v 0 0 0\n");
  fs::create_symlink("in.obj", dir / "sym.obj");
  fs::create_hard_link(in, dir / "hard.obj");
  for (const fs::path& out : {in, dir / "sym.obj", dir / "hard.obj", dir / "." / "in.obj"}) {
    const Status st = io::CheckOutputs({out}, {in});
    ASSERT_FALSE(st.ok()) << out;
    EXPECT_NE(st.error().message.find("refusing to overwrite the input file"), std::string::npos)
        << st.error().message;
  }
  // An input named through a symlink is the same file too.
  EXPECT_FALSE(io::CheckOutputs({in}, {dir / "sym.obj"}).ok());
  EXPECT_TRUE(io::CheckOutputs({dir / "out.json"}, {in}).ok());
  EXPECT_TRUE(io::CheckOutputs({"/dev/null"}, {"/dev/null"}).ok());  // devices are exempt
  EXPECT_EQ(test::ReadFile(in), "v 0 0 0\n");
}

TEST(ImageWriter, NeverWritesNanOrInfAndClampsHalf) {
  TempDir dir;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  io::Image img = io::MakeImage(3, 1, 2);
  img.channel_names = {"Y", "Z"};
  img.alpha_channel = -1;
  img.pixels = {1.0f, 1e9f, std::nanf(""), -kInf, kInf, -70000.0f};
  for (const auto type : {io::PixelType::half, io::PixelType::float32}) {
    io::WriteCounts counts;
    io::WriteOptions wo;
    wo.pixel_type = type;
    wo.counts = &counts;
    const fs::path p = dir / "clean.exr";
    ASSERT_TRUE(io::WriteImage(p.string(), img, wo).ok());
    auto back = io::ReadImage(p.string());
    ASSERT_TRUE(back.ok()) << back.error().message;
    const bool half = type == io::PixelType::half;
    const float big = half ? io::kHalfMax : std::numeric_limits<float>::max();
    const std::vector<float> want = {1.0f, half ? io::kHalfMax : 1e9f,      0.0f, -big,
                                     big,  half ? -io::kHalfMax : -70000.0f};
    EXPECT_EQ(back->pixels, want) << io::PixelTypeName(type);
    EXPECT_EQ(counts.non_finite, 3) << io::PixelTypeName(type);
    EXPECT_EQ(counts.out_of_range, half ? 2 : 0);
    EXPECT_EQ(counts.channels, (std::vector<std::string>{"Y", "Z"}));
  }
  EXPECT_TRUE(std::isnan(img.pixels[2]));  // the caller's image is left as it was
}

TEST(ImageWriter, EncodesToADeviceThroughATemporaryFile) {
  TempDir dir;
  Fifo fifo(dir / "pipe");
  io::WriteOptions wo;
  wo.format = "openexr";  // the name has no extension
  ASSERT_TRUE(io::WriteImage(fifo.path.string(), io::MakeImage(4, 2, 3), wo).ok());
  EXPECT_TRUE(fs::is_fifo(fifo.path));
  const std::string bytes = fifo.Drain();
  EXPECT_EQ(bytes.substr(0, 4), std::string("v/1\x01", 4));
  EXPECT_EQ(CountEntries(dir.path()), 1);
  // Without a format the name says none.
  const Status st = io::WriteImage(fifo.path.string(), io::MakeImage(4, 2, 3));
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("no image format"), std::string::npos);
}

}  // namespace
}  // namespace lensmap
