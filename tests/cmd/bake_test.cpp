// `lensmap bake` and `lensmap render --bake` on a small scene (a mirror ball over a floor, 16^2
// faces): read back equals baked in-process bit for bit, the manifest, the files cubemap reads,
// and every refusal (stale, another scene, truncated or changed files, bad manifests, face
// sizes, outputs that are files or inputs), with nothing written.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <OpenImageIO/imageio.h>

#include "io/image.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Q;
using test::RunLensmap;
using test::TempDir;

const std::string kEnv = std::string(LENSMAP_SOURCE_DIR) + "/data/envmaps/courtyard_512.exr";

struct SceneParts {
  std::string ball = "ball";
  std::string floor = "floor";
  std::string floor_color = "[0.8, 0.3, 0.2]";
  std::string env = kEnv;
  std::string render_extra;  // more fields of the render block, each with a leading comma
  bool floor_too = true;
  bool glass_floor = false;  // a glass floor: glass in the ball's probe
};

std::string SceneText(const SceneParts& p) {
  std::string objects = R"([{"name": ")" + p.ball +
                        R"(", "mesh": {"sphere": {"radius": 0.8, "subdivisions": 2}},
     "material": {"mirror": {}}})";
  if (p.floor_too)
    objects += R"(, {"name": ")" + p.floor + R"(", "mesh": {"box": {"size": [4, 0.05, 4]}},
     "transform": {"translate": [0, -0.85, 0]},
     "material": )" +
               (p.glass_floor ? std::string(R"({"glass": {"ior": 1.5}})")
                              : R"({"diffuse": {"color": )" + p.floor_color + "}}") +
               "}";
  objects += "]";
  return R"({"camera": {"position": [0, 0.6, 3], "look_at": [0, -0.2, 0], "width": 32,
             "height": 24},
  "environment": {"image": ")" +
         p.env + R"("},
  "objects": )" +
         objects +
         R"(,
  "render": {"spp": 1, "pixel_type": "float", "near_field": {"face_size": 16})" +
         p.render_extra + "}}";
}

fs::path WriteScene(const TempDir& dir, const SceneParts& p, const std::string& name = "s.json") {
  const fs::path path = dir / name;
  test::WriteFile(path, SceneText(p));
  return path;
}

json Parse(const std::string& text) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << text;
  return j;
}

io::Image Read(const fs::path& p) {
  Expected<io::Image> im = io::ReadImage(p.string());
  EXPECT_TRUE(im.ok()) << (im.ok() ? "" : im.error().message);
  return im.ok() ? *im : io::Image{};
}

// Bakes `scene` into `dir`; the bake's --json.
json Bake(const fs::path& scene, const fs::path& dir, const std::string& args = "") {
  const test::RunResult r = RunLensmap("bake " + Q(scene) + " -o " + Q(dir) + " --json " + args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return r.exit_code == 0 ? Parse(r.out) : json();
}

// `render --bake` that must fail: exit 1, a message holding every one of `want`, no output.
void ExpectRenderRefused(const fs::path& scene, const fs::path& bake,
                         const std::vector<std::string>& want) {
  const fs::path out = scene.parent_path() / "refused.exr";
  const test::RunResult r =
      RunLensmap("render " + Q(scene) + " -o " + Q(out) + " --bake " + Q(bake));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  for (const std::string& w : want)
    EXPECT_NE(r.err.find(w), std::string::npos) << w << "\n" << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliBake, RenderReadingTheBakeEqualsBakingInProcessBitForBit) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  const json bake = Bake(scene, dir / "probes");
  ASSERT_EQ(bake["probes"].size(), 1u) << bake.dump();
  EXPECT_EQ(bake["probes"][0]["object"], "ball");
  EXPECT_EQ(bake["probes"][0]["face_size"], 16);
  EXPECT_EQ(bake["probes"][0]["hash"].get<std::string>().size(), 16u);
  EXPECT_TRUE(bake["probes"][0]["seconds"].is_number());
  EXPECT_TRUE(bake["seconds"].is_number());

  const test::RunResult baked =
      RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr") + " --json");
  ASSERT_EQ(baked.exit_code, 0) << baked.err;
  EXPECT_EQ(Parse(baked.out)["near_field"]["source"], "baked");
  const test::RunResult read = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "b.exr") +
                                          " --bake " + Q(dir / "probes") + " --json");
  ASSERT_EQ(read.exit_code, 0) << read.err;
  const json j = Parse(read.out);
  EXPECT_EQ(j["near_field"]["source"], "read");
  EXPECT_EQ(j["near_field"]["probes"].size(), 1u);
  EXPECT_GT(j["near_field"]["lookups"].get<long long>(), 0);
  const io::Image a = Read(dir / "a.exr"), b = Read(dir / "b.exr");
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_TRUE(a.pixels == b.pixels);  // bit for bit (float EXR)
  // The near field shows: without it the ball reflects the courtyard's ground.
  ASSERT_EQ(
      RunLensmap("render " + Q(scene) + " -o " + Q(dir / "c.exr") + " --near-field off").exit_code,
      0);
  EXPECT_FALSE(Read(dir / "c.exr").pixels == a.pixels);

  // Another camera, the same bake (a probe does not depend on the camera).
  std::string moved_camera = SceneText({});
  moved_camera.replace(moved_camera.find("[0, 0.6, 3]"), 11, "[1, 0.2, 2.5]");
  test::WriteFile(scene, moved_camera);
  const test::RunResult moved = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "d.exr") +
                                           " --size 16x12 --bake " + Q(dir / "probes"));
  EXPECT_EQ(moved.exit_code, 0) << moved.err;
}

