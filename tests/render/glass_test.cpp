// Glass in the rasterizer: every refraction model against analytic and optics-core traces,
// the fallback counters, determinism, no NaN.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>

#include "analytic_sphere.h"
#include "env_test_util.h"
#include "envmap/mapping.h"
#include "mesh/primitives.h"
#include "optics/optics.h"
#include "render/renderer.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

glm::vec3 EnvFunction(const glm::dvec3& d) {
  return glm::vec3(float(0.5 + 0.5 * d.x), float(0.5 + 0.4 * d.y * d.y + 0.1 * d.z),
                   float(1.0 + 2.0 * std::max(0.0, d.y) + 0.5 * d.z));
}

std::shared_ptr<const Environment> LatLongEnv() {
  return test::LatLongEnvironment(1024, 512, EnvFunction);
}

std::shared_ptr<const Environment> CubeEnv(int size) {
  envmap::CubeMap m;
  m.size = size;
  m.channels = 3;
  for (int f = 0; f < 6; ++f) {
    m.faces[f].resize(std::size_t(size) * size * 3);
    for (int r = 0; r < size; ++r)
      for (int c = 0; c < size; ++c) {
        const glm::vec3 v = EnvFunction(envmap::CubeTexelToDirection(f, c, r, size));
        float* p = m.texel(f, c, r);
        p[0] = v.r, p[1] = v.g, p[2] = v.b;
      }
  }
  return *MakeEnvironment(std::move(m), glm::dmat3(1.0), 1.0f);
}

Object GlassSphere(double radius, int subdivisions, Glass g = {}) {
  Object o;
  o.name = "glass";
  o.mesh = *mesh::Sphere(radius, subdivisions);
  o.curvature.assign(o.mesh.positions.size(), float(1 / radius));
  o.material = g;
  return o;
}

Scene BaseScene(int w, int h) {
  Scene s;
  s.camera.position = {0, 0.4, 4};
  s.camera.look_at = {0, 0, 0};
  s.camera.width = w;
  s.camera.height = h;
  s.environment = LatLongEnv();
  return s;
}

const float* Px(const Frame& f, int x, int y) {
  return &f.pixels[(std::size_t(y) * f.region.width() + x) * f.channels()];
}

using test::AnalyticSphere;

TEST(RenderGlass, LocalExactSphereMatchesTheAnalyticTrace) {
  Scene s = BaseScene(96, 96);
  Glass g;
  g.fresnel = false;
  g.model = RenderModel::exact;
  s.objects.push_back(GlassSphere(1.0, 6, g));
  RenderSettings rs;
  rs.spp = 1;
  RenderStats stats;
  const Frame f = *Render(s, rs, &stats);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0, worst = 0;
  int n = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      double cos_i;
      const auto out = AnalyticSphere(cam.position, d, 1.0, 1.5, &cos_i);
      if (!out || cos_i < 0.3) continue;  // off the sphere or near its silhouette
      const glm::vec3 want = s.environment->Lookup(glm::vec3(*out));
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(Px(f, x, y)[k] - want[k]);
        sum += e;
        worst = std::max(worst, e);
        ++n;
      }
    }
  ASSERT_GT(n, 3 * 2000);
  // The osculating spheres are the sphere itself (concentric: the axis follows the ray). The
  // residue is the icosphere's tessellation (subdivisions 6) in the entry/exit points.
  EXPECT_LT(sum / n, 0.01);
  EXPECT_LT(worst, 0.08);
  EXPECT_GT(stats.glass_samples, 2000);
  EXPECT_GT(stats.lens_paths[int(LensPath::concentric)], 0);
  EXPECT_EQ(stats.fallbacks[int(Fallback::no_exit)], 0);
}

// A biconvex lens on the z axis facing the camera, as a mesh and as the optics core's lens.
struct LensSetup {
  Scene scene;
  optics::Lens<double> lens;
  optics::LensFrame<double> frame;
};

