// Tests of the rasterizer and the renderer: exact coverage, clipping, z-order, an analytic
// mirror sphere, the background, determinism, regions.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "env_test_util.h"
#include "envmap/mapping.h"
#include "mesh/primitives.h"
#include "render/pipeline.h"
#include "render/raster.h"
#include "render/renderer.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

struct Rng {
  std::uint64_t s;
  double Uniform(double lo, double hi) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * double(s >> 11) * 0x1.0p-53;
  }
};

// ---- Coverage -------------------------------------------------------------------------------

// A square [0, 16]^2 split into triangles over a jittered grid (shared edges everywhere).
std::vector<std::array<glm::dvec2, 3>> JitteredGrid(int n, Rng& rng, bool mixed_winding) {
  std::vector<glm::dvec2> v((n + 1) * (n + 1));
  const double step = 16.0 / n;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool border = i == 0 || j == 0 || i == n || j == n;
      v[j * (n + 1) + i] = {i * step + (border ? 0 : rng.Uniform(-0.3, 0.3) * step),
                            j * step + (border ? 0 : rng.Uniform(-0.3, 0.3) * step)};
    }
  std::vector<std::array<glm::dvec2, 3>> tris;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const glm::dvec2 a = v[j * (n + 1) + i], b = v[j * (n + 1) + i + 1],
                       c = v[(j + 1) * (n + 1) + i], d = v[(j + 1) * (n + 1) + i + 1];
      std::array<glm::dvec2, 3> t1{a, b, d}, t2{a, d, c};
      if (mixed_winding && (i + j) % 2) std::swap(t1[1], t1[2]);
      tris.push_back(t1);
      tris.push_back(t2);
    }
  return tris;
}

TEST(RenderRaster, SharedEdgesCoverEverySampleExactlyOnce) {
  Rng rng{3};
  for (int trial = 0; trial < 4; ++trial) {
    const auto tris = JitteredGrid(7, rng, trial % 2 == 1);
    std::vector<EdgeSetup> setups;
    for (const auto& t : tris) {
      EdgeSetup s;
      bool back;
      ASSERT_TRUE(SetupTriangle(t, s, back));
      setups.push_back(s);
    }
    // Every fixed-point position strictly inside the square, on a fine lattice that includes
    // the vertices and many points exactly on edges.
    const std::int64_t lo = 1, hi = 16 * kSubpixel - 1;
    int checked = 0;
    for (std::int64_t y = lo; y <= hi; y += 13)
      for (std::int64_t x = lo; x <= hi; x += 7) {
        int count = 0;
        std::array<std::int64_t, 3> e;
        for (const EdgeSetup& s : setups) count += Covers(s, x, y, e) ? 1 : 0;
        ASSERT_EQ(count, 1) << "at " << x << "," << y;
        ++checked;
      }
    // Each triangle vertex (shared by up to six triangles) is covered exactly once too.
    for (const auto& t : tris)
      for (int k = 0; k < 3; ++k) {
        const std::int64_t vx = ToFixed(t[k].x), vy = ToFixed(t[k].y);
        if (vx <= 0 || vy <= 0 || vx >= 16 * kSubpixel || vy >= 16 * kSubpixel) continue;
        int count = 0;
        std::array<std::int64_t, 3> e;
        for (const EdgeSetup& s : setups) count += Covers(s, vx, vy, e) ? 1 : 0;
        ASSERT_EQ(count, 1);
      }
    EXPECT_GT(checked, 10000);
  }
}

TEST(RenderRaster, TopLeftFillRule) {
  // A square of two triangles [0,4]^2: samples on its top and left edges are inside, those on
  // its bottom and right edges are not.
  const std::array<glm::dvec2, 3> t1{{{0, 0}, {4, 0}, {4, 4}}}, t2{{{0, 0}, {4, 4}, {0, 4}}};
  EdgeSetup s1, s2;
  bool b;
  ASSERT_TRUE(SetupTriangle(t1, s1, b));
  ASSERT_TRUE(SetupTriangle(t2, s2, b));
  auto covered = [&](double x, double y) {
    std::array<std::int64_t, 3> e;
    return Covers(s1, ToFixed(x), ToFixed(y), e) || Covers(s2, ToFixed(x), ToFixed(y), e);
  };
  EXPECT_TRUE(covered(2, 0));   // top edge
  EXPECT_TRUE(covered(0, 2));   // left edge
  EXPECT_FALSE(covered(2, 4));  // bottom edge
  EXPECT_FALSE(covered(4, 2));  // right edge
  EXPECT_TRUE(covered(0, 0));   // top-left corner
  EXPECT_FALSE(covered(4, 4));
  EXPECT_TRUE(covered(2, 2));  // the shared diagonal: exactly one of the two
  std::array<std::int64_t, 3> e;
  EXPECT_NE(Covers(s1, ToFixed(2), ToFixed(2), e), Covers(s2, ToFixed(2), ToFixed(2), e));
}

