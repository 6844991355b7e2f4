// Tests of glTF 2.0 input (lib/gltf, scenefile::LoadAnyScene): the material mapping, node
// transforms and cameras against hand-computed matrices, Draco and meshopt against the
// uncompressed mesh, .gltf against .glb bit for bit, a glTF scene against the equivalent lensmap
// scene file, the `gltf` block of a scene file, and every bad input located.
#include <gtest/gtest.h>

#include <meshoptimizer.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "builder/builder.h"
#include "gltf/gltf.h"
#include "gltf_draco_util.h"
#include "gltf_test_util.h"
#include "io/image.h"
#include "mesh/mesh_io.h"
#include "mesh/normals.h"
#include "mesh/primitives.h"
#include "render/renderer.h"
#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap::gltf {
namespace {

using nlohmann::json;
using test::GltfDoc;
using test::TempDir;

const std::string kEnv = std::string(LENSMAP_SOURCE_DIR) + "/data/envmaps/courtyard_512.exr";
const std::string kChecker = std::string(LENSMAP_SOURCE_DIR) + "/data/textures/checker.png";

// x rounded to a float. (Through a volatile: GCC 12.2's SLP vectorizer drops the round trip
// double(float(x)) in a loop over vectors of glm::dvec3, at -O2 and -O3.)
double ToFloat(double x) {
  volatile float f = float(x);
  return f;
}

// A lensmap mesh with positions and normals rounded to floats (what glTF stores).
mesh::TriangleMesh AsFloats(mesh::TriangleMesh m) {
  for (auto& p : m.positions) p = {ToFloat(p.x), ToFloat(p.y), ToFloat(p.z)};
  for (auto& n : m.normals) {
    n = glm::dvec3(glm::normalize(glm::vec3(n)));
    n = {ToFloat(n.x), ToFloat(n.y), ToFloat(n.z)};
  }
  return m;
}

const mesh::TriangleMesh& MeshOf(const Object& o) {
  return *std::get<builder::MeshData>(o.source.mesh).mesh;
}

// Every triangle as its three corner positions, sorted: the same mesh whatever the order of
// vertices and faces (and rotation of each face's corners) a codec chose.
std::vector<std::array<double, 9>> Triangles(const mesh::TriangleMesh& m) {
  std::vector<std::array<double, 9>> out;
  for (const auto& f : m.faces) {
    std::array<glm::dvec3, 3> c = {m.positions[f[0]], m.positions[f[1]], m.positions[f[2]]};
    auto less = [](const glm::dvec3& a, const glm::dvec3& b) {
      return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
    };
    const int first = int(std::min_element(c.begin(), c.end(), less) - c.begin());
    std::rotate(c.begin(), c.begin() + first, c.end());  // keeps the winding
    out.push_back({c[0].x, c[0].y, c[0].z, c[1].x, c[1].y, c[1].z, c[2].x, c[2].y, c[2].z});
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string ReadError(const std::filesystem::path& p) {
  auto a = ReadAsset(p);
  return a ? std::string("(no error)") : a.error().message;
}

// ---- Materials --------------------------------------------------------------------------------

TEST(GltfRead, MaterialsMapAsTheReadmeTableSays) {
  TempDir dir;
  GltfDoc doc;
  const mesh::TriangleMesh box = AsFloats(*mesh::Box({1, 1, 1}));
  std::vector<json> materials = {
      // 0: glass with a volume
      {{"extensions",
        {{"KHR_materials_transmission", {{"transmissionFactor", 1}}},
         {"KHR_materials_ior", {{"ior", 1.7}}},
         {"KHR_materials_dispersion", {{"dispersion", 0.4}}},
         {"KHR_materials_volume",
          {{"thicknessFactor", 1},
           {"attenuationColor", {0.5, 0.8, 1}},
           {"attenuationDistance", 2}}}}},
       {"pbrMetallicRoughness", {{"roughnessFactor", 0}}}},
      // 1: thin-walled glass
      {{"extensions", {{"KHR_materials_transmission", {{"transmissionFactor", 1}}}}},
       {"pbrMetallicRoughness", {{"roughnessFactor", 0}}}},
      // 2: mirror
      {{"pbrMetallicRoughness",
        {{"baseColorFactor", {0.9, 0.8, 0.7, 1}}, {"metallicFactor", 1}, {"roughnessFactor", 0}}}},
      // 3: diffuse with a texture, transformed
      {{"pbrMetallicRoughness",
        {{"baseColorFactor", {0.2, 0.4, 0.6, 1}},
         {"metallicFactor", 0},
         {"baseColorTexture",
          {{"index", 0},
           {"extensions",
            {{"KHR_texture_transform", {{"scale", {2, 4}}, {"offset", {0.25, 0.5}}}}}}}}}}},
      // 4: emissive with a strength
      {{"emissiveFactor", {1, 0.5, 0.25}},
       {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4}}}}}},
      // 5: a rough metal: diffuse, with a warning
      {{"pbrMetallicRoughness", {{"metallicFactor", 1}, {"roughnessFactor", 0.5}}}},
      // 6: clearcoat: not rendered, a warning
      {{"pbrMetallicRoughness", {{"metallicFactor", 0}}},
       {"extensions", {{"KHR_materials_clearcoat", {{"clearcoatFactor", 1}}}}}},
  };
  std::vector<int> roots;
  for (std::size_t i = 0; i < materials.size(); ++i) {
    const int m = doc.AddMesh(box, doc.AddMaterial(materials[i]));
    roots.push_back(doc.AddNode({{"mesh", m}, {"name", "m" + std::to_string(i)}}));
  }
  const std::string png = test::ReadFile(kChecker);
  const int view = doc.AddView(png.data(), png.size());
  doc.j["images"] = {{{"bufferView", view}, {"mimeType", "image/png"}}};
  doc.j["samplers"] = {{{"wrapS", 33071}, {"wrapT", 33648}}};
  doc.j["textures"] = {{{"source", 0}, {"sampler", 0}}};
  doc.j["extensionsUsed"] = {"KHR_materials_transmission", "KHR_materials_clearcoat"};
  doc.SetScene(roots);
  doc.WriteGlb(dir / "m.glb");
  auto a = ReadAsset(dir / "m.glb");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->objects.size(), materials.size());
  auto material = [&](int i) -> const scene::Material& { return a->objects[i].source.material; };

  const auto& g = std::get<scene::Glass>(material(0));
  EXPECT_FLOAT_EQ(g.ior, 1.7f);
  EXPECT_FLOAT_EQ(g.abbe, 50.0f);  // 20 / dispersion
  EXPECT_EQ(g.attenuation_color, glm::vec3(0.5f, 0.8f, 1.0f));
  EXPECT_FLOAT_EQ(g.attenuation_distance, 2.0f);
  EXPECT_EQ(g.lens, scene::LensSource::local);
  EXPECT_FALSE(g.model.has_value());

  const auto& thin = std::get<scene::Glass>(material(1));
  EXPECT_FLOAT_EQ(thin.ior, 1.5f);
  EXPECT_EQ(thin.model, scene::RenderModel::none);
  EXPECT_FLOAT_EQ(thin.attenuation_distance, 0.0f);

  EXPECT_EQ(std::get<scene::Mirror>(material(2)).tint, glm::vec3(0.9f, 0.8f, 0.7f));

  const auto& d = std::get<scene::Diffuse>(material(3));
  EXPECT_EQ(d.color, glm::vec3(0.2f, 0.4f, 0.6f));
  ASSERT_TRUE(d.texture);
  EXPECT_EQ(d.texture.texture->width(), io::ProbeImage(kChecker)->width);
  EXPECT_EQ(d.texture.sampler.wrap_u, scene::TextureWrap::clamp);
  EXPECT_EQ(d.texture.sampler.wrap_v, scene::TextureWrap::mirror);
  // uv' = uv * s + o in glTF's v-down space is v' = v * 4 + (1 - 4 - 0.5) in lensmap's.
  EXPECT_EQ(d.texture.sampler.scale, glm::dvec2(2, 4));
  EXPECT_EQ(d.texture.sampler.offset, glm::dvec2(0.25, -3.5));

  const auto& e = std::get<scene::Emissive>(material(4));
  EXPECT_EQ(e.color, glm::vec3(1.0f, 0.5f, 0.25f));
  EXPECT_FLOAT_EQ(e.strength, 4.0f);

  EXPECT_EQ(std::get<scene::Diffuse>(material(5)).color, glm::vec3(1.0f));
  EXPECT_TRUE(std::holds_alternative<scene::Diffuse>(material(6)));

  auto warned = [&](const std::string& s) {
    for (const std::string& w : a->warnings)
      if (w.find(s) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(
      warned("materials[5].pbrMetallicRoughness.metallicFactor: metallic 1, roughness "
             "0.5: rendered as diffuse"));
  EXPECT_TRUE(warned("materials[6].extensions.KHR_materials_clearcoat: not rendered"));
  EXPECT_TRUE(warned("extensionsUsed[1]: extension \"KHR_materials_clearcoat\" is not supported"));
  EXPECT_FALSE(warned("extensionsUsed[0]"));
}

// ---- Node transforms and cameras --------------------------------------------------------------

TEST(GltfRead, NodeTransformsComposeAsHandComputed) {
  TempDir dir;
  GltfDoc doc;
  const int m = doc.AddMesh(AsFloats(*mesh::Box({1, 1, 1})));
  const double h = std::sqrt(0.5);
  // Child: scale x by 3, then translate (0, 1, 0), as a column-major matrix.
  const int child =
      doc.AddNode({{"mesh", m}, {"matrix", {3, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1}}});
  // Parent: T(1, 2, 3) R_z(90 degrees) S(2).
  const int parent = doc.AddNode({{"translation", {1, 2, 3}},
                                  {"rotation", {0, 0, h, h}},
                                  {"scale", {2, 2, 2}},
                                  {"children", {child}}});
  // A camera at (5, 0, 0) turned 90 degrees about +Y: it looks down -X.
  doc.j["cameras"] = {{{"type", "perspective"},
                       {"name", "side"},
                       {"perspective", {{"yfov", 0.5}, {"aspectRatio", 2.0}, {"znear", 0.05}}}}};
  const int cam = doc.AddNode(
      {{"camera", 0}, {"name", "cam"}, {"translation", {5, 0, 0}}, {"rotation", {0, h, 0, h}}});
  doc.SetScene({parent, cam});
  doc.WriteGltf(dir / "t.gltf", "t.bin");
  auto a = ReadAsset(dir / "t.gltf");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->objects.size(), 1u);
  // By hand: columns M0 * M1 e_i: (0, 6, 0), (-2, 0, 0), (0, 0, 2); origin M0 (0, 1, 0, 1) =
  // (1, 2, 3) + R (0, 2, 0) = (-1, 2, 3).
  const glm::dmat4 want(0, 6, 0, 0, -2, 0, 0, 0, 0, 0, 2, 0, -1, 2, 3, 1);
  const glm::dmat4& got = a->objects[0].source.transform;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(got[c][r], want[c][r], 1e-12) << c << "," << r;
  EXPECT_EQ(a->objects[0].source.name, "nodes[0]");

  auto camera = ChooseCamera(*a, "");
  ASSERT_TRUE(camera) << camera.error().message;
  EXPECT_NEAR(glm::length(camera->position - glm::dvec3(5, 0, 0)), 0, 1e-12);
  EXPECT_NEAR(glm::length(camera->look_at - glm::dvec3(4, 0, 0)), 0, 1e-12);
  EXPECT_NEAR(glm::length(camera->up - glm::dvec3(0, 1, 0)), 0, 1e-12);
  EXPECT_NEAR(camera->vfov_deg, 0.5 * 180 / M_PI, 1e-9);
  EXPECT_EQ(camera->width, 960);
  EXPECT_EQ(camera->height, 480);
  EXPECT_DOUBLE_EQ(camera->near, 0.05);
  for (const char* select : {"0", "cam", "side"}) EXPECT_TRUE(ChooseCamera(*a, select)) << select;
  auto missing = ChooseCamera(*a, "front");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("--camera front: no camera named front"),
            std::string::npos)
      << missing.error().message;

  // Without a camera: the framing camera, on +Z raised 20 degrees, the bounds in view.
  doc.SetScene({parent});
  doc.WriteGltf(dir / "f.gltf", "f.bin");
  auto b = ReadAsset(dir / "f.gltf");
  ASSERT_TRUE(b);
  auto framing = ChooseCamera(*b, "");
  ASSERT_TRUE(framing);
  const glm::dvec3 center = 0.5 * (b->min + b->max);
  EXPECT_NEAR(glm::length(framing->look_at - center), 0, 1e-12);
  const glm::dvec3 dir_to = glm::normalize(framing->position - center);
  EXPECT_NEAR(dir_to.x, 0, 1e-12);
  EXPECT_NEAR(dir_to.y, std::sin(glm::radians(20.0)), 1e-12);
}

