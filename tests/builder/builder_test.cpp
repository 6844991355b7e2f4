// The scene builder and its glass preparation pass: what each model gets prepared, the model
// given on the command line prepared like the file's, the models `render --json` reports, and
// mesh warnings located like errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <string>

#include "builder/builder.h"
#include "builder/prepare.h"
#include "compare/run.h"
#include "io/image.h"
#include "mesh/measure.h"
#include "scenefile/scene_file.h"
#include "test_paths.h"
#include "test_util.h"

namespace lensmap {
namespace {

using nlohmann::json;
using scene::RenderModel;
using test::Q;
using test::RunLensmap;
namespace fs = std::filesystem;

// A small lat-long environment with a smooth gradient in every direction, so that any change
// of a refracted direction changes the pixel.
void WriteEnvironment(const fs::path& path) {
  io::Image env = io::MakeImage(64, 32, 3);
  for (int y = 0; y < env.height; ++y)
    for (int x = 0; x < env.width; ++x) {
      float* p = env.pixel(x, y);
      p[0] = 0.1f + float(x) / env.width;
      p[1] = 0.1f + float(y) / env.height;
      p[2] = 0.5f + 0.4f * float((x * 7 + y * 3) % 16) / 16;
    }
  ASSERT_TRUE(io::WriteImage(path.string(), env));
}

// Glass under every kind of lens: a ball (the lattice of lenses), a lens fitted to its mesh
// and a lens given on the object; `render` is the render block's contents.
std::string GlassScene(const std::string& render) {
  return R"({"camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "vfov_deg": 40,
               "width": 48, "height": 36},
    "environment": {"image": "env.exr", "layout": "latlong"},
    "objects": [
      {"name": "ball", "mesh": {"sphere": {"radius": 0.7, "subdivisions": 3}},
       "transform": {"translate": [-1.1, 0, 0]},
       "material": {"glass": {"lens": "local", "attenuation_color": [0.8, 0.9, 0.9],
                              "attenuation_distance": 1}}},
      {"name": "fitted", "mesh": {"lens": {"rho1": 0.6, "rho2": -0.6, "thickness": 0.6,
                                           "diameter": 1.4, "segments": 48, "rings": 12}},
       "transform": {"translate": [0.4, 0.3, 0]},
       "material": {"glass": {"lens": "fit"}}},
      {"name": "given", "mesh": {"lens": {"rho1": 0.5, "rho2": -0.5, "thickness": 0.6,
                                          "diameter": 1.5, "segments": 48, "rings": 12}},
       "transform": {"translate": [1.4, -0.6, 0], "scale": 0.5},
       "material": {"glass": {"lens": {"rho1": 0.5, "rho2": -0.5, "d": 0.6,
                                       "axis": [0, 0, -1], "vertex": [0, 0, 0.6]}}}}
    ],
    "render": {)" +
         render + "}}";
}

// The pixels of an EXR, as read back.
std::vector<float> Pixels(const fs::path& path) {
  auto img = io::ReadImage(path.string());
  EXPECT_TRUE(img) << img.error().message;
  return img ? img->pixels : std::vector<float>{};
}

TEST(CliRender, ModelOnTheCommandLineIsPreparedAsTheFilesModel) {
  // A scene saying "model": "none" rendered with --model M renders exactly as the scene saying
  // "model": "M": the preparation follows the model actually used (curvature for the lattice
  // of lenses, the fitted lens, the mirrored environment).
  test::TempDir dir;
  WriteEnvironment(dir / "env.exr");
  test::WriteFile(dir / "none.json", GlassScene(R"("model": "none", "spp": 1)"));
  for (const std::string_view model : scene::ModelNames()) {
    const std::string m(model);
    SCOPED_TRACE(m);
    test::WriteFile(dir / (m + ".json"), GlassScene(R"("model": ")" + m + R"(", "spp": 1)"));
    const std::string common = " --pixel-type float --quiet --json -o ";
    const auto by_file =
        RunLensmap("render " + Q(dir / (m + ".json")) + common + Q(dir / (m + "_file.exr")));
    const auto by_option = RunLensmap("render " + Q(dir / "none.json") + " --model " + m + common +
                                      Q(dir / (m + "_option.exr")));
    ASSERT_EQ(by_file.exit_code, 0) << by_file.err;
    ASSERT_EQ(by_option.exit_code, 0) << by_option.err;
    const std::vector<float> a = Pixels(dir / (m + "_file.exr"));
    const std::vector<float> b = Pixels(dir / (m + "_option.exr"));
    ASSERT_EQ(a.size(), b.size());
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
    EXPECT_EQ(json::parse(by_file.out)["fallbacks"], json::parse(by_option.out)["fallbacks"]);
  }
}

TEST(CliRender, JsonReportsTheModelEveryGlassObjectUsed) {
  test::TempDir dir;
  test::WriteFile(dir / "s.json", R"({"camera": {"width": 16, "height": 12},
    "objects": [
      {"name": "own", "mesh": {"sphere": {"subdivisions": 1}},
       "material": {"glass": {"model": "exact"}}},
      {"name": "default", "mesh": {"sphere": {"subdivisions": 1}},
       "transform": {"translate": [1, 0, 0]}, "material": {"glass": {}}},
      {"name": "opaque", "mesh": {"box": {}}, "material": {"mirror": {}}}
    ],
    "render": {"model": "thin", "spp": 1}})");
  auto models = [&](const std::string& args) {
    const auto r =
        RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "o.exr") + " --json" + args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const json j = json::parse(r.out);
    return std::make_pair(j["model"], j["models"]);
  };
  const auto [model, used] = models("");
  EXPECT_EQ(model, "thin");
  EXPECT_EQ(used, json({{"own", "exact"}, {"default", "thin"}}));
  // The command line overrides every object's own model.
  for (const std::string m : {"paraxial", "raytrace"})
    EXPECT_EQ(models(" --model " + m).second, json({{"own", m}, {"default", m}}));
}

