// Start-up: what a command maps (OpenImageIO and Embree only in their modules, opened on first
// use; EXR and PNG without either), the modules' lookup and their errors. The shared libraries a
// run loads are the dynamic loader's own record (LD_DEBUG=libs), so a DT_NEEDED on OpenImageIO or
// Embree coming back into the executable fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using test::Q;
using test::ReadFile;
using test::TempDir;

struct TracedRun {
  int exit_code = -1;
  std::string out, err;
  std::vector<std::string> libraries;  // the file names the loader initialised
};

// Runs `env ENV lensmap ARGS` with LD_DEBUG=libs, collecting what the loader initialised.
TracedRun RunTraced(const TempDir& dir, const std::string& env, const std::string& args) {
  const fs::path trace = dir / "ld";
  fs::create_directories(trace);
  for (const auto& e : fs::directory_iterator(trace)) fs::remove(e.path());
  const std::string cmd = "env LD_DEBUG=libs LD_DEBUG_OUTPUT=" + Q(trace / "ld") + " " + env + " " +
                          Q(LENSMAP_EXE) + " " + args + " < /dev/null > " + Q(dir / "stdout") +
                          " 2> " + Q(dir / "stderr");
  const int status = std::system(cmd.c_str());
  TracedRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(dir / "stdout");
  r.err = ReadFile(dir / "stderr");
  for (const auto& e : fs::directory_iterator(trace)) {
    const std::string text = ReadFile(e.path());
    const std::string mark = "calling init: ";
    for (std::size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at)) {
      at += mark.size();
      const std::size_t end = text.find('\n', at);
      r.libraries.push_back(fs::path(text.substr(at, end - at)).filename().string());
    }
  }
  return r;
}

bool Loaded(const TracedRun& r, const std::string& name) {
  return std::any_of(r.libraries.begin(), r.libraries.end(),
                     [&](const std::string& l) { return l.find(name) != std::string::npos; });
}

// None of the heavy libraries: OpenImageIO and what it pulls in, Embree, the modules.
void ExpectLight(const TracedRun& r) {
  ASSERT_TRUE(Loaded(r, "libstdc++")) << "the loader's trace was not read";
  for (const char* heavy :
       {"libOpenImageIO", "libopencv", "libavcodec", "libavformat", "libgdal", "libpoppler",
        "libhdf5", "libembree", "liblensmap_oiio", "liblensmap_embree"})
    EXPECT_FALSE(Loaded(r, heavy)) << heavy;
  EXPECT_LT(r.libraries.size(), 40u);
}

std::string Scene(const char* name) {
  return Q(fs::path(LENSMAP_SOURCE_DIR) / "data" / "scenes" / name);
}