LensSetup BiconvexScene(RenderModel model, LensSource source, bool cube_env = false) {
  LensSetup ls;
  ls.scene = BaseScene(80, 80);
  ls.scene.camera.position = {0, 0, 5};
  ls.scene.camera.look_at = {0, 0, 0};
  ls.scene.camera.vfov_deg = 20;
  if (cube_env) ls.scene.environment = CubeEnv(128);
  mesh::LensShape shape;
  shape.rho1 = 0.4;
  shape.rho2 = -0.4;
  shape.thickness = 0.5;
  shape.diameter = 1.6;
  Object o;
  o.name = "lens";
  o.mesh = *mesh::SphericalLens(shape);
  // Light travels toward -z (from the camera at +z): mirror the lens so its first vertex
  // faces the camera at z = +0.25, the second at z = -0.25.
  for (auto& p : o.mesh.positions) p = glm::dvec3(p.x, p.y, 0.25 - p.z);
  for (auto& nm : o.mesh.normals) nm.z = -nm.z;
  for (auto& f : o.mesh.faces) std::swap(f[1], f[2]);
  // Analytic mean curvature: +rho on the caps (convex), 0 on the rim.
  o.curvature.assign(o.mesh.positions.size(), 0.0f);
  for (std::size_t i = 0; i < o.mesh.positions.size(); ++i) {
    if (std::abs(o.mesh.normals[i].z) > 1e-9) o.curvature[i] = float(shape.rho1);
  }
  Glass g;
  g.fresnel = false;
  g.model = model;
  g.lens = source;
  g.object_lens = {shape.rho1, shape.rho2, shape.thickness, {0, 0, -1}, {0, 0, 0.25}};
  o.material = g;
  if (model == RenderModel::mirror && source != LensSource::local)
    o.mirrored_environment = *MakeMirroredEnvironment(*ls.scene.environment, {0, 0, -1});
  ls.scene.objects.push_back(std::move(o));
  ls.lens = {shape.rho1, shape.rho2, shape.thickness, 1.5, 1.0};
  ls.frame = *optics::LensFrame<double>::Make({0, 0, -1}, {0, 0, 0.25});
  return ls;
}

TEST(RenderGlass, UserLensEqualsTheOpticsCorePerPixel) {
  for (RenderModel m : {RenderModel::exact, RenderModel::paraxial, RenderModel::thin}) {
    LensSetup ls = BiconvexScene(m, LensSource::user);
    RenderSettings rs;
    rs.spp = 1;
    rs.record_directions = true;
    const Frame f = *Render(ls.scene, rs);
    ASSERT_EQ(f.directions.size(), std::size_t(80 * 80));
    const CameraFrame cam = *MakeCameraFrame(ls.scene.camera);
    int n = 0;
    for (int y = 0; y < 80; ++y)
      for (int x = 0; x < 80; ++x) {
        if (Px(f, x, y)[3] == 0) continue;
        const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
        const auto t = optics::TraceWorld(ls.lens, optics::Model(int(m)), ls.frame,
                                          optics::Ray<double>{cam.position, d});
        if (t.status != optics::Status::ok) continue;
        const glm::vec3 want = ls.scene.environment->Lookup(glm::vec3(t.direction));
        for (int k = 0; k < 3; ++k) ASSERT_EQ(Px(f, x, y)[k], want[k]) << x << "," << y;
        ASSERT_LT(glm::length(glm::dvec3(f.directions[y * 80 + x]) - t.direction), 1e-6);
        ++n;
      }
    EXPECT_GT(n, 1000);
  }
}

// An object's one lens under exact, where the ray misses its spheres: the paraxial matrix of the
// same lens (Eq. 12) gives the pixel, and exact's failure is counted, once per sample, whether
// the paraxial ray exists or not (the row's traces, RowTracer, and ShadeGlass's agree).
TEST(RenderGlass, AnObjectsLensUnderExactTakesItsParaxialMatrixWhereExactHasNoRay) {
  LensSetup ls = BiconvexScene(RenderModel::exact, LensSource::user);
  // A lens more curved than the mesh it stands for: its spheres end inside the mesh's rim.
  auto& g = std::get<Glass>(ls.scene.objects[0].material);
  g.object_lens.rho1 = ls.lens.rho1 = 1.6;
  g.object_lens.rho2 = ls.lens.rho2 = -1.6;
  RenderSettings rs;
  rs.spp = 1;
  rs.record_directions = true;
  RenderStats st;
  const Frame f = *Render(ls.scene, rs, &st);
  const CameraFrame cam = *MakeCameraFrame(ls.scene.camera);
  long long exact_ok = 0, retried = 0, exact_failed = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      if (Px(f, x, y)[3] == 0) continue;
      const optics::Ray<double> ray{cam.position,
                                    glm::normalize(cam.RayDirection(x + 0.5, y + 0.5))};
      optics::Traced<double> t = optics::TraceWorld(ls.lens, optics::Model::exact, ls.frame, ray);
      if (t.status == optics::Status::ok) {
        ++exact_ok;
      } else {
        ++exact_failed;
        t = optics::TraceWorld(ls.lens, optics::Model::paraxial, ls.frame, ray);
        if (t.status != optics::Status::ok) continue;
        ++retried;
      }
      const glm::vec3 want = ls.scene.environment->Lookup(glm::vec3(t.direction));
      for (int k = 0; k < 3; ++k) ASSERT_EQ(Px(f, x, y)[k], want[k]) << x << "," << y;
      ASSERT_LT(glm::length(glm::dvec3(f.directions[y * 80 + x]) - t.direction), 1e-6);
    }
  EXPECT_GT(exact_ok, 100);
  EXPECT_GT(retried, 50);
  EXPECT_EQ(st.fallbacks[int(Fallback::miss)] + st.fallbacks[int(Fallback::tir)] +
                st.fallbacks[int(Fallback::outside_domain)],
            exact_failed);
}