TEST(CliRender, PreparationErrorsAreLocatedAtTheMaterial) {
  // An open triangle has no lens to fit: nothing to prepare under `none`, an error under the
  // model given on the command line, at the object's material.
  test::TempDir dir;
  test::WriteFile(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::WriteFile(dir / "s.json", R"({"camera": {"width": 16, "height": 12},
    "objects": [{"name": "tri", "mesh": {"file": "tri.obj"}, "material": {"glass": {"lens": "fit"}}}],
    "render": {"model": "none", "spp": 1}})");
  const std::string base = "render " + Q(dir / "s.json") + " -o " + Q(dir / "o.exr");
  EXPECT_EQ(RunLensmap(base).exit_code, 0);
  fs::remove(dir / "o.exr");
  const auto r = RunLensmap(base + " --model exact");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((dir / "s.json").string() + ":2:74: objects[0].material: object \"tri\": "),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.exr"));
}

TEST(SceneFile, MeshFileWarningsAreLocatedAndPrinted) {
  // Faces with fewer than 3 vertices are dropped by the reader: the load says so, at the
  // object's mesh file, once however many objects name the file.
  test::TempDir dir;
  test::WriteFile(dir / "short.off",
                  "OFF\n4 5 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n2 0 1\n1 2\n"
                  "3 0 3 2\n");
  test::WriteFile(dir / "s.json", R"({"camera": {"width": 16, "height": 12},
    "objects": [
      {"name": "a", "mesh": {"box": {}}, "material": {"diffuse": {}}},
      {"name": "b", "mesh": {"file": "short.off"}, "material": {"diffuse": {}}},
      {"name": "c", "mesh": {"file": "short.off"}, "material": {"mirror": {}}}
    ]})");
  auto s = scenefile::LoadScene(dir / "s.json");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->warnings.size(), 1u);
  const std::string where = (dir / "s.json").string() + ":4:38: objects[1].mesh.file: ";
  EXPECT_EQ(s->warnings[0], where + "skipped 2 faces with fewer than 3 vertices");
  const auto r = RunLensmap("render " + Q(dir / "s.json") + " -o " + Q(dir / "o.exr"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("lensmap WARNING: render : " + s->warnings[0]), std::string::npos) << r.err;
}

// ---- The builder's interface ------------------------------------------------------------------

