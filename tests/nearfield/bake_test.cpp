// Tests of the near field: the probe faces' cameras, baked distances against closed forms, the
// plan (what bakes and what does not), mirrors and glass looking up the floor, determinism.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "env_test_util.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "mesh/primitives.h"
#include "nearfield/bake.h"
#include "render/pipeline.h"
#include "render/raster.h"
#include "render/renderer.h"

namespace lensmap::nearfield {
namespace {

using scene::Object;
using scene::Scene;

mesh::TriangleMesh Translated(mesh::TriangleMesh m, const glm::dvec3& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

// A courtyard-free environment: a smooth function of direction.
std::shared_ptr<const scene::Environment> SkyEnvironment() {
  return test::LatLongEnvironment(64, 32, [](const glm::dvec3& d) {
    return glm::vec3(0.5f + 0.4f * float(d.y), 0.05f, 0.2f + 0.1f * float(d.x));
  });
}

TEST(NearFieldBake, FaceCamerasLookAlongTheCubeTexels) {
  for (int size : {1, 4, 7}) {
    for (int face = 0; face < 6; ++face) {
      const FaceCamera fc = ProbeFaceCamera(face, size, {0.5, -2, 3}, 1e-3);
      auto cam = scene::MakeCameraFrame(fc.camera);
      ASSERT_TRUE(cam);
      for (int row = 0; row < size; ++row)
        for (int col = 0; col < size; ++col) {
          const glm::dvec3 ray = glm::normalize(cam->RayDirection(col + 0.5, row + 0.5));
          const int texel_col = fc.flip_columns ? size - 1 - col : col;
          const glm::dvec3 texel =
              glm::normalize(envmap::CubeTexelToDirection(face, texel_col, row, size));
          EXPECT_LT(glm::length(ray - texel), 1e-12) << face << " " << col << " " << row;
        }
    }
  }
}

// The inside of a box [-1, 1] x [-0.5, 0.5] x [-2, 2] seen from an off-centre probe point: each
// texel's distance is the ray's exit from the box, in closed form.
TEST(NearFieldBake, DistancesInsideABoxAreAnalytic) {
  Scene s;
  s.environment = SkyEnvironment();
  s.objects.push_back(scene::MakeObject(
      "ball", Translated(*mesh::Sphere(0.05, 2), {0.2, 0.1, -0.3}), scene::Mirror{}));
  s.objects.push_back(
      scene::MakeObject("room", *mesh::Box({2, 1, 4}), scene::Diffuse{glm::vec3(0.5f), {}}));
  ProbePlan plan;
  plan.object = 0;
  plan.center = {0.2, 0.1, -0.3};
  plan.face_size = 32;
  auto probe = BakeProbe(s, plan, {});
  ASSERT_TRUE(probe) << probe.error().message;
  const glm::dvec3 half(1, 0.5, 2);
  auto exit_distance = [&](const glm::dvec3& dir) {
    const glm::dvec3 d = glm::normalize(dir);
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
      if (d[a] != 0) t = std::min(t, ((d[a] > 0 ? half[a] : -half[a]) - plan.center[a]) / d[a]);
    return t;
  };
  // The rasterizer snaps vertices to 1/kSubpixel of a pixel: each texel's distance lies within
  // the analytic distances of the directions within that much of the texel centre (and float's
  // rounding); the centre's own distance is within a few 1e-4 of it at grazing walls.
  const double eps = 1.0 / (double(render::kSubpixel) * 32);
  int outside = 0;
  double worst = 0;
  for (int face = 0; face < 6; ++face)
    for (int row = 0; row < 32; ++row)
      for (int col = 0; col < 32; ++col) {
        const double s0 = (col + 0.5) / 32, t0 = (row + 0.5) / 32;
        const double t = exit_distance(envmap::CubeTexelToDirection(face, s0, t0));
        double lo = t, hi = t;
        for (int i = -1; i <= 1; ++i)
          for (int j = -1; j <= 1; ++j) {
            const double tij =
                exit_distance(envmap::CubeTexelToDirection(face, s0 + i * eps, t0 + j * eps));
            lo = std::min(lo, tij);
            hi = std::max(hi, tij);
          }
        const double z = probe->map.texel(face, col, row)[3];
        outside += z < lo * (1 - 1e-6) || z > hi * (1 + 1e-6);
        worst = std::max(worst, std::abs(z - t) / t);
      }
  EXPECT_EQ(outside, 0);
  EXPECT_LT(worst, 1e-3);
}

TEST(NearFieldBake, TexelsThatSeeTheEnvironmentAreInfinitelyFar) {
  Scene s;
  s.environment = SkyEnvironment();
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(0.5, 3), scene::Mirror{}));
  s.objects.push_back(scene::MakeObject("floor", Translated(*mesh::Box({40, 0.1, 40}), {0, -1, 0}),
                                        scene::Diffuse{}));
  auto plans = PlanProbes(s, {});
  ASSERT_TRUE(plans);
  ASSERT_EQ(plans->size(), 1u);
  auto probe = BakeProbe(s, (*plans)[0], {});
  ASSERT_TRUE(probe);
  const int n = probe->map.size;
  // Straight up: the environment (and its radiance); straight down: the floor at 0.95.
  int face, col, row;
  envmap::DirectionToCubeTexel({0, 1, 0}, n, &face, &col, &row);
  const float* up = probe->map.texel(face, col, row);
  EXPECT_TRUE(std::isinf(up[3]));
  const glm::vec3 sky = s.environment->Lookup(
      glm::vec3(glm::normalize(envmap::CubeTexelToDirection(face, col, row, n))));
  EXPECT_NEAR(up[0], sky.r, 1e-6);
  envmap::DirectionToCubeTexel({0, -1, 0}, n, &face, &col, &row);
  EXPECT_NEAR(probe->map.texel(face, col, row)[3], 0.95, 0.95 * 1e-3);
}

// A baked probe carries its acceleration data (scene::MakeDistanceProbe), and lookups with it
// are those without it.
TEST(NearFieldBake, BakedProbesCarryTheirAccelerationData) {
  Scene s;
  s.environment = SkyEnvironment();
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(0.5, 3), scene::Mirror{}));
  s.objects.push_back(scene::MakeObject("floor", Translated(*mesh::Box({40, 0.1, 40}), {0, -1, 0}),
                                        scene::Diffuse{}));
  ProbePlan plan;
  plan.face_size = 24;
  auto probe = BakeProbe(s, plan, {});
  ASSERT_TRUE(probe);
  EXPECT_EQ(probe->acceleration.size, 24);
  scene::DistanceProbe bare;
  bare.center = probe->center;
  bare.map = probe->map;
  int hits = 0;
  for (int k = 0; k < 500; ++k) {
    const double a = 0.37 * k, b = 0.11 * k;
    const glm::dvec3 p(0.4 * std::cos(a), 0.4 * std::sin(b), 0.4 * std::sin(a));
    const glm::dvec3 dir(std::cos(b) * std::cos(a), -std::abs(std::sin(0.7 * k)), std::sin(b));
    const scene::ProbeLookup x = scene::TraceProbe(*probe, p, dir);
    const scene::ProbeLookup y = scene::TraceProbe(bare, p, dir);
    hits += x.hit == scene::ProbeHit::surface;
    ASSERT_EQ(x.hit, y.hit) << k;
    ASSERT_EQ(std::memcmp(&x.point, &y.point, sizeof x.point), 0) << k;
    ASSERT_EQ(std::memcmp(&x.radiance, &y.radiance, sizeof x.radiance), 0) << k;
  }
  EXPECT_GT(hits, 250);
}

