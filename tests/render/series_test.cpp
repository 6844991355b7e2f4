// Tests of the series of lenses (depth-peeled glass): a thick-walled hollow sphere against an
// analytic four-interface trace, glass standing apart, the layer limit, single objects unchanged,
// thin shells at a hollow object's silhouette, the object lens's paraxial fallback.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>
#include <limits>

#include "env_test_util.h"
#include "mesh/cavity.h"
#include "mesh/primitives.h"
#include "optics/interface.h"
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

// The shell (radii 1 and 0.8, subdivisions 6) from (0, 0, 4), size x size pixels, exact, one
// sample per pixel, directions recorded; Offset(x, y): the pixel ray's distance from the centre.
// The hollow sphere (inner radius 0.8) under the sky, seen from 4 units away in a square image.
Scene HollowSphereScene(int size, int subdivisions) {
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 4};
  s.camera.width = s.camera.height = size;
  s.camera.vfov_deg = 35;
  s.objects.push_back(HollowSphere(0.8, subdivisions));
  return s;
}

struct ShellRender {
  Scene scene;
  Frame frame;
  RenderStats stats;
  CameraFrame cam;

  // With `principal`, the shell's principal curvatures (k1 = k2 = H, any tangent).
  explicit ShellRender(int size, bool principal = false) {
    scene = HollowSphereScene(size, 6);
    if (principal) {
      Object& o = scene.objects.back();
      for (std::size_t i = 0; i < o.curvature.size(); ++i) {
        const glm::dvec3 n = o.mesh.normals[i];
        const glm::dvec3 t =
            glm::cross(n, std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
        o.principal.push_back({o.curvature[i], o.curvature[i], glm::vec3(glm::normalize(t))});
      }
    }
    RenderSettings rs;
    rs.spp = 1;
    rs.model = RenderModel::exact;
    rs.record_directions = true;
    frame = *Render(scene, rs, &stats);
    cam = *MakeCameraFrame(scene.camera);
  }
  glm::dvec3 View(int x, int y) const { return glm::normalize(cam.RayDirection(x + 0.5, y + 0.5)); }
  double Offset(int x, int y) const {
    const double b = glm::dot(cam.position, View(x, y));
    return std::sqrt(std::max(0.0, glm::dot(cam.position, cam.position) - b * b));
  }
};

// The angle in degrees between two directions.
double AngleDeg(const glm::dvec3& a, const glm::dvec3& b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180 /
         M_PI;
}

TEST(Series, HollowSphereMatchesTheAnalyticFourInterfaceTrace) {
  const ShellRender r(64);
  const Frame& f = r.frame;
  const RenderStats& stats = r.stats;
  EXPECT_GT(stats.series_samples, 500);
  EXPECT_EQ(stats.series_cut, 0);
  const CameraFrame& cam = r.cam;
  double sum = 0;
  int n = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const glm::dvec3 v = r.View(x, y);
      // Rays that cross all four walls, away from the inner sphere's rim (tessellation).
      if (r.Offset(x, y) > 0.7) continue;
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

TEST(Series, GlassBehindGlassAtQuadricsIsOneSeries) {
  // The same two balls with their principal curvatures (exact at quadrics): one series, and
  // the bent ray meets the second ball wherever it does, as an analytic trace through both.
  Scene s;
  s.environment = Sky();
  s.camera.position = {0.2, 0.1, 6};
  s.camera.width = s.camera.height = 48;
  s.camera.vfov_deg = 20;
  const std::array<glm::dvec3, 2> centre = {glm::dvec3(0), glm::dvec3(-0.2, 0, -2.5)};
  const std::array<double, 2> radius = {0.6, 0.8};
  for (int b = 0; b < 2; ++b) {
    Glass g;
    g.fresnel = false;
    Object ball = MakeObject(b == 0 ? "front" : "back", *mesh::Sphere(radius[b], 5), g);
    for (auto& p : ball.mesh.positions) p += centre[b];
    ball.curvature.assign(ball.mesh.positions.size(), float(1 / radius[b]));
    for (const glm::dvec3& n : ball.mesh.normals)
      ball.principal.push_back({float(1 / radius[b]), float(1 / radius[b]),
                                glm::vec3(glm::cross(n, glm::dvec3(0, 1, 0)))});
    s.objects.push_back(ball);
  }
  RenderSettings rs;
  rs.spp = 1;
  rs.model = RenderModel::exact;
  rs.record_directions = true;
  RenderStats st;
  const Frame f = *Render(s, rs, &st);
  EXPECT_GT(st.series_samples, 200);
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0;
  int n = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::dvec3 v = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      // Analytic: each ball in turn, where the (bent) ray meets it, Snell in and out.
      glm::dvec3 o = cam.position, d = v;
      bool front_hit = false, ok = true;
      for (int b = 0; b < 2 && ok; ++b) {
        glm::dvec3 rel = o - centre[b];
        double bb = glm::dot(rel, d), cc = glm::dot(rel, rel) - radius[b] * radius[b];
        if (bb * bb - cc <= 0 || -bb - std::sqrt(bb * bb - cc) <= 0) continue;
        front_hit = front_hit || b == 0;
        for (int side = 0; side < 2 && ok; ++side) {
          rel = o - centre[b];
          bb = glm::dot(rel, d);
          cc = glm::dot(rel, rel) - radius[b] * radius[b];
          o += (side == 0 ? -bb - std::sqrt(bb * bb - cc) : -bb + std::sqrt(bb * bb - cc)) * d;
          const optics::Interaction<double> r =
              optics::Refract(d * (side == 0 ? 1.0 : 1.5), (o - centre[b]) / radius[b],
                              side == 0 ? 1.0 : 1.5, side == 0 ? 1.5 : 1.0);
          ok = r.status == optics::Status::ok;
          d = glm::normalize(r.s);
        }
      }
      // Rays through the front ball, away from its rim (tessellation).
      const glm::dvec3 to = centre[0] - cam.position;
      const double off = glm::length(to - glm::dot(to, v) * v);
      if (!ok || !front_hit || off > 0.5) continue;
      sum += AngleDeg(glm::dvec3(f.directions[std::size_t(y) * 48 + x]), d);
      ++n;
    }
  ASSERT_GT(n, 200);
  // (Measured 0.025 degrees over 400 pixels; ending the series at the first ball, 13.0
  // against the reference on data/scenes/compare_series_two_balls.json.)
  EXPECT_LT(sum / n, 0.05) << n << " pixels";
}

TEST(Series, TheLayerLimitCutsAndCounts) {
  Scene s = HollowSphereScene(32, 4);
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

// The exact path through a glass shell between concentric spheres (outer radius 1, inner
// `inner`, index nu): refraction, and total internal reflection where Snell has no ray, up to
// 16 interfaces (the reference's default depth), until the ray leaves the outer sphere.
bool TraceShell(glm::dvec3 o, glm::dvec3 d, double inner, double nu, glm::dvec3* out) {
  for (int k = 0; k < 16; ++k) {
    double best = 1e300, radius = 0;
    for (double r : {1.0, inner}) {
      const double b = glm::dot(o, d), c = glm::dot(o, o) - r * r, disc = b * b - c;
      if (disc < 0) continue;
      for (double t : {-b - std::sqrt(disc), -b + std::sqrt(disc)})
        if (t > 1e-9 && t < best) best = t, radius = r;
    }
    if (radius == 0) {
      if (k == 0) return false;
      *out = d;
      return true;
    }
    const double mid = glm::length(o + 0.5 * best * d);  // where the segment runs
    o += best * d;
    glm::dvec3 normal = o / radius;
    const bool outward = glm::dot(normal, d) > 0;
    if (outward) normal = -normal;
    const bool in_glass = mid > inner && mid < 1;
    const double n1 = in_glass ? nu : 1, n2 = in_glass ? 1 : nu;
    const double eta = n1 / n2, cos_i = -glm::dot(normal, d);
    const double q = 1 - eta * eta * (1 - cos_i * cos_i);
    d = q < 0 ? d + 2 * cos_i * normal
              : glm::normalize(eta * d + (eta * cos_i - std::sqrt(q)) * normal);
  }
  return false;
}

TEST(Series, TheCavityIsFoundOnHollowMeshesOnly) {
  // The hollow sphere's cavity: points on its inner sphere (r = 0.8) only.
  const Object hollow = HollowSphere(0.8, 5);
  const mesh::SurfaceSamples samples = mesh::CavitySurface(hollow.mesh, hollow.curvature);
  const std::vector<glm::dvec3>& points = samples.points;
  ASSERT_GT(points.size(), 1000u);
  ASSERT_EQ(samples.normals.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_NEAR(glm::length(points[i]), 0.8, 0.01);
    // The glass's outward normal: into the cavity, toward the centre.
    ASSERT_GT(glm::dot(samples.normals[i], -glm::normalize(points[i])), 0.99);
  }
  const mesh::PointGrid grid(samples);
  EXPECT_TRUE(grid.Enters({0, 0.79, 0}, {0, 0.79, 0}, 0.02));
  EXPECT_FALSE(grid.Enters({0, 0.9, 0}, {0, 0.9, 0}, 0.05));
  EXPECT_FALSE(grid.Enters({0, 0, 0}, {0, 0, 0}, 0.7));  // (no point near: deep inside)
  int within = 0;
  grid.Within({0, 0.8, 0}, 0.05, [&](std::uint32_t i, const glm::dvec3& p) {
    EXPECT_EQ(p, points[i]);
    EXPECT_LT(glm::length(p - glm::dvec3(0, 0.8, 0)), 0.05);
    ++within;
  });
  EXPECT_GT(within, 10);
  ASSERT_TRUE(grid.Nearest({0, 0.9, 0}, {0, 0.8, 0}, 0.05));
  EXPECT_NEAR(glm::length(*grid.Nearest({0, 0.9, 0}, {0, 0.8, 0}, 0.05)), 0.8, 0.01);
  // Entering the cavity, not only passing near its surface: into it from the glass, or along
  // it just inside; a chord of the glass just outside it stays out.
  EXPECT_TRUE(grid.Enters({0, 0.9, 0}, {0, 0.7, 0}, 0.02));
  EXPECT_TRUE(grid.Enters({-0.1, 0.78, 0}, {0.1, 0.78, 0}, 0.02));
  EXPECT_FALSE(grid.Enters({-0.1, 0.81, 0}, {0.1, 0.81, 0}, 0.02));
  EXPECT_FALSE(mesh::PointGrid(points).Enters({0, 0.9, 0}, {0, 0.7, 0}, 0.02));  // no normals
  // A segment not finite, or absurdly long for the step, is refused, not walked.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(grid.Enters({0, 0.9, 0}, {0, nan, 0}, 0.02));
  EXPECT_FALSE(grid.Enters({0, 0.9, 0}, {0, -1e300, 0}, 0.02));
  EXPECT_FALSE(grid.Enters({0, 0.9, 0}, {0, 0.7, 0}, nan));
  // A solid ball and a biconcave lens (concave caps facing the open) wrap none.
  const mesh::TriangleMesh ball = *mesh::Sphere(1, 4);
  EXPECT_TRUE(mesh::CavitySurface(ball, std::vector<float>(ball.positions.size(), 1.0f)).empty());
  mesh::LensShape shape;
  shape.rho1 = -0.6;
  shape.rho2 = 0.6;
  shape.thickness = 0.2;
  shape.diameter = 1.6;
  const mesh::TriangleMesh lens = *mesh::SphericalLens(shape);
  std::vector<float> k;
  for (const glm::dvec3& n : lens.normals) k.push_back(std::abs(n.z) > 0.5 ? -0.6f : 0.625f);
  EXPECT_TRUE(mesh::CavitySurface(lens, k).empty());
}

TEST(Series, ATumblersCavityHoldsItsFlatFloorNotItsRim) {
  // A tumbler (outer radius 0.45 to 0.5, a cavity of radius 0.39 to 0.44 over a solid base
  // 0.1 thick, a flat rim at the top), with its analytic curvature: the cavity's surface is
  // its inner wall and its flat floor, all of it, and none of the rim or the outside.
  mesh::Curvatures k;
  const mesh::TriangleMesh m = *mesh::Revolution(
      {{0, 0}, {0.45, 0}, {0.5, 1.2}, {0.44, 1.2}, {0.39, 0.1}, {0, 0.1}}, 64, 30, &k);
  std::vector<float> mean;
  for (const auto& c : k) mean.push_back(0.5f * (c.k1 + c.k2));
  const mesh::SurfaceSamples cavity = mesh::CavitySurface(m, mean);
  ASSERT_FALSE(cavity.empty());
  int floor = 0, centre = 0;
  for (std::size_t i = 0; i < cavity.points.size(); ++i) {
    const glm::dvec3& p = cavity.points[i];
    const double r = std::hypot(p.x, p.y), h = p.z;  // (the profile's axis is z)
    ASSERT_GT(h, 0.1 - 1e-9) << "below the floor";
    ASSERT_LT(r, 0.44 + 1e-9) << "outside, or on the rim";
    if (h > 1.1) {
      ASSERT_LT(cavity.normals[i].z, 0.99) << "a face of the rim";
    }
    if (std::abs(h - 0.1) < 1e-9 && r < 0.38) {  // (not the wall's lower edge)
      ++floor;
      EXPECT_GT(cavity.normals[i].z, 0.99);  // up, into the cavity
      if (r < 0.1) ++centre;
    }
  }
  EXPECT_GT(floor, 500);
  EXPECT_GT(centre, 20);
  // A path beneath the floor up to its corner stays in the glass; one up through it enters.
  const mesh::PointGrid grid(cavity);
  const double spacing = 2 * mesh::CavitySpacing(std::sqrt(1.0 + 1.0 + 1.44));
  EXPECT_FALSE(grid.Enters({0, -0.3, 0.095}, {0, -0.435, 0.095}, spacing));
  EXPECT_TRUE(grid.Nearest({0, -0.3, 0.095}, {0, -0.3, 0.095}, spacing));  // (near it)
  EXPECT_TRUE(grid.Enters({0, -0.2, 0.05}, {0, -0.2, 0.15}, spacing));
}

TEST(Series, TheRendererUsesTheCavityFoundBeforehand) {
  // Found by the preparation (scene::Object::cavity): the same frame as when the renderer
  // searches itself; marked searched with none found, no wall is a thin shell.
  Scene s = HollowSphereScene(48, 5);
  RenderSettings rs;
  rs.spp = 1;
  rs.model = RenderModel::exact;
  RenderStats searched_here, none;
  const Frame a = *Render(s, rs, &searched_here);
  Object& o = s.objects[0];
  o.cavity = std::make_shared<mesh::PointGrid>(mesh::CavitySurface(o.mesh, o.curvature));
  o.cavity_searched = true;
  const Frame b = *Render(s, rs);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0);
  EXPECT_GT(searched_here.lens_paths[int(LensPath::thin_shell)], 10);
  o.cavity.reset();
  ASSERT_TRUE(Render(s, rs, &none));
  EXPECT_EQ(none.lens_paths[int(LensPath::thin_shell)], 0);
}

TEST(Series, AHollowObjectsWallNearItsSilhouetteIsAThinShell) {
  // View rays that cross only the outer sphere of a shell (offset 0.82..0.97): two spheres
  // make a solid ball of that chord; the true ray bends into the cavity and crosses the wall
  // beyond. Kept straight, they are closer to the analytic trace than the ball lens is.
  const ShellRender r(96);
  const Frame& f = r.frame;
  const RenderStats& stats = r.stats;
  EXPECT_GT(stats.lens_paths[int(LensPath::thin_shell)], 100);
  const CameraFrame& cam = r.cam;
  double shell = 0, ball = 0;
  int n = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const glm::dvec3 v = r.View(x, y);
      const double offset = r.Offset(x, y);
      if (offset < 0.82 || offset > 0.97) continue;
      glm::dvec3 want, solid;
      if (!TraceShell(cam.position, v, 0.8, 1.5, &want)) continue;
      ASSERT_TRUE(TraceConcentric(cam.position, v, {1, 1}, {1.5, 1}, &solid));
      const glm::dvec3 got(f.directions[std::size_t(y) * 96 + x]);
      EXPECT_LT(AngleDeg(got, v), 1e-4);  // the direction kept
      shell += AngleDeg(got, want);
      ball += AngleDeg(solid, want);
      ++n;
    }
  ASSERT_GT(n, 100);
  // (Measured: 27.6 degrees kept straight, 83.0 through the solid ball, over 1352 pixels.)
  EXPECT_LT(shell / n, 0.5 * ball / n) << n << " pixels";
}

