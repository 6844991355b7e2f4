// Scene files and `lensmap render` on real files: located errors, overrides, regions, the
// golden demo image, AOVs, determinism through the CLI.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "io/image.h"
#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using test::RunLensmap;
namespace fs = std::filesystem;

const std::string kDemo = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/demo.json";
const std::string kGolden = std::string(LENSMAP_SOURCE_DIR) + "/data/golden/demo_160x90.exr";

using test::Q;

// A minimal valid scene around `objects` (a JSON array text), with an emissive backdrop.
std::string SceneText(const std::string& objects, const std::string& extra = "") {
  return R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "width": 32, "height": 24},
  "objects": )" +
         objects + extra + "}";
}

TEST(SceneFile, ErrorsNameFileLineColumnAndPath) {
  test::TempDir dir;
  const std::string sphere = R"({"mesh": {"sphere": {}}, "material": {"mirror": {}}})";
  test::ExpectRenderErrors(
      dir,
      {
          {"{\"camera\": {\n  \"width\": 10,,\n}}", ":2:15: not valid JSON"},
          {R"({"camera": {"width": 10, "heigth": 5}})", "camera.heigth: unknown field \"heigth\""},
          {R"({"objects": []})", "missing \"camera\""},
          {SceneText("[" + sphere +
                     ", {\"mesh\": {\"file\": \"nope.obj\"}, \"material\": {\"mirror\": {}}}]"),
           "objects[1].mesh.file: mesh file not found"},
          {SceneText(R"([{"mesh": {"sphere": {"radius": -2}}, "material": {"mirror": {}}}])"),
           "objects[0].mesh.sphere.radius: expected a number in (0"},
          {SceneText(
               R"([{"mesh": {"sphere": {"subdivisions": 2.5}}, "material": {"mirror": {}}}])"),
           "objects[0].mesh.sphere.subdivisions: expected a whole number"},
          {SceneText(R"([{"mesh": {"cube": {}}, "material": {"mirror": {}}}])"),
           "objects[0].mesh.cube: unknown field \"cube\""},
          {SceneText(R"([{"mesh": {"sphere": {}}, "material": {"glassy": {}}}])"),
           "objects[0].material.glassy: unknown field"},
          {SceneText(R"([{"mesh": {"sphere": {}}}])"), "objects[0]: missing \"material\""},
          {SceneText("[" + sphere + "]", R"(, "render": {"spp": 0})"),
           "render.spp: expected a whole number in [1"},
          {SceneText("[" + sphere + "]", R"(, "render": {"aov": ["albedo"]})"),
           "render.aov[0]: unknown AOV"},
          {SceneText("[" + sphere + "]", R"(, "environment": {"image": "missing.exr"})"),
           "environment.image: environment image not found"},
          {R"({"camera": {"width": 100000, "height": 10}})",
           "camera.width: expected a whole number in [1, 32768]"},
          {R"({"camera": {"position": [0, 0, 0], "look_at": [0, 0, 0]}})",
           "camera: camera: look_at must differ"},
          {SceneText(R"([{"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}},
                    {"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}},
                    {"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}},
                    {"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}},
                    {"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}},
                    {"mesh": {"sphere": {"subdivisions": 10}}, "material": {"mirror": {}}}])"),
           "objects[4].mesh: the scene would have more than 100000000 triangles"},
          {SceneText(
               R"([{"mesh": {"lens": {"rho1": 2, "rho2": -2, "diameter": 3}}, "material": {"mirror": {}}}])"),
           "objects[0].mesh.lens:"},
      });
}

TEST(SceneFile, LineAndColumnPointAtTheValue) {
  test::TempDir dir;
  const fs::path scene = dir / "s.json";
  test::WriteFile(
      scene,
      "{\n  \"camera\": {\"width\": 32, \"height\": 24},\n  \"objects\": [\n    "
      "{\"mesh\": {\"sphere\": {\"radius\": \"big\"}}, \"material\": {\"mirror\": {}}}\n  ]\n}\n");
  auto s = scenefile::LoadScene(scene);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find(scene.string() +
                                   ":4:36: objects[0].mesh.sphere.radius: expected a number"),
            std::string::npos)
      << s.error().message;
}