TEST(RenderRaster, WindingTellsFacing) {
  EdgeSetup s;
  bool back = false;
  // Counter-clockwise in a y-up view is clockwise in y-down pixels: front-facing.
  ASSERT_TRUE(SetupTriangle({{{0, 4}, {4, 4}, {0, 0}}}, s, back));
  EXPECT_FALSE(back);
  ASSERT_TRUE(SetupTriangle({{{0, 4}, {0, 0}, {4, 4}}}, s, back));
  EXPECT_TRUE(back);
  EXPECT_FALSE(SetupTriangle({{{0, 0}, {1, 1}, {2, 2}}}, s, back));  // degenerate
}

TEST(RenderRaster, CullsTrianglesThatMissEverySample) {
  // At spp 1 the samples sit at pixel centres: a triangle is kept only if its box holds one,
  // and, when it holds exactly one, only if it covers it.
  const SampleWindow centres = SamplesOf(Region{0, 0, 8, 8}, 1);
  auto kept = [](const SampleWindow& w, std::array<glm::dvec2, 3> t) {
    EdgeSetup s;
    bool back = false;
    return SetupTriangle({ToFixed(t[0]), ToFixed(t[1]), ToFixed(t[2])}, w, s, back);
  };
  const std::array<glm::dvec2, 3> between = {{{2.6, 2.6}, {2.9, 2.6}, {2.6, 2.9}}};
  const std::array<glm::dvec2, 3> covering = {{{2.4, 2.4}, {2.7, 2.4}, {2.4, 2.7}}};
  const std::array<glm::dvec2, 3> beside = {{{2.3, 2.3}, {2.6, 2.3}, {2.3, 2.6}}};
  const std::array<glm::dvec2, 3> outside = {{{10.4, 2.4}, {10.7, 2.4}, {10.4, 2.7}}};
  EXPECT_FALSE(kept(centres, between));
  EXPECT_TRUE(kept(centres, covering));
  EXPECT_FALSE(kept(centres, beside));  // its box holds (2.5, 2.5), the triangle does not
  EXPECT_FALSE(kept(centres, outside));
  // Samples anywhere in the pixel (spp > 1, or no window): all but the one outside are kept.
  const SampleWindow jittered = SamplesOf(Region{0, 0, 8, 8}, 4);
  for (const auto& t : {between, covering, beside}) {
    EXPECT_TRUE(kept(jittered, t));
    EXPECT_TRUE(kept(SampleWindow{}, t));
  }
  EXPECT_FALSE(kept(jittered, outside));
  // A kept triangle's pixel box holds only pixels whose samples can lie in its box.
  EdgeSetup s;
  bool back = false;
  ASSERT_TRUE(SetupTriangle(
      {ToFixed(glm::dvec2(1.6, 1.2)), ToFixed(glm::dvec2(3.4, 1.2)), ToFixed(glm::dvec2(1.6, 3.4))},
      centres, s, back));
  EXPECT_EQ(s.min_x, 2);
  EXPECT_EQ(s.max_x, 2);
  EXPECT_EQ(s.min_y, 1);
  EXPECT_EQ(s.max_y, 2);
}