TEST(Series, AThinShellsInnerSurfaceReflectsTotallyAtItsSilhouette) {
  // The same chords under exact with principal curvatures: the refracted ray meets the inner
  // sphere beyond its critical angle (offset > 0.8) and leaves through the outer one again. The
  // wall's inner surface, parallel to the outer at the distance to the cavity, reflects it.
  const ShellRender r(96, /*principal=*/true);
  double sum = 0;
  int n = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const double offset = r.Offset(x, y);
      if (offset < 0.82 || offset > 0.97) continue;
      glm::dvec3 want;
      if (!TraceShell(r.cam.position, r.View(x, y), 0.8, 1.5, &want)) continue;
      sum += AngleDeg(glm::dvec3(r.frame.directions[std::size_t(y) * 96 + x]), want);
      ++n;
    }
  ASSERT_GT(n, 100);
  // (Measured 0.014 degrees over 1352 pixels; 27.6 kept straight.)
  EXPECT_LT(sum / n, 0.1);
}

TEST(Series, ConcaveLensesAndSolidBallsAreNotHollow) {
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 4};
  s.camera.width = s.camera.height = 48;
  mesh::LensShape shape;
  shape.rho1 = -0.6;
  shape.rho2 = 0.6;
  shape.thickness = 0.2;
  shape.diameter = 1.6;
  Object lens = MakeObject("biconcave", *mesh::SphericalLens(shape), Glass{});
  // Caps concave (H = -0.6), the rim a cylinder (H = 1 / diameter).
  for (const glm::dvec3& n : lens.mesh.normals)
    lens.curvature.push_back(std::abs(n.z) > 0.5 ? -0.6f : float(1 / shape.diameter));
  s.objects.push_back(lens);
  Object ball = MakeObject("ball", *mesh::Sphere(0.5, 4), Glass{});
  for (auto& p : ball.mesh.positions) p.x += 1.4;
  ball.curvature.assign(ball.mesh.positions.size(), 2.0f);
  s.objects.push_back(ball);
  RenderSettings rs;
  rs.model = RenderModel::exact;
  RenderStats stats;
  ASSERT_TRUE(Render(s, rs, &stats));
  EXPECT_GT(stats.glass_samples, 500);
  EXPECT_EQ(stats.lens_paths[int(LensPath::thin_shell)], 0);
}

