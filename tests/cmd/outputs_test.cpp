// Outputs of every subcommand: devices written in place (never replaced), no output over an
// input, no partial output on failure, cubemap's memory budget, never a NaN or Inf written.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "envmap/layout.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "mesh/primitives.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Fifo;
using test::Q;
using test::RunLensmap;
using test::TempDir;

// A device like /dev/full (every write fails with ENOSPC) of the test's own: a fresh node in
// `dir` when the test may make one (root), else /dev/full itself (which a user who cannot make
// nodes cannot replace either).
fs::path FullDevice(const TempDir& dir) {
  const fs::path p = dir / "full";
  if (::mknod(p.c_str(), S_IFCHR | 0666, makedev(1, 7)) == 0) return p;
  return "/dev/full";
}

// A coarse sphere (42 vertices: its per-vertex CSV fits a pipe's buffer).
fs::path WriteBall(const TempDir& dir, const std::string& name = "ball.obj") {
  const fs::path p = dir / name;
  EXPECT_TRUE(mesh::WriteMesh(p, *mesh::Sphere(2.0, 1)).ok());
  return p;
}

// A 32 x 24 scene of an emissive sphere in front of a small lat-long map `env.exr`, with a
// textured box (`tex.png`), both written into `dir`.
fs::path WriteScene(const TempDir& dir, const std::string& extra_objects = "") {
  io::Image env = io::MakeImage(16, 8, 3);
  for (float& v : env.pixels) v = 0.5f;
  EXPECT_TRUE(io::WriteImage((dir / "env.exr").string(), env).ok());
  io::Image tex = io::MakeImage(2, 2, 3);
  for (float& v : tex.pixels) v = 0.25f;
  tex.source_type = io::PixelType::uint8;
  EXPECT_TRUE(io::WriteImage((dir / "tex.png").string(), tex).ok());
  const fs::path scene = dir / "scene.json";
  test::WriteFile(scene, R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0],
    "width": 32, "height": 24},
  "environment": {"image": "env.exr", "layout": "latlong"},
  "objects": [
    {"mesh": {"sphere": {"radius": 0.5, "subdivisions": 2}},
     "material": {"emissive": {"color": [1, 1, 1]}}},
    {"mesh": {"box": {}}, "transform": {"translate": [1.5, 0, 0]},
     "material": {"diffuse": {"texture": "tex.png"}}})" +
                             extra_objects + "]}");
  return scene;
}

TEST(CliOutput, FitToAFullDeviceFailsAndKeepsTheDevice) {
  TempDir dir;
  const fs::path ball = WriteBall(dir);
  const fs::path full = FullDevice(dir);
  for (const std::string option : {"-o ", "--per-vertex "}) {
    const auto r = RunLensmap("fit " + Q(ball) + " --no-cache --axis 1,0,0 " + option + Q(full));
    EXPECT_EQ(r.exit_code, 1) << option << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_character_file(full)) << option;
  }
  // Standard output is checked too.
  const std::string cmd = std::string("'") + LENSMAP_EXE + "' fit " + Q(ball) +
                          " --no-cache --axis 1,0,0 --json > " + Q(full) + " 2>/dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
}

