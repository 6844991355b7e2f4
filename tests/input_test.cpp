// Tests of reading input: lib/core/json_read (nesting bound, duplicate keys, located errors),
// lib/core/files (what may be read, size caps, bounded lines), byte sizes, the frame's memory
// estimate, and the readers that use them (scene files, images, meshes). No case is a crash or
// an exception (the CLI's "internal error").
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/files.h"
#include "core/json_read.h"
#include "core/text.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "render/renderer.h"
#include "scenefile/scene_file.h"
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

std::string Nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// The error message of parsing `text` (empty when it parses).
std::string JsonError(const std::string& text, long first_line = 1) {
  Expected<nlohmann::json> j = ParseJson(text, "in.json", first_line);
  return j ? std::string() : j.error().message;
}

TEST(JsonRead, NestingDuplicatesSyntaxAndRangeAreLocated) {
  {
    EXPECT_EQ(JsonError(Nested(kMaxJsonDepth)), "");
    // The object is level 1, so the 256th array is level 257: column 8 + 255.
    const std::string deep = "{\"id\": " + Nested(100000) + "}";
    const std::string e = JsonError(deep);
    EXPECT_TRUE(Contains(e, "in.json:1:263: id[0][0][0][0][0][0][0]...: nested deeper than 256"))
        << e.substr(0, 300);
    EXPECT_TRUE(Contains(JsonError(Nested(kMaxJsonDepth + 1)), "in.json:1:257: "));
  }
  {  // duplicate keys: an error at the second
    EXPECT_EQ(JsonError(R"({"a": 1,
 "b": {"c": 2, "c": 3}})"),
              "in.json:2:16: b.c: duplicate key \"c\" (first at 2:8)");
    // Keys compare as values: an escape spells the same key.
    EXPECT_TRUE(Contains(JsonError(R"({"a": 1, "\u0061": 2})"), "duplicate key \"a\""));
    EXPECT_TRUE(Contains(JsonError(R"([0, {"x": [{"k": 1, "k": 1}]}])"), "[1].x[0].k: duplicate"));
    // The same key in different objects, or as a value, is fine.
    EXPECT_EQ(JsonError(R"([{"a": 1}, {"a": {"a": "a"}}, "a"])"), "");
  }
  {  // syntax and range errors
    EXPECT_TRUE(Contains(JsonError("{\n  \"w\": 10,,\n}"), "in.json:2:11: not valid JSON: syntax"));
    EXPECT_TRUE(Contains(JsonError("[1, 1e999]"), "in.json:1:5: [1]: non-finite number"));
    // A JSON Lines line gives its own line number.
    EXPECT_TRUE(Contains(JsonError("{\"a\": [1,", 7), "in.json:7:"));
    EXPECT_TRUE(Contains(JsonError("{\"a\": 1, \"a\": 2}", 7), "in.json:7:10: a: duplicate key"));
    EXPECT_TRUE(Contains(JsonError(""), "not valid JSON"));
    // The parser would stop at a NUL byte and take the text before it.
    const std::string nul = "not valid JSON: a NUL byte";
    EXPECT_EQ(JsonError(std::string("{}\n\0{", 4)),
              "in.json:2:1: " + nul + " (in a string, write \\u0000)");
    EXPECT_TRUE(Contains(JsonError(std::string("[1,\0]", 5)), "in.json:1:4: " + nul));
    EXPECT_TRUE(
        Contains(JsonError(std::string("[1,,\0]", 6)), "in.json:1:4: not valid JSON: syntax"));
    EXPECT_TRUE(Contains(JsonError(std::string("[\"a\0\"]", 6)), "in.json:1:4: " + nul));
  }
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
  EXPECT_EQ(error(dir / "ok.txt" / "sub"), "scene file not found: '" +
                                               (dir / "ok.txt" / "sub").string() +
                                               "' (no such file)");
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
    {
      std::ofstream(dir / "huge.json").put(' ');
    }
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