TEST(NearFieldPlan, GlassAndMirrorsAloneBakeNothing) {
  Scene s;
  s.environment = SkyEnvironment();
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(1, 3), scene::Glass{}));
  auto plans = PlanProbes(s, {});
  ASSERT_TRUE(plans);
  EXPECT_TRUE(plans->empty());
  // With a floor: one probe, at the bounding-box centre, face size 256.
  s.objects.push_back(scene::MakeObject("floor", Translated(*mesh::Box({4, 0.1, 4}), {0, -1.05, 0}),
                                        scene::Diffuse{}));
  plans = PlanProbes(s, {});
  ASSERT_TRUE(plans);
  ASSERT_EQ(plans->size(), 1u);
  EXPECT_EQ((*plans)[0].object, 0u);
  EXPECT_EQ((*plans)[0].face_size, scene::kDefaultProbeFaceSize);
  EXPECT_LT(glm::length((*plans)[0].center), 1e-12);
  // Off per object, off by force, and a probe point and face size of the object's own.
  s.objects[0].near_field.mode = scene::NearFieldMode::off;
  EXPECT_TRUE(PlanProbes(s, {})->empty());
  s.objects[0].near_field = {scene::NearFieldMode::automatic, 64, glm::dvec3(0, 0.5, 0)};
  EXPECT_EQ((*PlanProbes(s, {}))[0].face_size, 64);
  EXPECT_EQ((*PlanProbes(s, {}))[0].center, glm::dvec3(0, 0.5, 0));
  NearFieldRequest off;
  off.force = scene::NearFieldMode::off;
  EXPECT_TRUE(PlanProbes(s, off)->empty());
  s.objects[0].near_field.face_size = scene::kMaxProbeFaceSize + 1;
  EXPECT_FALSE(PlanProbes(s, {}));
}

