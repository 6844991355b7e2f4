// Bad input through the real executable: deep and repeated JSON, endless lines, devices and
// pipes as inputs, options named in messages, the memory budget of `render`. (The scene loader's
// cases are in input_test.cpp, in-process.)
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "test_util.h"

namespace lensmap {
namespace {

using test::Q;
using test::RunLensmap;
namespace fs = std::filesystem;

const std::string kRay = R"({"origin":[0,0,0],"direction":[0,0,1]})";

std::string Nested(int depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A small valid scene with `rest` (JSON members) after its camera.
std::string Scene(const std::string& rest) {
  return R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "width": 32, "height": 24})" +
         rest + "}";
}

TEST(CliInput, TraceRefusesDeepAndRepeatedJson) {
  // An "id" nested 100000 deep used to overflow the stack when it was copied to the output.
  const std::string deep =
      R"({"origin":[0,0,0],"direction":[0,0,1],"id":)" + Nested(100000) + "}\n";
  auto r = RunLensmap("trace --lens 1,-1,2,1.5", kRay + "\n" + deep);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(Contains(r.err, "<stdin>:2:299: id[0][0][0][0][0][0][0]...: nested deeper than 256"))
      << r.err.substr(0, 300);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1);  // the good line only

  r = RunLensmap("trace --lens 1,-1,2,1.5",
                 R"({"origin":[0,0,0],"direction":[0,0,1],"origin":[1,1,1]})"
                 "\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(Contains(r.err, "<stdin>:1:39: origin: duplicate key \"origin\" (first at 1:2)"))
      << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST(CliInput, TraceBoundsLinesRefusesDevicesTakesPipes) {
  {
    // A line without end (as /dev/zero on stdin would give) stops at 1 MiB.
    auto r = RunLensmap("trace --lens 1,-1,2,1.5", kRay + "\n" + std::string(3 << 20, ' '));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "<stdin>:2: the line is longer than 1 MiB")) << r.err;
    r = RunLensmap("trace --lens 1,-1,2,1.5 --rays /dev/zero");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "--rays: rays file '/dev/zero' is a device")) << r.err;
  }
  {  // a named pipe is a fine source of rays
    test::TempDir dir;
    const fs::path fifo = dir / "rays";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // The writer blocks until lensmap opens the pipe; if it never does, the test unblocks it.
    std::thread writer([&] { std::ofstream(fifo) << kRay << '\n' << kRay << '\n'; });
    const auto r = RunLensmap("trace --lens 1,-1,2,1.5 --rays " + Q(fifo));
    const int fd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    writer.join();
    if (fd >= 0) ::close(fd);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2);
  }
}

TEST(CliInput, TraceLensMessagesNameTheirSource) {
  {
    test::TempDir dir;
    auto r = RunLensmap("trace --lens 1,-1,2,0", kRay + "\n");
    EXPECT_EQ(r.exit_code, 2);  // the command line's lens; the lens file's below is bad input
    EXPECT_TRUE(Contains(r.err, "--lens RHO1,RHO2,D,NU: the lens index NU must be > 0, got 0"))
        << r.err;
    // A lens file's values are located in it.
    test::WriteFile(dir / "lens.json", R"({"lens": {"rho1": 1, "rho2": -1, "d": 2, "nu": -1}})");
    r = RunLensmap("trace --lens-file " + Q(dir / "lens.json"), kRay + "\n");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, (dir / "lens.json").string() +
                                    ":1:48: lens.nu: the lens index NU must be > 0, got -1"))
        << r.err;
  }
  {  // the lens file is read like every JSON input
    test::TempDir dir;
    test::WriteFile(dir / "dup.json", R"({"lens": {"rho1": 1, "rho2": -1, "d": 2, "nu": 1.5,
  "nu": 0}})");
    const auto r = RunLensmap("trace --lens-file " + Q(dir / "dup.json"), kRay + "\n");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "dup.json:2:3: lens.nu: duplicate key \"nu\" (first at 1:42)"))
        << r.err;
  }
}

TEST(CliInput, RenderRefusesADeviceSceneAndFramesOverBudget) {
  {
    test::TempDir dir;
    const auto r = RunLensmap("render /dev/zero -o " + Q(dir / "out.exr"));  // it grew to 6.5 GB
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "scene file '/dev/zero' is a device, not a file")) << r.err;
  }
  {  // the memory budget
    test::TempDir dir;
    test::WriteFile(dir / "s.json", Scene(""));
    const fs::path out = dir / "out.exr";
    const std::string render = "render " + Q(dir / "s.json") + " -o " + Q(out) + " --quiet ";
    auto r = RunLensmap(render + "--memory-limit 64K");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err,
                         "the frame needs about 132 KiB (32x24 pixels x 4 channels x 4 "
                         "bytes, and tile buffers), over the memory budget of 64 KiB"))
        << r.err;
    ::setenv("LENSMAP_MEMORY_LIMIT", "64K", 1);
    r = RunLensmap(render);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "over the memory budget of 64 KiB")) << r.err;
    EXPECT_FALSE(fs::exists(out));
    ::setenv("LENSMAP_MEMORY_LIMIT", "lots", 1);
    r = RunLensmap(render);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_TRUE(Contains(r.err, "LENSMAP_MEMORY_LIMIT=lots: expected a size such as")) << r.err;
    ::unsetenv("LENSMAP_MEMORY_LIMIT");
    // The default budget, 8 GiB, refuses the largest frame the size limits allow.
    r = RunLensmap(render + "--size 32768x32768");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_TRUE(Contains(r.err, "needs about 16.0 GiB (32768x32768 pixels")) << r.err;
  }
}

}  // namespace
}  // namespace lensmap