TEST(ByteSizes, ParseAndPrint) {
  EXPECT_EQ(ParseByteSize("16G"), std::uint64_t(16) << 30);
  EXPECT_EQ(ParseByteSize("512MiB"), std::uint64_t(512) << 20);
  EXPECT_EQ(ParseByteSize("1.5k"), 1536u);
  EXPECT_EQ(ParseByteSize("4096"), 4096u);
  EXPECT_EQ(ParseByteSize("0"), 0u);
  for (const char* bad : {"", "G", "16X", "-1G", "1..5G", "99999999999T"})
    EXPECT_FALSE(ParseByteSize(bad)) << bad;
  EXPECT_EQ(ByteSizeText(512), "512 bytes");
  EXPECT_EQ(ByteSizeText(std::uint64_t(64) << 20), "64 MiB");
  EXPECT_EQ(ByteSizeText((std::uint64_t(33) << 29)), "16.5 GiB");
}

TEST(MemoryBudget, TheLargestFrameIsRefusedBeforeAllocation) {
  scene::Camera cam;
  cam.width = cam.height = render::kMaxImageSide;  // within the side and sample limits
  render::RenderSettings rs;
  rs.spp = 4;
  EXPECT_GE(render::EstimateFrameBytes(rs, cam), std::uint64_t(16) << 30);
  Status st = render::CheckMemoryBudget(rs, cam, render::kDefaultMemoryBudget);
  ASSERT_FALSE(st);
  EXPECT_TRUE(Contains(st.error().message, "32768x32768 pixels x 4 channels"));
  EXPECT_TRUE(Contains(st.error().message, "over the memory budget of 8 GiB"));
  EXPECT_TRUE(render::CheckMemoryBudget(rs, cam, std::uint64_t(32) << 30));
  EXPECT_TRUE(render::CheckMemoryBudget(rs, cam, 0));  // no budget
  // A region is what is allocated; AOVs add channels.
  rs.region = render::Region{0, 0, 64, 64};
  EXPECT_LT(render::EstimateFrameBytes(rs, cam), std::uint64_t(64) << 20);
  rs.region.reset();
  cam.width = cam.height = 1000;
  const std::uint64_t rgba = render::EstimateFrameBytes(rs, cam);
  rs.aov_normal = true;
  EXPECT_EQ(render::EstimateFrameBytes(rs, cam) - rgba, 1000u * 1000u * 3u * 4u);
}

// A small valid scene with `rest` (JSON members) after its camera.
std::string Scene(const std::string& rest) {
  return R"({"camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "width": 32, "height": 24})" +
         rest + "}";
}
std::string WithObject(const std::string& mesh, const std::string& material) {
  return Scene(R"(, "objects": [{"mesh": )" + mesh + R"(, "material": )" + material + "}]");
}

// Loads each case's scene (written into `dir`): an error naming the file and a place
// (file:line:column) and holding `expect`.
void ExpectSceneErrors(const TempDir& dir, const std::vector<test::SceneErrorCase>& cases) {
  int k = 0;
  for (const test::SceneErrorCase& c : cases) {
    std::string name = "s";  // (appended: GCC 12 warns falsely on "s" + std::string)
    name += std::to_string(k++);
    const fs::path path = dir / (name + ".json");
    WriteFile(path, c.text);
    Expected<scenefile::SceneFile> s = scenefile::LoadScene(path);
    ASSERT_FALSE(s) << c.text.substr(0, 300);
    EXPECT_TRUE(Contains(s.error().message, path.string() + ":")) << s.error().message;
    EXPECT_TRUE(Contains(s.error().message, c.expect))
        << "want: " << c.expect << "\ngot: " << s.error().message.substr(0, 300);
  }
}

