// CLI tests of `lensmap cubemap`: the real executable on real files in a temporary folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "envmap/layout.h"
#include "envmap/transform.h"
#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using envmap::CubeMap;
using envmap::Layout;
using nlohmann::json;
using test::RunLensmap;
using test::TempDir;

// The path in single quotes for the shell.
using test::Q;

// A cube with a unique value per texel and channel, HDR values included.
CubeMap NumberedCube(int n, int channels) {
  CubeMap cube = envmap::MakeCubeMap(n, channels);
  for (int f = 0; f < 6; ++f) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        for (int c = 0; c < channels; ++c) {
          cube.texel(f, x, y)[c] = 1000.0f * f + 10.0f * y + x + 0.25f * c;
        }
      }
    }
  }
  return cube;
}

io::Image Info(int channels) {
  io::Image info = io::MakeImage(1, 1, channels);
  info.pixels.clear();
  return info;
}

void WriteCubeFile(const fs::path& path, const CubeMap& cube, Layout layout) {
  Status s = envmap::WriteCube(path.string(), cube, layout, Info(cube.channels));
  ASSERT_TRUE(s.ok()) << s.error().message;
}

CubeMap ReadCube(const fs::path& path, std::optional<Layout> layout = std::nullopt) {
  Expected<envmap::EnvironmentImage> env = envmap::ReadEnvironment(path.string(), layout);
  EXPECT_TRUE(env.ok()) << (env.ok() ? "" : env.error().message);
  return env.ok() ? env->cube : CubeMap{};
}

json ParseJson(const std::string& text) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << text;
  return j;
}

glm::dmat3 MatrixOf(const json& j) {
  glm::dmat3 m(0.0);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) m[k][i] = j["matrix"][i][k].get<double>();
  }
  return m;
}

void ExpectMatrixNear(const glm::dmat3& a, const glm::dmat3& b) {
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k][i], b[k][i], 1e-12) << i << "," << k;
  }
}

int CountFiles(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
  return n;
}