TEST(CliOutput, DevicesAndFifosAreWrittenInPlace) {
  TempDir dir;
  const fs::path ball = WriteBall(dir);
  {
    Fifo fifo(dir / "pv.pipe");
    const auto r = RunLensmap("fit " + Q(ball) + " --no-cache --axis 1,0,0 --per-vertex " +
                              Q(fifo.path) + " -o " + Q(dir / "lens.json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(fs::is_fifo(fifo.path));
    EXPECT_EQ(fifo.Drain().rfind("x,y,z,nx,ny,nz,k1,k2,H,flag", 0), 0u);
    EXPECT_TRUE(fs::is_regular_file(dir / "lens.json"));
  }
  // `-o /dev/stdout` in a pipeline: the EXR comes through the pipe.
  const fs::path scene = WriteScene(dir);
  const fs::path piped = dir / "piped.exr";
  const std::string cmd = std::string("'") + LENSMAP_EXE + "' render " + Q(scene) +
                          " -o /dev/stdout --quiet 2>/dev/null | cat > " + Q(piped);
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::is_symlink("/dev/stdout"));
  auto img = io::ReadImage(piped.string());
  ASSERT_TRUE(img.ok()) << img.error().message;
  EXPECT_EQ(img->source_format, "openexr");
  EXPECT_EQ(img->width, 32);
  // A folder is refused.
  fs::create_directory(dir / "folder.exr");
  const auto r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "folder.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("it is a folder"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_directory(dir / "folder.exr"));
}

TEST(CliOutput, NoOutputOverAnInput) {
  TempDir dir;
  const fs::path scene = WriteScene(dir);
  const std::string env_before = test::ReadFile(dir / "env.exr");
  const std::string tex_before = test::ReadFile(dir / "tex.png");
  fs::create_hard_link(dir / "env.exr", dir / "env_link.exr");
  fs::create_symlink("tex.png", dir / "tex_link.png");
  for (const std::string& args :
       {" -o " + Q(dir / "env.exr"), " -o " + Q(dir / "env_link.exr"),
        " -o " + Q(dir / "out.exr") + " --preview " + Q(dir / "tex_link.png")}) {
    const auto r = RunLensmap("render " + Q(scene) + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find("refusing to overwrite the input file"), std::string::npos) << r.err;
  }
  EXPECT_EQ(test::ReadFile(dir / "env.exr"), env_before);
  EXPECT_EQ(test::ReadFile(dir / "tex.png"), tex_before);
  EXPECT_FALSE(fs::exists(dir / "out.exr"));

  // fit: the mesh, by any name.
  const fs::path ball = WriteBall(dir);
  const std::string mesh_before = test::ReadFile(ball);
  fs::create_hard_link(ball, dir / "ball_link.obj");
  for (const std::string& args : {" -o " + Q(ball), " --per-vertex " + Q(dir / "ball_link.obj")}) {
    const auto r = RunLensmap("fit " + Q(ball) + " --no-cache" + args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find("refusing to overwrite the input file"), std::string::npos) << r.err;
  }
  EXPECT_EQ(test::ReadFile(ball), mesh_before);

  // cubemap: a hard link to the input, and a face of a six-file input.
  auto r = RunLensmap("cubemap " + Q(dir / "env.exr") + " -o " + Q(dir / "env_link.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("overwrite the input"), std::string::npos) << r.err;
  io::Image info = io::MakeImage(1, 1, 3);
  info.pixels.clear();
  ASSERT_TRUE(envmap::WriteCube((dir / "f_{face}.exr").string(), envmap::MakeCubeMap(4, 3),
                                envmap::Layout::faces, info)
                  .ok());
  fs::create_hard_link(dir / "f_nz.exr", dir / "nz_copy.exr");
  const std::string nz_before = test::ReadFile(dir / "f_nz.exr");
  r = RunLensmap("cubemap " + Q(dir / "f_{face}.exr") + " -o " + Q(dir / "nz_copy.exr") +
                 " --out-layout vstrip");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(test::ReadFile(dir / "f_nz.exr"), nz_before);

  // compare: its folder holds an input under one of its output names.
  const fs::path cdir = dir / "cmp";
  fs::create_directory(cdir);
  const fs::path glass = dir / "glass.json";
  test::WriteFile(glass, R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0],
    "width": 16, "height": 12},
  "environment": {"image": "cmp/reference.exr", "layout": "latlong"},
  "objects": [{"mesh": {"sphere": {"radius": 0.8, "subdivisions": 2}},
               "material": {"glass": {"ior": 1.5}}}]})");
  fs::copy_file(dir / "env.exr", cdir / "reference.exr");
  r = RunLensmap("compare " + Q(glass) + " --runs 1 --models none -o " + Q(cdir) + " --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("refusing to overwrite the input file"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(cdir / "reference.exr"), env_before);
}

TEST(CliOutput, AFailingFitLeavesNoFile) {
  TempDir dir;
  const fs::path ball = WriteBall(dir);
  // The fit fails after the per-vertex results exist: the axis misses the ball.
  const auto r = RunLensmap("fit " + Q(ball) + " --no-cache --axis 0,0,1 --through 100,0,0 " +
                            "--per-vertex " + Q(dir / "pv.csv") + " -o " + Q(dir / "lens.json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("misses the object"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "pv.csv"));
  EXPECT_FALSE(fs::exists(dir / "lens.json"));
}

TEST(CliOutput, CubemapMemoryBudget) {
  TempDir dir;
  io::Image env = io::MakeImage(64, 32, 3);
  const fs::path in = dir / "in.exr";
  ASSERT_TRUE(io::WriteImage(in.string(), env).ok());
  const fs::path out = dir / "out.exr";
  // Refused before anything is allocated, naming the estimate and the budget.
  auto r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --face-size 16384");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("GiB of memory"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("budget of 8 GiB"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --out-layout latlong --face-size 8000");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("32000x16000"), std::string::npos) << r.err;
  // The budget from the command line, then from the environment.
  r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --face-size 64 --memory-limit 256K");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("budget of 256 KiB"), std::string::npos) << r.err;
  r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --face-size 64 --memory-limit 2M");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --face-size 64 --memory-limit lots");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  // LENSMAP_MEMORY_LIMIT when --memory-limit is not given.
  auto with_env = [&](const std::string& limit, const fs::path& output) {
    const std::string cmd = "LENSMAP_MEMORY_LIMIT=" + limit + " '" + LENSMAP_EXE + "' cubemap " +
                            Q(in) + " -o " + Q(output) + " >/dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(with_env("50K", dir / "o1.exr"), 1);
  EXPECT_FALSE(fs::exists(dir / "o1.exr"));
  EXPECT_EQ(with_env("1Q", dir / "o3.exr"), 2);
}

// A float EXR holding `image`'s values as they are (lensmap's writer would clean NaN and Inf).
void WriteRawExr(const fs::path& path, const io::Image& image) {
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(path.string(), OIIO::ImageSpec(image.width, image.height, image.channels,
                                                       OIIO::TypeDesc::FLOAT)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()));
  ASSERT_TRUE(out->close());
}

