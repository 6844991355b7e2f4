// Tests of the exit layer's rasterization: a solid glass's back faces, left out of the depth pass
// and rasterized in the peel only, give the same bits as rasterizing them in both, under any
// tile size and thread count, and where a back face is the nearest (the tile done again).
#include <gtest/gtest.h>

#include <cstring>
#include <utility>

#include "env_test_util.h"
#include "mesh/primitives.h"
#include "render/renderer.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

// A glass ball (the lattice of lenses) in front of a second glass ball and a mirror torus (a
// series where they overlap), over an environment.
Scene GlassBalls() {
  Scene s;
  s.camera.position = {0.3, 0.6, 5};
  s.camera.width = 96;
  s.camera.height = 72;
  s.environment = test::LatLongEnvironment(64, 32, [](const glm::dvec3& d) {
    return glm::vec3(0.5f + 0.4f * float(d.y), 0.4f + 0.3f * float(d.x), 0.3f);
  });
  Glass glass;
  glass.abbe = 40;
  Object ball = MakeObject("ball", *mesh::Sphere(1, 4), glass);
  ball.curvature.assign(ball.mesh.positions.size(), 1.0f);
  s.objects.push_back(ball);
  Object back = MakeObject("back", *mesh::Sphere(0.7, 3), glass);
  for (auto& p : back.mesh.positions) p += glm::dvec3(0.9, 0.3, -2);
  back.curvature.assign(back.mesh.positions.size(), float(1 / 0.7));
  s.objects.push_back(back);
  mesh::TriangleMesh torus = *mesh::Torus(0.8, 0.25, 48, 24);
  for (auto& p : torus.positions) p += glm::dvec3(-1.4, -0.4, -1);
  s.objects.push_back(MakeObject("torus", torus, Mirror{}));
  return s;
}

Frame RenderWith(const Scene& scene, int tile, int threads) {
  RenderSettings rs;
  rs.spp = 4;
  rs.tile = tile;
  rs.threads = threads;
  rs.aov_depth = rs.aov_normal = rs.aov_id = rs.aov_lens = true;
  return *Render(scene, rs);
}

bool SameBits(const Frame& a, const Frame& b) {
  return a.pixels.size() == b.pixels.size() &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

TEST(RenderExitLayer, SolidGlassBackFacesPeeledOnlyRenderTheSameBits) {
  // Not solid: every triangle in the depth pass; solid: the balls' back faces in the peel only.
  const Scene open = GlassBalls();
  Scene solid = open;
  for (Object& o : solid.objects) o.solid = true;
  const Frame ref = RenderWith(open, 32, 1);
  for (const auto& [tile, threads] : {std::pair{32, 1}, {7, 2}, {64, 2}, {1, 1}}) {
    SCOPED_TRACE(testing::Message() << "tile " << tile << ", threads " << threads);
    EXPECT_TRUE(SameBits(RenderWith(solid, tile, threads), ref));
    EXPECT_TRUE(SameBits(RenderWith(open, tile, threads), ref));
  }
}

TEST(RenderExitLayer, ABackFaceThatIsTheNearestRendersTheSameBits) {
  // An inside-out ball marked solid: its near side is made of back faces, the nearest surface
  // wherever it covers, so every tile it meets is rasterized again with them in the depth pass.
  Scene s = GlassBalls();
  for (auto& f : s.objects[0].mesh.faces) std::swap(f[1], f[2]);
  for (auto& n : s.objects[0].mesh.normals) n = -n;
  const Frame ref = RenderWith(s, 16, 1);
  for (Object& o : s.objects) o.solid = true;
  EXPECT_TRUE(SameBits(RenderWith(s, 16, 1), ref));
  EXPECT_TRUE(SameBits(RenderWith(s, 5, 2), ref));
}

TEST(RenderExitLayer, TilesTooLargeForPackedSamplesRenderTheSameBits) {
  // Tiles of 128 pixels or more keep the samples' 64-bit coverage test (CoverageMask) alone;
  // smaller ones test small triangles in 32 bits (CoverageMaskSmall).
  Scene s = GlassBalls();
  for (Object& o : s.objects) o.solid = true;
  const Frame ref = RenderWith(s, 32, 1);
  EXPECT_TRUE(SameBits(RenderWith(s, 128, 1), ref));
  EXPECT_TRUE(SameBits(RenderWith(s, 200, 2), ref));
}

}  // namespace
}  // namespace lensmap::render