TEST(SceneInput, JsonIsBoundedKeysUniqueAndPathsWithoutNul) {
  {
    TempDir dir;
    ExpectSceneErrors(dir, {
        {Scene(R"(, "comment": )" + Nested(100000)),
         ": comment[0][0][0][0][0][0][0]...: nested deeper than 256 arrays and objects"},
        {R"({"camera": {"width": 32, "height": 24, "width": 16}})",
         ":1:40: camera.width: duplicate key \"width\" (first at 1:13)"},
        {WithObject(R"({"sphere": {}})", R"({"mirror": {}, "mirror": {"tint": [1, 0, 0]}})"),
         "objects[0].material.mirror: duplicate key \"mirror\""},
        {Scene(R"(, "ambient": [1, 1, 1e400])"), "ambient[2]: non-finite number"},
    });
  }
  {  // a NUL in any file name
    TempDir dir;
    fs::copy_file(kData / "envmaps" / "night.exr", dir / "env.exr");
    fs::copy_file(kData / "meshes" / "icosphere.obj", dir / "ball.obj");
    fs::copy_file(kData / "textures" / "checker.png", dir / "checker.png");
    const std::string nul = "a file name must not hold a NUL character (\\u0000)";
    ExpectSceneErrors(dir, {
        {Scene(R"(, "environment": {"image": "env.exr\u0000x"})"), "environment.image: " + nul},
        {WithObject(R"({"file": "ball.obj\u0000.ply"})", R"({"mirror": {}})"),
         "objects[0].mesh.file: " + nul},
        {WithObject(R"({"file": {"path": "ball.obj\u0000"}})", R"({"mirror": {}})"),
         "objects[0].mesh.file.path: " + nul},
        {WithObject(R"({"sphere": {}})", R"({"diffuse": {"texture": "checker.png\u0000"}})"),
         "objects[0].material.diffuse.texture: " + nul},
        {Scene(R"(, "render": {"output": "out.exr\u0000.png"})"), "render.output: " + nul},
        {Scene(R"(, "render": {"preview": "p.png\u0000"})"), "render.preview: " + nul},
    });
  }
}

TEST(SceneInput, InputsThatAreNotFilesAreNamed) {
  {
    TempDir dir;
    fs::create_directory(dir / "folder.png");
    fs::create_symlink(dir / "loop2.obj", dir / "loop.obj");
    fs::create_symlink(dir / "loop.obj", dir / "loop2.obj");
    ASSERT_EQ(::mkfifo((dir / "fifo.exr").c_str(), 0600), 0);
    const std::string loop = "': a symlink loop (too many levels of symbolic links)";
    ExpectSceneErrors(dir, {
        {Scene(R"(, "environment": {"image": "/dev/zero"})"),
         "environment.image: environment image '/dev/zero' is a device, not a file"},
        {Scene(R"(, "environment": {"image": "fifo.exr"})"),
         "environment.image: environment image '" + (dir / "fifo.exr").string() + "' is a FIFO"},
        {Scene(R"(, "environment": {"image": "loop.obj"})"),
         "environment.image: environment image '" + (dir / "loop.obj").string() + loop},
        {WithObject(R"({"file": "loop.obj"})", R"({"mirror": {}})"),
         ":1:116: objects[0].mesh.file: mesh file '" + (dir / "loop.obj").string() + loop},
        {WithObject(R"({"file": "/dev/zero"})", R"({"mirror": {}})"),
         "objects[0].mesh.file: mesh file '/dev/zero' is a device, not a file"},
        {WithObject(R"({"file": {}})", R"({"mirror": {}})"),
         "objects[0].mesh.file: missing \"path\""},
        {WithObject(R"({"box": {}})", R"({"diffuse": {"texture": "/dev/zero"}})"),
         "objects[0].material.diffuse.texture: texture image '/dev/zero' is a device, not a file"},
        {WithObject(R"({"box": {}})", R"({"diffuse": {"texture": "folder.png"}})"),
         "texture image '" + (dir / "folder.png").string() + "' is a folder, not a file"},
        {WithObject(R"({"box": {}})", R"({"diffuse": {"texture": {"image": "loop.obj"}}})"),
         "objects[0].material.diffuse.texture.image: texture image '" +
             (dir / "loop.obj").string() + loop},
    });
  }
  {  // the scene file itself
    TempDir dir;
    auto error = [](const fs::path& p) {
      Expected<scenefile::SceneFile> s = scenefile::LoadScene(p);
      return s ? std::string() : s.error().message;
    };
    EXPECT_EQ(error("/dev/zero"), "scene file '/dev/zero' is a device, not a file");
    ASSERT_EQ(::mkfifo((dir / "scene.json").c_str(), 0600), 0);
    EXPECT_TRUE(Contains(error(dir / "scene.json"), "is a FIFO (named pipe), not a file"));
    // A sparse file one byte over the cap: refused from its size.
    WriteFile(dir / "big.json", "{}");
    fs::resize_file(dir / "big.json", kMaxJsonFileBytes + 1);
    EXPECT_TRUE(
        Contains(error(dir / "big.json"), "big.json' is 64.0 MiB, over the limit of 64 MiB"));
  }
}