TEST(CliOutput, CubemapNeverWritesNanOrInf) {
  TempDir dir;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  auto run = [&](const std::string& name, float fill, int bright, const std::string& options) {
    io::Image env = io::MakeImage(32, 16, 3);
    for (float& v : env.pixels) v = fill;
    for (int i = 0; i < bright; ++i) env.pixel(5 + 3 * i, 7)[0] = kInf;
    const fs::path in = dir / (name + ".exr"), out = dir / (name + "_out.exr");
    WriteRawExr(in, env);
    const auto r = RunLensmap("cubemap " + Q(in) + " -o " + Q(out) + " --json " + options);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    auto back = io::ReadImage(out.string());
    EXPECT_TRUE(back.ok());
    long long bad = 0;
    if (back.ok())
      for (float v : back->pixels) bad += !std::isfinite(v);
    EXPECT_EQ(bad, 0) << name;
    EXPECT_NE(r.err.find("NaN/Inf values replaced"), std::string::npos) << r.err;
    return std::make_pair(json::parse(r.out), back.ok() ? back->pixels : std::vector<float>{});
  };
  auto [nan_json, nan_pixels] = run("nan", std::nanf(""), 0, "--out-layout hcross");
  EXPECT_EQ(nan_json["non_finite_cleaned"], 32 * 16 * 3);
  for (float v : nan_pixels) EXPECT_EQ(v, 0.0f);
  // +Inf becomes the largest float (a float output), whatever the filter does with it.
  auto [inf_json, inf_pixels] = run("inf", kInf, 0, "--out-layout hstrip");
  EXPECT_GE(inf_json["non_finite_cleaned"].get<long long>(), 32 * 16 * 3);
  for (float v : inf_pixels) ASSERT_GE(v, 0.99f * std::numeric_limits<float>::max());
  // A few Inf texels through Catmull-Rom (negative lobes): no NaN around them.
  auto [few_json, few_pixels] = run("few", 1.0f, 4, "--filter catmull-rom --face-size 12");
  EXPECT_GE(few_json["non_finite_cleaned"].get<long long>(), 4);
  EXPECT_GT(*std::max_element(few_pixels.begin(), few_pixels.end()), 1e30f);
}

TEST(CliOutput, RenderClampsDepthToTheHalfRange) {
  TempDir dir;
  // Inside a sphere of radius 2^32: every depth is beyond half's 65504.
  const fs::path scene = dir / "huge.json";
  test::WriteFile(scene, R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0],
    "width": 32, "height": 16},
  "objects": [{"mesh": {"sphere": {"radius": 4294967296, "subdivisions": 1}},
               "material": {"emissive": {"color": [1, 1, 1]}}}]})");
  const fs::path out = dir / "huge.exr";
  const auto r = RunLensmap("render " + Q(scene) + " -o " + Q(out) + " --aov depth --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["out_of_range_clamped"], 32 * 16);
  EXPECT_NE(r.err.find("clamped to +-65504 (channel Z)"), std::string::npos) << r.err;
  auto img = io::ReadImage(out.string());
  ASSERT_TRUE(img.ok()) << img.error().message;
  const int z = img->channels - 1;
  ASSERT_EQ(img->channel_names[z], "Z");
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) ASSERT_EQ(img->pixel(x, y)[z], io::kHalfMax);
}

}  // namespace
}  // namespace lensmap
