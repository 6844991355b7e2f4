// Textures in scene files and through `lensmap render`: located errors, one load per file and
// colour space, colour spaces, a textured render from the command line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "io/image.h"
#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using test::RunLensmap;
namespace fs = std::filesystem;

const fs::path kData = fs::path(LENSMAP_SOURCE_DIR) / "data";

using test::Q;

// A scene with one box whose material is `material` (JSON text), in `dir`.
std::string BoxScene(const std::string& material, const std::string& mesh = R"({"box": {}})") {
  return R"({"camera": {"position": [0, 2, 4], "look_at": [0, 0, 0], "width": 32, "height": 24},
  "objects": [{"name": "box", "mesh": )" +
         mesh + R"(, "material": )" + material + "}]}";
}

// A 2 x 1 8-bit PNG holding the code values 128 and 255 (written without encoding).
fs::path WritePng(const test::TempDir& dir) {
  io::Image img = io::MakeImage(2, 1, 3);
  for (int c = 0; c < 3; ++c) {
    img.pixel(0, 0)[c] = 128.0f / 255.0f;
    img.pixel(1, 0)[c] = 1.0f;
  }
  img.source_type = io::PixelType::uint8;
  io::WriteOptions wo;
  wo.encode_srgb = false;
  const fs::path p = dir / "codes.png";
  EXPECT_TRUE(io::WriteImage(p.string(), img, wo));
  return p;
}

TEST(SceneTexture, ErrorsAreLocated) {
  test::TempDir dir;
  fs::copy_file(kData / "textures" / "checker.png", dir / "checker.png");
  test::WriteFile(dir / "broken.png", "not an image");
  // A header promising 20000 x 20000 texels and no pixels: refused from the header alone.
  test::WriteFile(dir / "huge.ppm", "P6\n20000 20000\n255\n");
  fs::copy_file(kData / "meshes" / "icosphere.obj", dir / "plain.obj");  // no vt
  test::ExpectRenderErrors(
      dir,
      {
          {BoxScene(R"({"diffuse": {"texture": "missing.png"}})"),
           "objects[0].material.diffuse.texture: texture image not found: "},
          {BoxScene(R"({"diffuse": {"texture": {"image": "missing.png"}}})"),
           "objects[0].material.diffuse.texture.image: texture image not found: "},
          {BoxScene(R"({"diffuse": {"texture": {"wrap": "clamp"}}})"),
           "objects[0].material.diffuse.texture: missing \"image\""},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "wrap": "tile"}}})"),
           "objects[0].material.diffuse.texture.wrap: unknown wrap mode \"tile\""},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "wrap": ["clamp"]}}})"),
           "objects[0].material.diffuse.texture.wrap: expected a wrap mode or an array of two"},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "wrap": ["clamp", 3]}}})"),
           "objects[0].material.diffuse.texture.wrap[1]: expected a string"},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "filter": "ewa"}}})"),
           "objects[0].material.diffuse.texture.filter: unknown texture filter \"ewa\""},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "scale": [1, 0]}}})"),
           "objects[0].material.diffuse.texture.scale: scale factors must not be zero"},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "max_anisotropy": 0}}})"),
           "objects[0].material.diffuse.texture.max_anisotropy: expected a whole number in [1, "
           "64]"},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "tiling": 2}}})"),
           "objects[0].material.diffuse.texture.tiling: unknown field \"tiling\""},
          {BoxScene(R"({"emissive": {"texture": 7}})"),
           "objects[0].material.emissive.texture: expected an image file name or an object "
           "{\"image\": ...}, got number"},
          {BoxScene(R"({"mirror": {"texture": "checker.png"}})"),
           "objects[0].material.mirror.texture: unknown field \"texture\""},
          {BoxScene(R"({"diffuse": {"texture": "huge.ppm"}})"),
           "the texture is 20000x20000, over the limit of 268435456 texels (32768 a side)"},
          {R"({"camera": {"width": 8, "height": 8}, "environment": {"image": "huge.ppm"}})",
           "environment: " + (dir / "huge.ppm").string() +
               ": the image is 20000x20000, over the limit of 268435456 texels"},
          {BoxScene(R"({"diffuse": {"texture": "broken.png"}})"),
           "objects[0].material.diffuse.texture: "},
          {BoxScene(R"({"diffuse": {"texture": {"image": "checker.png", "colorspace": "nope"}}})"),
           "objects[0].material.diffuse.texture.colorspace: "},
          {BoxScene(R"({"diffuse": {"texture": "checker.png"}})", R"({"file": "plain.obj"})"),
           "objects[0].material.diffuse.texture: the object's mesh has no texture coordinates"},
      });
}

TEST(SceneTexture, EachFileAndColourSpaceIsLoadedOnce) {
  test::TempDir dir;
  fs::create_directories(dir / "tex");
  fs::copy_file(kData / "textures" / "checker.png", dir / "tex" / "checker.png");
  test::WriteFile(dir / "s.json", R"({"camera": {"position": [0, 2, 4], "look_at": [0, 0, 0]},
    "objects": [
      {"name": "a", "mesh": {"box": {}}, "material": {"diffuse": {"texture": "tex/checker.png"}}},
      {"name": "b", "mesh": {"sphere": {}}, "material": {"emissive": {"texture": {"image": "tex/../tex/checker.png", "wrap": "clamp"}}}},
      {"name": "c", "mesh": {"box": {}}, "material": {"diffuse": {"texture": {"image": "tex/checker.png", "colorspace": "linear"}}}}
    ]})");
  auto s = scenefile::LoadScene(dir / "s.json");
  ASSERT_TRUE(s) << s.error().message;
  const auto& o = s->scene.objects;
  const auto* a = scene::TextureOf(o[0].material);
  const auto* b = scene::TextureOf(o[1].material);
  const auto* c = scene::TextureOf(o[2].material);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->texture, b->texture);  // the same file, the same colour space: one texture
  EXPECT_NE(a->texture, c->texture);  // another colour space: another texture
  EXPECT_EQ(b->sampler.wrap_u, scene::TextureWrap::clamp);
  EXPECT_EQ(a->texture->width(), 512);
  EXPECT_EQ(a->texture->levels(), 10);
}