TEST(RenderGlass, MirrorModelIsThePreMirroredMapsLookupPerPixel) {
  // Procedure 11 for a user lens: the reflection of the view ray about the lens, looked up in
  // the pre-mirrored map, bit for bit (the renderer makes its lookups in batches per map).
  LensSetup ls = BiconvexScene(RenderModel::mirror, LensSource::user);
  RenderSettings rs;
  rs.spp = 1;
  const Frame f = *Render(ls.scene, rs);
  const CameraFrame cam = *MakeCameraFrame(ls.scene.camera);
  const Environment& mirrored = *ls.scene.objects.back().mirrored_environment;
  int n = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      if (Px(f, x, y)[3] == 0) continue;
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const auto t =
          optics::ReflectEquivalentMirror(ls.lens, ls.frame, optics::Ray<double>{cam.position, d});
      if (t.status != optics::Status::ok) continue;
      const glm::vec3 want = mirrored.Lookup(glm::vec3(t.direction));
      for (int k = 0; k < 3; ++k) ASSERT_EQ(Px(f, x, y)[k], want[k]) << x << "," << y;
      ++n;
    }
  EXPECT_GT(n, 1000);
}

TEST(RenderGlass, LocalLensOnTheProceduralLensAgreesWithItsTrueLens) {
  // The lattice of lenses, from the caps' analytic curvature, against the lens itself.
  LensSetup local = BiconvexScene(RenderModel::exact, LensSource::local);
  LensSetup user = BiconvexScene(RenderModel::exact, LensSource::user);
  RenderSettings rs;
  rs.spp = 1;
  const Frame a = *Render(local.scene, rs), b = *Render(user.scene, rs);
  double sum = 0;
  int n = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      // Only the central part of the lens, away from the rim band.
      const double r = std::hypot(x + 0.5 - 40, y + 0.5 - 40);
      if (r > 20) continue;
      for (int k = 0; k < 3; ++k) sum += std::abs(Px(a, x, y)[k] - Px(b, x, y)[k]);
      n += 3;
    }
  ASSERT_GT(n, 3000);
  EXPECT_LT(sum / n, 0.01);
}

TEST(RenderGlass, MirrorEqualsThinUpToTheMapsResampling) {
  // Axis along -z (a cube symmetry): the mirrored map is an exact face permutation, so the
  // two differ only by the bilinear weights computed from r instead of M_n r.
  LensSetup thin = BiconvexScene(RenderModel::thin, LensSource::user, true);
  LensSetup mirror = BiconvexScene(RenderModel::mirror, LensSource::user, true);
  bool exact = false;
  ASSERT_TRUE(MakeMirroredEnvironment(*mirror.scene.environment, {0, 0, -1}, &exact));
  EXPECT_TRUE(exact);
  RenderSettings rs;
  rs.spp = 1;
  rs.record_directions = true;
  const Frame a = *Render(thin.scene, rs), b = *Render(mirror.scene, rs);
  double worst = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i)
    worst = std::max(worst, double(std::abs(a.pixels[i] - b.pixels[i])));
  EXPECT_LT(worst, 1e-5);
  // The recorded refracted directions agree too (M_n r, not the looked-up r).
  for (std::size_t i = 0; i < a.directions.size(); ++i)
    ASSERT_LT(glm::length(a.directions[i] - b.directions[i]), 1e-5f) << i;
  // An oblique axis needs resampling: still close.
  ASSERT_TRUE(MakeMirroredEnvironment(*mirror.scene.environment, {0.3, 0.2, -1}, &exact));
  EXPECT_FALSE(exact);
}