TEST(GltfRead, MissingNormalsAreFlat) {
  TempDir dir;
  GltfDoc doc;
  const mesh::TriangleMesh sphere = AsFloats(*mesh::Sphere(1, 1));
  doc.SetScene({doc.AddNode({{"mesh", doc.AddMesh(sphere, -1, false)}})});
  doc.WriteGlb(dir / "s.glb");
  auto a = ReadAsset(dir / "s.glb");
  ASSERT_TRUE(a) << a.error().message;
  const mesh::TriangleMesh& m = MeshOf(a->objects[0]);
  ASSERT_EQ(m.faces.size(), sphere.faces.size());
  ASSERT_EQ(m.positions.size(), 3 * m.faces.size());
  for (const auto& f : m.faces) {
    const glm::dvec3 n = glm::normalize(
        glm::cross(m.positions[f[1]] - m.positions[f[0]], m.positions[f[2]] - m.positions[f[0]]));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(glm::length(m.normals[f[k]] - n), 0, 1e-12);
  }
  EXPECT_EQ(Triangles(m), Triangles(sphere));
  EXPECT_TRUE(a->warnings.empty());
  // On glass, a warning: its lenses come from single triangles.
  doc.j["materials"] = {{{"extensions",
                          {{"KHR_materials_transmission", {{"transmissionFactor", 1}}},
                           {"KHR_materials_volume", {{"thicknessFactor", 1}}}}},
                         {"pbrMetallicRoughness", {{"roughnessFactor", 0}}}}};
  doc.j["meshes"][0]["primitives"][0]["material"] = 0;
  doc.WriteGlb(dir / "g.glb");
  auto g = ReadAsset(dir / "g.glb");
  ASSERT_TRUE(g) << g.error().message;
  ASSERT_EQ(g->warnings.size(), 1u);
  EXPECT_NE(g->warnings[0].find("meshes[0].primitives[0].attributes: no NORMAL: flat normals"),
            std::string::npos)
      << g->warnings[0];
}

