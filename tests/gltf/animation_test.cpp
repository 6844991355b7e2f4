// Tests of glTF camera animation (lib/gltf/animation.h, gltf::CameraAnimation): the samplers
// against hand-computed values (LINEAR, slerp, STEP, CUBICSPLINE's Hermite curve), the camera
// of each frame against the hand-computed transform, `render --frames` of an animated .glb
// against single renders of static cameras bit for bit, the warnings, and bad input located.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "frames_test_util.h"
#include "gltf/gltf.h"
#include "gltf_test_util.h"
#include "scene/camera_path.h"
#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::gltf {
namespace {

using nlohmann::json;
using test::GltfDoc;
using test::Q;
using test::RunLensmap;
using test::TempDir;

void ExpectNear(const glm::dvec4& got, const glm::dvec4& want, double tol, const char* what) {
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], want[i], tol) << what << ", component " << i;
}
void ExpectNear(const glm::dvec3& got, const glm::dvec3& want, double tol, const char* what) {
  ExpectNear(glm::dvec4(got, 0), glm::dvec4(want, 0), tol, what);
}

Sampler Make(Interpolation in, bool rotation, std::vector<double> times,
             std::vector<glm::dvec4> values) {
  return {in, rotation, std::move(times), std::move(values)};
}

// A quaternion (x, y, z, w) turning `deg` degrees about +Y.
glm::dvec4 AboutY(double deg) {
  const double h = glm::radians(deg) / 2;
  return {0, std::sin(h), 0, std::cos(h)};
}

TEST(GltfAnimation, SamplersMatchHandComputedValues) {
  // LINEAR translation: between keys, at keys, and the end values held outside.
  const Sampler lin = Make(Interpolation::linear, false, {0.5, 1.5, 3.5},
                           {{0, 0, 0, 0}, {2, 4, 6, 0}, {2, 0, 6, 0}});
  ExpectNear(Sample(lin, 0.75), {0.5, 1, 1.5, 0}, 1e-15, "linear at 0.75");
  ExpectNear(Sample(lin, 2.5), {2, 2, 6, 0}, 1e-15, "linear at 2.5");
  EXPECT_EQ(Sample(lin, 1.5), glm::dvec4(2, 4, 6, 0));
  EXPECT_EQ(Sample(lin, 0), glm::dvec4(0, 0, 0, 0));
  EXPECT_EQ(Sample(lin, 9), glm::dvec4(2, 0, 6, 0));

  // LINEAR rotation: slerp, 0 to 90 degrees about +Y at a third is 30 degrees; with the second
  // key negated (the same rotation) along the shorter arc, the same.
  const Sampler rot = Make(Interpolation::linear, true, {0, 3}, {AboutY(0), AboutY(90)});
  ExpectNear(Sample(rot, 1), AboutY(30), 1e-14, "slerp at 1/3");
  ExpectNear(Sample(rot, 2.25), AboutY(67.5), 1e-14, "slerp at 3/4");
  const Sampler flipped = Make(Interpolation::linear, true, {0, 3}, {AboutY(0), -AboutY(90)});
  ExpectNear(Sample(flipped, 1), AboutY(30), 1e-14, "slerp the short way");
  // 20 to 340 degrees the short way passes 0 (slerp is not a lerp of the angle).
  const Sampler wrap = Make(Interpolation::linear, true, {0, 1}, {AboutY(20), AboutY(340)});
  ExpectNear(Sample(wrap, 0.5), AboutY(0), 1e-14, "slerp across 0");
  EXPECT_EQ(Sample(rot, 3), AboutY(90));

  // STEP: a key's value until the next key's time.
  const Sampler step =
      Make(Interpolation::step, false, {0, 1, 2}, {{1, 0, 0, 0}, {2, 0, 0, 0}, {3, 0, 0, 0}});
  EXPECT_EQ(Sample(step, 0.999).x, 1);
  EXPECT_EQ(Sample(step, 1).x, 2);
  EXPECT_EQ(Sample(step, 1.5).x, 2);
  EXPECT_EQ(Sample(step, 7).x, 3);

  // CUBICSPLINE over t = 0..2: at t = 0.5, u = 1/4, the Hermite basis h00 = 0.84375,
  // h10 = 0.140625, h01 = 0.15625, h11 = -0.046875; the tangents scaled by dt = 2:
  // p = h00 v0 + 2 h10 b0 + h01 v1 + 2 h11 a1 with v0 = 0, b0 = (1, 0, 0), v1 = (4, 2, 0),
  // a1 = (0, 3, 0): (0.28125 + 0.625, 0.3125 - 0.28125, 0).
  const Sampler cubic =
      Make(Interpolation::cubic_spline, false, {0, 2},
           {{9, 9, 9, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 3, 0, 0}, {4, 2, 0, 0}, {9, 9, 9, 0}});
  ExpectNear(Sample(cubic, 0.5), {0.90625, 0.03125, 0, 0}, 1e-15, "cubic at 0.5");
  EXPECT_EQ(Sample(cubic, 0), glm::dvec4(0, 0, 0, 0));
  EXPECT_EQ(Sample(cubic, 2), glm::dvec4(4, 2, 0, 0));
  EXPECT_EQ(Sample(cubic, 5), glm::dvec4(4, 2, 0, 0));
  // A cubic rotation is normalised: zero tangents between 0 and 90 degrees about +Y at the
  // middle are h00 q0 + h01 q1 = (q0 + q1) / 2 normalised, 45 degrees.
  const Sampler cubic_rot =
      Make(Interpolation::cubic_spline, true, {0, 1},
           {glm::dvec4(0), AboutY(0), glm::dvec4(0), glm::dvec4(0), AboutY(90), glm::dvec4(0)});
  ExpectNear(Sample(cubic_rot, 0.5), AboutY(45), 1e-14, "cubic rotation at 0.5");
}