// A scene with a glass ball and a diffuse floor, then `compare` (a JSON value) on line 4.
std::string CompareScene(const std::string& compare) {
  return Scene(R"(, "objects": [
  {"name": "ball", "mesh": {"sphere": {}}, "material": {"glass": {}}},
  {"name": "floor", "mesh": {"box": {}}, "material": {"diffuse": {}}}],
"compare": )" + compare);
}
std::string Part(const std::string& name, const std::string& rest = "") {
  return R"({"name": ")" + name + R"(", "box": {"min": [0, 0, 0], "max": [1, 1, 1]})" + rest +
         "}";
}

TEST(SceneInput, CompareParts) {
  TempDir dir;
  {  // parts in file order, the objects resolved to indices
    WriteFile(dir / "ok.json",
              CompareScene(R"({"parts": [{"name": "a-1", "box": {"min": [-1, -2, -3],
                                          "max": [1, 2, 3]}, "objects": ["ball"]}, )" +
                           Part("B_2") + "]}"));
    Expected<scenefile::SceneFile> s = scenefile::LoadScene(dir / "ok.json");
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_EQ(s->compare.parts.size(), 2u);
    const scenefile::ComparePart& a = s->compare.parts[0];
    EXPECT_EQ(a.name, "a-1");
    EXPECT_EQ(a.min, glm::dvec3(-1, -2, -3));
    EXPECT_EQ(a.max, glm::dvec3(1, 2, 3));
    EXPECT_EQ(a.objects, std::vector<std::size_t>{0});
    EXPECT_EQ(s->compare.parts[1].name, "B_2");
    EXPECT_TRUE(s->compare.parts[1].objects.empty());
    // No block, or no parts: none.
    WriteFile(dir / "none.json", CompareScene("{}"));
    s = scenefile::LoadScene(dir / "none.json");
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_TRUE(s->compare.parts.empty());
  }
  ExpectSceneErrors(
      dir,
      {
          {CompareScene(R"({"masks": []})"),
           ":4:22: compare.masks: unknown field \"masks\" (expected one of: parts)"},
          {CompareScene(R"({"parts": {}})"), ":4:22: compare.parts: expected an array of parts"},
          {CompareScene("{\"parts\": [" + Part("a", R"(, "colour": 1)") + "]}"),
           ":4:92: compare.parts[0].colour: unknown field \"colour\" (expected one of: name, "
           "box, objects)"},
          {CompareScene(R"({"parts": [{"name": "a"}]})"),
           ":4:23: compare.parts[0]: missing \"box\""},
          {CompareScene("{\"parts\": [" + Part("") + "]}"),
           ":4:32: compare.parts[0].name: a part's name must not be empty"},
          {CompareScene("{\"parts\": [" + Part("a b") + "]}"),
           "compare.parts[0].name: a part's name holds letters, digits, '_' and '-' only, got "
           "\"a b\""},
          {CompareScene("{\"parts\": [" + Part("a") + ", " + Part("a") + "]}"),
           ":4:92: compare.parts[1].name: duplicate part name \"a\""},
          {CompareScene(
               R"({"parts": [{"name": "a", "box": {"min": [0, 2, 0], "max": [1, 1, 1]}}]})"),
           ":4:74: compare.parts[0].box.max[1]: min.y 2 exceeds max.y 1"},
          {CompareScene(R"({"parts": [{"name": "a", "box": {"min": [0, 0], "max": [1, 1, 1]}}]})"),
           "compare.parts[0].box.min: expected an array of 3 numbers"},
          {CompareScene("{\"parts\": [" + Part("a", R"(, "objects": ["cup"])") + "]}"),
           ":4:94: compare.parts[0].objects[0]: unknown object \"cup\""},
          {CompareScene("{\"parts\": [" + Part("a", R"(, "objects": ["floor"])") + "]}"),
           "compare.parts[0].objects[0]: object \"floor\" is not glass"},
          {CompareScene("{\"parts\": [" + Part("a", R"(, "objects": [])") + "]}"),
           "compare.parts[0].objects: expected an array of object names"},
      });
}

}  // namespace
}  // namespace lensmap
