// Tests of reading scene files as input: bounded JSON, unique keys, paths, inputs that are not
// files, compare parts; every error located (file:line:column).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/json_read.h"
#include "scenefile/scene_file.h"

#include "test_paths.h"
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

std::string Nested(int depth) {
  return std::string(depth, '[') + std::string(depth, ']');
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
    ExpectSceneErrors(
        dir,
        {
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
    ExpectSceneErrors(
        dir,
        {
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
    ExpectSceneErrors(
        dir,
        {
            {Scene(R"(, "environment": {"image": "/dev/zero"})"),
             "environment.image: environment image '/dev/zero' is a device, not a file"},
            {Scene(R"(, "environment": {"image": "fifo.exr"})"),
             "environment.image: environment image '" + (dir / "fifo.exr").string() +
                 "' is a FIFO"},
            {Scene(R"(, "environment": {"image": "loop.obj"})"),
             "environment.image: environment image '" + (dir / "loop.obj").string() + loop},
            {WithObject(R"({"file": "loop.obj"})", R"({"mirror": {}})"),
             ":1:116: objects[0].mesh.file: mesh file '" + (dir / "loop.obj").string() + loop},
            {WithObject(R"({"file": "/dev/zero"})", R"({"mirror": {}})"),
             "objects[0].mesh.file: mesh file '/dev/zero' is a device, not a file"},
            {WithObject(R"({"file": {}})", R"({"mirror": {}})"),
             "objects[0].mesh.file: missing \"path\""},
            {WithObject(R"({"box": {}})", R"({"diffuse": {"texture": "/dev/zero"}})"),
             "objects[0].material.diffuse.texture: texture image '/dev/zero' is a device, not a "
             "file"},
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
  return R"({"name": ")" + name + R"(", "box": {"min": [0, 0, 0], "max": [1, 1, 1]})" + rest + "}";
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