builder::ObjectSource GlassObject(const std::string& name, scene::LensSource lens,
                                  std::optional<RenderModel> model = std::nullopt) {
  builder::ObjectSource o;
  o.name = name;
  mesh::LensShape shape;
  shape.rho1 = 0.6;
  shape.rho2 = -0.6;
  shape.thickness = 0.6;
  shape.diameter = 1.4;
  shape.segments = 32;
  shape.rings = 8;
  o.mesh = builder::Primitive(shape);
  scene::Glass g;
  g.lens = lens;
  g.model = model;
  if (lens == scene::LensSource::user) g.object_lens = {0.5, -0.5, 0.6, {0, 0, 1}, {0, 0, 0}};
  o.material = g;
  return o;
}

TEST(Builder, PrepareGivesEachModelWhatItNeeds) {
  builder::SceneBuilder b;
  ASSERT_TRUE(b.SetCamera({}));
  auto env = scene::MakeEnvironment(envmap::MakeLatLongMap(8, 4, 3), glm::dmat3(1.0), 1);
  ASSERT_TRUE(env);
  b.SetEnvironment(*env);
  ASSERT_TRUE(b.AddObject(GlassObject("local", scene::LensSource::local)));
  ASSERT_TRUE(b.AddObject(GlassObject("fit", scene::LensSource::fit)));
  ASSERT_TRUE(b.AddObject(GlassObject("own", scene::LensSource::local, RenderModel::exact)));
  scene::Scene s = b.Take();
  auto& o = s.objects;
  // `none` and `raytrace` need nothing, but an object's own model is prepared for.
  for (RenderModel m : {RenderModel::raytrace, RenderModel::none}) {
    ASSERT_TRUE(builder::Prepare(s, {&m, 1}));
    EXPECT_TRUE(o[0].curvature.empty());
    EXPECT_FALSE(o[1].lens_fitted);
    EXPECT_EQ(o[2].curvature.empty(), m == RenderModel::raytrace);
  }
  const RenderModel paraxial = RenderModel::paraxial, mirror = RenderModel::mirror;
  ASSERT_TRUE(builder::Prepare(s, {&paraxial, 1}));
  EXPECT_EQ(o[0].curvature.size(), o[0].mesh.positions.size());
  EXPECT_TRUE(o[0].cavity_searched);  // (a solid: none found)
  EXPECT_FALSE(o[0].cavity);
  EXPECT_FALSE(o[1].cavity_searched);  // (one lens: no lattice, no thin shells)
  EXPECT_TRUE(o[1].lens_fitted);
  EXPECT_GT(std::get<scene::Glass>(o[1].material).object_lens.d, 0.5);
  EXPECT_FALSE(o[1].mirrored_environment);
  // Again, for more models: what is there is kept, the mirrored map added.
  const auto curvature = o[0].curvature.data();
  ASSERT_TRUE(builder::Prepare(s, {&mirror, 1}));
  EXPECT_EQ(o[0].curvature.data(), curvature);
  EXPECT_TRUE(o[1].mirrored_environment);
  EXPECT_FALSE(o[0].mirrored_environment);  // the lattice of lenses mirrors per pixel
}

TEST(Builder, PrepareFindsAHollowObjectsCavityOnce) {
  builder::SceneBuilder b;
  ASSERT_TRUE(b.SetCamera({}));
  builder::ObjectSource spec;
  spec.name = "wine";
  spec.mesh = builder::Primitive(mesh::WineGlassShape{});
  scene::Glass g;
  g.lens = scene::LensSource::local;
  spec.material = g;
  ASSERT_TRUE(b.AddObject(spec));
  scene::Scene s = b.Take();
  const RenderModel exact = RenderModel::exact;
  ASSERT_TRUE(builder::Prepare(s, {&exact, 1}));
  ASSERT_TRUE(s.objects[0].cavity_searched);
  ASSERT_TRUE(s.objects[0].cavity);
  const auto* found = s.objects[0].cavity.get();
  ASSERT_TRUE(builder::Prepare(s, {&exact, 1}));
  EXPECT_EQ(s.objects[0].cavity.get(), found);  // not searched again
}