// A glTF document: an emissive quad, and a camera (node 2) under a rig node (node 1).
GltfDoc Rig() {
  GltfDoc doc;
  const int mesh = doc.AddEmissiveQuad();
  doc.j["cameras"] = {{{"type", "perspective"},
                       {"name", "cam"},
                       {"perspective", {{"yfov", 0.9}, {"aspectRatio", 1.5}, {"znear", 0.1}}}}};
  const int quad = doc.AddNode({{"mesh", mesh}, {"name", "quad"}});
  const int camera = 2;
  const int rig = doc.AddNode({{"name", "rig"}, {"children", {camera}}});
  doc.AddNode({{"camera", 0}, {"name", "cam"}, {"translation", {0, 0, 4}}});
  doc.SetScene({quad, rig});
  return doc;
}

Expected<scenefile::SceneFile> Load(const GltfDoc& doc, const TempDir& dir, double fps = 0,
                                    const std::string& name = "a.glb") {
  doc.WriteGlb(dir / name);
  scenefile::GltfOptions options;
  options.fps = fps;
  return scenefile::LoadAnyScene(dir / name, options);
}

TEST(GltfAnimation, TheCameraOfEachFrameIsTheHandComputedTransform) {
  TempDir dir;
  GltfDoc doc = Rig();
  // The rig turns 0 to 90 degrees about +Y (LINEAR: slerp) over t = 0..1 and moves along a
  // CUBICSPLINE from 0 to 0 with out-tangent (1, 0, 0): at t the x of
  // h10(t) = t^3 - 2 t^2 + t. The camera's own translation goes (0, 0, 4) to (0, 2, 4) by
  // t = 1 (LINEAR) and its scale steps (STEP) from 1 to 2 at t = 0.5.
  const glm::vec4 q90 = glm::vec4(AboutY(90));
  doc.AddChannel(0, 1, "rotation", {0, 1}, {0, 0, 0, 1, q90.x, q90.y, q90.z, q90.w});
  doc.AddChannel(0, 1, "translation", {0, 1},
                 {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}, "CUBICSPLINE");
  doc.AddChannel(0, 2, "translation", {0, 1}, {0, 0, 4, 0, 2, 4});
  doc.AddChannel(0, 2, "scale", {0, 0.5}, {1, 1, 1, 2, 2, 2}, "STEP");
  auto file = Load(doc, dir, 4);
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_TRUE(file->warnings.size() == 1) << "only the one about the environment";
  // Frames 0..4 at 4 frames a second: a key each.
  const scene::CameraPath& path = file->camera_path;
  ASSERT_EQ(path.keys.size(), 5u);
  EXPECT_EQ(path.keys.front().frame, 0);
  EXPECT_EQ(path.keys.back().frame, 4);
  const scene::Camera& base = file->scene.camera;
  EXPECT_EQ(base.width, 720);
  EXPECT_DOUBLE_EQ(base.near, 0.1);
  for (int frame = 0; frame <= 6; ++frame) {
    const double t = std::min(frame / 4.0, 1.0);
    const double angle = glm::radians(90 * t);
    const double c = std::cos(angle), s = std::sin(angle);
    const glm::dvec3 rig(t * t * t - 2 * t * t + t, 0, 0);
    const glm::dvec3 local(0, 2 * t, 4);
    // R_y(angle) applied to the camera's translation, then the rig's translation.
    const glm::dvec3 position = rig + glm::dvec3(s * local.z, local.y, c * local.z);
    const glm::dvec3 forward(-s, 0, -c);
    const double scale = t >= 0.5 ? 2 : 1;
    const scene::Camera cam = scene::CameraAt(path, base, frame);
    const std::string what = "frame " + std::to_string(frame);
    ExpectNear(cam.position, position, 1e-6, what.c_str());
    ExpectNear(cam.look_at - cam.position, forward, 1e-6, what.c_str());
    ExpectNear(cam.up, {0, scale, 0}, 1e-6, what.c_str());
    EXPECT_NEAR(cam.vfov_deg, glm::degrees(0.9), 1e-12);
    EXPECT_EQ(cam.width, base.width);
  }
  // 24 frames a second by default: frame N at N / 24 s, frames 0..24.
  auto fps24 = Load(doc, dir);
  ASSERT_TRUE(fps24);
  ASSERT_EQ(fps24->camera_path.keys.size(), 25u);
  ExpectNear(scene::CameraAt(fps24->camera_path, base, 12).position,
             scene::CameraAt(path, base, 2).position, 1e-15, "t = 0.5");
  // A static camera has no path; nor has the one --camera chooses when another is animated.
  EXPECT_TRUE(Load(Rig(), dir, 0, "static.glb")->camera_path.empty());
}