TEST(RenderRaster, NearPlaneClippingKeepsTheVisiblePart) {
  // A triangle with one vertex behind the camera (w < near).
  const std::array<glm::dvec4, 3> clip = {glm::dvec4(-1, -1, 0, 2), glm::dvec4(1, -1, 0, 2),
                                          glm::dvec4(0, -1, 0, -1)};
  const ClipPolygon p = ClipTriangle(clip, 0.1, 1e6);
  ASSERT_EQ(p.count, 4);
  for (int k = 0; k < p.count; ++k) {
    EXPECT_GE(p.v[k].clip.w, 0.1 - 1e-12);
    EXPECT_NEAR(p.v[k].bary.x + p.v[k].bary.y + p.v[k].bary.z, 1.0, 1e-12);
  }
  // Fully behind: nothing.
  const std::array<glm::dvec4, 3> behind = {glm::dvec4(0, 0, 0, -1), glm::dvec4(1, 0, 0, -2),
                                            glm::dvec4(0, 1, 0, -1)};
  EXPECT_EQ(ClipTriangle(behind, 0.1, 1e6).count, 0);
  // A shared edge is cut at bit-identical points from both sides.
  const glm::dvec4 a(0.3, -0.7, 0, 3), b(-0.2, 0.9, 0, -1.5);
  const ClipPolygon p1 = ClipTriangle({a, b, glm::dvec4(1, 1, 0, 2)}, 0.1, 1e6);
  const ClipPolygon p2 = ClipTriangle({b, a, glm::dvec4(-1, 1, 0, 2)}, 0.1, 1e6);
  int shared = 0;
  for (int i = 0; i < p1.count; ++i)
    for (int j = 0; j < p2.count; ++j)
      if (std::abs(p1.v[i].clip.w - 0.1) < 1e-12 &&
          std::memcmp(&p1.v[i].clip, &p2.v[j].clip, sizeof(glm::dvec4)) == 0)
        ++shared;
  EXPECT_EQ(shared, 1);
}

// ---- Scenes ---------------------------------------------------------------------------------

// A smooth, colourful lat-long environment (no seams): a function of direction.
glm::vec3 EnvFunction(const glm::dvec3& d) {
  return glm::vec3(float(0.5 + 0.5 * d.x), float(0.5 + 0.4 * d.y * d.y + 0.1 * d.z),
                   float(1.0 + 2.0 * std::max(0.0, d.y)));
}

std::shared_ptr<const Environment> SmoothEnvironment() {
  return test::LatLongEnvironment(512, 256, EnvFunction);
}

Scene MirrorSphereScene(int width, int height) {
  Scene s;
  s.camera.position = {0, 0.3, 4};
  s.camera.look_at = {0, 0, 0};
  s.camera.width = width;
  s.camera.height = height;
  s.environment = SmoothEnvironment();
  s.objects.push_back(MakeObject("ball", *mesh::Sphere(1.0, 6), Mirror{}));
  // A diffuse box partly in front, partly behind, for z-order and more triangles.
  auto box = *mesh::Box({0.6, 0.6, 0.6});
  for (auto& p : box.positions) p += glm::dvec3(0.9, -0.6, 0.6);
  s.objects.push_back(MakeObject("box", std::move(box), Diffuse{{0.8f, 0.3f, 0.2f}, {}}));
  return s;
}

TEST(RenderScene, BackgroundIsTheEnvironmentLookup) {
  Scene s;
  s.camera.width = 64;
  s.camera.height = 48;
  s.environment = SmoothEnvironment();
  RenderSettings rs;
  rs.spp = 1;
  const Frame f = *Render(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const glm::vec3 want =
          s.environment->Lookup(glm::vec3(glm::normalize(cam.RayDirection(x + 0.5, y + 0.5))));
      const float* p = &f.pixels[(std::size_t(y) * 64 + x) * 4];
      ASSERT_EQ(p[0], want.r);
      ASSERT_EQ(p[1], want.g);
      ASSERT_EQ(p[2], want.b);
      ASSERT_EQ(p[3], 0.0f);  // no coverage
    }
}