// Non-indexed triangles read as they come; points, lines and strips are skipped, one warning
// each.
TEST(GltfRead, NonIndexedTrianglesAndOtherModes) {
  TempDir dir;
  GltfDoc doc;
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                    {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  const std::vector<glm::vec3> n(6, glm::vec3(0, 0, 1));
  const int pa = doc.AddVec3(p), na = doc.AddVec3(n);
  json prims = json::array();
  for (int mode : {4, 1, 5, 4})
    prims.push_back({{"attributes", {{"POSITION", pa}, {"NORMAL", na}}}, {"mode", mode}});
  doc.j["meshes"] = {{{"primitives", prims}}};
  doc.SetScene({doc.AddNode({{"mesh", 0}, {"name", "n"}})});
  doc.WriteGlb(dir / "m.glb");
  auto a = ReadAsset(dir / "m.glb");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->objects.size(), 2u);
  EXPECT_EQ(a->objects[0].source.name, "n/0");
  EXPECT_EQ(a->objects[1].source.name, "n/3");
  const mesh::TriangleMesh& m = MeshOf(a->objects[0]);
  EXPECT_EQ(m.faces, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {3, 4, 5}}));
  ASSERT_EQ(a->warnings.size(), 2u);
  EXPECT_NE(a->warnings[0].find("meshes[0].primitives[1].mode: mode 1 (LINES) is not rendered: "
                                "the primitive is skipped"),
            std::string::npos)
      << a->warnings[0];
  EXPECT_NE(a->warnings[1].find("primitives[2].mode: mode 5 (TRIANGLE_STRIP)"), std::string::npos);
}