// A mirror ball above an emissive floor whose colour is a ramp in x: every reflected ray that
// meets the floor sees the ramp at its analytic hit point (the ball's exact sphere, reflect,
// the plane y = -1.199).
TEST(NearFieldRender, MirrorBallShowsTheFloorWhereTheReflectedRayMeetsIt) {
  Scene s;
  s.environment = SkyEnvironment();
  s.camera.position = {0, 0.3, 4};
  s.camera.look_at = {0, -0.3, 0};
  s.camera.width = 64;
  s.camera.height = 64;
  s.camera.vfov_deg = 35;
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(1, 6), scene::Mirror{}));
  // The floor: a fine grid (per-vertex colour is not a thing; an emissive texture is).
  auto plate = *mesh::Plate(40, 40, 0.001);
  std::vector<float> ramp(256 * 3);
  for (int i = 0; i < 256; ++i) {
    ramp[i * 3 + 0] = (i + 0.5f) / 256;
    ramp[i * 3 + 1] = 0.25f;
    ramp[i * 3 + 2] = 0.5f;
  }
  scene::Emissive em;
  em.texture.texture = *scene::Texture::Make(256, 1, 3, ramp);
  em.texture.sampler.filter = scene::TextureFilter::bilinear;
  em.texture.sampler.wrap_u = em.texture.sampler.wrap_v = scene::TextureWrap::clamp;
  // The plate lies in z = 0 (x, y in [-20, 20]): turn it to y = -1.2, u along x.
  for (auto& p : plate.positions) p = {p.x, -1.2 + p.z, -p.y};
  for (auto& n : plate.normals) n = {n.x, n.z, -n.y};
  s.objects.push_back(scene::MakeObject("floor", plate, em));
  ASSERT_TRUE(plate.has_uvs());

  NearFieldRequest request;
  request.face_size = 256;
  auto report = BakeProbes(s, request, {});
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_EQ(report->probes.size(), 1u);
  render::RenderSettings rs;
  rs.spp = 1;
  render::RenderStats stats;
  auto frame = render::Render(s, rs, &stats);
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_GT(stats.probe_hits, 0);
  auto cam = *scene::MakeCameraFrame(s.camera);
  int checked = 0;
  double worst = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const glm::dvec3 o = cam.position;
      const double b = glm::dot(o, d), c = glm::dot(o, o) - 1, disc = b * b - c;
      if (disc < 0.05) continue;  // off the ball or near its rim (tessellation)
      const glm::dvec3 p = o + (-b - std::sqrt(disc)) * d;
      const glm::dvec3 r = glm::reflect(d, p);
      if (r.y > -0.1) continue;  // the environment, or grazing the floor
      const glm::dvec3 hit = p + ((-1.199 - p.y) / r.y) * r;
      if (std::abs(hit.x) > 19 || std::abs(hit.z) > 19) continue;
      const double expect = (hit.x + 20) / 40;  // the ramp's red at the hit
      const float red = frame->pixels[(std::size_t(y) * 64 + x) * 4];
      worst = std::max(worst, std::abs(red - expect));
      ++checked;
    }
  EXPECT_GT(checked, 100);
  // The tessellated sphere's normals and the probe's 256 texels a face: within 2% of the ramp.
  EXPECT_LT(worst, 0.02);
}