TEST(CliBake, TheManifestAndTheProbeFile) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  Bake(scene, dir / "out" / "probes", "--threads 2");
  const json m = Parse(test::ReadFile(dir / "out" / "probes" / "manifest.json"));
  EXPECT_EQ(m["format"], "lensmap-bake");
  EXPECT_EQ(m["version"], 2);
  EXPECT_EQ(m["scene"], "s.json");
  EXPECT_EQ(m["layout"], "hstrip");
  EXPECT_TRUE(m["overrides"].empty());
  ASSERT_EQ(m["probes"].size(), 1u);
  const json& p = m["probes"][0];
  EXPECT_EQ(p["object"], "ball");
  EXPECT_EQ(p["index"], 0);
  EXPECT_EQ(p["face_size"], 16);
  EXPECT_FALSE(p.contains("model")) << p;  // no glass in the probe: no model it depends on
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p["probe"][i].get<double>(), 0.0, 1e-12);
  for (const char* key : {"hash", "texels"}) {
    const std::string h = p[key].get<std::string>();
    EXPECT_EQ(h.size(), 16u);
    EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos) << h;
  }
  EXPECT_EQ(p["file"], "probe-0-ball.exr");

  const fs::path file = dir / "out" / "probes" / "probe-0-ball.exr";
  const io::Image img = Read(file);
  EXPECT_EQ(img.width, 96);
  EXPECT_EQ(img.height, 16);
  ASSERT_EQ(img.channels, 4);
  EXPECT_EQ(img.channel_names, (std::vector<std::string>{"R", "G", "B", "Z"}));
  EXPECT_EQ(img.source_type, io::PixelType::float32);
  EXPECT_EQ(img.Meta("lensmap:layout"), "hstrip");
  // Z: the floor below (the -Y face, cell 3) at finite distances, the sky (+Y, cell 2) at the
  // largest float, which stands for +inf.
  const float far = std::numeric_limits<float>::max();
  EXPECT_EQ(img.pixel(2 * 16 + 8, 8)[3], far);
  const float below = img.pixel(3 * 16 + 8, 8)[3];
  EXPECT_GT(below, 0.8f);
  EXPECT_LT(below, 0.9f);  // the floor's top at y = -0.825
  for (float v : img.pixels) EXPECT_TRUE(std::isfinite(v));

  // lensmap cubemap reads it (the layout found from its tag).
  const test::RunResult r =
      RunLensmap("cubemap " + Q(file) + " -o " + Q(dir / "ll.exr") + " --out-layout latlong");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Read(dir / "ll.exr").channels, 4);
}