TEST(RenderGlass, NoneIsTheStraightThroughLookup) {
  Scene s = BaseScene(48, 48);
  Glass g;
  g.fresnel = false;
  g.model = RenderModel::none;
  s.objects.push_back(GlassSphere(1.0, 4, g));
  RenderSettings rs;
  rs.spp = 1;
  const Frame f = *Render(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const glm::vec3 want = s.environment->Lookup(glm::vec3(d));
      for (int k = 0; k < 3; ++k) ASSERT_EQ(Px(f, x, y)[k], want[k]);
    }
}

TEST(RenderGlass, PlateOnASlabLeavesDirectionsUnchanged) {
  Scene s = BaseScene(48, 48);
  s.camera.position = {1.5, 1.0, 3};
  Glass g;
  g.fresnel = false;
  g.model = RenderModel::plate;
  Object slab;
  slab.name = "slab";
  slab.mesh = *mesh::Box({2, 2, 0.3});
  slab.curvature.assign(slab.mesh.positions.size(), 0.0f);
  slab.material = g;
  s.objects.push_back(slab);
  RenderSettings rs;
  rs.spp = 1;
  RenderStats stats;
  const Frame f = *Render(s, rs, &stats);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  int n = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      if (Px(f, x, y)[3] == 0) continue;
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const glm::vec3 want = s.environment->Lookup(glm::vec3(d));
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(Px(f, x, y)[k], want[k], 1e-5);
      ++n;
    }
  EXPECT_GT(n, 300);
  EXPECT_GT(stats.lens_paths[int(LensPath::flat)], 0);  // flat faces, handled and counted
}

TEST(RenderGlass, FallbacksAreCounted) {
  RenderSettings rs;
  rs.spp = 1;
  {  // An open mesh: one glass triangle has no exit surface.
    Scene s = BaseScene(32, 32);
    Object tri;
    tri.name = "sheet";
    tri.mesh.positions = {{-2, -2, 0}, {2, -2, 0}, {0, 2, 0}};
    tri.mesh.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
    tri.mesh.faces = {{0, 1, 2}};
    tri.curvature = {0, 0, 0};
    tri.material = Glass{};
    s.objects.push_back(tri);
    RenderStats st;
    ASSERT_TRUE(Render(s, rs, &st));
    EXPECT_GT(st.fallbacks[int(Fallback::no_exit)], 100);
  }
  {  // The camera inside a glass sphere.
    Scene s = BaseScene(32, 32);
    s.camera.position = {0, 0, 0.2};
    s.objects.push_back(GlassSphere(1.0, 3));
    RenderStats st;
    ASSERT_TRUE(Render(s, rs, &st));
    EXPECT_EQ(st.fallbacks[int(Fallback::inside)], 32 * 32);
  }
  {  // A low-index sphere (nu < 1, a bubble): total internal reflection near its rim.
    Scene s = BaseScene(64, 64);
    Glass g;
    g.ior = 0.7f;
    g.model = RenderModel::exact;
    s.objects.push_back(GlassSphere(1.0, 5, g));
    RenderStats st;
    const Frame f = *Render(s, rs, &st);
    EXPECT_GT(st.fallbacks[int(Fallback::tir)], 10);
    for (float v : f.pixels) ASSERT_TRUE(std::isfinite(v));
  }
}