TEST(SceneTexture, ColourSpaces) {
  // Code value 128: sRGB-decoded 0.21586 (auto and an explicit "sRGB", through OCIO), raw
  // 0.50196 ("linear").
  test::TempDir dir;
  WritePng(dir);
  auto texel = [&](const std::string& colorspace) {
    const std::string tex = colorspace.empty()
                                ? R"("codes.png")"
                                : R"({"image": "codes.png", "colorspace": ")" + colorspace + "\"}";
    test::WriteFile(dir / "s.json", BoxScene(R"({"diffuse": {"texture": )" + tex + "}}"));
    auto s = scenefile::LoadScene(dir / "s.json");
    EXPECT_TRUE(s) << s.error().message;
    return s ? scene::TextureOf(s->scene.objects[0].material)->texture->Texel(0, 0, 0).r : -1.0f;
  };
  const double srgb = std::pow((128 / 255.0 + 0.055) / 1.055, 2.4);
  EXPECT_NEAR(texel(""), srgb, 2e-4);
  EXPECT_NEAR(texel("sRGB"), srgb, 2e-4);
  EXPECT_NEAR(texel("linear"), 128 / 255.0, 1e-6);
}

TEST(CliTexture, TexturedDemoRendersFinite) {
  test::TempDir dir;
  const auto r = RunLensmap("render " + Q(kData / "scenes" / "demo.json") + " -o " +
                            Q(dir / "d.exr") + " --size 96x54 --spp 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto img = io::ReadImage((dir / "d.exr").string());
  ASSERT_TRUE(img) << img.error().message;
  // The floor's checkerboard: light and dark squares in the lower rows.
  float lo = 1e30f, hi = 0;
  for (int y = img->height * 3 / 4; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x) {
      const float v = img->pixel(x, y)[1];
      ASSERT_TRUE(std::isfinite(v));
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  EXPECT_GT(hi, 3 * lo);
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

TEST(CliTexture, ObjTextureCoordinatesReadUprightEndToEnd) {
  // A square facing the camera, its OBJ vt at the corners, a 2 x 2 texture with four colours:
  // the rendered image must show the texture upright and unmirrored (v up: the image's top row
  // at the square's top).
  test::TempDir dir;
  test::WriteFile(dir / "square.obj",
                  "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                  "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                  "f 1/1 2/2 3/3 4/4\n");
  io::Image tex = io::MakeImage(2, 2, 3);
  const float colours[2][2][3] = {{{1, 0, 0}, {0, 1, 0}},   // top row: red, green
                                  {{0, 0, 1}, {1, 1, 1}}};  // bottom row: blue, white
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x)
      for (int c = 0; c < 3; ++c) tex.pixel(x, y)[c] = colours[y][x][c];
  tex.source_type = io::PixelType::uint8;
  ASSERT_TRUE(io::WriteImage((dir / "four.png").string(), tex));
  test::WriteFile(dir / "s.json", R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0],
      "width": 64, "height": 64, "vfov_deg": 60},
    "objects": [{"mesh": {"file": "square.obj"},
                 "material": {"emissive": {"texture": {"image": "four.png", "filter": "nearest"}}}}]})");
  const auto r = RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "o.exr") +
                            " --spp 1 --pixel-type float --aov uv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto img = io::ReadImage((dir / "o.exr").string());
  ASSERT_TRUE(img) << img.error().message;
  // The square spans about pixels 9..55; sample each quadrant's middle.
  const int lo = 20, hi = 44;
  const int at[4][2] = {{lo, lo}, {hi, lo}, {lo, hi}, {hi, hi}};  // (x, y), y down
  const float* want[4] = {colours[0][0], colours[0][1], colours[1][0], colours[1][1]};
  for (int q = 0; q < 4; ++q) {
    const float* px = img->pixel(at[q][0], at[q][1]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(px[c], want[q][c], 1e-6) << "quadrant " << q;
  }
  // The uv AOV at every pixel centre inside the square: the analytic mapping, u = (x + 1) / 2
  // and v = (y + 1) / 2 of the point the pixel sees on z = 0.
  ASSERT_EQ(img->channel_names, (std::vector<std::string>{"R", "G", "B", "A", "uv.U", "uv.V"}));
  const double half = 3 * std::tan(M_PI / 6);  // half the view's height on z = 0
  int checked = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double wx = (2 * (x + 0.5) / 64 - 1) * half, wy = (1 - 2 * (y + 0.5) / 64) * half;
      if (std::abs(wx) > 0.95 || std::abs(wy) > 0.95) continue;
      const float* px = img->pixel(x, y);
      EXPECT_NEAR(px[4], (wx + 1) / 2, 1e-4) << x << "," << y;
      EXPECT_NEAR(px[5], (wy + 1) / 2, 1e-4) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

}  // namespace
}  // namespace lensmap