TEST(GltfAnimation, KeysLaterThanZeroAndTheNonAnimatedRender) {
  TempDir dir;
  GltfDoc doc = Rig();
  // Keys at 1.125 s and 1.625 s at 8 frames a second: frames 9..13; before them the first key.
  doc.AddChannel(0, 2, "translation", {1.125f, 1.625f}, {0, 0, 4, 0, 0, 9});
  auto file = Load(doc, dir, 8);
  ASSERT_TRUE(file) << file.error().message;
  const scene::CameraPath& path = file->camera_path;
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.keys.front().frame, 9);
  EXPECT_EQ(path.keys.back().frame, 13);
  const scene::Camera& base = file->scene.camera;
  EXPECT_EQ(scene::CameraAt(path, base, 1).position, glm::dvec3(0, 0, 4));
  EXPECT_EQ(scene::CameraAt(path, base, 11).position, glm::dvec3(0, 0, 6.5));
  EXPECT_EQ(scene::CameraAt(path, base, 100).position, glm::dvec3(0, 0, 9));
  // Without --frames the render is of the nodes' own transforms: the scene's camera.
  EXPECT_EQ(base.position, glm::dvec3(0, 0, 4));
}

TEST(GltfAnimation, WarningsForWhatIsNotRendered) {
  TempDir dir;
  GltfDoc doc = Rig();
  doc.AddChannel(0, 2, "translation", {0, 1}, {0, 0, 4, 0, 2, 4});
  doc.AddChannel(0, 0, "translation", {0, 1}, {0, 0, 0, 1, 0, 0});     // the quad moves
  doc.AddChannel(1, 1, "rotation", {0, 1}, {0, 0, 0, 1, 0, 1, 0, 0});  // a second clip
  // KHR_animation_pointer: the camera's yfov.
  doc.j["extensionsUsed"] = {"KHR_animation_pointer"};
  doc.j["animations"][1]["channels"].push_back(
      {{"sampler", 0},
       {"target",
        {{"path", "pointer"},
         {"extensions",
          {{"KHR_animation_pointer", {{"pointer", "/cameras/0/perspective/yfov"}}}}}}}});
  auto file = Load(doc, dir, 4);
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_FALSE(file->camera_path.empty());
  std::vector<std::string> found;
  for (const std::string& w : file->warnings)
    if (w.find("environment") == std::string::npos) found.push_back(w);
  ASSERT_EQ(found.size(), 3u) << ::testing::PrintToString(found);
  EXPECT_NE(found[0].find("extensionsUsed[0]: KHR_animation_pointer is not supported"),
            std::string::npos)
      << found[0];
  EXPECT_NE(found[1].find("animations[1]: moves the camera \"cam\" too: not rendered "
                          "(animations[0], the first, is)"),
            std::string::npos)
      << found[1];
  EXPECT_NE(found[2].find("animations: object animation is not rendered: 1 moving object "
                          "(quad) is drawn where its node's own transform puts it"),
            std::string::npos)
      << found[2];
}