TEST(RenderScene, BackgroundSumsEverySamplesLookup) {
  // 4 samples a pixel, a turned environment, a sphere covering some tiles and not others (the
  // renderer's empty-tile path and its row path): a pixel that met nothing is the mean of the
  // environment along its samples' view rays, summed in sample order, bit for bit.
  Scene s = MirrorSphereScene(96, 72);
  auto env = std::make_shared<Environment>(*s.environment);
  env->rotation = glm::dmat3(glm::dvec3(0.36, 0.48, -0.8), glm::dvec3(-0.8, 0.6, 0),
                             glm::dvec3(0.48, 0.64, 0.6));
  s.environment = env;
  RenderSettings rs;
  rs.spp = 4;
  rs.tile = 16;
  const Frame f = *Render(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  int background = 0;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) {
      const float* p = &f.pixels[(std::size_t(y) * 96 + x) * 4];
      if (p[3] != 0) continue;
      glm::vec3 sum(0);
      for (int k = 0; k < 4; ++k) {
        const CameraSample c = SampleAt(x, y, k, 4);
        sum += env->Lookup(glm::vec3(ViewRay(cam, c.x, c.y)));
      }
      ASSERT_EQ(p[0], sum.r * 0.25f) << x << "," << y;
      ASSERT_EQ(p[1], sum.g * 0.25f) << x << "," << y;
      ASSERT_EQ(p[2], sum.b * 0.25f) << x << "," << y;
      ++background;
    }
  EXPECT_GT(background, 96 * 72 / 3);
  EXPECT_LT(background, 96 * 72);
}

TEST(RenderScene, MirrorSphereMatchesAnalyticReflection) {
  Scene s = MirrorSphereScene(96, 96);
  s.objects.pop_back();  // the sphere alone
  RenderSettings rs;
  rs.spp = 1;
  const Frame f = *Render(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0, worst = 0;
  int n = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      // The true sphere: intersect, reflect about the true normal, look up the same map.
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const glm::dvec3 o = cam.position;
      const double b = glm::dot(o, d), c = glm::dot(o, o) - 1, disc = b * b - c;
      if (disc < 0) continue;
      const glm::dvec3 p = o + (-b - std::sqrt(disc)) * d;
      const glm::dvec3 nrm = glm::normalize(p);
      if (-glm::dot(nrm, d) < 0.3) continue;  // skip the silhouette, where tessellation shows
      const glm::dvec3 r = d - 2 * glm::dot(d, nrm) * nrm;
      const glm::vec3 want = s.environment->Lookup(glm::vec3(r));
      const float* px = &f.pixels[(std::size_t(y) * 96 + x) * 4];
      ASSERT_EQ(px[3], 1.0f);
      for (int k = 0; k < 3; ++k) {
        const double err = std::abs(px[k] - want[k]);
        sum += err;
        worst = std::max(worst, err);
        ++n;
      }
    }
  ASSERT_GT(n, 3 * 2000);
  // Icosphere with 6 subdivisions, smooth normals: mean error below 0.2% of the map's range
  // (0..3), worst below 1%.
  EXPECT_LT(sum / n, 0.006);
  EXPECT_LT(worst, 0.03);
}

TEST(RenderScene, NearestSurfaceWinsWhateverTheOrder) {
  Scene s;
  s.camera.width = 32;
  s.camera.height = 32;
  auto near_box = *mesh::Box({1, 1, 1});
  auto far_box = *mesh::Box({1, 1, 1});
  for (auto& p : far_box.positions) p += glm::dvec3(0, 0, -2);
  s.objects.push_back(MakeObject("far", far_box, Emissive{{0, 1, 0}, 1, {}}));
  s.objects.push_back(MakeObject("near", near_box, Emissive{{1, 0, 0}, 1, {}}));
  RenderSettings rs;
  rs.spp = 1;
  const Frame a = *Render(s, rs);
  std::swap(s.objects[0], s.objects[1]);
  const Frame b = *Render(s, rs);
  const std::size_t centre = (std::size_t(16) * 32 + 16) * 4;
  EXPECT_EQ(a.pixels[centre + 0], 1.0f);
  EXPECT_EQ(a.pixels[centre + 1], 0.0f);
  EXPECT_EQ(b.pixels[centre + 0], 1.0f);
  EXPECT_EQ(b.pixels[centre + 1], 0.0f);
}