TEST(Series, AnObjectLensFallsBackToItsParaxialMatrix) {
  // One lens for a whole flattened ball: the rays near the rim miss its spheres under exact;
  // they take the paraxial model's ray of the same lens, counted, not the straight one.
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, 0, 5};
  s.camera.width = s.camera.height = 48;
  s.camera.vfov_deg = 25;
  Glass g;
  g.lens = LensSource::user;
  g.object_lens = {2.0, -2.0, 0.6, {0, 0, -1}, {0, 0, 0.3}};
  g.fresnel = false;
  mesh::TriangleMesh m = *mesh::Sphere(1, 4);
  for (auto& p : m.positions) p.z *= 0.3;
  s.objects.push_back(MakeObject("flat", m, g));
  RenderSettings rs;
  rs.spp = 1;
  rs.record_directions = true;
  rs.model = RenderModel::exact;
  RenderStats exact;
  const Frame fe = *Render(s, rs, &exact);
  rs.model = RenderModel::paraxial;
  const Frame fp = *Render(s, rs);
  const long long failed =
      exact.fallbacks[int(Fallback::miss)] + exact.fallbacks[int(Fallback::tir)];
  ASSERT_GT(failed, 20);
  // The pixels whose exact ray failed carry the paraxial direction (the straight one only
  // where the paraxial ray fails too: its outgoing transverse component beyond the index).
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  int paraxial = 0, straight = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const std::size_t i = std::size_t(y) * 48 + x;
      if (fe.directions[i] == glm::vec3(0)) continue;
      const glm::dvec3 v = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      if (AngleDeg(glm::dvec3(fe.directions[i]), v) < 1e-3)
        ++straight;
      else
        paraxial += fe.directions[i] == fp.directions[i];
    }
  EXPECT_EQ(paraxial + straight, failed);
  EXPECT_GT(paraxial, failed / 3);  // (measured 592 of 1296)
}