class CliCubemap : public ::testing::Test {
 protected:
  void SetUp() override {
    cube_ = NumberedCube(8, 3);
    WriteCubeFile(dir_ / "cross.exr", cube_, Layout::hcross);
  }
  // Runs a command that must fail: non-zero exit, the error format, every `needles` in stderr,
  // and no new file in the folder.
  void ExpectFailure(const std::string& args, std::vector<std::string> needles) {
    const int before = CountFiles(dir_.path());
    test::RunResult r = RunLensmap("cubemap " + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("lensmap ERROR: cubemap : "), std::string::npos) << r.err;
    for (const std::string& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << r.err;
    EXPECT_EQ(CountFiles(dir_.path()), before) << "a file was written by: " << args;
    EXPECT_FALSE(fs::exists(dir_ / "out.exr"));
  }

  TempDir dir_;
  CubeMap cube_;
};

TEST_F(CliCubemap, JsonFieldsForLatLongToCube) {
  envmap::LatLongMap ll = envmap::MakeLatLongMap(64, 32, 3);
  for (std::size_t i = 0; i < ll.pixels.size(); ++i) ll.pixels[i] = 0.01f * (i % 300);
  ASSERT_TRUE(envmap::WriteLatLong((dir_ / "ll.exr").string(), ll, Info(3)).ok());
  test::RunResult r =
      RunLensmap("cubemap " + Q(dir_ / "ll.exr") + " -o " + Q(dir_ / "out_{face}.exr") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = ParseJson(r.out);
  EXPECT_EQ(j["exact"], false);
  EXPECT_EQ(j["in_layout"], "latlong");
  EXPECT_EQ(j["out_layout"], "faces");
  EXPECT_EQ(j["face_size"], 16);  // lat-long width / 4
  EXPECT_TRUE(j["seconds"].is_number());
  EXPECT_GE(j["seconds"].get<double>(), 0.0);
  ExpectMatrixNear(MatrixOf(j), glm::dmat3(1.0));
  for (int f = 0; f < 6; ++f) {
    EXPECT_TRUE(fs::exists(envmap::FacePath((dir_ / "out_{face}.exr").string(), f)));
  }
  // And back to lat-long: 4N x 2N by default, and --face-size sets N.
  r = RunLensmap("cubemap " + Q(dir_ / "out_{face}.exr") + " -o " + Q(dir_ / "back.exr") +
                 " --out-layout latlong --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = ParseJson(r.out);
  EXPECT_EQ(j["in_layout"], "faces");
  EXPECT_EQ(j["out_layout"], "latlong");
  Expected<io::Image> back = io::ReadImage((dir_ / "back.exr").string());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 64);
  EXPECT_EQ(back->height, 32);
  EXPECT_EQ(back->Meta("textureformat"), "LatLong Environment");
  r = RunLensmap("cubemap " + Q(dir_ / "ll.exr") + " -o " + Q(dir_ / "c.exr") +
                 " --out-layout vcross --face-size 5 --filter catmull-rom --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out)["face_size"], 5);
  Expected<io::Image> c = io::ReadImage((dir_ / "c.exr").string());
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->width, 15);
  EXPECT_EQ(c->height, 20);
}

TEST_F(CliCubemap, RingingBelowZeroIsClampedAndCounted) {
  // A sharp edge: a dark half and a bright half (a bright sky over a dark ground).
  envmap::LatLongMap ll = envmap::MakeLatLongMap(64, 32, 3);
  for (int y = 0; y < ll.height; ++y) {
    for (int x = 0; x < ll.width; ++x) {
      for (int c = 0; c < 3; ++c) ll.texel(x, y)[c] = y < ll.height / 2 ? 100.0f : 0.0f;
    }
  }
  ASSERT_TRUE(envmap::WriteLatLong((dir_ / "edge.exr").string(), ll, Info(3)).ok());
  auto run = [&](const std::string& filter) {
    test::RunResult r =
        RunLensmap("cubemap " + Q(dir_ / "edge.exr") + " -o " + Q(dir_ / (filter + ".exr")) +
                   " --out-layout hcross --face-size 24 --rotate 1,1,0:17 "
                   "--filter " +
                   filter + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    Expected<io::Image> out = io::ReadImage((dir_ / (filter + ".exr")).string());
    EXPECT_TRUE(out.ok());
    float low = 0.0f;
    if (out.ok()) {
      for (float v : out->pixels) low = std::min(low, v);
    }
    EXPECT_GE(low, 0.0f) << filter;
    return ParseJson(r.out)["negative_clamped"];
  };
  // The kernels with negative lobes ring below 0 at the edge: set to 0 and counted.
  for (const char* f : {"lanczos3", "catmull-rom"}) {
    const json n = run(f);
    ASSERT_TRUE(n.is_number_integer()) << f;
    EXPECT_GT(n.get<long long>(), 0) << f;
  }
  // The positive kernels cannot ring.
  for (const char* f : {"bilinear", "bspline"}) EXPECT_EQ(run(f), 0) << f;
  // The help says which filters ring.
  const test::RunResult help = RunLensmap("cubemap --help");
  EXPECT_NE(help.out.find("can ring"), std::string::npos) << help.out;
}

TEST_F(CliCubemap, ShippedHdrMapConvertsWithHdrValuesKept) {
  const fs::path map = fs::path(LENSMAP_SOURCE_DIR) / "data" / "envmaps" / "courtyard_512.exr";
  test::RunResult r = RunLensmap("cubemap " + Q(map) + " -o " + Q(dir_ / "c.exr") +
                                 " --out-layout exr-cube --face-size 32 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out)["in_layout"], "latlong");  // from the EXR envmap attribute
  Expected<io::Image> in = io::ReadImage(map.string());
  Expected<io::Image> out = io::ReadImage((dir_ / "c.exr").string());
  ASSERT_TRUE(in.ok() && out.ok());
  EXPECT_EQ(out->Meta("textureformat"), "CubeFace Environment");
  EXPECT_EQ(out->source_type, io::PixelType::half);  // the input's pixel type
  float in_max = 0, out_max = 0;
  for (float v : in->pixels) in_max = std::max(in_max, v);
  for (float v : out->pixels) out_max = std::max(out_max, v);
  EXPECT_GT(in_max, 1.0f);
  EXPECT_GT(out_max, 1.0f);  // not clamped
}

TEST_F(CliCubemap, ExactPathBetweenLayoutsIsBitExact) {
  for (const char* layout : {"vstrip", "exr-cube", "rman-3x2", "hstrip", "vcross"}) {
    const fs::path out = dir_ / (std::string("o_") + layout + ".exr");
    test::RunResult r = RunLensmap("cubemap " + Q(dir_ / "cross.exr") + " -o " + Q(out) +
                                   " --out-layout " + layout + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json j = ParseJson(r.out);
    EXPECT_EQ(j["exact"], true);
    EXPECT_EQ(j["in_layout"], "hcross");
    EXPECT_EQ(j["out_layout"], layout);
    EXPECT_EQ(j["face_size"], 8);
    CubeMap back = ReadCube(out);
    EXPECT_EQ(back.faces, cube_.faces) << layout;
  }
  // A different face size resamples.
  test::RunResult r = RunLensmap("cubemap " + Q(dir_ / "cross.exr") + " -o " +
                                 Q(dir_ / "small.exr") + " --face-size 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out)["exact"], false);
}

TEST_F(CliCubemap, LensAxisEqualsMirrorAndIsExact) {
  test::RunResult a = RunLensmap("cubemap " + Q(dir_ / "cross.exr") + " -o " +
                                 Q(dir_ / "lens.exr") + " --lens-axis 0,1,0 --json");
  test::RunResult b = RunLensmap("cubemap " + Q(dir_ / "cross.exr") + " -o " +
                                 Q(dir_ / "mirror.exr") + " --mirror 0,1,0 --json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  json ja = ParseJson(a.out), jb = ParseJson(b.out);
  EXPECT_EQ(ja["exact"], true);
  EXPECT_EQ(jb["exact"], true);
  EXPECT_EQ(ja["matrix"], jb["matrix"]);
  ExpectMatrixNear(MatrixOf(ja), glm::dmat3(1, 0, 0, 0, -1, 0, 0, 0, 1));
  CubeMap lens = ReadCube(dir_ / "lens.exr");
  CubeMap mirror = ReadCube(dir_ / "mirror.exr");
  EXPECT_EQ(lens.faces, mirror.faces);
  // env'(r) = env(M_y r): +Y and -Y swap, flipped top-bottom; +X keeps its top row at the bottom.
  const int n = cube_.size;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      EXPECT_EQ(lens.texel(2, x, y)[0], cube_.texel(3, x, n - 1 - y)[0]);
      EXPECT_EQ(lens.texel(0, x, y)[0], cube_.texel(0, x, n - 1 - y)[0]);
    }
  }
  // A lens axis that is not a cube symmetry's mirror needs resampling.
  test::RunResult c = RunLensmap("cubemap " + Q(dir_ / "cross.exr") + " -o " +
                                 Q(dir_ / "tilted.exr") + " --lens-axis 1,2,3 --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(ParseJson(c.out)["exact"], false);
}

TEST_F(CliCubemap, CompositionFollowsTheCommandLineOrder) {
  const std::string in = Q(dir_ / "cross.exr");
  test::RunResult rm = RunLensmap("cubemap " + in + " -o " + Q(dir_ / "rm.exr") +
                                  " --rotate 0,1,0:90 --mirror 1,0,0 --json");
  test::RunResult mr = RunLensmap("cubemap " + in + " -o " + Q(dir_ / "mr.exr") +
                                  " --mirror 1,0,0 --rotate 0,1,0:90 --json");
  ASSERT_EQ(rm.exit_code, 0) << rm.err;
  ASSERT_EQ(mr.exit_code, 0) << mr.err;
  // Expected: M = M_1 M_2 with M_rotate = R^T, M_mirror = I - 2 n n^T.
  const glm::dmat3 r = *envmap::RotationMatrix({0, 1, 0}, 90);
  const glm::dmat3 mx = *envmap::MirrorMatrix({1, 0, 0});
  json jrm = ParseJson(rm.out), jmr = ParseJson(mr.out);
  ExpectMatrixNear(MatrixOf(jrm), glm::transpose(r) * mx);
  ExpectMatrixNear(MatrixOf(jmr), mx * glm::transpose(r));
  EXPECT_NE(jrm["matrix"], jmr["matrix"]);
  EXPECT_EQ(jrm["exact"], true);
  CubeMap a = ReadCube(dir_ / "rm.exr"), b = ReadCube(dir_ / "mr.exr");
  EXPECT_NE(a.faces, b.faces);
  // One run with two operations equals two runs with one each, in the same order.
  test::RunResult step1 =
      RunLensmap("cubemap " + in + " -o " + Q(dir_ / "s1.exr") + " --rotate 0,1,0:90");
  ASSERT_EQ(step1.exit_code, 0) << step1.err;
  test::RunResult step2 =
      RunLensmap("cubemap " + Q(dir_ / "s1.exr") + " -o " + Q(dir_ / "s2.exr") + " --mirror 1,0,0");
  ASSERT_EQ(step2.exit_code, 0) << step2.err;
  EXPECT_EQ(ReadCube(dir_ / "s2.exr").faces, a.faces);
  // The rotation moves content: what the input shows at +X is shown at R(+X) = -Z.
  CubeMap rot = ReadCube(dir_ / "s1.exr");
  float centre_in[3], centre_out[3];
  envmap::Sample(cube_, glm::dvec3(1, 0, 0), envmap::Filter::bilinear, centre_in);
  envmap::Sample(rot, glm::dvec3(0, 0, -1), envmap::Filter::bilinear, centre_out);
  EXPECT_FLOAT_EQ(centre_in[0], centre_out[0]);
  envmap::Sample(cube_, glm::dvec3(0, 0, 1), envmap::Filter::bilinear, centre_in);
  envmap::Sample(rot, glm::dvec3(1, 0, 0), envmap::Filter::bilinear, centre_out);  // R(+Z) = +X
  EXPECT_FLOAT_EQ(centre_in[0], centre_out[0]);
  // Repeated options accumulate: two quarter turns are a half turn.
  test::RunResult twice = RunLensmap("cubemap " + in + " -o " + Q(dir_ / "t.exr") +
                                     " --rotate 0,1,0:90 --rotate 0,1,0:90 --json");
  ASSERT_EQ(twice.exit_code, 0) << twice.err;
  ExpectMatrixNear(MatrixOf(ParseJson(twice.out)), glm::transpose(r * r));
}

TEST_F(CliCubemap, AlphaAndChannelsAreKept) {
  CubeMap rgba = NumberedCube(4, 4);
  WriteCubeFile(dir_ / "rgba.exr", rgba, Layout::hstrip);
  test::RunResult r = RunLensmap("cubemap " + Q(dir_ / "rgba.exr") + " -o " + Q(dir_ / "o.exr") +
                                 " --mirror 0,0,1 --out-layout hcross");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Expected<io::Image> out = io::ReadImage((dir_ / "o.exr").string());
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->channels, 4);
  EXPECT_EQ(out->alpha_channel, 3);
  EXPECT_EQ(out->channel_names.back(), "A");
}

TEST_F(CliCubemap, LatLongConventionIsABasisChange) {
  // cmft's lat-long has +X where OpenEXR's has -X: d_cmft(u, v) = diag(-1, 1, 1) d_exr(u, v), so
  // reading a map as cmft is reading it as OpenEXR and mirroring in x.
  envmap::LatLongMap ll = envmap::MakeLatLongMap(32, 16, 3);
  for (std::size_t i = 0; i < ll.pixels.size(); ++i) ll.pixels[i] = 0.1f * (i % 97);
  ASSERT_TRUE(envmap::WriteLatLong((dir_ / "ll.exr").string(), ll, Info(3)).ok());
  test::RunResult a = RunLensmap("cubemap " + Q(dir_ / "ll.exr") + " -o " + Q(dir_ / "a.exr") +
                                 " --out-layout hcross --latlong-convention cmft");
  test::RunResult b = RunLensmap("cubemap " + Q(dir_ / "ll.exr") + " -o " + Q(dir_ / "b.exr") +
                                 " --out-layout hcross --mirror 1,0,0");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  CubeMap ca = ReadCube(dir_ / "a.exr"), cb = ReadCube(dir_ / "b.exr");
  ASSERT_EQ(ca.size, cb.size);
  for (int f = 0; f < 6; ++f) {
    for (std::size_t i = 0; i < ca.faces[f].size(); ++i) {
      ASSERT_NEAR(ca.faces[f][i], cb.faces[f][i], 1e-4) << "face " << f << " float " << i;
    }
  }
}

TEST_F(CliCubemap, EightBitPngCubeStaysWithinOneCode) {
  // An 8-bit sRGB PNG cross through a lossless cube conversion keeps its codes within 1/255.
  io::Image png = io::MakeImage(32, 24, 3);
  for (std::size_t i = 0; i < png.pixels.size(); ++i) png.pixels[i] = (i * 37 % 256) / 255.0f;
  io::WriteOptions raw;
  raw.pixel_type = io::PixelType::uint8;
  raw.encode_srgb = false;  // store the codes as they are
  ASSERT_TRUE(io::WriteImage((dir_ / "in.png").string(), png, raw).ok());
  test::RunResult r = RunLensmap("cubemap " + Q(dir_ / "in.png") + " -o " + Q(dir_ / "mid.exr") +
                                 " --mirror 0,0,1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out)["in_layout"], "hcross");
  r = RunLensmap("cubemap " + Q(dir_ / "mid.exr") + " -o " + Q(dir_ / "out.png") +
                 " --mirror 0,0,1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ParseJson(r.out)["exact"], true);
  io::ReadOptions codes;
  codes.decode_srgb = false;
  Expected<io::Image> out = io::ReadImage((dir_ / "out.png").string(), codes);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->source_type, io::PixelType::uint8);
  // The crosses' unused cells are written as 0; compare the face cells.
  Expected<CubeMap> a = envmap::UnpackCube(png, Layout::hcross, "in");
  Expected<CubeMap> b = envmap::UnpackCube(*out, Layout::hcross, "out");
  ASSERT_TRUE(a.ok() && b.ok());
  for (int f = 0; f < 6; ++f) {
    for (std::size_t i = 0; i < a->faces[f].size(); ++i) {
      ASSERT_NEAR(a->faces[f][i], b->faces[f][i], 1.0 / 255.0 + 1e-6) << f << " " << i;
    }
  }
}

TEST_F(CliCubemap, BadInputIsRefusedAndWritesNothing) {
  const std::string in = Q(dir_ / "cross.exr");
  const std::string out = " -o " + Q(dir_ / "out.exr");
  // Unknown layouts, bad axes (usage errors also exit non-zero and write nothing).
  for (const char* args : {" --in-layout octahedral", " --out-layout sphere", " --mirror 1,2",
                           " --rotate 0,1,0", " --filter box"}) {
    test::RunResult r = RunLensmap("cubemap " + in + out + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_FALSE(r.err.empty()) << args;
    EXPECT_FALSE(fs::exists(dir_ / "out.exr")) << args;
  }
  test::RunResult unknown = RunLensmap("cubemap " + in + out + " --in-layout octahedral");
  EXPECT_NE(unknown.err.find("octahedral"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("hcross"), std::string::npos) << unknown.err;

  // Zero axes.
  ExpectFailure(in + out + " --mirror 0,0,0", {"--mirror 0,0,0", "non-zero"});
  ExpectFailure(in + out + " --lens-axis 0,0,0", {"--lens-axis 0,0,0"});
  ExpectFailure(in + out + " --rotate 0,0,0:45", {"--rotate 0,0,0:45"});
  // Missing and corrupt files.
  ExpectFailure(Q(dir_ / "missing.exr") + out, {"missing.exr", "no such file"});
  test::WriteFile(dir_ / "corrupt.exr", std::string(300, 'z'));
  ExpectFailure(Q(dir_ / "corrupt.exr") + out, {"corrupt.exr", "corrupt"});
  const std::string bytes = test::ReadFile(dir_ / "cross.exr");
  test::WriteFile(dir_ / "truncated.exr", bytes.substr(0, bytes.size() / 2));
  ExpectFailure(Q(dir_ / "truncated.exr") + out, {"truncated.exr", "corrupt"});
  // A size that does not fit the layout.
  ASSERT_TRUE(io::WriteImage((dir_ / "odd.exr").string(), io::MakeImage(30, 21, 3)).ok());
  ExpectFailure(Q(dir_ / "odd.exr") + out + " --in-layout hcross", {"odd.exr", "does not fit"});
  ExpectFailure(Q(dir_ / "odd.exr") + out, {"odd.exr", "--in-layout"});
  // Ambiguous 1:6 without metadata.
  ASSERT_TRUE(io::WriteImage((dir_ / "tall.exr").string(), io::MakeImage(8, 48, 3)).ok());
  ExpectFailure(Q(dir_ / "tall.exr") + out,
                {"tall.exr", "ambiguous", "vstrip", "exr-cube", "--in-layout"});
  // Faces of unequal and non-square size.
  WriteCubeFile(dir_ / "f_{face}.exr", cube_, Layout::faces);
  ASSERT_TRUE(io::WriteImage((dir_ / "f_pz.exr").string(), io::MakeImage(4, 4, 3)).ok());
  ExpectFailure(Q(dir_ / "f_{face}.exr") + out, {"f_pz.exr", "all six must be equal"});
  ASSERT_TRUE(io::WriteImage((dir_ / "f_pz.exr").string(), io::MakeImage(8, 6, 3)).ok());
  ExpectFailure(Q(dir_ / "f_{face}.exr") + out, {"f_pz.exr", "not square"});
  // The output may not be the input, and its layout must match its path.
  const std::string before = test::ReadFile(dir_ / "cross.exr");
  ExpectFailure(in + " -o " + in + " --mirror 1,0,0", {"overwrite the input"});
  ExpectFailure(in + " -o " + Q(dir_ / "." / "cross.exr"), {"overwrite the input"});
  EXPECT_EQ(test::ReadFile(dir_ / "cross.exr"), before);
  ExpectFailure(in + out + " --out-layout faces", {"{face}"});
  ExpectFailure(in + " -o " + Q(dir_ / "o_{face}.exr") + " --out-layout hcross", {"{face}"});
  // An output the writer cannot make.
  ExpectFailure(in + " -o " + Q(dir_ / "no" / "out.exr"), {"does not exist"});
}

}  // namespace
}  // namespace lensmap