// ---- Compressed meshes ------------------------------------------------------------------------

// The sphere written plainly, with Draco, with meshopt and with quantized (KHR_mesh_quantization)
// positions: every variant decodes to the plain one.
TEST(GltfRead, CompressedMeshesDecodeToTheUncompressedMesh) {
  TempDir dir;
  const mesh::TriangleMesh sphere = AsFloats(*mesh::Sphere(1, 2));
  std::vector<glm::vec3> pos(sphere.positions.begin(), sphere.positions.end());
  std::vector<glm::vec3> nrm(sphere.normals.begin(), sphere.normals.end());
  std::vector<std::uint32_t> idx;
  for (const auto& f : sphere.faces) idx.insert(idx.end(), f.begin(), f.end());

  GltfDoc plain;
  plain.SetScene({plain.AddNode({{"mesh", plain.AddMesh(sphere)}})});
  plain.WriteGlb(dir / "plain.glb");
  auto a = ReadAsset(dir / "plain.glb");
  ASSERT_TRUE(a) << a.error().message;
  const mesh::TriangleMesh& want = MeshOf(a->objects[0]);
  EXPECT_EQ(want.positions, sphere.positions);
  EXPECT_EQ(want.faces, sphere.faces);

  {  // Draco: encoded with Draco's own encoder, sequential, positions not quantized.
    ASSERT_TRUE(test::WriteDracoGltf(sphere, dir.path(), "draco"));
    auto d = ReadAsset(dir / "draco.gltf");
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_TRUE(d->warnings.empty());
    EXPECT_EQ(Triangles(MeshOf(d->objects[0])), Triangles(want));
  }
  {  // meshopt: the vertex streams and the indices encoded with meshoptimizer, on a fallback
     // buffer.
    GltfDoc doc;
    std::string compressed;
    json views = json::array();
    auto stream = [&](const std::vector<unsigned char>& bytes, std::size_t count,
                      std::size_t stride, const char* mode, std::size_t fallback_offset) {
      while (compressed.size() % 4) compressed.push_back('\0');
      json ext = {{"buffer", 0},
                  {"byteOffset", compressed.size()},
                  {"byteLength", bytes.size()},
                  {"byteStride", stride},
                  {"count", count},
                  {"mode", mode}};
      compressed.append(bytes.begin(), bytes.end());
      json v = {{"buffer", 1},
                {"byteOffset", fallback_offset},
                {"byteLength", count * stride},
                {"extensions", {{"EXT_meshopt_compression", ext}}}};
      if (std::string(mode) == "ATTRIBUTES") v["byteStride"] = stride;
      views.push_back(v);
    };
    auto vertices = [&](const std::vector<glm::vec3>& v, std::size_t at) {
      std::vector<unsigned char> b(meshopt_encodeVertexBufferBound(v.size(), 12));
      b.resize(meshopt_encodeVertexBuffer(b.data(), b.size(), v.data(), v.size(), 12));
      stream(b, v.size(), 12, "ATTRIBUTES", at);
    };
    vertices(pos, 0);
    vertices(nrm, pos.size() * 12);
    std::vector<unsigned char> ib(meshopt_encodeIndexBufferBound(idx.size(), pos.size()));
    ib.resize(meshopt_encodeIndexBuffer(ib.data(), ib.size(), idx.data(), idx.size()));
    stream(ib, idx.size(), 4, "TRIANGLES", pos.size() * 24);
    doc.j["bufferViews"] = views;
    doc.j["accessors"] = {
        {{"bufferView", 0}, {"componentType", 5126}, {"count", pos.size()}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", pos.size()}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}}};
    doc.j["meshes"] = {
        {{"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}}}}}};
    doc.j["extensionsUsed"] = doc.j["extensionsRequired"] = {"EXT_meshopt_compression"};
    doc.SetScene({doc.AddNode({{"mesh", 0}})});
    // Buffer 0 holds the compressed streams; buffer 1 is the fallback, with no data.
    doc.j["buffers"] = {{{"byteLength", compressed.size()}, {"uri", "meshopt.bin"}},
                        {{"byteLength", pos.size() * 24 + idx.size() * 4},
                         {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}};
    test::WriteFile(dir / "meshopt.bin", compressed);
    test::WriteFile(dir / "meshopt.gltf", doc.j.dump());
    auto mo = ReadAsset(dir / "meshopt.gltf");
    ASSERT_TRUE(mo) << mo.error().message;
    EXPECT_EQ(MeshOf(mo->objects[0]).positions, want.positions);
    EXPECT_EQ(MeshOf(mo->objects[0]).normals, want.normals);
    // (The index codec may rotate a triangle's corners: the same triangles, the same winding.)
    EXPECT_EQ(Triangles(MeshOf(mo->objects[0])), Triangles(want));
  }
  {  // KHR_mesh_quantization: positions as normalized shorts, the node scaling them back.
    GltfDoc doc;
    std::vector<std::int16_t> q;
    for (const glm::vec3& p : pos)
      for (int c = 0; c < 3; ++c) q.push_back(std::int16_t(std::lround(p[c] * 32767)));
    std::vector<std::int16_t> padded;
    for (std::size_t i = 0; i < pos.size(); ++i) {
      padded.insert(padded.end(), {q[3 * i], q[3 * i + 1], q[3 * i + 2], 0});
    }
    const int pv = doc.AddView(padded.data(), padded.size() * 2, 8);
    const int pa = doc.AddAccessor(pv, 5122, pos.size(), "VEC3");
    doc.j["accessors"][pa]["normalized"] = true;
    const int ia = doc.AddIndices(idx);
    doc.j["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pa}}}, {"indices", ia}}}}}};
    doc.j["extensionsUsed"] = doc.j["extensionsRequired"] = {"KHR_mesh_quantization"};
    doc.SetScene({doc.AddNode({{"mesh", 0}})});
    doc.WriteGlb(dir / "quantized.glb");
    auto qa = ReadAsset(dir / "quantized.glb");
    ASSERT_TRUE(qa) << qa.error().message;
    const mesh::TriangleMesh& m = MeshOf(qa->objects[0]);
    ASSERT_EQ(m.faces.size(), want.faces.size());
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const std::size_t c = 3 * f + std::size_t(k);  // flat: three vertices a face
        EXPECT_NEAR(glm::length(m.positions[c] - want.positions[want.faces[f][k]]), 0, 1e-4);
      }
  }
}

// ---- Bad input --------------------------------------------------------------------------------

// A valid one-triangle asset to break.
GltfDoc Triangle() {
  GltfDoc doc;
  mesh::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.normals.assign(3, glm::dvec3(0, 0, 1));
  m.faces = {{0, 1, 2}};
  doc.SetScene({doc.AddNode({{"mesh", doc.AddMesh(m)}})});
  return doc;
}

TEST(GltfRead, BadInputIsLocated) {
  TempDir dir;
  {  // the valid one reads
    Triangle().WriteGltf(dir / "ok.gltf", "ok.bin");
    EXPECT_TRUE(ReadAsset(dir / "ok.gltf"));
  }
  struct Case {
    std::string name;
    std::function<void(GltfDoc&)> edit;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"cycle",
       [](GltfDoc& d) {
         d.j["nodes"].push_back({{"children", {0}}});
         d.j["nodes"][0]["children"] = {1};
       },
       "nodes[1].children[0]: node 0 is an ancestor of node 1: a cycle in the node graph"},
      {"self cycle", [](GltfDoc& d) { d.j["nodes"][0]["children"] = {0}; },
       "nodes[0].children[0]: node 0 is an ancestor of node 0"},
      {"accessor overrun", [](GltfDoc& d) { d.j["accessors"][0]["count"] = 100; },
       "meshes[0].primitives[0].attributes.POSITION: accessor 0 count 100 x stride 12 exceeds "
       "bufferView 0 length 36"},
      {"accessor offset overrun", [](GltfDoc& d) { d.j["accessors"][0]["byteOffset"] = 4; },
       "accessor 0 count 3 x stride 12 from byteOffset 4 exceeds bufferView 0 length 36"},
      {"accessor offset that would wrap a sum",
       [](GltfDoc& d) { d.j["accessors"][0]["byteOffset"] = (std::uint64_t(1) << 63) - 1; },
       "accessor 0 count 3 x stride 12 from byteOffset 92233720368547758"},
      {"view offset that would wrap a sum",
       [](GltfDoc& d) { d.j["bufferViews"][1]["byteOffset"] = (std::uint64_t(1) << 63) - 1; },
       "bufferViews[1]: byteOffset 9223372036854775807 + byteLength 36 exceeds buffer 0 length"},
      {"offset past 2^63",
       [](GltfDoc& d) { d.j["bufferViews"][1]["byteOffset"] = ~std::uint64_t(0); },
       "bufferViews[1].byteOffset: expected a whole number in [0, 2^63), got 18446744073709551615"},
      {"index out of range",
       [](GltfDoc& d) {
         const std::uint32_t bad = 7;
         std::memcpy(&d.bin[std::size_t(d.j["bufferViews"][2]["byteOffset"]) + 4], &bad, 4);
       },
       "meshes[0].primitives[0].indices: index 7 at element 1 of accessor 2 is out of range (the "
       "primitive has 3 vertices)"},
      {"bad stride", [](GltfDoc& d) { d.j["bufferViews"][0]["byteStride"] = 6; },
       "bufferViews[0].byteStride: byteStride 6 (expected a multiple of 4 in [4, 252])"},
      {"stride under the element", [](GltfDoc& d) { d.j["bufferViews"][0]["byteStride"] = 8; },
       "meshes[0].primitives[0].attributes.POSITION: accessor 0: bufferView 0 byteStride 8 is "
       "smaller than"},
      {"view past its buffer", [](GltfDoc& d) { d.j["bufferViews"][1]["byteLength"] = 4000; },
       "bufferViews[1]: byteOffset 36 + byteLength 4000 exceeds buffer 0 length"},
      {"unknown accessor", [](GltfDoc& d) { d.j["meshes"][0]["primitives"][0]["indices"] = 9; },
       "meshes[0].primitives[0].indices: accessor 9 does not exist (the file has 3)"},
      {"unknown node", [](GltfDoc& d) { d.j["scenes"][0]["nodes"] = {4}; },
       "scenes[0].nodes[0]: node 4 does not exist (the file has 1 nodes)"},
      {"unknown required extension",
       [](GltfDoc& d) { d.j["extensionsRequired"] = {"KHR_texture_basisu"}; },
       "extensionsRequired[0]: extension \"KHR_texture_basisu\" is required by the asset and not "
       "supported"},
      {"wrong type", [](GltfDoc& d) { d.j["accessors"][0]["type"] = "VEC2"; },
       "meshes[0].primitives[0].attributes.POSITION: accessor 0 is VEC2, expected VEC3"},
      {"not whole triangles", [](GltfDoc& d) { d.j["accessors"][2]["count"] = 2; },
       "meshes[0].primitives[0].indices: 2 indices do not make whole triangles"},
      {"camera without znear",
       [](GltfDoc& d) {
         d.j["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1}}}}};
       },
       "cameras[0].perspective: missing \"znear\""},
      {"accessor without a type", [](GltfDoc& d) { d.j["accessors"][1].erase("type"); },
       "accessors[1]: missing \"type\""},
      {"matrix and TRS",
       [](GltfDoc& d) {
         d.j["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
         d.j["nodes"][0]["scale"] = {1, 1, 1};
       },
       "nodes[0]: both \"matrix\" and translation/rotation/scale"},
  };
  int k = 0;
  for (const Case& c : cases) {
    GltfDoc d = Triangle();
    c.edit(d);
    const auto file = dir / ("bad" + std::to_string(k++) + ".gltf");
    d.WriteGltf(file, "bad.bin");
    const std::string e = ReadError(file);
    EXPECT_NE(e.find(file.string() + ":"), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ":\n  " << e;
  }

  // Buffers: a missing file, a bad data URI, a short file.
  GltfDoc d = Triangle();
  d.WriteGltf(dir / "missing.gltf", "missing.bin");
  std::filesystem::remove(dir / "missing.bin");
  EXPECT_NE(ReadError(dir / "missing.gltf").find("buffers[0].uri: buffer file not found"),
            std::string::npos)
      << ReadError(dir / "missing.gltf");
  d.WriteGltf(dir / "uri.gltf", "");
  std::string text = test::ReadFile(dir / "uri.gltf");
  text.replace(text.find("base64,") + 7, 2, "*!");
  test::WriteFile(dir / "uri.gltf", text);
  EXPECT_NE(ReadError(dir / "uri.gltf")
                .find("buffers[0].uri: bad data URI: character 0 of the "
                      "base64 data is not base64 ('*')"),
            std::string::npos)
      << ReadError(dir / "uri.gltf");
  d.WriteGltf(dir / "short.gltf", "short.bin");
  test::WriteFile(dir / "short.bin", d.bin.substr(0, 20));
  EXPECT_NE(ReadError(dir / "short.gltf").find("buffers[0].byteLength: byteLength 84, but"),
            std::string::npos)
      << ReadError(dir / "short.gltf");

  // GLB framing: truncated anywhere, a wrong magic, a BIN chunk shorter than the buffer.
  const std::string glb = d.Glb();
  for (std::size_t cut :
       {std::size_t(0), std::size_t(7), std::size_t(16), glb.size() / 2, glb.size() - 1}) {
    test::WriteFile(dir / "cut.glb", glb.substr(0, cut));
    const std::string e = ReadError(dir / "cut.glb");
    EXPECT_NE(e.find("truncated GLB"), std::string::npos) << cut << ": " << e;
    EXPECT_EQ(e.rfind((dir / "cut.glb").string() + ": byte ", 0), 0u) << e;
  }
  std::string magic = glb;
  magic[0] = 'x';
  test::WriteFile(dir / "magic.glb", magic);
  EXPECT_NE(ReadError(dir / "magic.glb").find("byte 0: not a GLB file"), std::string::npos);
}

// ---- Rendering --------------------------------------------------------------------------------

render::Frame RenderFile(scenefile::SceneFile& sc, int w = 64, int h = 48) {
  sc.scene.camera.width = w;
  sc.scene.camera.height = h;
  render::RenderSettings rs;
  rs.spp = 1;
  rs.threads = 2;
  EXPECT_TRUE(scenefile::PrepareScene(sc, {&rs.model, 1}));
  auto f = render::Render(sc.scene, rs);
  EXPECT_TRUE(f) << f.error().message;
  return f ? *f : render::Frame{};
}

// The scene both forms describe: a glass ball on a textured diffuse floor, the camera on +Z.
struct TwoForms {
  std::filesystem::path gltf, glb, json;
};
TwoForms WriteGlassOnFloor(const TempDir& dir) {
  // Both forms carry the same float normals (the OBJs' vn are their file normals, which shade
  // and which the curvature fit reads, as glTF's NORMAL are): computed, then rounded to floats.
  mesh::TriangleMesh ball = AsFloats(*mesh::Sphere(0.8, 2));
  mesh::TriangleMesh floor = AsFloats(*mesh::Box({4, 0.1, 4}));
  mesh::ComputeVertexNormals(ball);
  mesh::ComputeVertexNormals(floor);
  ball = AsFloats(ball);
  floor = AsFloats(floor);
  EXPECT_TRUE(mesh::WriteMesh(dir / "ball.obj", ball));
  EXPECT_TRUE(mesh::WriteMesh(dir / "floor.obj", floor));
  GltfDoc doc;
  const int glass = doc.AddMaterial({{"extensions",
                                      {{"KHR_materials_transmission", {{"transmissionFactor", 1}}},
                                       {"KHR_materials_volume", {{"thicknessFactor", 1}}}}},
                                     {"pbrMetallicRoughness", {{"roughnessFactor", 0}}}});
  const int diffuse = doc.AddMaterial({{"pbrMetallicRoughness",
                                        {{"baseColorFactor", {0.8, 0.8, 0.8, 1}},
                                         {"metallicFactor", 0},
                                         {"baseColorTexture", {{"index", 0}}}}}});
  const std::string png = test::ReadFile(kChecker);
  doc.j["images"] = {
      {{"bufferView", doc.AddView(png.data(), png.size())}, {"mimeType", "image/png"}}};
  doc.j["textures"] = {{{"source", 0}}};
  doc.j["cameras"] = {
      {{"type", "perspective"}, {"perspective", {{"yfov", glm::radians(40.0)}, {"znear", 0.01}}}}};
  doc.SetScene({doc.AddNode({{"name", "ball"}, {"mesh", doc.AddMesh(ball, glass)}}),
                doc.AddNode({{"name", "floor"},
                             {"mesh", doc.AddMesh(floor, diffuse)},
                             {"translation", {0, -0.85, 0}}}),
                doc.AddNode({{"camera", 0}, {"translation", {0, 0.5, 4}}})});
  TwoForms f{dir / "s.gltf", dir / "s.glb", dir / "s.json"};
  doc.WriteGltf(f.gltf, "s.bin");
  doc.WriteGlb(f.glb);
  test::WriteFile(f.json, R"({
    "camera": {"position": [0, 0.5, 4], "look_at": [0, 0.5, 0], "up": [0, 1, 0],
               "vfov_deg": 40, "width": 64, "height": 48, "near": 0.01},
    "environment": {"image": ")" +
                              kEnv + R"("},
    "objects": [
      {"name": "ball", "mesh": {"file": "ball.obj"}, "material": {"glass": {}}},
      {"name": "floor", "mesh": {"file": "floor.obj"}, "transform": {"translate": [0, -0.85, 0]},
       "material": {"diffuse": {"color": [0.8, 0.8, 0.8], "texture": ")" +
                              kChecker + R"("}}}
    ]})");
  return f;
}

TEST(GltfRender, GltfAndGlbRenderBitIdentically) {
  TempDir dir;
  const TwoForms f = WriteGlassOnFloor(dir);
  auto a = scenefile::LoadAnyScene(f.gltf, {-1, "", kEnv});
  auto b = scenefile::LoadAnyScene(f.glb, {-1, "", kEnv});
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  const render::Frame fa = RenderFile(*a), fb = RenderFile(*b);
  ASSERT_FALSE(fa.pixels.empty());
  EXPECT_EQ(fa.pixels, fb.pixels);
}

// The glTF scene against the lensmap scene file of the same meshes (OBJ files of the same
// float coordinates), materials and camera: equal to 1e-4 per channel (the only differences
// are the camera frame's rounding from a quaternion and the floor's uvs through t = 1 - v in
// floats).
TEST(GltfRender, RendersLikeTheEquivalentSceneFile) {
  TempDir dir;
  const TwoForms f = WriteGlassOnFloor(dir);
  auto g = scenefile::LoadAnyScene(f.glb, {-1, "", kEnv});
  auto j = scenefile::LoadAnyScene(f.json);
  ASSERT_TRUE(g) << g.error().message;
  ASSERT_TRUE(j) << j.error().message;
  const render::Frame fg = RenderFile(*g), fj = RenderFile(*j);
  ASSERT_EQ(fg.pixels.size(), fj.pixels.size());
  double worst = 0, sum = 0;
  for (std::size_t i = 0; i < fg.pixels.size(); ++i) {
    worst = std::max(worst, double(std::abs(fg.pixels[i] - fj.pixels[i])));
    sum += fj.pixels[i];
  }
  EXPECT_LE(worst, 1e-4);
  EXPECT_GT(sum, 0);
}

// The camera's orientation in the image: a red square at +X and a blue one at -X seen by a
// camera behind them turned 180 degrees about +Y (looking down +Z): red on the image's left,
// blue on its right; and from the front, the other way round. Not mirrored, not upside down
// (a green square at +Y is in the top half).
TEST(GltfRender, CameraOrientationInTheImage) {
  TempDir dir;
  GltfDoc doc;
  const mesh::TriangleMesh square = AsFloats(*mesh::Box({0.8, 0.8, 0.8}));
  auto emissive = [&](double r, double g, double b) {
    return doc.AddMaterial({{"emissiveFactor", {r, g, b}}});
  };
  const int red = doc.AddMesh(square, emissive(1, 0, 0));
  const int blue = doc.AddMesh(square, emissive(0, 0, 1));
  const int green = doc.AddMesh(square, emissive(0, 1, 0));
  doc.j["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}}};
  doc.SetScene({doc.AddNode({{"mesh", red}, {"translation", {1, 0, 0}}}),
                doc.AddNode({{"mesh", blue}, {"translation", {-1, 0, 0}}}),
                doc.AddNode({{"mesh", green}, {"translation", {0, 1, 0}}}),
                doc.AddNode({{"camera", 0},
                             {"name", "back"},
                             {"translation", {0, 0, -4}},
                             {"rotation", {0, 1, 0, 0}}}),
                doc.AddNode({{"camera", 0},
                             {"name", "front"},
                             {"translation", {0, 0, 4}},
                             {"rotation", {0, 0, 0, 1}}})});
  doc.WriteGlb(dir / "o.glb");
  for (const char* camera : {"back", "front"}) {
    auto sc = scenefile::LoadAnyScene(dir / "o.glb", {-1, camera, ""});
    ASSERT_TRUE(sc) << sc.error().message;
    const render::Frame f = RenderFile(*sc, 40, 40);
    ASSERT_EQ(f.pixels.size(), 40u * 40 * 4);
    auto sum = [&](int x0, int x1, int y0, int y1, int c) {
      double t = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) t += f.pixels[(std::size_t(y) * 40 + x) * 4 + c];
      return t;
    };
    const bool back = std::string(camera) == "back";
    EXPECT_GT(sum(0, 20, 0, 40, back ? 0 : 2), 10) << camera;  // left half
    EXPECT_EQ(sum(0, 20, 0, 40, back ? 2 : 0), 0) << camera;
    EXPECT_GT(sum(20, 40, 0, 40, back ? 2 : 0), 10) << camera;  // right half
    EXPECT_GT(sum(0, 40, 0, 20, 1), 10) << camera;              // green: top half
    EXPECT_EQ(sum(0, 40, 20, 40, 1), 0) << camera;
  }
}

// A scene file's `gltf` block places the asset with its own transform, beside its objects.
TEST(GltfScene, SceneFilePlacesAGltfAsset) {
  TempDir dir;
  const TwoForms f = WriteGlassOnFloor(dir);
  test::WriteFile(dir / "placed.json", R"({
    "camera": {"position": [0, 0.5, 4], "look_at": [0, 0.5, 0], "width": 32, "height": 24},
    "environment": {"image": ")" + kEnv + R"("},
    "objects": [{"name": "cube", "mesh": {"box": {}}, "material": {"mirror": {}}}],
    "gltf": [{"file": "s.glb", "name": "asset", "transform": {"translate": [10, 0, 0], "scale": 2}}]
  })");
  auto s = scenefile::LoadAnyScene(dir / "placed.json");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->scene.objects.size(), 3u);
  EXPECT_EQ(s->scene.objects[1].name, "asset/ball");
  EXPECT_EQ(s->scene.objects[2].name, "asset/floor");
  // The ball (radius 0.8 at the origin) scaled by 2 and moved to x = 10.
  double max_x = -1e9;
  for (const glm::dvec3& p : s->scene.objects[1].mesh.positions) max_x = std::max(max_x, p.x);
  EXPECT_NEAR(max_x, 10 + 1.6, 1e-6);
  EXPECT_TRUE(std::holds_alternative<scene::Glass>(s->scene.objects[1].material));

  // Errors inside the asset name the scene file's place and the asset's.
  GltfDoc bad = Triangle();
  bad.j["nodes"][0]["children"] = {0};
  bad.WriteGlb(dir / "bad.glb");
  test::WriteFile(dir / "bad.json", R"({"camera": {}, "gltf": [{"file": "bad.glb"}]})");
  auto e = scenefile::LoadAnyScene(dir / "bad.json");
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("bad.json:1:"), std::string::npos) << e.error().message;
  EXPECT_NE(e.error().message.find("gltf[0].file: " + (dir / "bad.glb").string() +
                                   ": nodes[0].children[0]: node 0 is an ancestor"),
            std::string::npos)
      << e.error().message;
  test::WriteFile(dir / "key.json", R"({"camera": {}, "gltf": [{"file": "s.glb", "nodes": 1}]})");
  auto k = scenefile::LoadAnyScene(dir / "key.json");
  ASSERT_FALSE(k);
  EXPECT_NE(k.error().message.find("gltf[0].nodes: unknown field"), std::string::npos)
      << k.error().message;
}

}  // namespace
}  // namespace lensmap::gltf
