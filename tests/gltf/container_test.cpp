// Tests of the glTF container (lib/gltf/container.cpp): a GLB's chunks, data URIs, relative URIs
// and the buffers they give, each bad one refused at its place; and of tinygltf's model built
// from the checked JSON tree (lib/gltf/gltf.cpp): what tinygltf's parsers refuse after lensmap's
// checks is still refused, in tinygltf's words.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "gltf/gltf.h"
#include "gltf_test_util.h"
#include "test_util.h"

namespace lensmap::gltf {
namespace {

using nlohmann::json;
using test::GltfDoc;
using test::TempDir;

// One triangle, its buffer 84 bytes (positions, normals, indices).
GltfDoc Triangle() {
  GltfDoc doc;
  mesh::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals.assign(3, glm::dvec3(0, 0, 1));
  m.faces = {{0, 1, 2}};
  doc.SetScene({doc.AddNode({{"mesh", doc.AddMesh(m)}})});
  return doc;
}

std::string ReadError(const std::filesystem::path& p) {
  auto a = ReadAsset(p);
  return a ? std::string("(no error)") : a.error().message;
}

// The document with buffer 0 as given.
json WithBuffer(const GltfDoc& d, json buffer) {
  json out = d.j;
  out["buffers"] = {std::move(buffer)};
  return out;
}

// A GLB of the given chunks (type, bytes), its header's length `length` (0: the real one).
std::string Glb(const std::vector<std::pair<std::uint32_t, std::string>>& chunks,
                std::uint32_t version = 2, std::uint32_t length = 0) {
  std::string body;
  auto u32 = [](std::string& s, std::uint32_t v) {
    s.append(reinterpret_cast<const char*>(&v), 4);
  };
  for (const auto& [type, bytes] : chunks) {
    u32(body, std::uint32_t(bytes.size()));
    u32(body, type);
    body += bytes;
  }
  std::string glb;
  u32(glb, 0x46546C67);
  u32(glb, version);
  u32(glb, length ? length : std::uint32_t(12 + body.size()));
  return glb + body;
}

constexpr std::uint32_t kJson = 0x4E4F534A;
constexpr std::uint32_t kBin = 0x004E4942;

// The JSON text padded to 4 bytes, as a GLB's JSON chunk.
std::string JsonChunk(const json& j) {
  std::string s = j.dump();
  while (s.size() % 4) s.push_back(' ');
  return s;
}

TEST(GltfContainer, GlbChunksAreChecked) {
  TempDir dir;
  const GltfDoc d = Triangle();
  const std::string json_chunk = JsonChunk(WithBuffer(d, {{"byteLength", d.bin.size()}}));
  const auto glb = dir / "a.glb";
  auto error = [&](const std::string& bytes) {
    test::WriteFile(glb, bytes);
    return ReadError(glb);
  };
  const std::string at = glb.string() + ": ";

  // The well-formed one reads, an unknown chunk after BIN skipped.
  EXPECT_EQ(error(Glb({{kJson, json_chunk}, {kBin, d.bin}, {0x12345678, "abcd"}})), "(no error)");
  EXPECT_EQ(error(Glb({{kJson, json_chunk}, {kBin, d.bin}}, 1)),
            at + "byte 4: GLB version 1 (expected 2)");
  EXPECT_EQ(error(Glb({{kBin, d.bin}, {kJson, json_chunk}})),
            at + "byte 12: the first GLB chunk is not JSON");
  EXPECT_EQ(error(Glb({})), at + "byte 12: truncated GLB: no JSON chunk");
  EXPECT_EQ(error(Glb({{kJson, json_chunk}}, 2, 1000)),
            at + "byte 8: truncated GLB: the header says 1000 bytes, the file holds " +
                std::to_string(12 + 8 + json_chunk.size()));
  {  // a chunk's size past the header's length
    std::string g = Glb({{kJson, json_chunk}, {kBin, d.bin}});
    const std::uint32_t big = 4096;
    std::memcpy(&g[12 + 8 + json_chunk.size()], &big, 4);
    EXPECT_EQ(error(g), at + "byte " + std::to_string(12 + 8 + json_chunk.size()) +
                            ": truncated GLB: chunk 1 (BIN) holds 4096 bytes, past the end at "
                            "byte " +
                            std::to_string(g.size()));
  }
  // Buffer 0 without a uri is the BIN chunk: there must be one, as long as the buffer.
  EXPECT_EQ(error(Glb({{kJson, json_chunk}})),
            at + "buffers[0]: the GLB has no BIN chunk for buffer 0");
  EXPECT_EQ(error(Glb({{kJson, JsonChunk(WithBuffer(d, {{"byteLength", 200}}))}, {kBin, d.bin}})),
            at + "buffers[0].byteLength: byteLength 200 exceeds the GLB's BIN chunk of 84 bytes");
  // The JSON chunk is parsed as the JSON of a .gltf is, named as the chunk.
  const std::string e = error(Glb({{kJson, "{\"asset\" "}, {kBin, d.bin}}));
  EXPECT_EQ(e.rfind(glb.string() + " (JSON chunk):1:", 0), 0u) << e;
}

TEST(GltfContainer, BuffersNeedAUriOutsideAGlb) {
  TempDir dir;
  const GltfDoc d = Triangle();
  test::WriteFile(dir / "a.gltf", WithBuffer(d, {{"byteLength", d.bin.size()}}).dump());
  const std::string e = ReadError(dir / "a.gltf");
  EXPECT_EQ(e.rfind((dir / "a.gltf").string() + ":1:", 0), 0u) << e;
  EXPECT_NE(e.find(": buffers[0]: missing \"uri\" (only a GLB's first buffer, its BIN chunk, "
                   "has none)"),
            std::string::npos)
      << e;
}

TEST(GltfContainer, DataUrisAreDecodedOrRefused) {
  TempDir dir;
  GltfDoc d = Triangle();
  d.bin += "\xfb\xff\xbf";  // (base64 "+/+/": the alphabets differ)
  const std::string base64 = GltfDoc::Base64(d.bin);
  ASSERT_NE(base64.find("+/+/"), std::string::npos);
  auto read = [&](const std::string& uri, std::size_t length) {
    test::WriteFile(dir / "a.gltf", WithBuffer(d, {{"byteLength", length}, {"uri", uri}}).dump());
    return ReadAsset(dir / "a.gltf");
  };
  const std::string head = "data:application/octet-stream;base64,";
  auto standard = read(head + base64, d.bin.size());
  ASSERT_TRUE(standard) << standard.error().message;
  // base64url ('-' and '_' for '+' and '/') gives the same bytes.
  std::string url = base64;
  for (char& c : url) c = c == '+' ? '-' : c == '/' ? '_' : c;
  auto safe = read(head + url, d.bin.size());
  ASSERT_TRUE(safe) << safe.error().message;
  EXPECT_EQ(std::get<builder::MeshData>(safe->objects.at(0).source.mesh).mesh->positions,
            std::get<builder::MeshData>(standard->objects.at(0).source.mesh).mesh->positions);

  auto error = [&](const std::string& uri, std::size_t length) {
    auto a = read(uri, length);
    return a ? std::string("(no error)") : a.error().message;
  };
  const std::string at = (dir / "a.gltf").string() + ":1:";
  EXPECT_NE(error(head + base64, d.bin.size() + 3)
                .find("buffers[0].uri: the data URI holds 87 bytes, byteLength says 90"),
            std::string::npos);
  EXPECT_NE(error("data:application/octet-stream;base64", 3)
                .find("buffers[0].uri: bad data URI: no ',' before the data"),
            std::string::npos);
  EXPECT_NE(error("data:application/octet-stream,abc", 3)
                .find("buffers[0].uri: bad data URI: only base64 data URIs are read"),
            std::string::npos);
  EXPECT_NE(error(head + "QUJD=", 3)
                .find("bad data URI: the base64 data is 5 characters, not a multiple of 4"),
            std::string::npos);
  EXPECT_NE(error(head + "QUJDR", 3).find("bad data URI: the base64 data ends in a lone character"),
            std::string::npos);
  EXPECT_NE(error(head + "QU.D", 3)
                .find("bad data URI: character 2 of the base64 data is not base64 ('.')"),
            std::string::npos);
  EXPECT_EQ(error(head + "QUJD", 3).rfind(at, 0), 0u);  // located in the text
}

TEST(GltfContainer, RelativeUrisArePercentDecodedFilesBesideTheGltf) {
  TempDir dir;
  const GltfDoc d = Triangle();
  test::WriteFile(dir / "tri angle.bin", d.bin);
  auto error = [&](const std::string& uri) {
    test::WriteFile(dir / "a.gltf",
                    WithBuffer(d, {{"byteLength", d.bin.size()}, {"uri", uri}}).dump());
    return ReadError(dir / "a.gltf");
  };
  EXPECT_EQ(error("tri%20angle.bin"), "(no error)");
  EXPECT_NE(error("tri%2").find("buffers[0].uri: bad URI: '%' not followed by two hex digits"),
            std::string::npos);
  EXPECT_NE(error("tri%00.bin").find("buffers[0].uri: bad URI: it holds a NUL character"),
            std::string::npos);
  EXPECT_NE(error("https://example.com/a.bin")
                .find("buffers[0].uri: only files beside the glTF are read, not "
                      "https://example.com/a.bin"),
            std::string::npos);
}

// What tinygltf's parsers refuse of the tree after lensmap's own checks: unlocated, in
// tinygltf's words (';' for its line breaks), one error text across the parsers.
TEST(GltfModel, TinygltfRefusesWhatItRefused) {
  TempDir dir;
  struct Case {
    const char* name;
    void (*edit)(json& j);
    std::string expect;  // after "FILE: "
  };
  const std::vector<Case> cases = {
      {"sparse accessor without indices",
       [](json& j) {
         j["accessors"][0]["sparse"] = {{"count", 1}, {"values", {{"bufferView", 0}}}};
       },
       "the sparse object of this accessor doesn't have indices"},
      {"unused material's emissiveFactor of 2",
       [](json& j) {
         j["materials"] = {{{"emissiveFactor", {1, 1}}}};
       },
       "Array length of `emissiveFactor` parameter in material must be 3, but got 2"},
      {"image with a uri and a null bufferView",
       [](json& j) {
         j["images"] = {{{"uri", "a.png"}, {"bufferView", nullptr}}};
       },
       "Only one of `bufferView` or `uri` should be defined, but both are defined for image[0] "
       "name = \"\""},
      {"skin without joints", [](json& j) { j["skins"] = {json::object()}; },
       "not a valid glTF asset"},
      {"light without a type",
       [](json& j) {
         j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"color", {1, 1, 1}}}};
       },
       "'type' property is missing."},
      {"a channel without a node, then a skin without joints",
       [](json& j) {
         j["animations"] = {{{"samplers", {{{"input", 0}, {"output", 0}}}},
                             {"channels", {{{"sampler", 0}, {"target", {{"path", "scale"}}}}}}}};
         j["skins"] = {json::object()};
       },
       "'node' property is missing.;`node` field is missing in animation.channels.target"},
  };
  int k = 0;
  for (const Case& c : cases) {
    GltfDoc d = Triangle();
    c.edit(d.j);
    std::filesystem::path file = dir / std::to_string(k++);
    file += ".gltf";
    d.WriteGltf(file, "m.bin");
    EXPECT_EQ(ReadError(file), file.string() + ": " + c.expect) << c.name;
  }
}

}  // namespace
}  // namespace lensmap::gltf
