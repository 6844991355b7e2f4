// Tests of the rasterizer's screen geometry (render/screen.h: projection, clipping at the near
// plane, culling, scene order) and binning (render/binning.h, the exit layer's entries marked),
// against direct computations.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cstdint>
#include <set>
#include <vector>

#include "mesh/primitives.h"
#include "render/binning.h"
#include "render/object_setup.h"
#include "render/pipeline.h"
#include "render/screen.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

Scene TwoObjects(int width, int height) {
  Scene s;
  s.camera.position = {0, 0.3, 4};
  s.camera.look_at = {0, 0, 0};
  s.camera.width = width;
  s.camera.height = height;
  s.objects.push_back(MakeObject("ball", *mesh::Sphere(1.0, 5), Mirror{}));
  auto box = *mesh::Box({0.6, 0.6, 0.6});
  for (auto& p : box.positions) p += glm::dvec3(0.9, -0.6, 0.6);
  s.objects.push_back(MakeObject("box", std::move(box), Diffuse{{0.8f, 0.3f, 0.2f}, {}}));
  return s;
}

Geometry Build(const Scene& s, const RenderSettings& rs, const CameraFrame& cam,
               std::vector<std::uint8_t> cull = {}) {
  if (cull.empty()) cull.assign(s.objects.size(), 0);
  return BuildScreenTriangles(s, rs, cam, Region{0, 0, cam.width, cam.height}, cull);
}

TEST(RenderScreen, TrianglesInSceneOrderWithTheirPixelBoxes) {
  // A ball of 20 480 faces (chunks of 4096 set up in parallel) and a box: the screen triangles
  // come in scene order (object, then face), each box is its edge setup's, and the corners of a
  // triangle that needs no clipping are its own vertices (barycentric identity), 1/w > 0.
  const Scene s = TwoObjects(160, 120);
  RenderSettings rs;
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  const Geometry g = Build(s, rs, cam);
  EXPECT_EQ(g.scene_triangles,
            (long long)(s.objects[0].mesh.faces.size() + s.objects[1].mesh.faces.size()));
  ASSERT_EQ(g.tris.size(), g.boxes.size());
  ASSERT_GT(g.tris.size(), 4096u * 2);
  for (std::size_t i = 0; i < g.tris.size(); ++i) {
    const ScreenTri& t = *g.tris[i];
    if (i > 0) {
      const ScreenTri& p = *g.tris[i - 1];
      ASSERT_TRUE(p.object < t.object || (p.object == t.object && p.face < t.face)) << i;
    }
    EXPECT_EQ(g.boxes[i].min_x, t.edges.min_x);
    EXPECT_EQ(g.boxes[i].max_y, t.edges.max_y);
    EXPECT_GT(t.edges.area2, 0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(t.inv_w[k], 0);
      EXPECT_EQ(t.bary[k], glm::dvec3(k == 0, k == 1, k == 2));
    }
  }
  // Every face the camera sees from the front and that has a sample is there, once; the back
  // faces too (nothing culled): a closed convex ball shows about half its faces each way.
  std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
  int back = 0;
  for (const ScreenTri* t : g.tris) {
    seen.insert({t->object, t->face});
    back += t->back_facing;
  }
  EXPECT_EQ(seen.size(), g.tris.size());
  EXPECT_GT(back, 1000);
}

TEST(RenderScreen, CulledBackFacesAreDroppedAndOnlyThey) {
  const Scene s = TwoObjects(160, 120);
  RenderSettings rs;
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  const Geometry all = Build(s, rs, cam);
  const Geometry culled = Build(s, rs, cam, {1, 0});
  std::size_t want = 0;
  for (const ScreenTri* t : all.tris) want += !(t->object == 0 && t->back_facing);
  ASSERT_EQ(culled.tris.size(), want);
  for (const ScreenTri* t : culled.tris) EXPECT_FALSE(t->object == 0 && t->back_facing);
}

TEST(RenderScreen, TheNearPlaneClipsIntoFanPiecesOfTheSceneTriangle) {
  // One big triangle through the camera's near plane, in front and behind: clipped, its fan
  // pieces' corners are points of the scene triangle (barycentrics >= 0 summing to 1), in
  // front of the camera (1/w > 0), and their barycentric-weighted positions lie on the near
  // plane or beyond it.
  Scene s;
  s.camera.position = {0, 0, 0};
  s.camera.look_at = {0, 0, -1};
  s.camera.width = 64;
  s.camera.height = 48;
  mesh::TriangleMesh m;
  m.positions = {{-1, -0.5, 2}, {1, -0.5, -3}, {0, 0.8, -3}};
  m.faces = {{0, 1, 2}};
  s.objects.push_back(MakeObject("tri", std::move(m), Diffuse{{1, 1, 1}, {}}));
  RenderSettings rs;
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  const Geometry g = Build(s, rs, cam);
  ASSERT_GE(g.tris.size(), 1u);
  const auto& P = s.objects[0].mesh.positions;
  for (const ScreenTri* t : g.tris) {
    EXPECT_EQ(t->face, 0u);
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 b = t->bary[k];
      EXPECT_GE(std::min({b.x, b.y, b.z}), -1e-12);
      EXPECT_NEAR(b.x + b.y + b.z, 1.0, 1e-12);
      EXPECT_GT(t->inv_w[k], 0);
      const glm::dvec3 p = b.x * P[0] + b.y * P[1] + b.z * P[2];
      EXPECT_GE(glm::dot(p - cam.position, cam.forward), cam.near * (1 - 1e-9));
    }
  }
}

