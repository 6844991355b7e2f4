// The preparation's per-object geometry (scene/object_geometry.h): found once by
// builder::Prepare, with the vertex grid only where the exact model reads it, and a render of
// the prepared scene the same bits as one that finds it itself.
#include <gtest/gtest.h>

#include <cstring>

#include "builder/builder.h"
#include "builder/prepare.h"
#include "mesh/measure.h"
#include "render/renderer.h"

namespace lensmap {
namespace {

using scene::RenderModel;

// Two glass balls side by side (a series: the exact model reads their vertex grids) over an
// opaque box, seen from the front.
scene::Scene TwoBalls() {
  builder::SceneBuilder b;
  scene::Camera cam;
  cam.position = {0, 0, 5};
  cam.look_at = {0, 0, 0};
  cam.width = 48;
  cam.height = 32;
  EXPECT_TRUE(b.SetCamera(cam));
  auto env = scene::MakeEnvironment(envmap::MakeLatLongMap(16, 8, 3), glm::dmat3(1.0), 1);
  EXPECT_TRUE(env);
  b.SetEnvironment(*env);
  for (double x : {-0.6, 0.6}) {
    builder::ObjectSource o;
    o.name = x < 0 ? "left" : "right";
    o.mesh = builder::Primitive(builder::SphereSpec{0.5, 3});
    o.transform = builder::ComposeTransform({x, 0, 0}, glm::dmat3(1.0), glm::dvec3(1.0));
    scene::Glass g;
    g.lens = scene::LensSource::local;
    o.material = g;
    EXPECT_TRUE(b.AddObject(o));
  }
  builder::ObjectSource box;
  box.name = "box";
  box.mesh = builder::Primitive(builder::BoxSpec{{4, 0.2, 4}});
  box.transform = builder::ComposeTransform({0, -0.8, 0}, glm::dmat3(1.0), glm::dvec3(1.0));
  box.material = scene::Diffuse{};
  EXPECT_TRUE(b.AddObject(box));
  return b.Take();
}

TEST(ObjectGeometry, BoundsAlwaysAndTheVertexGridWhenAsked) {
  const mesh::TriangleMesh sphere = *builder::BuildPrimitive(builder::SphereSpec{1, 2});
  const scene::ObjectGeometry plain = scene::MakeObjectGeometry(sphere, false);
  const mesh::Bounds b = mesh::ComputeBounds(sphere);
  EXPECT_EQ(plain.bounds.lo, b.lo);
  EXPECT_EQ(plain.bounds.hi, b.hi);
  EXPECT_TRUE(plain.finite);
  EXPECT_FALSE(plain.vertices);
  const scene::ObjectGeometry grid = scene::MakeObjectGeometry(sphere, true);
  ASSERT_TRUE(grid.vertices);
  EXPECT_GT(grid.edge, 0);
  EXPECT_GT(grid.reach, 1.5 * grid.edge);
  mesh::TriangleMesh bad = sphere;
  bad.positions[3].x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(scene::MakeObjectGeometry(bad, false).finite);
}

TEST(ObjectGeometry, PreparedOnceWithTheGridsTheModelsRead) {
  scene::Scene s = TwoBalls();
  const RenderModel paraxial = RenderModel::paraxial, exact = RenderModel::exact;
  ASSERT_TRUE(builder::Prepare(s, {&paraxial, 1}));
  for (const scene::Object& o : s.objects) {
    ASSERT_TRUE(o.geometry) << o.name;
    EXPECT_FALSE(o.geometry->vertices) << o.name;  // (paraxial reads none)
  }
  const scene::ObjectGeometry* box = s.objects[2].geometry.get();
  ASSERT_TRUE(builder::Prepare(s, {&exact, 1}));
  EXPECT_TRUE(s.objects[0].geometry->vertices);
  EXPECT_TRUE(s.objects[1].geometry->vertices);
  EXPECT_EQ(s.objects[2].geometry.get(), box);  // kept: opaque, no grid
}

TEST(ObjectGeometry, APreparedSceneRendersTheSameBitsAsOneThatFindsItItself) {
  for (RenderModel m : {RenderModel::exact, RenderModel::paraxial, RenderModel::mirror}) {
    scene::Scene s = TwoBalls();
    ASSERT_TRUE(builder::Prepare(s, {&m, 1}));
    render::RenderSettings rs;
    rs.model = m;
    rs.spp = 2;
    rs.aov_lens = true;
    auto prepared = render::Render(s, rs);
    ASSERT_TRUE(prepared);
    for (scene::Object& o : s.objects) o.geometry.reset();
    auto found = render::Render(s, rs);
    ASSERT_TRUE(found);
    ASSERT_EQ(prepared->pixels.size(), found->pixels.size());
    EXPECT_EQ(std::memcmp(prepared->pixels.data(), found->pixels.data(),
                          prepared->pixels.size() * sizeof(float)),
              0)
        << scene::ModelName(m);
  }
}

}  // namespace
}  // namespace lensmap