TEST(SceneFile, DemoSceneLoadsWithEveryPart) {
  auto s = scenefile::LoadScene(kDemo);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->scene.objects.size(), 6u);  // glass_ball, tumbler, water, mirror_ball, box, floor
  EXPECT_TRUE(s->scene.environment);
  EXPECT_EQ(s->render.spp, 4);
  EXPECT_GT(s->triangles, 50000);
  for (const auto& o : s->scene.objects) EXPECT_EQ(o.mesh.normals.size(), o.mesh.positions.size());
}

TEST(SceneFile, EveryPrimitiveAndAMeshFile) {
  test::TempDir dir;
  test::WriteFile(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string objects = R"([
    {"name": "a", "mesh": {"sphere": {"radius": 0.3, "subdivisions": 2}}, "material": {"diffuse": {}}},
    {"name": "b", "mesh": {"uv_sphere": {"radius": 0.3}}, "material": {"mirror": {}}},
    {"name": "c", "mesh": {"ellipsoid": {"radii": [0.3, 0.2, 0.1]}}, "material": {"emissive": {"strength": 2}}},
    {"name": "d", "mesh": {"torus": {}}, "material": {"mirror": {"tint": [1, 0.5, 0.5]}}},
    {"name": "e", "mesh": {"box": {"size": [1, 2, 3]}}, "material": {"diffuse": {"color": [0.1, 0.2, 0.3]}}},
    {"name": "f", "mesh": {"plate": {}}, "material": {"diffuse": {}}},
    {"name": "g", "mesh": {"lens": {"rho1": 0.5, "rho2": -0.5, "thickness": 0.5, "diameter": 1.5}}, "material": {"mirror": {}}},
    {"name": "h", "mesh": {"revolution": {"profile": [[0, 0], [1, 0], [1, 1], [0, 1]]}}, "material": {"mirror": {}}},
    {"name": "i", "mesh": {"wine_glass": {}}, "transform": {"scale": 0.1}, "material": {"mirror": {}}},
    {"name": "j", "mesh": {"file": "tri.obj"}, "transform": {"translate": [0, 0, -1], "rotate": [0, 1, 0, 30], "scale": [1, -1, 1]}, "material": {"mirror": {}}},
    {"name": "k", "mesh": {"file": {"path": "tri.obj"}}, "material": {"mirror": {}}}
  ])";
  test::WriteFile(dir / "all.json", SceneText(objects));
  auto s = scenefile::LoadScene(dir / "all.json");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->scene.objects.size(), 11u);
  // The mirroring transform (scale y by -1) keeps faces outward: the normal stays on the side
  // the winding says.
  const auto& tri = s->scene.objects[9].mesh;
  const glm::dvec3 g = glm::cross(tri.positions[tri.faces[0][1]] - tri.positions[tri.faces[0][0]],
                                  tri.positions[tri.faces[0][2]] - tri.positions[tri.faces[0][0]]);
  EXPECT_GT(glm::dot(g, tri.normals[0]), 0.0);
  const auto r = RunLensmap("render " + Q(dir / "all.json") + " -o " + Q(dir / "all.exr") +
                            " --spp 1 --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(CliRender, FittedCurvatureIsCachedByMeshContent) {
  // A glass mesh file with the lattice of lenses: fitted once, then read from the cache by
  // the world-space mesh's content; the render is the same bytes either way.
  test::TempDir dir;
  const std::string mesh = std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj";
  test::WriteFile(dir / "s.json", SceneText(R"([{"name": "ball", "mesh": {"file": ")" + mesh +
                                            R"("}, "transform": {"scale": 0.8},
                   "material": {"glass": {"lens": "local", "model": "exact"}}}])"));
  const std::string base = "render " + Q(dir / "s.json") + " --spp 1 --pixel-type float --quiet " +
                           "--json --cache-dir " + Q(dir / "cache") + " ";
  auto run = [&](const std::string& out, const std::string& extra) {
    const auto r = RunLensmap(base + "-o " + Q(dir / out) + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out)["curvature"];
  };
  const json first = run("a.exr", ""), second = run("b.exr", "");
  EXPECT_EQ(first["fitted"], 1);
  EXPECT_EQ(first["cached"], 0);
  EXPECT_EQ(second["fitted"], 0);
  EXPECT_EQ(second["cached"], 1);
  ASSERT_EQ(std::distance(fs::directory_iterator(dir / "cache"), fs::directory_iterator()), 1);
  // Another place is another world-space mesh: fitted again.
  const json moved = [&] {
    test::WriteFile(dir / "s.json",
                    test::ReadFile(dir / "s.json")
                        .replace(test::ReadFile(dir / "s.json").find("0.8"), 3, "0.7"));
    return run("c.exr", "");
  }();
  EXPECT_EQ(moved["fitted"], 1);
  EXPECT_EQ(run("d.exr", " --no-cache")["fitted"], 1);
  // A cache folder that cannot be made (a file stands there): a warning naming it, the render
  // done.
  test::WriteFile(dir / "blocked", "a file");
  const auto blocked = RunLensmap("render " + Q(dir / "s.json") + " --spp 1 --quiet -o " +
                                  Q(dir / "f.exr") + " --cache-dir " + Q(dir / "blocked"));
  EXPECT_EQ(blocked.exit_code, 0) << blocked.err;
  EXPECT_NE(blocked.err.find("curvature cache not written"), std::string::npos) << blocked.err;
  EXPECT_NE(blocked.err.find("object \"ball\""), std::string::npos) << blocked.err;
  EXPECT_TRUE(fs::exists(dir / "f.exr"));
  // A corrupt entry is a miss: fitted again, the same image.
  for (const auto& e : fs::directory_iterator(dir / "cache")) test::WriteFile(e.path(), "junk");
  EXPECT_EQ(run("e.exr", "")["fitted"], 1);
  for (const char* other : {"b.exr", "d.exr", "e.exr"}) {
    const auto x = *io::ReadImage((dir / (other[0] == 'b' ? "a.exr" : "c.exr")).string());
    const auto y = *io::ReadImage((dir / other).string());
    ASSERT_EQ(x.pixels.size(), y.pixels.size());
    EXPECT_EQ(std::memcmp(x.pixels.data(), y.pixels.data(), x.pixels.size() * sizeof(float)), 0)
        << other;
  }
}

