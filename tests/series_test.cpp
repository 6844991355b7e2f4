// Tests of the series of lenses (depth-peeled glass): a thick-walled hollow sphere against an
// analytic four-interface trace, glass standing apart, the layer limit, single objects unchanged.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>

#include "env_test_util.h"
#include "mesh/primitives.h"
#include "render/renderer.h"

namespace lensmap::render {
namespace {

using namespace scene;

std::shared_ptr<const Environment> Sky() {
  return test::LatLongEnvironment(128, 64, [](const glm::dvec3& d) {
    return glm::vec3(0.5f + 0.4f * float(d.y), 0.4f + 0.3f * float(d.x), 0.3f + 0.2f * float(d.z));
  });
}

// A glass shell: the outer sphere (radius 1) and the inner one (radius `inner`), its faces
// turned so that the solid's normals point into the cavity; the exact curvature per vertex
// (H = 1 outside, -1/inner inside: concave seen from the glass).
Object HollowSphere(double inner, int subdivisions) {
  mesh::TriangleMesh m = *mesh::Sphere(1, subdivisions);
  const mesh::TriangleMesh in = *mesh::Sphere(inner, subdivisions);
  const auto base = std::uint32_t(m.positions.size());
  std::vector<float> curvature(m.positions.size(), 1.0f);
  for (std::size_t i = 0; i < in.positions.size(); ++i) {
    m.positions.push_back(in.positions[i]);
    m.normals.push_back(-in.normals[i]);
    curvature.push_back(float(-1 / inner));
  }
  for (auto f : in.faces) m.faces.push_back({base + f[0], base + f[2], base + f[1]});
  m.uvs.clear();
  m.uv_faces.clear();
  Glass g;
  g.fresnel = false;
  Object o = MakeObject("shell", std::move(m), g);
  o.curvature = std::move(curvature);
  return o;
}

// The exact path of a ray through concentric spheres at the origin (radii in the order met),
// refracting by Snell in double; returns false on a miss or TIR.
bool TraceConcentric(glm::dvec3 o, glm::dvec3 d, const std::vector<double>& radii,
                     const std::vector<double>& n_after, glm::dvec3* out) {
  double n = 1;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const double b = glm::dot(o, d), c = glm::dot(o, o) - radii[i] * radii[i];
    const double disc = b * b - c;
    if (disc < 0) return false;
    const double r = std::sqrt(disc);
    const double t = (-b - r > 1e-12) ? -b - r : -b + r;
    o += t * d;
    glm::dvec3 normal = o / radii[i];
    if (glm::dot(normal, d) > 0) normal = -normal;
    const double eta = n / n_after[i];
    const double cos_i = -glm::dot(normal, d);
    const double k = 1 - eta * eta * (1 - cos_i * cos_i);
    if (k < 0) return false;
    d = glm::normalize(eta * d + (eta * cos_i - std::sqrt(k)) * normal);
    n = n_after[i];
  }
  *out = d;
  return true;
}

TEST(Series, HollowSphereMatchesTheAnalyticFourInterfaceTrace) {
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 4};
  s.camera.width = s.camera.height = 64;
  s.camera.vfov_deg = 35;
  s.objects.push_back(HollowSphere(0.8, 6));
  RenderSettings rs;
  rs.spp = 1;
  rs.model = RenderModel::exact;
  rs.record_directions = true;
  RenderStats stats;
  const Frame f = *Render(s, rs, &stats);
  EXPECT_GT(stats.series_samples, 500);
  EXPECT_EQ(stats.series_cut, 0);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0;
  int n = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const glm::dvec3 v = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      // Rays that cross all four walls, away from the inner sphere's rim (tessellation).
      const double b = glm::dot(cam.position, v);
      const double offset = std::sqrt(std::max(0.0, glm::dot(cam.position, cam.position) - b * b));
      if (offset > 0.7) continue;
      glm::dvec3 want;
      if (!TraceConcentric(cam.position, v, {1, 0.8, 0.8, 1}, {1.5, 1, 1.5, 1}, &want)) continue;
      const glm::dvec3 got(f.directions[std::size_t(y) * 64 + x]);
      sum += std::acos(std::clamp(glm::dot(glm::normalize(got), want), -1.0, 1.0)) * 180 / M_PI;
      ++n;
    }
  ASSERT_GT(n, 300);
  // (Measured 0.0011 degrees; one lens per object, layers = 2, gives 3.8.)
  EXPECT_LT(sum / n, 0.05) << "mean angle over " << n << " pixels";
}

TEST(Series, SingleConvexObjectsAreUnchangedByTheLayerLimit) {
  Scene s;
  s.environment = Sky();
  s.camera.width = s.camera.height = 32;
  Object ball = MakeObject("ball", *mesh::Sphere(1, 4), Glass{});
  ball.curvature.assign(ball.mesh.positions.size(), 1.0f);
  s.objects.push_back(ball);
  RenderSettings a, b;
  a.layers = 2;
  b.layers = 0;
  a.model = b.model = RenderModel::exact;
  RenderStats st;
  const Frame fa = *Render(s, a), fb = *Render(s, b, &st);
  EXPECT_EQ(st.series_samples, 0);
  EXPECT_EQ(0, std::memcmp(fa.pixels.data(), fb.pixels.data(), fa.pixels.size() * 4));
}

TEST(Series, GlassStandingApartIsNotASeries) {
  // Two balls in a row: each its own lens (what lies beyond the first is the near field's).
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 6};
  s.camera.width = s.camera.height = 32;
  s.camera.vfov_deg = 20;
  for (double z : {0.0, -2.5}) {
    Object ball = MakeObject(z == 0 ? "front" : "back", *mesh::Sphere(0.8, 4), Glass{});
    for (auto& p : ball.mesh.positions) p.z += z;
    ball.curvature.assign(ball.mesh.positions.size(), float(1 / 0.8));
    s.objects.push_back(ball);
  }
  RenderSettings rs;
  rs.model = RenderModel::exact;
  RenderStats st;
  const Frame f = *Render(s, rs, &st);
  EXPECT_GT(st.glass_samples, 0);
  EXPECT_EQ(st.series_samples, 0);
  for (float v : f.pixels) ASSERT_TRUE(std::isfinite(v));
}

TEST(Series, TheLayerLimitCutsAndCounts) {
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 4};
  s.camera.width = s.camera.height = 32;
  s.camera.vfov_deg = 35;
  s.objects.push_back(HollowSphere(0.8, 4));
  RenderSettings rs;
  rs.model = RenderModel::exact;
  rs.layers = 3;
  RenderStats st;
  const Frame f = *Render(s, rs, &st);
  EXPECT_GT(st.series_cut, 0);
  EXPECT_LE(st.series_cut, st.series_samples);
  for (float v : f.pixels) ASSERT_TRUE(std::isfinite(v));
  rs.layers = 0;
  RenderStats all;
  ASSERT_TRUE(Render(s, rs, &all));
  EXPECT_EQ(all.series_cut, 0);
  EXPECT_EQ(all.series_samples, st.series_samples);
}

}  // namespace
}  // namespace lensmap::render