// A rod (radius 0.3, axis y, ends at y = +-1.5) with its principal curvatures (1/r around, 0
// along) on its side and the mean curvature's H = 1/(2r).
Object GlassRod() {
  mesh::TriangleMesh m = *mesh::Revolution({{0, -1.5}, {0.3, -1.5}, {0.3, 1.5}, {0, 1.5}}, 128, 30);
  for (auto* v : {&m.positions, &m.normals})
    for (glm::dvec3& p : *v) p = {p.x, p.z, -p.y};
  Glass g;
  g.fresnel = false;
  Object rod = MakeObject("rod", m, g);
  for (const glm::dvec3& n : rod.mesh.normals) {
    const bool side = std::abs(n.y) < 0.5;
    rod.curvature.push_back(side ? float(1 / 0.6) : 0.0f);
    rod.principal.push_back(
        {side ? float(1 / 0.3) : 0.0f, 0.0f, glm::vec3(glm::cross(glm::dvec3(0, 1, 0), n))});
  }
  return rod;
}

// The rod from (0, camera_y, 4) toward (0, look_y, 0), 64x64 pixels, one sample per pixel: over the
// pixels whose straight ray crosses the side twice between y_lo and y_hi, the mean angle to an
// analytic trace through the cylinder (Snell at its two crossings, in double), the largest change
// of the direction's y component (0 through a cylinder about y) and the samples counted `quadric`.
struct RodMeasure {
  double mean_deg = 0, max_dy = 0;
  long long quadric = 0;
  int pixels = 0;
};