TEST(GltfAnimation, BadInputIsLocated) {
  TempDir dir;
  struct Case {
    std::string name;
    std::function<void(GltfDoc&)> edit;
    std::string expect;
  };
  // Each edits an animated Rig: animations[0] with samplers[0] (camera translation, LINEAR,
  // accessors 3 and 4).
  const std::vector<Case> cases = {
      {"output count", [](GltfDoc& d) { d.j["accessors"][4]["count"] = 1; },
       "animations[0].samplers[0].output: accessor 4 has 1 elements, expected 2 (one for each of "
       "input accessor 3's 2 times)"},
      {"cubic output count",
       [](GltfDoc& d) { d.j["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE"; },
       "animations[0].samplers[0].output: accessor 4 has 2 elements, expected 6 (CUBICSPLINE: an "
       "in-tangent, a value and an out-tangent for each"},
      {"times not increasing",
       [](GltfDoc& d) {
         const float t = 0;
         std::memcpy(&d.bin[std::size_t(d.j["bufferViews"][3]["byteOffset"]) + 4], &t, 4);
       },
       "animations[0].samplers[0].input: accessor 3 element 1: time 0 does not follow 0 (the "
       "times must increase strictly)"},
      {"negative time",
       [](GltfDoc& d) {
         const float t = -1;
         std::memcpy(&d.bin[std::size_t(d.j["bufferViews"][3]["byteOffset"])], &t, 4);
       },
       "animations[0].samplers[0].input: accessor 3 element 0: time -1 (times are seconds, >= 0)"},
      {"missing node",
       [](GltfDoc& d) { d.j["animations"][0]["channels"][0]["target"]["node"] = 9; },
       "animations[0].channels[0].target.node: node 9 does not exist (the file has 3)"},
      {"output type", [](GltfDoc& d) { d.j["accessors"][4]["type"] = "VEC4"; },
       "animations[0].samplers[0].output: accessor 4 is VEC4, expected VEC3"},
      {"input type", [](GltfDoc& d) { d.j["accessors"][3]["type"] = "VEC2"; },
       "animations[0].samplers[0].input: accessor 3 is VEC2, expected SCALAR"},
      {"integer translation", [](GltfDoc& d) { d.j["accessors"][4]["componentType"] = 5122; },
       "animations[0].samplers[0].output: accessor 4 has componentType 5122, not valid here"},
      {"missing accessor", [](GltfDoc& d) { d.j["animations"][0]["samplers"][0]["input"] = 40; },
       "animations[0].samplers[0].input: accessor 40 does not exist"},
      {"interpolation",
       [](GltfDoc& d) { d.j["animations"][0]["samplers"][0]["interpolation"] = "SMOOTH"; },
       "animations[0].samplers[0].interpolation: expected \"LINEAR\", \"STEP\" or "
       "\"CUBICSPLINE\", got \"SMOOTH\""},
      {"sampler index", [](GltfDoc& d) { d.j["animations"][0]["channels"][0]["sampler"] = 3; },
       "animations[0].channels[0].sampler: sampler 3 does not exist (the animation has 1)"},
      {"path", [](GltfDoc& d) { d.j["animations"][0]["channels"][0]["target"]["path"] = "size"; },
       "animations[0].channels[0].target.path: expected \"translation\", \"rotation\", \"scale\" "
       "or \"weights\", got \"size\""},
      {"no channels", [](GltfDoc& d) { d.j["animations"][0].erase("channels"); },
       "animations[0]: missing \"channels\""},
      {"twice the same target",
       [](GltfDoc& d) {
         d.j["animations"][0]["channels"].push_back(d.j["animations"][0]["channels"][0]);
       },
       "animations[0].channels[1].target: node 2's translation is the target of an earlier "
       "channel of the animation too"},
      {"an animated matrix",
       [](GltfDoc& d) {
         d.j["nodes"][2].erase("translation");
         d.j["nodes"][2]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 4, 1};
       },
       "animations[0].channels[0].target.node: node 2 has a \"matrix\": an animated node has "
       "translation, rotation and scale instead"},
  };
  int k = 0;
  for (const Case& c : cases) {
    GltfDoc d = Rig();
    d.AddChannel(0, 2, "translation", {0, 1}, {0, 0, 4, 0, 2, 4});
    ASSERT_EQ(d.j["animations"][0]["samplers"][0]["input"], 3);
    c.edit(d);
    const auto file = dir / ("bad" + std::to_string(k++) + ".gltf");
    d.WriteGltf(file, "bad.bin");
    auto a = ReadAsset(file);
    const std::string e = a ? "(no error)" : a.error().message;
    EXPECT_NE(e.find(file.string() + ":"), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ":\n  " << e;
  }
  // A camera that the animation scales to nothing: the frame where it is singular.
  GltfDoc d = Rig();
  d.AddChannel(0, 2, "scale", {0, 1}, {1, 1, 1, 0, 0, 0});
  auto file = Load(d, dir, 2);
  ASSERT_FALSE(file);
  EXPECT_NE(file.error().message.find(
                (dir / "a.glb").string() +
                ": animations[0]: frame 2 (1 s): nodes[2]: the camera's transform is singular"),
            std::string::npos)
      << file.error().message;
}

TEST(GltfAnimation, TheBundledOrbit) {
  auto file = scenefile::LoadAnyScene(std::string(LENSMAP_SOURCE_DIR) +
                                      "/data/gltf/glass_on_floor_orbit.glb");
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_EQ(file->warnings.size(), 1u) << "only the one about the environment";
  const scene::CameraPath& path = file->camera_path;
  ASSERT_EQ(path.keys.size(), 49u);
  EXPECT_EQ(path.keys.front().frame, 0);
  // Frame 0 is the static demo's camera; frame 48 (2 s) turned -60 degrees about +Y, raised to
  // 1.2.
  const scene::Camera& base = file->scene.camera;
  ExpectNear(scene::CameraAt(path, base, 0).position, {0, 0.6, 4.2}, 1e-6, "frame 0");
  const double a = glm::radians(-60.0);
  ExpectNear(scene::CameraAt(path, base, 48).position, {4.2 * std::sin(a), 1.2, 4.2 * std::cos(a)},
             1e-6, "frame 48");
}

// ---- lensmap render ---------------------------------------------------------------------------

// The Rig's camera turning about its own +Y and rising: keys at t = 0, 0.25, 0.5, so at 4
// frames a second frames 0, 1 and 2 are the keys.
const std::vector<float> kTimes = {0, 0.25f, 0.5f};
const std::vector<std::vector<float>> kTranslations = {
    {0, 0, 4}, {0.5f, 0.25f, 4}, {1, 0.5f, 3.5f}};
const std::vector<std::vector<float>> kRotations = {
    {0, 0, 0, 1}, {0, 0.0871557f, 0, 0.9961947f}, {0, 0.1736482f, 0, 0.9848078f}};

TEST(GltfAnimation, RenderFramesIsTheStaticCamerasRenderedAlone) {
  TempDir dir;
  GltfDoc doc = Rig();
  std::vector<float> t, r;
  for (int k = 0; k < 3; ++k) {
    t.insert(t.end(), kTranslations[k].begin(), kTranslations[k].end());
    r.insert(r.end(), kRotations[k].begin(), kRotations[k].end());
  }
  doc.AddChannel(0, 2, "translation", kTimes, t);
  doc.AddChannel(0, 2, "rotation", kTimes, r);
  doc.WriteGlb(dir / "anim.glb");
  const std::string opts = " --size 24x16 --spp 1 --quiet";
  const test::RunResult run = RunLensmap(
      "render " + Q(dir / "anim.glb") + " --frames 0-2 --fps 4 -o " + Q(dir / "a.####.exr") + opts);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The warning about the environment, nothing about the animation.
  EXPECT_EQ(run.err.find("animation"), std::string::npos) << run.err;
  std::vector<std::vector<float>> frames;
  auto name = [&](std::string stem, int k, const char* ext) {
    stem += std::to_string(k);
    stem += ext;
    return dir / stem;
  };
  for (int k = 0; k < 3; ++k) {
    GltfDoc still = Rig();
    still.j["nodes"][2]["translation"] = kTranslations[k];
    still.j["nodes"][2]["rotation"] = kRotations[k];
    const auto file = name("still", k, ".glb");
    still.WriteGlb(file);
    const auto out = name("s", k, ".exr");
    ASSERT_EQ(RunLensmap("render " + Q(file) + " -o " + Q(out) + opts).exit_code, 0);
    frames.push_back(test::Pixels(name("a.000", k, ".exr")));
    ASSERT_FALSE(frames.back().empty());
    EXPECT_TRUE(frames.back() == test::Pixels(out)) << "frame " << k;
  }
  EXPECT_FALSE(frames[0] == frames[1]);
  EXPECT_FALSE(frames[1] == frames[2]);
  // --fps is for glTF only; a bad animation exits 1 writing nothing.
  test::RunResult r2 =
      RunLensmap("render " + Q(std::string(LENSMAP_SOURCE_DIR) + "/data/scenes/demo.json") +
                 " --fps 30 -o " + Q(dir / "x.exr") + opts);
  EXPECT_EQ(r2.exit_code, 1);
  EXPECT_NE(r2.err.find("--fps is for glTF animations"), std::string::npos) << r2.err;
  doc.j["accessors"][doc.j["animations"][0]["samplers"][1]["output"].get<int>()]["count"] = 2;
  doc.WriteGlb(dir / "bad.glb");
  r2 = RunLensmap("render " + Q(dir / "bad.glb") + " --frames 0-2 -o " + Q(dir / "b.####.exr") +
                  opts);
  EXPECT_EQ(r2.exit_code, 1);
  EXPECT_NE(r2.err.find("bad.glb: animations[0].samplers[1].output: accessor"), std::string::npos)
      << r2.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b.0000.exr"));
}

}  // namespace
}  // namespace lensmap::gltf