TEST(CmdStartup, VersionAndTraceMapNoHeavyLibrary) {
  TempDir dir;
  TracedRun version = RunTraced(dir, "", "--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("lensmap "), std::string::npos);
  ExpectLight(version);
  test::WriteFile(dir / "rays.json", "{\"origin\":[0,0,-1],\"direction\":[0,0,1]}\n");
  TracedRun trace = RunTraced(dir, "", "trace --lens 1,-1,0.5,1.5 --rays " + Q(dir / "rays.json"));
  EXPECT_EQ(trace.exit_code, 0) << trace.err;
  EXPECT_NE(trace.out.find("\"status\":\"ok\""), std::string::npos) << trace.out;
  ExpectLight(trace);
}

TEST(CmdStartup, ExrOnlyRenderMapsNoOpenImageIO) {
  TempDir dir;
  TracedRun r = RunTraced(
      dir, "", "render " + Scene("glass.json") + " --size 32x18 --quiet -o " + Q(dir / "a.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Loaded(r, "libOpenEXR"));
  ExpectLight(r);
  Expected<io::Image> image = io::ReadImage((dir / "a.exr").string());
  ASSERT_TRUE(image.ok()) << image.error().message;
  EXPECT_EQ(image->width, 32);
}

// The README's quick start: the demo scene (a PNG texture) with a PNG preview, through libpng.
TEST(CmdStartup, DemoWithAPngTextureAndPreviewMapsNoOpenImageIO) {
  TempDir dir;
  TracedRun r = RunTraced(dir, "",
                          "render " + Scene("demo.json") + " --size 64x36 --quiet -o " +
                              Q(dir / "demo.exr") + " --preview " + Q(dir / "demo.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Loaded(r, "libpng16"));
  ExpectLight(r);
  Expected<io::Image> png = io::ReadImage((dir / "demo.png").string());
  ASSERT_TRUE(png.ok()) << png.error().message;
  EXPECT_EQ(png->source_type, io::PixelType::uint8);
  EXPECT_EQ(png->width, 64);
}

TEST(CmdStartup, TiffPreviewAndRaytraceOpenTheirModules) {
  TempDir dir;
  TracedRun r = RunTraced(dir, "",
                          "render " + Scene("glass.json") + " --size 32x18 --quiet -o " +
                              Q(dir / "a.exr") + " --preview " + Q(dir / "a.tif"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Loaded(r, "liblensmap_oiio.so"));
  EXPECT_TRUE(Loaded(r, "libOpenImageIO"));
  EXPECT_FALSE(Loaded(r, "libembree"));
  Expected<io::Image> tif = io::ReadImage((dir / "a.tif").string());
  ASSERT_TRUE(tif.ok()) << tif.error().message;
  EXPECT_EQ(tif->source_type, io::PixelType::uint8);
  EXPECT_EQ(tif->width, 32);

  TracedRun rt = RunTraced(dir, "",
                           "render " + Scene("glass.json") + " --size 16x9 --spp 1 --quiet " +
                               "--model raytrace -o " + Q(dir / "rt.exr"));
  ASSERT_EQ(rt.exit_code, 0) << rt.err;
  EXPECT_TRUE(Loaded(rt, "liblensmap_embree.so"));
  EXPECT_TRUE(Loaded(rt, "libembree3"));
  EXPECT_FALSE(Loaded(rt, "libOpenImageIO"));
}

TEST(CmdStartup, MissingModulesGiveAClearErrorAndExrStillWorks) {
  TempDir dir;
  const fs::path empty = dir / "no modules";
  fs::create_directories(empty);
  const std::string env = "LENSMAP_MODULE_DIR=" + Q(empty);
  TracedRun tif = RunTraced(dir, env,
                            "render " + Scene("glass.json") + " --size 32x18 --quiet -o " +
                                Q(dir / "a.exr") + " --preview " + Q(dir / "a.tif"));
  EXPECT_EQ(tif.exit_code, 1);
  for (const std::string& needle :
       {"cannot write '" + (dir / "a.tif").string() + "'", std::string("liblensmap_oiio.so"),
        std::string("OpenImageIO"), "searched '" + empty.string() + "' (LENSMAP_MODULE_DIR)",
        std::string("cannot open shared object file")})
    EXPECT_NE(tif.err.find(needle), std::string::npos) << needle << "\n" << tif.err;
  EXPECT_FALSE(fs::exists(dir / "a.exr"));  // one transaction: nothing written
  EXPECT_FALSE(fs::exists(dir / "a.tif"));

  TracedRun exr = RunTraced(
      dir, env, "render " + Scene("glass.json") + " --size 32x18 --quiet -o " + Q(dir / "a.exr"));
  EXPECT_EQ(exr.exit_code, 0) << exr.err;
  EXPECT_TRUE(fs::exists(dir / "a.exr"));
  ExpectLight(exr);
  // PNG needs no module: the demo (a PNG texture) with a PNG preview.
  TracedRun png = RunTraced(dir, env,
                            "render " + Scene("demo.json") + " --size 32x18 --quiet -o " +
                                Q(dir / "d.exr") + " --preview " + Q(dir / "d.png"));
  EXPECT_EQ(png.exit_code, 0) << png.err;
  EXPECT_TRUE(fs::exists(dir / "d.png"));
  ExpectLight(png);

  TracedRun rt =
      RunTraced(dir, env,
                "render " + Scene("glass.json") + " --size 16x9 --quiet --model raytrace " + "-o " +
                    Q(dir / "rt.exr"));
  EXPECT_EQ(rt.exit_code, 1);
  for (const char* needle :
       {"liblensmap_embree.so", "Embree", "LENSMAP_MODULE_DIR", "cannot open shared object file"})
    EXPECT_NE(rt.err.find(needle), std::string::npos) << needle << "\n" << rt.err;

  // A file of that name that is no library: dlopen's own words.
  test::WriteFile(empty / "liblensmap_oiio.so", "not a shared library\n");
  TracedRun broken = RunTraced(dir, env,
                               "render " + Scene("glass.json") + " --size 32x18 --quiet -o " +
                                   Q(dir / "b.exr") + " --preview " + Q(dir / "b.tif"));
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_NE(broken.err.find((empty / "liblensmap_oiio.so").string()), std::string::npos)
      << broken.err;
  EXPECT_TRUE(broken.err.find("invalid ELF header") != std::string::npos ||
              broken.err.find("file too short") != std::string::npos)
      << broken.err;
}

}  // namespace
}  // namespace lensmap