RodMeasure MeasureRod(const Object& rod, RenderModel model, double camera_y = 0.2,
                      double look_y = 0, double y_lo = -1.2, double y_hi = 1.2) {
  Scene s;
  s.environment = Sky();
  s.camera.position = {0, camera_y, 4};
  s.camera.look_at = {0, look_y, 0};
  s.camera.width = s.camera.height = 64;
  s.camera.vfov_deg = 20;
  RenderSettings rs;
  rs.spp = 1;
  rs.model = model;
  rs.record_directions = true;
  s.objects = {rod};
  RenderStats st;
  const Frame f = *Render(s, rs, &st);
  RodMeasure r;
  r.quadric = st.lens_paths[int(LensPath::quadric)];
  const CameraFrame cam = *MakeCameraFrame(s.camera);
  double sum = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const glm::dvec3 v = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      // The straight ray's crossings of the infinite cylinder, both on the side (|y| < 1.2).
      const double a = v.x * v.x + v.z * v.z, b = cam.position.x * v.x + cam.position.z * v.z;
      const double c = glm::dot(glm::dvec2(cam.position.x, cam.position.z),
                                glm::dvec2(cam.position.x, cam.position.z)) -
                       0.09;
      if (b * b - a * c <= 0) continue;
      const double root = std::sqrt(b * b - a * c);
      const double t1 = (-b - root) / a, t2 = (-b + root) / a;
      const double y1 = cam.position.y + t1 * v.y, y2 = cam.position.y + t2 * v.y;
      if (!(y1 > y_lo && y1 < y_hi && y2 > y_lo && y2 < y_hi)) continue;
      // Analytic: Snell at the two crossings of the cylinder, in double.
      glm::dvec3 o2 = cam.position, d = v;
      bool ok = true;
      for (int i = 0; i < 2 && ok; ++i) {
        const double aa = d.x * d.x + d.z * d.z, bb = o2.x * d.x + o2.z * d.z;
        const double cc = o2.x * o2.x + o2.z * o2.z - 0.09, disc = bb * bb - aa * cc;
        if (disc < 0) {
          ok = false;
          break;
        }
        o2 += ((i == 0 ? -1 : 1) * std::sqrt(disc) - bb) / aa * d;
        glm::dvec3 nn = glm::normalize(glm::dvec3(o2.x, 0, o2.z));
        const optics::Interaction<double> r =
            optics::Refract(d * (i == 0 ? 1.0 : 1.5), nn, i == 0 ? 1.0 : 1.5, i == 0 ? 1.5 : 1.0);
        ok = r.status == optics::Status::ok;
        d = glm::normalize(r.s);
      }
      if (!ok) continue;
      const glm::dvec3 got(f.directions[std::size_t(y) * 64 + x]);
      sum += AngleDeg(got, d);
      r.max_dy = std::max(r.max_dy, std::abs(got.y - v.y));
      ++r.pixels;
    }
  r.mean_deg = sum / std::max(r.pixels, 1);
  return r;
}