TEST(Builder, ObjectsAndTheirErrors) {
  builder::SceneBuilder b;
  // A lens given on an object follows its transform into world space.
  builder::ObjectSource given = GlassObject("given", scene::LensSource::user);
  given.transform = builder::ComposeTransform({1, 0, 0}, glm::dmat3(1.0), glm::dvec3(2));
  ASSERT_TRUE(b.AddObject(given));
  const auto& ol = std::get<scene::Glass>(b.scene().objects[0].material).object_lens;
  EXPECT_DOUBLE_EQ(ol.rho1, 0.25);
  EXPECT_DOUBLE_EQ(ol.d, 1.2);
  EXPECT_EQ(ol.vertex, glm::dvec3(1, 0, 0));
  // Errors name what they are about.
  builder::Part part = builder::Part::mesh;
  given.transform = builder::ComposeTransform({0, 0, 0}, glm::dmat3(1.0), {1, 2, 1});
  auto r = b.AddObject(given, &part);
  ASSERT_FALSE(r);
  EXPECT_EQ(part, builder::Part::material);
  EXPECT_NE(r.error().message.find("uniform scale"), std::string::npos);
  builder::ObjectSource textured;
  textured.mesh = builder::MeshFile{std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj"};
  textured.texture = builder::TextureSource{"no-such.png"};
  textured.material = scene::Diffuse{};
  r = b.AddObject(textured, &part);
  ASSERT_FALSE(r);
  EXPECT_EQ(part, builder::Part::texture);
  builder::SceneBuilder small({/*max_triangles=*/10});
  r = small.AddObject(textured, &part);
  ASSERT_FALSE(r);
  EXPECT_EQ(part, builder::Part::mesh);
  EXPECT_NE(r.error().message.find("more than 10 triangles"), std::string::npos);
  EXPECT_EQ(b.scene().objects.size(), 1u);
}

TEST(Builder, SolidPrimitivesAreWatertightAndMarkedSo) {
  // Each primitive the builder calls solid is watertight once welded (the renderer drops an
  // opaque solid's back faces on that word); a revolution open at an end is neither, and a
  // mesh file is not known to be.
  const builder::Primitive solids[] = {
      builder::SphereSpec{1, 3},
      builder::UvSphereSpec{1, 24, 12},
      builder::EllipsoidSpec{{1, 0.5, 0.7}, 3},
      builder::TorusSpec{1, 0.3, 32, 16},
      builder::BoxSpec{{1, 2, 3}},
      builder::PlateSpec{1, 1, 0.1},
      mesh::LensShape{},
      builder::RevolutionSpec{
          {{0, 0}, {0.45, 0}, {0.5, 1.2}, {0.44, 1.2}, {0.39, 0.1}, {0, 0.1}}, 32, 30},
      mesh::WineGlassShape{}};
  for (const builder::Primitive& p : solids) {
    SCOPED_TRACE(p.index());
    EXPECT_TRUE(builder::PrimitiveIsSolid(p));
    const mesh::TriangleMesh m = *builder::BuildPrimitive(p);
    EXPECT_TRUE(mesh::CheckEdges(mesh::WeldByPosition(m)).watertight());
    EXPECT_GT(mesh::SignedVolume(m), 0);  // faces outward
  }
  const builder::Primitive open = builder::RevolutionSpec{{{0.3, 0}, {0.5, 1}, {0, 1.2}}, 32, 30};
  EXPECT_FALSE(builder::PrimitiveIsSolid(open));
  EXPECT_FALSE(mesh::CheckEdges(mesh::WeldByPosition(*builder::BuildPrimitive(open))).watertight());
  builder::SceneBuilder b;
  builder::ObjectSource ball;
  ball.mesh = builder::SphereSpec{1, 2};
  ball.material = scene::Mirror{};
  ASSERT_TRUE(b.AddObject(ball));
  builder::ObjectSource file;
  file.mesh = builder::MeshFile{std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj"};
  file.material = scene::Mirror{};
  ASSERT_TRUE(b.AddObject(file));
  EXPECT_TRUE(b.scene().objects[0].solid);
  EXPECT_FALSE(b.scene().objects[1].solid);
}

TEST(Builder, ComparisonNeedsGlass) {
  builder::SceneBuilder b;
  builder::ObjectSource o;
  o.mesh = builder::Primitive(builder::BoxSpec{});
  o.material = scene::Mirror{};
  ASSERT_TRUE(b.AddObject(o));
  scene::Scene s = b.Take();
  compare::RunOptions ro;
  ro.models = {RenderModel::none};
  auto c = compare::RunComparison(s, ro);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("no glass object"), std::string::npos);
}

}  // namespace
}  // namespace lensmap