TEST(RenderScene, FloorCrossingTheCameraPlaneIsClipped) {
  Scene s;
  s.camera.position = {0, 1, 0};
  s.camera.look_at = {0, 0.5, -5};
  s.camera.width = 64;
  s.camera.height = 48;
  mesh::TriangleMesh floor;
  floor.positions = {{-100, 0, -100}, {100, 0, -100}, {100, 0, 100}, {-100, 0, 100}};
  floor.faces = {{0, 2, 1}, {0, 3, 2}};
  s.objects.push_back(MakeObject("floor", floor, Emissive{{1, 1, 1}, 1, {}}));
  RenderSettings rs;
  rs.spp = 4;
  const Frame f = *Render(s, rs);
  // Every pixel of the bottom row sees the floor fully; the top row does not see it.
  for (int x = 0; x < 64; ++x) {
    EXPECT_EQ(f.pixels[(std::size_t(47) * 64 + x) * 4 + 3], 1.0f);
    EXPECT_EQ(f.pixels[(std::size_t(0) * 64 + x) * 4 + 3], 0.0f);
  }
}

TEST(RenderScene, SolidsSeenFromOutsideDropTheirBackFaces) {
  // A mirror sphere, a diffuse torus and an emissive box, solids, over the environment: marked
  // solid they rasterize about half their triangles and render bit for bit the same, AOVs
  // included; seen from inside the sphere's box, or as glass that reads its exit layer,
  // nothing is dropped.
  Scene s;
  s.camera.position = {0.3, 0.8, 5};
  s.camera.width = 96;
  s.camera.height = 72;
  s.environment = test::LatLongEnvironment(64, 32, [](const glm::dvec3& d) {
    return glm::vec3(0.5f + 0.4f * float(d.y), 0.4f + 0.3f * float(d.x), 0.3f);
  });
  s.objects.push_back(MakeObject("ball", *mesh::Sphere(1, 4), Mirror{}));
  mesh::TriangleMesh torus = *mesh::Torus(0.8, 0.25, 48, 24);
  for (auto& p : torus.positions) p += glm::dvec3(1.6, -0.4, -1);
  s.objects.push_back(MakeObject("torus", torus, Diffuse{}));
  mesh::TriangleMesh box = *mesh::Box({0.8, 0.8, 0.8});
  for (auto& p : box.positions) p += glm::dvec3(-1.7, 0.2, -0.5);
  s.objects.push_back(MakeObject("box", box, Emissive{{1, 0.5, 0.2}, 1, {}}));
  RenderSettings rs;
  rs.spp = 4;
  rs.aov_depth = rs.aov_normal = rs.aov_id = true;
  auto render = [&](const Scene& scene, RenderStats* stats) { return *Render(scene, rs, stats); };
  RenderStats all, culled;
  const Frame ref = render(s, &all);
  Scene solid = s;
  for (Object& o : solid.objects) o.solid = true;
  const Frame f = render(solid, &culled);
  ASSERT_EQ(f.pixels.size(), ref.pixels.size());
  EXPECT_EQ(std::memcmp(f.pixels.data(), ref.pixels.data(), f.pixels.size() * sizeof(float)), 0);
  EXPECT_LT(double(culled.rasterized), 0.6 * double(all.rasterized));
  EXPECT_GT(double(culled.rasterized), 0.3 * double(all.rasterized));
  // From inside the ball: its inside is what the camera sees.
  solid.camera.position = s.camera.position = {0, 0, 0.5};
  solid.camera.look_at = s.camera.look_at = {0, 0, -1};
  RenderStats inside_all, inside_solid;
  const Frame g = render(s, &inside_all), h = render(solid, &inside_solid);
  EXPECT_EQ(std::memcmp(g.pixels.data(), h.pixels.data(), g.pixels.size() * sizeof(float)), 0);
  EXPECT_GT(inside_solid.rasterized, 0);
  // Glass with its own lens reads no exit layer: it drops them too, bit for bit the same.
  Scene lens = solid;
  lens.camera = Scene{}.camera;
  lens.camera.position = {0.3, 0.8, 5};
  lens.camera.width = 96;
  lens.camera.height = 72;
  {
    Glass g;
    g.lens = LensSource::user;
    g.model = RenderModel::thin;
    g.object_lens = {1.0, -1.0, 2.0, glm::dvec3(0, 0, -1), glm::dvec3(0, 0, 1)};
    lens.objects[0].material = g;
  }
  RenderStats lens_solid, lens_all;
  const Frame ls = render(lens, &lens_solid);
  lens.objects[0].solid = false;
  const Frame la = render(lens, &lens_all);
  EXPECT_EQ(std::memcmp(ls.pixels.data(), la.pixels.data(), ls.pixels.size() * sizeof(float)), 0);
  EXPECT_LT(lens_solid.rasterized, lens_all.rasterized);
  // Glass with the lattice of lenses keeps its back faces (its exit layer).
  Scene glass = solid;
  glass.camera = Scene{}.camera;
  glass.camera.position = {0.3, 0.8, 5};
  glass.camera.width = 96;
  glass.camera.height = 72;
  for (Object& o : glass.objects) o.material = Glass{};
  RenderStats glass_solid;
  render(glass, &glass_solid);
  for (Object& o : glass.objects) o.solid = false;
  RenderStats glass_all;
  render(glass, &glass_all);
  EXPECT_EQ(glass_solid.rasterized, glass_all.rasterized);
}