TEST(Series, AGlassRodRefractsAtItsOsculatingQuadrics) {
  // Under exact, with its principal curvatures the rays through its side match an analytic trace
  // through the cylinder; with the mean curvature's spheres alone they do not.
  Object rod = GlassRod();
  const RodMeasure quadric = MeasureRod(rod, RenderModel::exact);
  rod.principal.clear();
  const RodMeasure spheres = MeasureRod(rod, RenderModel::exact);
  EXPECT_GT(quadric.pixels, 300);
  EXPECT_GT(spheres.pixels, 300);
  EXPECT_GT(quadric.quadric, 300);
  EXPECT_EQ(spheres.quadric, 0);
  // (Measured 0.024 degrees at the quadrics, 21.9 with the spheres.)
  EXPECT_LT(quadric.mean_deg, 0.05);
  EXPECT_GT(spheres.mean_deg, 1.0);
}

TEST(Series, ParaxialAndThinAtAGlassRodBendOneWayOnly) {
  // Paraxial and thin with the rod's principal curvatures: the astigmatic lens (a 4x4 matrix)
  // bends the rays across the rod only, as the cylinder does (the direction's y component kept);
  // the lens of the mean curvature's spheres bends them along it too.
  for (const RenderModel model : {RenderModel::paraxial, RenderModel::thin}) {
    SCOPED_TRACE(int(model));
    Object rod = GlassRod();
    const RodMeasure astigmatic = MeasureRod(rod, model);
    rod.principal.clear();
    const RodMeasure spheres = MeasureRod(rod, model);
    EXPECT_GT(astigmatic.quadric, 300);
    EXPECT_EQ(spheres.quadric, 0);
    EXPECT_LT(astigmatic.max_dy, 1e-6);
    EXPECT_GT(spheres.max_dy, 0.01);
    // (Measured: paraxial 3.17 degrees against 6.49 with the spheres, thin 9.06 against 17.7;
    // the y component kept to 2e-8 against changes of 0.12 and 0.44.)
    EXPECT_LT(astigmatic.mean_deg, spheres.mean_deg);
  }
}