TEST(CliBake, OverridesAreRecordedAndKeptByTheReader) {
  TempDir dir;
  SceneParts glass;
  glass.glass_floor = true;
  const fs::path scene = WriteScene(dir, glass);
  const json bake = Bake(scene, dir / "probes", "--face-size 8 --model exact");
  EXPECT_EQ(bake["probes"][0]["face_size"], 8);
  const json m = Parse(test::ReadFile(dir / "probes" / "manifest.json"));
  EXPECT_EQ(m["overrides"], json({{"face_size", 8}, {"model", "exact"}}));
  EXPECT_EQ(m["probes"][0]["model"], "exact");
  const test::RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr") +
                                       " --bake " + Q(dir / "probes") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Parse(r.out)["near_field"]["probes"][0]["face_size"], 8);
  // The bake's --face-size is kept whatever the scene asks for now.
  std::string text = SceneText(glass);
  text.replace(text.find("\"face_size\": 16"), 15, "\"face_size\": 32");
  test::WriteFile(scene, text);
  EXPECT_EQ(RunLensmap("render " + Q(scene) + " -o " + Q(dir / "b.exr") + " --bake " +
                       Q(dir / "probes") + " --model exact")
                .exit_code,
            0);
}

TEST(CliBake, AStaleBakeIsRefused) {
  TempDir dir;
  SceneParts parts;
  const fs::path scene = WriteScene(dir, parts);
  Bake(scene, dir / "probes");
  parts.floor_color = "[0.2, 0.3, 0.8]";
  WriteScene(dir, parts);
  ExpectRenderRefused(
      scene, dir / "probes",
      {"manifest.json:", "probes[0].hash", "stale", "object \"ball\"", "changed since the bake"});
  // The face size the scene asks for changed.
  parts = {};
  std::string text = SceneText(parts);
  text.replace(text.find("\"face_size\": 16"), 15, "\"face_size\": 32");
  test::WriteFile(scene, text);
  ExpectRenderRefused(scene, dir / "probes", {"probes[0].face_size", "stale", "32", "16"});
  // The render's model differs from the one the bake took from the scene, for glass in the
  // probe.
  parts = {};
  parts.glass_floor = true;
  WriteScene(dir, parts);
  Bake(scene, dir / "glass-probes");
  EXPECT_EQ(Parse(test::ReadFile(dir / "glass-probes" / "manifest.json"))["probes"][0]["model"],
            "paraxial");
  const fs::path out = dir / "m.exr";
  const test::RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(out) + " --bake " +
                                       Q(dir / "glass-probes") + " --model exact");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("glass in its probe was shaded with paraxial"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--model exact"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliBake, AProbeWithoutGlassIsReadForAnyModel) {
  // The ball's probe sees a diffuse floor and the sky: nothing in it depends on the model.
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  Bake(scene, dir / "probes");
  for (const char* model : {"exact", "thin", "mirror"}) {
    const std::string m = std::string(" --model ") + model;
    const test::RunResult read = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "r.exr") +
                                            " --bake " + Q(dir / "probes") + m + " --json");
    ASSERT_EQ(read.exit_code, 0) << model << ": " << read.err;
    EXPECT_EQ(Parse(read.out)["near_field"]["source"], "read");
    ASSERT_EQ(RunLensmap("render " + Q(scene) + " -o " + Q(dir / "b.exr") + m).exit_code, 0);
    EXPECT_TRUE(Read(dir / "r.exr").pixels == Read(dir / "b.exr").pixels) << model;
  }
}

TEST(CliBake, ABakeOfAnotherSceneIsRefused) {
  TempDir dir;
  SceneParts other;
  other.ball = "sphere";
  other.floor = "ground";
  Bake(WriteScene(dir, other, "other.json"), dir / "probes");
  ExpectRenderRefused(WriteScene(dir, {}), dir / "probes",
                      {"a bake of another scene", "other.json", "\"sphere\"", "\"ball\""});
}

TEST(CliBake, DamagedFilesAreRefused) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  const fs::path probes = dir / "probes", file = probes / "probe-0-ball.exr";
  Bake(scene, probes);
  const std::string good = test::ReadFile(file);
  // Truncated.
  test::WriteFile(file, good.substr(0, good.size() / 2));
  ExpectRenderRefused(scene, probes, {file.string(), "object \"ball\""});
  // Rewritten with other texels.
  test::WriteFile(file, good);
  io::Image img = Read(file);
  img.pixel(5, 5)[0] += 0.5f;
  ASSERT_TRUE(io::WriteImage(file.string(), img).ok());
  ExpectRenderRefused(scene, probes, {file.string(), "changed or damaged"});
  // A NaN distance (written through OIIO: lensmap's writer writes no NaN).
  img.pixel(5, 5)[3] = std::numeric_limits<float>::quiet_NaN();
  {
    auto out = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(img.width, img.height, 4, OIIO::TypeDesc::FLOAT);
    spec.channelnames = img.channel_names;
    spec.alpha_channel = -1;
    ASSERT_TRUE(out->open(file.string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, img.pixels.data()));
    ASSERT_TRUE(out->close());
  }
  ExpectRenderRefused(scene, probes, {file.string(), "face px texel (5, 5)", "Z is NaN"});
  // The wrong size.
  io::Image small = io::MakeImage(48, 8, 4);
  small.channel_names = {"R", "G", "B", "Z"};
  small.alpha_channel = -1;
  ASSERT_TRUE(io::WriteImage(file.string(), small).ok());
  ExpectRenderRefused(scene, probes, {file.string(), "48 x 8", "expected 96 x 16"});
  // Missing.
  fs::remove(file);
  ExpectRenderRefused(scene, probes, {file.string(), "not found"});
}