// Renders a glass ball and a mirror ball on a textured floor with the near field.
Scene FloorScene() {
  Scene s;
  s.environment = SkyEnvironment();
  s.camera.position = {0, 1.5, 5};
  s.camera.look_at = {0, 0.5, 0};
  s.camera.width = 48;
  s.camera.height = 32;
  s.objects.push_back(scene::MakeObject("glass", Translated(*mesh::Sphere(0.7, 4), {-0.8, 0.7, 0}),
                                        scene::Glass{}));
  s.objects.push_back(scene::MakeObject("mirror", Translated(*mesh::Sphere(0.5, 4), {0.9, 0.5, 0}),
                                        scene::Mirror{}));
  s.objects.push_back(scene::MakeObject("floor", Translated(*mesh::Box({6, 0.1, 6}), {0, -0.05, 0}),
                                        scene::Diffuse{{0.2f, 0.7f, 0.3f}, {}}));
  s.objects.back().material = scene::Emissive{{0.2f, 0.7f, 0.3f}, 1, {}};
  return s;
}

TEST(NearFieldRender, BitIdenticalAcrossThreadsAndTiles) {
  Scene a = FloorScene();
  Scene b = FloorScene();
  NearFieldRequest request;
  request.face_size = 24;
  ASSERT_TRUE(BakeProbes(a, request, {scene::RenderModel::paraxial, 1}));
  ASSERT_TRUE(BakeProbes(b, request, {scene::RenderModel::paraxial, 2}));
  ASSERT_EQ(a.objects[0].probe->map.faces, b.objects[0].probe->map.faces);
  render::RenderSettings r1, r2;
  r1.threads = 1;
  r1.tile = 32;
  r2.threads = 2;
  r2.tile = 5;
  for (auto model : {scene::RenderModel::exact, scene::RenderModel::paraxial,
                     scene::RenderModel::thin, scene::RenderModel::none}) {
    r1.model = r2.model = model;
    auto f1 = render::Render(a, r1), f2 = render::Render(b, r2);
    ASSERT_TRUE(f1 && f2);
    ASSERT_EQ(f1->pixels.size(), f2->pixels.size());
    EXPECT_EQ(0, std::memcmp(f1->pixels.data(), f2->pixels.data(), f1->pixels.size() * 4));
  }
}

TEST(NearFieldRender, TheFloorShowsInGlassAndMirror) {
  Scene with = FloorScene();
  const Scene without = FloorScene();
  NearFieldRequest request;
  request.face_size = 32;
  auto report = BakeProbes(with, request, {});
  ASSERT_TRUE(report);
  EXPECT_EQ(report->probes.size(), 2u);  // the glass and the mirror; not the floor
  render::RenderSettings rs;
  rs.spp = 1;  // (one surface a pixel)
  rs.aov_id = true;
  render::RenderStats stats;
  auto f1 = render::Render(with, rs, &stats), f0 = render::Render(without, rs);
  ASSERT_TRUE(f1 && f0);
  EXPECT_GT(stats.probe_lookups, 0);
  EXPECT_GT(stats.probe_hits, 0);
  // The green floor now shows in both (G > R): in the mirror's lower half, in the glass's
  // upper half (the ball inverts what is behind it). Without the probes the sky (R = 0.5 + 0.4 y,
  // G = 0.05) is all they can show.
  const int ch = f1->channels();
  int greener[2] = {0, 0}, pixels[2] = {0, 0};
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 48; ++x) {
      const float* p1 = &f1->pixels[(std::size_t(y) * 48 + x) * ch];
      const float* p0 = &f0->pixels[(std::size_t(y) * 48 + x) * ch];
      EXPECT_FALSE(p0[1] > p0[0] && (p0[4] == 1 || p0[4] == 2));
      const int id = int(p1[4]);
      if (id == 1 || id == 2) {
        pixels[id - 1]++;
        greener[id - 1] += p1[1] > p1[0];
      }
    }
  EXPECT_GT(greener[0], pixels[0] / 6);
  EXPECT_GT(greener[1], pixels[1] / 6);
}

}  // namespace
}  // namespace lensmap::nearfield