TEST(CliRender, GoldenDemoWithinTolerance) {
  // Golden: data/golden/demo_160x90.exr, rendered by `lensmap render data/scenes/demo.json
  // --size 160x90 --spp 4 --pixel-type float --near-field off` (the renderer before the near
  // field, unchanged). Tolerance: 1e-4 relative (+1e-5 absolute) per channel: the renderer is
  // deterministic, so only compiler-level floating-point differences may show.
  test::TempDir dir;
  const auto r = RunLensmap("render " + Q(kDemo) + " -o " + Q(dir / "demo.exr") +
                            " --size 160x90 --spp 4 --pixel-type float --near-field off --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["width"], 160);
  EXPECT_EQ(j["height"], 90);
  EXPECT_EQ(j["spp"], 4);
  EXPECT_GT(j["triangles"].get<int>(), 50000);
  for (const char* key : {"seconds", "threads", "output"}) EXPECT_TRUE(j.contains(key)) << key;
  auto got = io::ReadImage((dir / "demo.exr").string());
  auto want = io::ReadImage(kGolden);
  ASSERT_TRUE(got) << got.error().message;
  ASSERT_TRUE(want) << want.error().message;
  ASSERT_EQ(got->width, want->width);
  ASSERT_EQ(got->height, want->height);
  ASSERT_EQ(got->channels, want->channels);
  int bad = 0;
  for (std::size_t i = 0; i < got->pixels.size(); ++i) {
    const float a = got->pixels[i], b = want->pixels[i];
    ASSERT_TRUE(std::isfinite(a));
    if (std::abs(a - b) > 1e-4f * std::abs(b) + 1e-5f) ++bad;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(got->Meta("lensmap:spp"), "4");
  EXPECT_FALSE(got->Meta("lensmap:version").empty());
  EXPECT_NE(got->Meta("lensmap:scene").find("demo.json"), std::string::npos);
}

TEST(CliRender, GoldenDemoWithTheNearFieldWithinTolerance) {
  // Golden: data/golden/demo_nearfield_160x90.exr, rendered by `lensmap render
  // data/scenes/demo.json --size 160x90 --spp 4 --pixel-type float` (the near field on: the
  // glass and the mirror show the checkered floor, the red box and each other). Tolerance as
  // above. The glass ball and the tumbler differ from the golden without the near field by far
  // more than it.
  test::TempDir dir;
  const auto r = RunLensmap("render " + Q(kDemo) + " -o " + Q(dir / "demo.exr") +
                            " --size 160x90 --spp 4 --pixel-type float --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["near_field"]["probes"].size(), 4u);  // glass_ball, tumbler, water, mirror_ball
  EXPECT_GT(j["near_field"]["hits"].get<long long>(), 0);
  auto got = io::ReadImage((dir / "demo.exr").string());
  auto want =
      io::ReadImage(std::string(LENSMAP_SOURCE_DIR) + "/data/golden/demo_nearfield_160x90.exr");
  auto far = io::ReadImage(kGolden);
  ASSERT_TRUE(got && want && far);
  ASSERT_EQ(got->pixels.size(), want->pixels.size());
  ASSERT_EQ(got->pixels.size(), far->pixels.size());
  int bad = 0, changed = 0;
  for (std::size_t i = 0; i < got->pixels.size(); ++i) {
    const float a = got->pixels[i], b = want->pixels[i];
    ASSERT_TRUE(std::isfinite(a));
    if (std::abs(a - b) > 1e-4f * std::abs(b) + 1e-5f) ++bad;
    if (std::abs(a - far->pixels[i]) > 0.05f) ++changed;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(changed, 500);
}

TEST(CliRender, RegionsPasteIntoTheFullFrame) {
  test::TempDir dir;
  const std::string base =
      "render " + Q(kDemo) + " --size 96x54 --spp 2 --pixel-type float --quiet ";
  ASSERT_EQ(RunLensmap(base + "-o " + Q(dir / "full.exr")).exit_code, 0);
  ASSERT_EQ(RunLensmap(base + "-o " + Q(dir / "top.exr") + " --region 0,0,96,30").exit_code, 0);
  ASSERT_EQ(RunLensmap(base + "-o " + Q(dir / "bottom.exr") + " --region 0,30,96,54").exit_code, 0);
  auto full = *io::ReadImage((dir / "full.exr").string());
  auto top = *io::ReadImage((dir / "top.exr").string());
  auto bottom = *io::ReadImage((dir / "bottom.exr").string());
  EXPECT_EQ(top.full_width, 96);
  EXPECT_EQ(top.full_height, 54);
  EXPECT_EQ(bottom.y, 30);
  EXPECT_EQ(bottom.height, 24);
  const std::size_t row = std::size_t(96) * full.channels;
  EXPECT_EQ(std::memcmp(full.pixels.data(), top.pixels.data(), 30 * row * sizeof(float)), 0);
  EXPECT_EQ(
      std::memcmp(full.pixels.data() + 30 * row, bottom.pixels.data(), 24 * row * sizeof(float)),
      0);
  // A region outside the image is refused (a bad command line) and writes nothing.
  const auto r = RunLensmap(base + "-o " + Q(dir / "bad.exr") + " --region 0,0,97,54");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("region"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "bad.exr"));
}

TEST(CliRender, ThreadsAndTilesGiveTheSameBytes) {
  test::TempDir dir;
  const std::string base =
      "render " + Q(kDemo) + " --size 80x45 --spp 3 --pixel-type float --quiet ";
  ASSERT_EQ(RunLensmap(base + "-o " + Q(dir / "a.exr") + " --threads 1 --tile 32").exit_code, 0);
  ASSERT_EQ(RunLensmap(base + "-o " + Q(dir / "b.exr") + " --threads 2 --tile 5").exit_code, 0);
  auto a = *io::ReadImage((dir / "a.exr").string());
  auto b = *io::ReadImage((dir / "b.exr").string());
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0);
}

TEST(CliRender, AovsAndPreview) {
  test::TempDir dir;
  const auto r =
      RunLensmap("render " + Q(kDemo) + " -o " + Q(dir / "aov.exr") +
                 " --size 64x36 --spp 1 --aov depth,normal,id --preview " + Q(dir / "preview.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "nothing on stderr when it is not a terminal: " << r.err;
  auto img = *io::ReadImage((dir / "aov.exr").string());
  EXPECT_EQ(img.channels, 9);
  EXPECT_EQ(img.source_type, io::PixelType::half);  // half by default
  int id = -1, z = -1;
  for (int c = 0; c < img.channels; ++c) {
    if (img.channel_names[c] == "id") id = c;
    if (img.channel_names[c] == "Z") z = c;
  }
  ASSERT_GE(id, 0);
  ASSERT_GE(z, 0);
  // The centre-left pixel sees the glass ball (object 1), the bottom row the floor (6).
  EXPECT_EQ(img.pixel(22, 14)[id], 1.0f);
  EXPECT_EQ(img.pixel(32, 35)[id], 6.0f);
  EXPECT_GT(img.pixel(22, 14)[z], 3.0f);
  auto pv = io::ReadImage((dir / "preview.png").string());
  ASSERT_TRUE(pv) << pv.error().message;
  EXPECT_EQ(pv->source_type, io::PixelType::uint8);
  EXPECT_EQ(pv->width, 64);
}

TEST(CliRender, BadCommandLines) {
  test::TempDir dir;
  // A malformed --size is a bad command line (2); a missing scene file bad input (1), as a
  // missing mesh for fit.
  auto r = RunLensmap("render " + Q(kDemo) + " -o " + Q(dir / "x.exr") + " --size 64by36");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("expected WxH"), std::string::npos);
  EXPECT_EQ(RunLensmap("render " + Q(kDemo) + " --spp 0").exit_code, 2);
  EXPECT_EQ(RunLensmap("render /no/such/scene.json -o x.exr").exit_code, 1);
  r = RunLensmap("render " + Q(kDemo) + " -o " + Q(kDemo));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("refusing to overwrite"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.exr"));
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

TEST(CliRender, EverySceneWithEveryModelIsFinite) {
  test::TempDir dir;
  int scenes = 0;
  for (const auto& entry :
       fs::directory_iterator(std::string(LENSMAP_SOURCE_DIR) + "/data/scenes")) {
    if (entry.path().extension() != ".json") continue;
    ++scenes;
    for (const char* model : {"none", "plate", "thin", "paraxial", "exact", "mirror"}) {
      const fs::path out = dir / (entry.path().stem().string() + "_" + model + ".exr");
      const auto r =
          RunLensmap("render " + Q(entry.path()) + " -o " + Q(out) +
                     " --size 96x54 --spp 2 --pixel-type float --aov lens --json --model " + model);
      ASSERT_EQ(r.exit_code, 0) << entry.path() << " " << model << ": " << r.err;
      const json j = json::parse(r.out);
      EXPECT_EQ(j["model"], model);
      ASSERT_TRUE(j.contains("fallbacks"));
      ASSERT_TRUE(j.contains("lens_paths"));
      EXPECT_EQ(j["fallbacks"].size(), std::size_t(render::kFallbackCount));
      EXPECT_EQ(j["lens_paths"].size(), std::size_t(render::kLensPathCount));
      auto img = io::ReadImage(out.string());
      ASSERT_TRUE(img) << img.error().message;
      for (float v : img->pixels) ASSERT_TRUE(std::isfinite(v)) << entry.path() << " " << model;
    }
  }
  EXPECT_GE(scenes, 2);
}

TEST(CliRender, GlassErrorsAreLocated) {
  test::TempDir dir;
  const std::pair<std::string, std::string> cases[] = {
      {R"({"glass": {"ior": -1}})", "objects[0].material.glass.ior: expected a number in (0"},
      {R"({"glass": {"lens": "nearby"}})", "objects[0].material.glass.lens: expected \"local\""},
      {R"({"glass": {"lens": {"rho1": 1, "rho2": -1, "d": 1, "axis": [0, 0, 0], "vertex": [0, 0, 0]}}})",
       "objects[0].material.glass.lens.axis: must not be zero"},
      {R"({"glass": {"model": "magic"}})",
       "objects[0].material.glass.model: unknown model \"magic\""},
      {R"({"glass": {"attenuation_color": [0, 1, 1]}})",
       "attenuation_color: components must lie in (0, 1]"},
  };
  std::vector<test::SceneErrorCase> scenes;
  for (const auto& [material, expect] : cases) {
    std::string text = R"({"camera": {"width": 16, "height": 16},
      "objects": [{"mesh": {"sphere": {}}, "material": )";
    text += material;
    text += "}]}";
    scenes.push_back({text, expect});
  }
  test::ExpectRenderErrors(dir, scenes, "g");
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

TEST(SceneFile, FittedLensRecoversTheProceduralLens) {
  test::TempDir dir;
  test::WriteFile(dir / "lens.json",
                  R"({"camera": {"position": [0, 0, -5], "width": 16, "height": 16},
    "objects": [{"name": "lens",
      "mesh": {"lens": {"rho1": 0.5, "rho2": -0.4, "thickness": 0.6, "diameter": 1.6, "segments": 128, "rings": 32}},
      "transform": {"translate": [0, 0, 0.3], "scale": 2},
      "material": {"glass": {"lens": "fit", "model": "exact"}}}]})");
  auto s = scenefile::LoadScene(dir / "lens.json");
  ASSERT_TRUE(s) << s.error().message;
  const Status prepared = scenefile::PrepareScene(*s, {&s->render.model, 1});
  ASSERT_TRUE(prepared) << prepared.error().message;
  const auto& g = std::get<scene::Glass>(s->scene.objects[0].material);
  // Scaled by 2: rho halves, d doubles. Light from the camera at z = -5 toward +z.
  EXPECT_NEAR(g.object_lens.rho1, 0.25, 0.25 * 0.03);
  EXPECT_NEAR(g.object_lens.rho2, -0.2, 0.2 * 0.03);
  EXPECT_NEAR(g.object_lens.d, 1.2, 1.2 * 0.01);
  EXPECT_GT(g.object_lens.axis.z, 0.999);
  EXPECT_NEAR(g.object_lens.vertex.z, 0.3, 0.01);
}

}  // namespace
}  // namespace lensmap

namespace lensmap {
namespace {

TEST(CliRender, RaytraceReferenceAndItsOptions) {
  test::TempDir dir;
  const std::string scene = std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/glass.json";
  const std::string base =
      "render " + Q(scene) + " --size 64x36 --spp 1 --pixel-type float --json ";
  const auto a = RunLensmap(base + "-o " + Q(dir / "a.exr") + " --model raytrace");
  const auto b = RunLensmap(base + "-o " + Q(dir / "b.exr") + " --model raytrace --fresnel-split");
  const auto c = RunLensmap(base + "-o " + Q(dir / "c.exr") + " --model raytrace --max-depth 1");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(json::parse(a.out)["model"], "raytrace");
  auto ia = *io::ReadImage((dir / "a.exr").string());
  auto ib = *io::ReadImage((dir / "b.exr").string());
  auto ic = *io::ReadImage((dir / "c.exr").string());
  EXPECT_NE(std::memcmp(ia.pixels.data(), ib.pixels.data(), ia.pixels.size() * sizeof(float)), 0);
  EXPECT_NE(std::memcmp(ia.pixels.data(), ic.pixels.data(), ia.pixels.size() * sizeof(float)), 0);
  for (float v : ib.pixels) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(ia.Meta("lensmap:model"), "raytrace");
  EXPECT_EQ(
      RunLensmap(base + "-o " + Q(dir / "d.exr") + " --model raytrace --max-depth 0").exit_code, 2);
}

}  // namespace
}  // namespace lensmap