TEST(CliBake, BadManifestsAreLocated) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  const fs::path probes = dir / "probes", manifest = probes / "manifest.json";
  Bake(scene, probes);
  const std::string good = test::ReadFile(manifest);
  test::WriteFile(manifest, "{\n  \"format\": ,\n}");
  ExpectRenderRefused(scene, probes, {manifest.string() + ":2:", "not valid JSON"});
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    test::WriteFile(manifest, t);
  };
  with("\"face_size\": 16", "\"face_size\": 0");
  ExpectRenderRefused(scene, probes, {manifest.string() + ":", "probes[0].face_size", "1..8192"});
  with("\"file\": \"probe-0-ball.exr\"", "\"file\": \"../s.json\"");
  ExpectRenderRefused(scene, probes, {"probes[0].file", "no folder"});
  with("\"version\": 2", "\"version\": 3");
  ExpectRenderRefused(scene, probes, {"version", "not supported"});
  with("\"object\": \"ball\"", "\"object\": \"ball\", \"extra\": 1");
  ExpectRenderRefused(scene, probes, {"probes[0].extra", "unknown field"});
  ExpectRenderRefused(scene, dir / "nowhere", {"bake folder not found"});
}

TEST(CliBake, BadFaceSizesAndOutputsWriteNothing) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  for (const char* n : {"0", "8193"}) {
    const test::RunResult r =
        RunLensmap("bake " + Q(scene) + " -o " + Q(dir / "probes") + " --face-size " + n);
    EXPECT_EQ(r.exit_code, 2) << n << r.err;
    EXPECT_FALSE(fs::exists(dir / "probes")) << n;
  }
  // In the scene: located, exit 1.
  std::string text = SceneText({});
  text.replace(text.find("\"face_size\": 16"), 15, "\"face_size\": 0");
  test::WriteFile(dir / "zero.json", text);
  test::RunResult r = RunLensmap("bake " + Q(dir / "zero.json") + " -o " + Q(dir / "probes"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("render.near_field.face_size"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "probes"));

  // -o onto a file.
  test::WriteFile(dir / "file", "keep");
  r = RunLensmap("bake " + Q(scene) + " -o " + Q(dir / "file"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a folder"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(dir / "file"), "keep");

  // A probe file that is one of the scene's inputs (its environment map).
  fs::create_directories(dir / "in");
  fs::copy_file(kEnv, dir / "in" / "probe-0-ball.exr");
  SceneParts parts;
  parts.env = (dir / "in" / "probe-0-ball.exr").string();
  const fs::path own = WriteScene(dir, parts, "own.json");
  const std::string before = test::ReadFile(dir / "in" / "probe-0-ball.exr");
  r = RunLensmap("bake " + Q(own) + " -o " + Q(dir / "in"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("input"), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(dir / "in" / "probe-0-ball.exr"), before);
  EXPECT_FALSE(fs::exists(dir / "in" / "manifest.json"));

  // No output at all.
  r = RunLensmap("bake " + Q(scene));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("-o DIR"), std::string::npos) << r.err;
}

TEST(CliBake, ASceneWithoutProbesBakesAnEmptyManifest) {
  TempDir dir;
  SceneParts parts;
  parts.floor_too = false;
  const fs::path scene = WriteScene(dir, parts);
  const test::RunResult r = RunLensmap("bake " + Q(scene) + " -o " + Q(dir / "probes") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no object needs a probe"), std::string::npos) << r.err;
  EXPECT_TRUE(Parse(r.out)["probes"].empty());
  const json m = Parse(test::ReadFile(dir / "probes" / "manifest.json"));
  EXPECT_TRUE(m["probes"].is_array() && m["probes"].empty());
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "probes"), fs::directory_iterator()), 1);
  const test::RunResult render = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr") +
                                            " --bake " + Q(dir / "probes") + " --json");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  EXPECT_TRUE(Parse(render.out)["near_field"]["probes"].empty());
  // The same bake is refused by a scene that needs a probe.
  ExpectRenderRefused(WriteScene(dir, {}, "two.json"), dir / "probes",
                      {"stale", "object \"ball\"", "no probe in the bake"});
}