TEST(RenderScene, BitIdenticalForAnyThreadCountAndTileSize) {
  const Scene s = MirrorSphereScene(80, 60);
  RenderSettings rs;
  rs.spp = 4;
  rs.aov_depth = rs.aov_normal = rs.aov_id = true;
  rs.threads = 1;
  rs.tile = 32;
  const Frame ref = *Render(s, rs);
  for (const auto& [threads, tile] : {std::pair{2, 32}, {2, 7}, {1, 1}, {2, 64}, {0, 16}}) {
    rs.threads = threads;
    rs.tile = tile;
    const Frame f = *Render(s, rs);
    ASSERT_EQ(f.pixels.size(), ref.pixels.size());
    EXPECT_EQ(std::memcmp(f.pixels.data(), ref.pixels.data(), f.pixels.size() * sizeof(float)), 0)
        << threads << " threads, tile " << tile;
  }
}

TEST(RenderScene, RegionsPasteIntoTheFullImage) {
  const Scene s = MirrorSphereScene(70, 50);
  RenderSettings rs;
  rs.spp = 2;
  const Frame full = *Render(s, rs);
  std::vector<float> pasted(full.pixels.size(), -1.0f);
  const int nc = full.channels();
  for (const Region& r : {Region{0, 0, 33, 20}, Region{33, 0, 70, 20}, Region{0, 20, 70, 50}}) {
    rs.region = r;
    const Frame f = *Render(s, rs);
    EXPECT_EQ(f.full_width, 70);
    for (int y = 0; y < r.height(); ++y)
      std::memcpy(&pasted[((std::size_t(r.y0 + y) * 70) + r.x0) * nc],
                  &f.pixels[std::size_t(y) * r.width() * nc], sizeof(float) * r.width() * nc);
  }
  EXPECT_EQ(std::memcmp(pasted.data(), full.pixels.data(), pasted.size() * sizeof(float)), 0);
}

TEST(RenderScene, SettingsAreChecked) {
  const Scene s = MirrorSphereScene(16, 16);
  RenderSettings rs;
  rs.spp = 0;
  EXPECT_FALSE(Render(s, rs));
  rs.spp = 1;
  rs.region = Region{0, 0, 17, 16};
  EXPECT_FALSE(Render(s, rs));
  rs.region = Region{4, 4, 4, 8};
  EXPECT_FALSE(Render(s, rs));
  rs.region.reset();
  rs.tile = 0;
  EXPECT_FALSE(Render(s, rs));
}

TEST(RenderScene, SamplePositionsAreStratifiedAndDeterministic) {
  for (int spp : {1, 2, 4, 6, 9, 16}) {
    std::vector<glm::dvec2> pts;
    for (int k = 0; k < spp; ++k) {
      const glm::dvec2 u = SamplePosition(12, 34, k, spp);
      EXPECT_EQ(u, SamplePosition(12, 34, k, spp));
      EXPECT_GE(u.x, 0.0);
      EXPECT_LT(u.x, 1.0);
      EXPECT_GE(u.y, 0.0);
      EXPECT_LT(u.y, 1.0);
      pts.push_back(u);
    }
    if (spp == 4) {
      // One sample per quadrant.
      int q[4] = {0, 0, 0, 0};
      for (const auto& u : pts) q[(u.x >= 0.5) + 2 * (u.y >= 0.5)]++;
      for (int k = 0; k < 4; ++k) EXPECT_EQ(q[k], 1);
    }
  }
  EXPECT_NE(SamplePosition(1, 2, 0, 4), SamplePosition(2, 1, 0, 4));
}

}  // namespace
}  // namespace lensmap::render