TEST(Series, AHollowObjectsSolidBaseIsNotAThinShell) {
  // A cup: the rod's side (radius 0.3) around a cavity of radius 0.25 over a solid base 0.3
  // thick (y from -1.5 to -1.2). Seen from the base's height, the rays through its side cross
  // solid glass, a cylinder, whose exact trace they match; a thin shell (the test before: the
  // path's middle nearer the cavity than half its length) would keep them straight.
  mesh::TriangleMesh m = *mesh::Revolution(
      {{0, -1.5}, {0.3, -1.5}, {0.3, 1.5}, {0.25, 1.5}, {0.25, -1.2}, {0, -1.2}}, 128, 30);
  for (auto* v : {&m.positions, &m.normals})
    for (glm::dvec3& p : *v) p = {p.x, p.z, -p.y};
  Glass g;
  g.fresnel = false;
  Object cup = MakeObject("cup", m, g);
  for (std::size_t i = 0; i < cup.mesh.positions.size(); ++i) {
    const glm::dvec3 n = cup.mesh.normals[i], p = cup.mesh.positions[i];
    const double r = std::hypot(p.x, p.z);
    const bool side = std::abs(n.y) < 0.5;
    // Outside the side bends away from its normal (convex), inside toward it (concave).
    const double k = side ? (glm::dot(n, glm::dvec3(p.x, 0, p.z)) > 0 ? 1 / r : -1 / r) : 0;
    cup.curvature.push_back(float(k / 2));
    cup.principal.push_back({float(std::max(k, 0.0)), float(std::min(k, 0.0)),
                             glm::vec3(glm::cross(glm::dvec3(0, 1, 0), n))});
  }
  const RodMeasure base = MeasureRod(cup, RenderModel::exact, -1.35, -1.35, -1.45, -1.25);
  EXPECT_GT(base.pixels, 200);
  // (Measured 0.029 degrees; 26.4 as thin shells.)
  EXPECT_LT(base.mean_deg, 0.1);
}

}  // namespace
}  // namespace lensmap::render