TEST(RenderScreen, TrianglesWithoutASampleOfTheRegionAreDropped) {
  const Scene s = TwoObjects(160, 120);
  RenderSettings rs;
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  std::vector<std::uint8_t> cull(2, 0);
  const Region left{0, 0, 40, 120};
  const Geometry g = BuildScreenTriangles(s, rs, cam, left, cull);
  const Geometry all = Build(s, rs, cam);
  ASSERT_LT(g.tris.size(), all.tris.size());
  for (std::size_t i = 0; i < g.tris.size(); ++i) EXPECT_LE(g.boxes[i].min_x, left.x1 - 1);
}

TEST(RenderBinning, EveryTileHoldsExactlyTheTrianglesOverlappingItInSceneOrder) {
  const Scene s = TwoObjects(203, 117);  // tiles not dividing the image
  RenderSettings rs;
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  const Region region{3, 5, 203, 117};
  const Geometry g = BuildScreenTriangles(s, rs, cam, region, std::vector<std::uint8_t>(2, 0));
  for (int size : {16, 37, 64}) {
    const TileGrid grid(region, size);
    const Bins bins = BinTriangles(g, grid);
    ASSERT_EQ(int(bins.size()), grid.count());
    for (int tile = 0; tile < grid.count(); ++tile) {
      const Region b = grid.Bounds(tile);
      std::vector<std::uint32_t> want;
      for (std::uint32_t i = 0; i < g.tris.size(); ++i) {
        const PixelBox& e = g.boxes[i];
        if (e.min_x <= b.x1 - 1 && e.max_x >= b.x0 && e.min_y <= b.y1 - 1 && e.max_y >= b.y0)
          want.push_back(i);
      }
      ASSERT_EQ(bins[tile], want) << "tile " << tile << " of size " << size;
    }
  }
}

// A solid glass ball with the lattice of lenses, a glass ball that is not solid, a solid glass
// ball with its own lens and an opaque solid box, the camera outside them all.
Scene FourSolids() {
  Scene s = TwoObjects(203, 117);
  s.objects[0].material = Glass{};
  s.objects[0].solid = true;
  s.objects[1].solid = true;
  Object open = MakeObject("open", *mesh::Sphere(0.5, 3), Glass{});
  for (auto& p : open.mesh.positions) p += glm::dvec3(-1.2, 0.5, 0.3);
  s.objects.push_back(open);
  Glass own;
  own.lens = LensSource::user;
  Object lens = MakeObject("lens", *mesh::Sphere(0.4, 3), own);
  for (auto& p : lens.mesh.positions) p += glm::dvec3(1.2, 0.7, 0.2);
  lens.solid = true;
  s.objects.push_back(lens);
  return s;
}

TEST(RenderExitBins, ExitLaterMarksTheSolidsThatReadTheirExitSeenFromOutside) {
  Scene s = FourSolids();
  RenderSettings rs;
  const std::vector<ObjectSetup> objects = *SetupObjects(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  EXPECT_EQ(ExitLater(s, objects, cam), (std::vector<std::uint8_t>{1, 0, 0, 0}));
  EXPECT_EQ(CullBackFaces(s, objects, cam), (std::vector<std::uint8_t>{0, 1, 0, 1}));
  // The camera inside the ball (its bounding box): its back faces are the nearest surface.
  s.camera.position = {0.1, 0, 0.2};
  const CameraFrame inside = *MakeCameraFrame(s.camera);
  EXPECT_EQ(ExitLater(s, objects, inside), (std::vector<std::uint8_t>(4, 0)));
}

TEST(RenderExitBins, TheExitLayersBackFacesAndOnlyTheyAreMarkedInEveryBin) {
  // The same triangles binned to the same tiles in the same order as without the exit layer;
  // an entry carries kExitEntry exactly where it is a back face of an object ExitLater marks.
  const Scene s = FourSolids();
  RenderSettings rs;
  const std::vector<ObjectSetup> objects = *SetupObjects(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  const Region region{3, 5, 203, 117};
  const std::vector<std::uint8_t> cull = CullBackFaces(s, objects, cam);
  const std::vector<std::uint8_t> later = ExitLater(s, objects, cam);
  const Geometry plain = BuildScreenTriangles(s, rs, cam, region, cull);
  const Geometry g = BuildScreenTriangles(s, rs, cam, region, cull, later);
  ASSERT_EQ(g.tris.size(), plain.tris.size());
  int marked = 0;
  for (std::size_t i = 0; i < g.tris.size(); ++i) {
    const ScreenTri& t = *g.tris[i];
    ASSERT_EQ(g.boxes[i].exit_later, t.back_facing && t.object == 0) << i;
    EXPECT_FALSE(plain.boxes[i].exit_later);
    marked += g.boxes[i].exit_later;
  }
  EXPECT_GT(marked, 1000);
  for (int size : {16, 37}) {
    const TileGrid grid(region, size);
    const Bins bins = BinTriangles(g, grid), want = BinTriangles(plain, grid);
    ASSERT_EQ(bins.size(), want.size());
    for (int tile = 0; tile < grid.count(); ++tile) {
      ASSERT_EQ(bins[tile].size(), want[tile].size());
      for (std::size_t j = 0; j < bins[tile].size(); ++j) {
        const std::uint32_t i = bins[tile][j] & ~kExitEntry;
        ASSERT_EQ(i, want[tile][j]);
        ASSERT_EQ(bool(bins[tile][j] & kExitEntry), g.boxes[i].exit_later);
      }
    }
  }
}

}  // namespace
}  // namespace lensmap::render