TEST(RenderGlass, EveryModelIsFiniteAndDeterministic) {
  for (RenderModel m : {RenderModel::none, RenderModel::plate, RenderModel::thin,
                        RenderModel::paraxial, RenderModel::exact, RenderModel::mirror}) {
    Scene s = BaseScene(40, 30);
    Glass g;
    g.abbe = 30;
    g.attenuation_color = {0.8f, 0.9f, 0.7f};
    g.attenuation_distance = 1.0f;
    s.objects.push_back(GlassSphere(1.0, 4, g));
    auto box = *mesh::Box({0.8, 0.8, 0.8});
    for (auto& p : box.positions) p += glm::dvec3(0.9, -0.5, 0.8);
    Object b;
    b.name = "box";
    b.mesh = box;
    b.curvature.assign(box.positions.size(), 0.0f);
    b.material = Glass{};
    s.objects.push_back(b);
    RenderSettings rs;
    rs.model = m;
    rs.spp = 4;
    rs.aov_lens = true;
    rs.threads = 1;
    const Frame a = *Render(s, rs);
    rs.threads = 2;
    rs.tile = 7;
    const Frame c = *Render(s, rs);
    for (float v : a.pixels) ASSERT_TRUE(std::isfinite(v));
    ASSERT_EQ(a.pixels.size(), c.pixels.size());
    EXPECT_EQ(std::memcmp(a.pixels.data(), c.pixels.data(), a.pixels.size() * sizeof(float)), 0)
        << int(m);
  }
  Scene s = BaseScene(8, 8);
  s.objects.push_back(GlassSphere(1.0, 2));
  RenderSettings rs;
  rs.model = RenderModel::raytrace;
  EXPECT_FALSE(Render(s, rs));  // the reference is not the rasterizer's
}

}  // namespace
}  // namespace lensmap::render

#include "reference/raytrace.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

TEST(RenderGlass, ExactAgreesWithTheReferenceWhereTheOsculatingSpheresAreExact) {
  // A glass sphere: its osculating spheres are the sphere itself, so the exact two-sphere model
  // and the exact trace through the mesh differ only by the tessellation.
  Scene s = BaseScene(96, 96);
  Glass g;
  g.model = RenderModel::exact;
  s.objects.push_back(GlassSphere(1.0, 6, g));
  RenderSettings rs;
  rs.spp = 1;
  rs.record_directions = true;
  const Frame a = *Render(s, rs);
  reference::RaytraceStats ts;
  const Frame b = *reference::RenderRaytrace(s, rs, {}, nullptr, &ts);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0, angle = 0;
  int n = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      double cos_i;
      if (!AnalyticSphere(cam.position, d, 1.0, 1.5, &cos_i) || cos_i < 0.3) continue;
      for (int k = 0; k < 3; ++k) sum += std::abs(Px(a, x, y)[k] - Px(b, x, y)[k]);
      const glm::vec3 da = a.directions[y * 96 + x], db = ts.exit_direction[y * 96 + x];
      angle += std::acos(std::min(1.0, double(glm::dot(da, db))));
      ++n;
    }
  ASSERT_GT(n, 2000);
  EXPECT_LT(sum / (3 * n), 0.01);  // mean absolute difference, linear RGB (map range 0..3.5)
  EXPECT_LT(angle / n, 2e-3);      // mean angle between the refracted rays, radians
}

TEST(RenderGlass, AbsorptionIsTheReferencesOutsideTheUnitRange) {
  // attenuation_color (0, 1, 2) straight through a sphere (ior 1, no Fresnel) in a grey
  // environment: red is absorbed completely, green passes, and blue (a colour above 1) is not
  // amplified; the reference, tracing the same chords, agrees (scene::Absorption).
  Scene s = BaseScene(48, 48);
  s.environment =
      test::LatLongEnvironment(64, 32, [](const glm::dvec3&) { return glm::vec3(0.5f); });
  Glass g;
  g.ior = 1.0f;
  g.fresnel = false;
  g.model = RenderModel::none;
  g.attenuation_color = {0.0f, 1.0f, 2.0f};
  g.attenuation_distance = 10.0f;  // chords of ~0.2 distances: 1e-30^0.2 is not a float 0
  s.objects.push_back(GlassSphere(1.0, 4, g));
  RenderSettings rs;
  rs.spp = 1;
  const Frame a = *Render(s, rs);
  const Frame b = *reference::RenderRaytrace(s, rs);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  int n = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      double cos_i;
      if (!AnalyticSphere(cam.position, d, 1.0, 1.0, &cos_i) || cos_i < 0.3) continue;
      ++n;
      for (const Frame* f : {&a, &b}) {
        ASSERT_EQ(Px(*f, x, y)[0], 0.0f) << x << "," << y;
        ASSERT_NEAR(Px(*f, x, y)[1], 0.5f, 1e-6) << x << "," << y;
        ASSERT_NEAR(Px(*f, x, y)[2], 0.5f, 1e-6) << x << "," << y;
      }
    }
  EXPECT_GT(n, 200);
}

}  // namespace
}  // namespace lensmap::render