TEST(CliBake, TheSceneNamesItsBake) {
  TempDir dir;
  SceneParts parts;
  parts.render_extra = R"(, "bake": "probes")";
  const fs::path scene = WriteScene(dir, parts);
  // Rendering before baking: the folder is missing.
  test::RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bake folder not found"), std::string::npos) << r.err;
  // bake writes where the scene says; render reads it.
  r = RunLensmap("bake " + Q(scene));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "probes" / "manifest.json"));
  r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = Parse(r.out);
  EXPECT_EQ(j["near_field"]["source"], "read");
  EXPECT_EQ(j["near_field"]["bake"], (dir / "probes").string());
  // A render whose output is one of the bake's files is refused.
  r = RunLensmap("render " + Q(scene) + " -o " + Q(dir / "probes" / "probe-0-ball.exr"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("input"), std::string::npos) << r.err;
}

// Layers (near_field.layers, --near-field-layers): bake writes 8 channels a layer and the
// entry's "layers"; render reads them with the same layers, refuses another count as stale; a
// version 1 manifest (before layers) reads as one layer a probe.
TEST(CliBake, LayeredProbesAndVersionOne) {
  TempDir dir;
  const fs::path scene = WriteScene(dir, {});
  const fs::path probes = dir / "probes", manifest = probes / "manifest.json";
  const json bake = Bake(scene, probes, "--near-field-layers 3");
  ASSERT_EQ(bake["probes"].size(), 1u);
  EXPECT_EQ(bake["probes"][0]["layers"], 3);
  const json m = Parse(test::ReadFile(manifest));
  EXPECT_EQ(m["overrides"], json({{"layers", 3}}));
  EXPECT_EQ(m["probes"][0]["layers"], 3);
  const io::Image img = Read(probes / "probe-0-ball.exr");
  ASSERT_GE(img.channels, 8);
  EXPECT_EQ(img.channels % 8, 0);
  // (The file's order is the EXR writer's; the reader finds the channels by name.)
  std::vector<std::string> first(img.channel_names.begin(), img.channel_names.begin() + 8);
  std::sort(first.begin(), first.end());
  EXPECT_EQ(first, (std::vector<std::string>{"B", "G", "N.X", "N.Y", "N.Z", "R", "Z", "id"}));
  const test::RunResult read =
      RunLensmap("render " + Q(scene) + " -o " + Q(dir / "a.exr") + " --json --bake " + Q(probes));
  EXPECT_EQ(read.exit_code, 0) << read.err;
  EXPECT_EQ(Parse(read.out)["near_field"]["source"], "read");
  // Baked without the override: the scene's one layer against the bake's three.
  Bake(scene, probes, "--near-field-layers 3");
  std::string text = test::ReadFile(manifest);
  text.replace(text.find("\"layers\": 3"), 13, "\"face_size\": 16");  // the override gone
  test::WriteFile(manifest, text);
  ExpectRenderRefused(scene, probes,
                      {"stale bake", "its layers are 1 in the scene, 3 in the bake"});
  // Version 1, one layer: read.
  Bake(scene, probes);
  text = test::ReadFile(manifest);
  text.replace(text.find("\"version\": 2"), 12, "\"version\": 1");
  test::WriteFile(manifest, text);
  const test::RunResult v1 =
      RunLensmap("render " + Q(scene) + " -o " + Q(dir / "b.exr") + " --bake " + Q(probes));
  EXPECT_EQ(v1.exit_code, 0) << v1.err;
  // Out of range.
  const test::RunResult bad =
      RunLensmap("bake " + Q(scene) + " -o " + Q(probes) + " --near-field-layers 9");
  EXPECT_EQ(bad.exit_code, 2);
}

}  // namespace
}  // namespace lensmap
