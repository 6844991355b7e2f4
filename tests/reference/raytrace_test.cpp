// Tests of the exact reference (lib/reference): the Fresnel reflectance, the renderer's
// conventions (background, a mirror sphere against render::Render), a glass icosphere against
// an analytic trace through the true sphere as it is subdivided, absorption, dispersion, total
// internal reflection, the Fresnel split, determinism and degenerate input.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "env_test_util.h"
#include "envmap/mapping.h"
#include "mesh/primitives.h"
#include "optics/interface.h"
#include "reference/raytrace.h"
#include "render/renderer.h"

namespace lensmap::reference {
namespace {

using optics::FresnelDielectric;
using render::Frame;
using render::RenderSettings;
using scene::Diffuse;
using scene::Emissive;
using scene::Environment;
using scene::Glass;
using scene::Mirror;
using scene::Scene;

// ---- Fresnel ----------------------------------------------------------------------------------

TEST(ReferenceFresnel, KnownValues) {
  EXPECT_NEAR(FresnelDielectric(1.0, 1.5), 0.04, 1e-15);
  EXPECT_NEAR(FresnelDielectric(1.0, 1 / 1.5), 0.04, 1e-15);
  EXPECT_NEAR(FresnelDielectric(-1.0, 1.5), 0.04, 1e-15);  // either side of the normal
  EXPECT_EQ(FresnelDielectric(0.0, 1.5), 1.0);             // grazing
  EXPECT_EQ(FresnelDielectric(1.0, 1.0), 0.0);             // no interface
  EXPECT_EQ(FresnelDielectric(0.5, 1.0), 0.0);
  // Leaving glass beyond the critical angle asin(1/1.5) = 41.8 degrees: total reflection.
  EXPECT_EQ(FresnelDielectric(std::cos(45 * M_PI / 180), 1 / 1.5), 1.0);
  EXPECT_LT(FresnelDielectric(std::cos(40 * M_PI / 180), 1 / 1.5), 1.0);
  // Brewster's angle atan(1.5): r_p = 0, F = r_s^2 / 2.
  const double tb = std::atan(1.5), ci = std::cos(tb), ct = std::sin(tb);
  const double rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
  EXPECT_NEAR(FresnelDielectric(ci, 1.5), 0.5 * rs * rs, 1e-15);
  // Bad input: never NaN.
  EXPECT_EQ(FresnelDielectric(0.5, 0.0), 1.0);
  EXPECT_EQ(FresnelDielectric(std::nan(""), 1.5), 1.0);
  EXPECT_EQ(FresnelDielectric(0.5, std::nan("")), 1.0);
  EXPECT_EQ(FresnelDielectric(2.0, 1.5), FresnelDielectric(1.0, 1.5));  // clamped
  EXPECT_NEAR(FresnelDielectric(0.7f, 1.5f), float(FresnelDielectric(0.7, 1.5)), 1e-6f);
}

TEST(ReferenceFresnel, ReciprocalAndMonotonic) {
  for (double eta : {1.01, 1.33, 1.5, 2.4}) {
    double prev = 1.0;
    for (int i = 1; i <= 200; ++i) {
      const double ci = i / 200.0;
      const double f = FresnelDielectric(ci, eta);
      EXPECT_LE(f, prev + 1e-15) << eta << " " << ci;  // falls toward normal incidence
      prev = f;
      // Reciprocity: the same interface crossed the other way has the same reflectance.
      const double ct = std::sqrt(1 - (1 - ci * ci) / (eta * eta));
      EXPECT_NEAR(FresnelDielectric(ct, 1 / eta), f, 1e-12) << eta << " " << ci;
    }
  }
}

// ---- Scenes -----------------------------------------------------------------------------------

// A smooth, colourful lat-long environment (no seams): a function of direction.
glm::vec3 EnvFunction(const glm::dvec3& d) {
  return glm::vec3(float(0.5 + 0.5 * d.x), float(0.5 + 0.4 * d.y * d.y + 0.1 * d.z),
                   float(1.0 + 2.0 * std::max(0.0, d.y)));
}

std::shared_ptr<const Environment> MakeEnv(bool constant) {
  if (constant) {
    return test::LatLongEnvironment(512, 256, [](const glm::dvec3&) { return glm::vec3(1); });
  }
  return test::LatLongEnvironment(512, 256, EnvFunction);
}

std::shared_ptr<const Environment> SmoothEnvironment() {
  static const std::shared_ptr<const Environment> env = MakeEnv(false);
  return env;
}

Scene BaseScene(int width, int height) {
  Scene s;
  s.camera.position = {0, 0.3, 4};
  s.camera.look_at = {0, 0, 0};
  s.camera.width = width;
  s.camera.height = height;
  s.environment = SmoothEnvironment();
  return s;
}

Scene GlassSphereScene(int width, int height, int subdivisions, Glass glass = {}) {
  Scene s = BaseScene(width, height);
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(1.0, subdivisions), glass));
  return s;
}

Glass GlassOf(float ior, float abbe = 0) {
  Glass g;
  g.ior = ior;
  g.abbe = abbe;
  return g;
}

bool AllFinite(const Frame& f) {
  for (float v : f.pixels)
    if (!std::isfinite(v)) return false;
  return true;
}

// The stats a render reports: its wall and CPU seconds (render --json's "seconds" and
// "cpu_seconds"), both measured, the CPU time at least the rendering threads' share.
TEST(ReferenceScene, ReportsItsWallAndCpuSeconds) {
  Scene s = GlassSphereScene(96, 72, 4, GlassOf(1.5f));
  RenderSettings rs;
  rs.spp = 4;
  rs.threads = 1;
  render::RenderStats stats;
  ASSERT_TRUE(RenderRaytrace(s, rs, {}, &stats).ok());
  EXPECT_GT(stats.seconds, 0);
  EXPECT_GT(stats.cpu_seconds, 0);
}

// ---- Conventions: the renderer's ---------------------------------------------------------------

TEST(ReferenceScene, BackgroundIsBitIdenticalToTheRenderer) {
  Scene s = BaseScene(64, 48);
  RenderSettings rs;
  rs.spp = 4;
  rs.aov_depth = rs.aov_normal = rs.aov_id = true;
  const Frame want = *render::Render(s, rs);
  const Frame got = *RenderRaytrace(s, rs);
  EXPECT_EQ(got.channel_names, want.channel_names);
  EXPECT_EQ(got.full_width, 64);
  ASSERT_EQ(got.pixels.size(), want.pixels.size());
  EXPECT_EQ(std::memcmp(got.pixels.data(), want.pixels.data(), got.pixels.size() * sizeof(float)),
            0);
}

// Where the ray (o, d) enters the box [lo, hi]: the unit normal of the face it enters by and
// whether the entry point is at least `margin` inside that face's edges (false when the ray
// starts inside); nullopt on a miss.
struct BoxEntry {
  glm::dvec3 normal{0};
  bool inside_face = false;
};
std::optional<BoxEntry> EnterBox(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo,
                                 const glm::dvec3& hi, double margin) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    if (a > t0) t0 = a, axis = k;
    t1 = std::min(t1, b);
  }
  if (!(t0 <= t1)) return std::nullopt;
  BoxEntry e;
  if (axis < 0) return e;  // starts inside
  e.normal[axis] = d[axis] > 0 ? -1 : 1;
  const glm::dvec3 q = o + t0 * d;
  e.inside_face = true;
  for (int k = 0; k < 3; ++k)
    if (k != axis) e.inside_face = e.inside_face && q[k] > lo[k] + margin && q[k] < hi[k] - margin;
  return e;
}

TEST(ReferenceScene, MirrorSphereAndDiffuseBoxMatchTheRenderer) {
  Scene s = BaseScene(128, 96);
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(1.0, 6), Mirror{}));
  auto box = *mesh::Box({0.6, 0.6, 0.6});
  const glm::dvec3 box_centre(0.9, -0.6, 0.6);
  for (auto& p : box.positions) p += box_centre;
  s.objects.push_back(scene::MakeObject("box", std::move(box), Diffuse{{0.8f, 0.3f, 0.2f}, {}}));
  RenderSettings rs;
  rs.spp = 4;
  rs.aov_depth = rs.aov_normal = rs.aov_id = true;
  const Frame want = *render::Render(s, rs);
  const Frame got = *RenderRaytrace(s, rs);
  ASSERT_EQ(got.channel_names, want.channel_names);
  ASSERT_EQ(got.pixels.size(), want.pixels.size());
  const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);
  const int nc = got.channels(), w = 128, h = 96;
  // The reference traces the mirror's reflection, the rasterizer looks it up in the
  // environment: they differ where the reflected ray (from the pixel centre, with the pixel's
  // mean normal) may meet the box, grown by 0.1 for the spread of the pixel's samples, and
  // next to such pixels (mixed ones: the box's id, some samples on the ball). There the
  // reference shows the box's face (checked away from its edges).
  const glm::dvec3 half(0.3);
  std::vector<bool> sees_box(std::size_t(w) * h, false);
  int on_face = 0;
  double box_err = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* a = &got.pixels[(std::size_t(y) * w + x) * nc];
      if (a[3] < 1 || a[8] != 1) continue;  // full pixels of the ball (ids count from 1)
      const glm::dvec3 v = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const glm::dvec3 p = cam.position + v * (double(a[4]) / glm::dot(v, cam.forward));
      const glm::dvec3 r = optics::Reflect(v, glm::normalize(glm::dvec3(a[5], a[6], a[7])));
      if (!EnterBox(p, r, box_centre - half - 0.1, box_centre + half + 0.1, 0)) continue;
      sees_box[std::size_t(y) * w + x] = true;
      const auto e = EnterBox(p, r, box_centre - half, box_centre + half, 0.05);
      if (!e || !e->inside_face) continue;
      ++on_face;
      const glm::vec3 face =
          scene::ShadeOpaqueColor(s, s.objects[1].material, r, e->normal, nullptr);
      for (int k = 0; k < 3; ++k) box_err = std::max(box_err, double(std::abs(a[k] - face[k])));
    }
  double sum = 0, depth_err = 0, normal_err = 0;
  int n = 0, partial = 0, id_diff = 0, worse = 0, excluded = 0;
  for (std::size_t i = 0; i < got.pixels.size() / nc; ++i) {
    const float* a = &got.pixels[i * nc];
    const float* b = &want.pixels[i * nc];
    if (a[3] != b[3] || a[3] < 1) {  // silhouette pixels: coverage may differ by a sample
      partial += a[3] != b[3];
      continue;
    }
    depth_err = std::max(depth_err, double(std::abs(a[4] - b[4])));
    for (int k = 5; k < 8; ++k) normal_err = std::max(normal_err, double(std::abs(a[k] - b[k])));
    id_diff += a[8] != b[8];
    const int x = int(i % w), y = int(i / w);
    bool near_box = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        near_box = near_box || (x + dx >= 0 && x + dx < w && y + dy >= 0 && y + dy < h &&
                                sees_box[std::size_t(y + dy) * w + x + dx]);
    if (near_box) {
      ++excluded;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const double e = std::abs(a[k] - b[k]);
      sum += e;
      worse += e > 1e-3;
      ++n;
    }
  }
  ASSERT_GT(n + 3 * excluded, 3 * 4000);
  std::printf(
      "mirror/diffuse vs render::Render: mean %.3g, share > 1e-3 %.3g, partial %d, depth "
      "%.3g, normal %.3g; %d pixels where the mirror may show the box left out (%d on a face: "
      "error %.3g)\n",
      sum / n, double(worse) / n, partial, depth_err, normal_err, excluded, on_face, box_err);
  // Same triangles, same normals: only the rasterizer's 1/256-pixel vertex snapping differs.
  EXPECT_LT(sum / n, 2e-5);
  EXPECT_LT(double(worse) / n, 0.01);
  EXPECT_LT(partial, 200);  // the silhouettes' pixels, ~1.5% of the image
  EXPECT_LT(depth_err, 1e-3);
  EXPECT_LT(normal_err, 2e-3);
  EXPECT_EQ(id_diff, 0);
  EXPECT_GT(on_face, 50);
  EXPECT_LT(box_err, 1e-5);  // every sample on one face: that face's constant colour
}

TEST(ReferenceScene, UvOfGlassMatchesTheRenderer) {
  // The uv AOV counts every sample on a mesh with texture coordinates, glass as opaque.
  const Scene s = GlassSphereScene(48, 48, 4);
  ASSERT_TRUE(s.objects[0].mesh.has_uvs());
  RenderSettings rs;
  rs.spp = 1;
  rs.aov_uv = true;
  const Frame want = *render::Render(s, rs);
  const Frame got = *RenderRaytrace(s, rs);
  ASSERT_EQ(got.channel_names, want.channel_names);
  ASSERT_EQ(got.channel_names[4], "uv.U");
  const int nc = got.channels();
  int n = 0;
  for (std::size_t i = 0; i < got.pixels.size() / nc; ++i) {
    const float* a = &got.pixels[i * nc];
    const float* b = &want.pixels[i * nc];
    if (a[3] < 1 || b[3] < 1) continue;
    // Away from the seam (u = 0 = 1) and the poles, where neighbouring faces' uvs jump.
    if (b[4] < 0.05f || b[4] > 0.95f || b[5] < 0.05f || b[5] > 0.95f) continue;
    ++n;
    EXPECT_NEAR(a[4], b[4], 1e-3) << i;
    EXPECT_NEAR(a[5], b[5], 1e-3) << i;
  }
  EXPECT_GT(n, 400);
}

TEST(ReferenceScene, RaysBeyondEmbreesRangeMeetNothing) {
  // A camera 3e18 from the origin: its rays start beyond the float range Embree accepts
  // (+-1.844e18, RayHit::valid, asserted by its intersectors). They meet nothing: the render
  // succeeds, every sample is the background, every value finite.
  Scene s = GlassSphereScene(16, 12, 2);
  s.camera.position = {0, 0, 3e18};
  RenderSettings rs;
  rs.spp = 1;
  const Expected<Frame> f = RenderRaytrace(s, rs);
  ASSERT_TRUE(f) << f.error().message;
  for (std::size_t i = 0; i < f->pixels.size(); ++i) ASSERT_TRUE(std::isfinite(f->pixels[i]));
  for (std::size_t i = 3; i < f->pixels.size(); i += std::size_t(f->channels()))
    EXPECT_EQ(f->pixels[i], 0.0f);  // no coverage
}

TEST(ReferenceScene, SettingsAreChecked) {
  const Scene s = GlassSphereScene(16, 16, 2);
  RenderSettings rs;
  RaytraceOptions opt;
  opt.max_depth = 0;
  EXPECT_FALSE(RenderRaytrace(s, rs, opt));
  opt.max_depth = 2000;
  EXPECT_FALSE(RenderRaytrace(s, rs, opt));
  opt = {};
  opt.split_min_weight = std::nan("");
  EXPECT_FALSE(RenderRaytrace(s, rs, opt));
  opt = {};
  rs.spp = 0;
  EXPECT_FALSE(RenderRaytrace(s, rs, opt));
  rs.spp = 1;
  rs.region = render::Region{0, 0, 17, 16};
  EXPECT_FALSE(RenderRaytrace(s, rs, opt));
  rs.region = render::Region{4, 4, 8, 12};
  const Frame f = *RenderRaytrace(s, rs, opt);
  EXPECT_EQ(f.pixels.size(), std::size_t(4 * 8 * 4));
  Scene bad = s;
  bad.camera.look_at = bad.camera.position;
  EXPECT_FALSE(RenderRaytrace(bad, rs, opt));
}

// ---- Glass against the true sphere -------------------------------------------------------------

struct TrueSphere {
  bool hit = false;
  double cos_i = 0;
  glm::vec3 color{0};
  glm::dvec3 exit{0};
};

// Exact trace through the sphere |p| = 1: refract in, the chord, refract out (a sphere has no
// total internal reflection for rays from outside), Fresnel at the entry, Beer-Lambert.
TrueSphere TraceTrueSphere(const Environment& env, const glm::dvec3& o, const glm::dvec3& d,
                           double ior, bool fresnel, const glm::dvec3& sigma) {
  TrueSphere r;
  const double b = glm::dot(o, d), c = glm::dot(o, o) - 1, disc = b * b - c;
  if (disc < 0) return r;
  r.hit = true;
  const glm::dvec3 p = o + (-b - std::sqrt(disc)) * d;
  const glm::dvec3 n = glm::normalize(p);
  r.cos_i = -glm::dot(d, n);
  const double f = fresnel ? FresnelDielectric(r.cos_i, ior) : 0.0;
  const glm::dvec3 refl = d - 2 * glm::dot(d, n) * n;
  const glm::dvec3 in = glm::normalize(optics::Refract(d, -n, 1.0, ior).s);
  const double chord = -2 * glm::dot(p, in);
  const glm::dvec3 q = p + chord * in;
  const auto out = optics::Refract(in * ior, glm::normalize(q), ior, 1.0);
  r.exit = glm::normalize(out.s);
  glm::vec3 t;
  for (int k = 0; k < 3; ++k) t[k] = float(std::exp(-sigma[k] * chord));
  r.color =
      float(f) * env.Lookup(glm::vec3(refl)) + float(1 - f) * t * env.Lookup(glm::vec3(r.exit));
  return r;
}

struct SphereError {
  double mean_abs = 0, worst_abs = 0, mean_angle = 0, worst_angle = 0;
  int pixels = 0;
};

// Reference render (spp 1, pixel centres) of a glass icosphere against the true sphere, on
// pixels whose true cosine of incidence is at least 0.3 (the silhouette is left out).
SphereError GlassSphereError(int subdivisions, const Glass& glass, RaytraceStats* stats_out) {
  const Scene s = GlassSphereScene(128, 128, subdivisions, glass);
  RenderSettings rs;
  rs.spp = 1;
  RaytraceOptions opt;
  opt.dispersion = false;
  RaytraceStats stats;
  const Frame f = *RenderRaytrace(s, rs, opt, nullptr, &stats);
  const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);
  glm::dvec3 sigma(0);
  if (glass.attenuation_distance > 0)
    for (int k = 0; k < 3; ++k)
      sigma[k] = -std::log(double(glass.attenuation_color[k])) / glass.attenuation_distance;
  SphereError e;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x) {
      const glm::dvec3 d = glm::normalize(cam.RayDirection(x + 0.5, y + 0.5));
      const TrueSphere t =
          TraceTrueSphere(*s.environment, cam.position, d, glass.ior, glass.fresnel, sigma);
      if (!t.hit || t.cos_i < 0.3) continue;
      const float* px = &f.pixels[(std::size_t(y) * 128 + x) * 4];
      EXPECT_EQ(px[3], 1.0f);
      for (int k = 0; k < 3; ++k) {
        const double err = std::abs(px[k] - t.color[k]);
        e.mean_abs += err;
        e.worst_abs = std::max(e.worst_abs, err);
      }
      const glm::dvec3 exit(stats.exit_direction[std::size_t(y) * 128 + x]);
      const double angle = std::acos(std::clamp(glm::dot(glm::normalize(exit), t.exit), -1.0, 1.0));
      e.mean_angle += angle;
      e.worst_angle = std::max(e.worst_angle, angle);
      ++e.pixels;
    }
  e.mean_abs /= 3.0 * e.pixels;
  e.mean_angle /= e.pixels;
  if (stats_out) *stats_out = std::move(stats);
  return e;
}

TEST(ReferenceGlass, IcosphereConvergesToTheTrueSphere) {
  Glass glass;
  glass.ior = 1.5f;
  glass.fresnel = true;
  double prev_abs = 1e9, prev_angle = 1e9;
  SphereError last;
  for (int sub : {3, 4, 5, 6}) {
    RaytraceStats stats;
    const SphereError e = GlassSphereError(sub, glass, &stats);
    ASSERT_GT(e.pixels, 5000);
    EXPECT_LT(e.mean_abs, 0.4 * prev_abs) << "subdivisions " << sub;
    EXPECT_LT(e.mean_angle, 0.4 * prev_angle) << "subdivisions " << sub;
    // A true sphere has no total internal reflection for rays from outside; the facets near
    // the silhouette have a little.
    EXPECT_LT(stats.tir, stats.glass_samples / 100);
    EXPECT_LT(stats.depth_exceeded, 10);
    prev_abs = e.mean_abs;
    prev_angle = e.mean_angle;
    last = e;
    std::printf(
        "subdivisions %d: mean |error| %.3g worst %.3g, mean exit angle %.3g rad worst %.3g"
        " (%d pixels)\n",
        sub, e.mean_abs, e.worst_abs, e.mean_angle, e.worst_angle, e.pixels);
  }
  // Subdivision 6 (81920 triangles), smooth normals; the map's values span 0..3. Reached:
  // mean 1.4e-5, worst 1.4e-4; exit angle mean 5.2e-5 rad, worst 2.7e-4 rad (each falling
  // ~4x per subdivision: the facets' deviation from the sphere goes as the edge squared).
  EXPECT_LT(last.mean_abs, 3e-5);
  EXPECT_LT(last.worst_abs, 3e-4);
  EXPECT_LT(last.mean_angle, 1e-4);
  EXPECT_LT(last.worst_angle, 5e-4);
}

TEST(ReferenceGlass, AbsorptionFollowsBeerLambert) {
  Glass glass;
  glass.ior = 1.33f;
  glass.fresnel = false;
  glass.attenuation_color = {0.9f, 0.5f, 0.2f};
  glass.attenuation_distance = 0.7f;
  const SphereError e = GlassSphereError(6, glass, nullptr);
  EXPECT_LT(e.mean_abs, 2e-4);
  EXPECT_LT(e.worst_abs, 3e-3);
}

TEST(ReferenceGlass, IndexOneIsInvisible) {
  Scene s = GlassSphereScene(64, 48, 3, GlassOf(1.0f));
  RenderSettings rs;
  rs.spp = 2;
  const Frame f = *RenderRaytrace(s, rs);
  s.objects.clear();
  const Frame bg = *render::Render(s, rs);
  double worst = 0;
  for (std::size_t i = 0; i < f.pixels.size(); ++i)
    if (i % 4 != 3) worst = std::max(worst, double(std::abs(f.pixels[i] - bg.pixels[i])));
  EXPECT_LT(worst, 1e-4);
}

TEST(ReferenceGlass, CameraInsideTheGlassLooksOutThroughIt) {
  // Camera at the centre of an absorbing sphere of index 1: every ray leaves through the
  // surface at distance ~1 (the icosphere's facets lie within 1 - cos(edge/2) of it).
  Glass glass = GlassOf(1.0f);
  glass.attenuation_color = {0.5f, 0.25f, 1.0f};
  glass.attenuation_distance = 1.0f;
  Scene s = GlassSphereScene(48, 36, 6, glass);
  s.camera.position = {0, 0, 0};
  s.camera.look_at = {0.2, 0.1, -1};
  RenderSettings rs;
  rs.spp = 1;
  RaytraceStats st;
  const Frame f = *RenderRaytrace(s, rs, {}, nullptr, &st);
  EXPECT_EQ(st.glass_samples, 48 * 36);
  EXPECT_EQ(st.tir, 0);
  const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);
  double worst = 0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::vec3 env =
          s.environment->Lookup(glm::vec3(glm::normalize(cam.RayDirection(x + 0.5, y + 0.5))));
      const glm::vec3 want = env * glm::vec3(0.5f, 0.25f, 1.0f);
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst,
                         double(std::abs(f.pixels[(std::size_t(y) * 48 + x) * 4 + k] - want[k])));
    }
  EXPECT_LT(worst, 2e-4);
}

TEST(ReferenceGlass, DispersionSeparatesTheChannels) {
  Glass glass;
  glass.ior = 1.6f;
  glass.abbe = 20;
  const Scene s = GlassSphereScene(64, 64, 4, glass);
  RenderSettings rs;
  rs.spp = 1;
  RaytraceOptions opt;
  RaytraceStats with, without;
  const Frame a = *RenderRaytrace(s, rs, opt, nullptr, &with);
  opt.dispersion = false;
  const Frame b = *RenderRaytrace(s, rs, opt, nullptr, &without);
  Scene s0 = s;
  std::get<Glass>(s0.objects[0].material).abbe = 0;
  const Frame c = *RenderRaytrace(s0, rs);
  // Off: the same as no dispersion at all.
  EXPECT_EQ(std::memcmp(b.pixels.data(), c.pixels.data(), b.pixels.size() * sizeof(float)), 0);
  // On: red and blue move, green (n_d) and the exit directions (of the n_d trace) stay.
  double dr = 0, dg = 0, db = 0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 4) {
    dr += std::abs(a.pixels[i] - b.pixels[i]);
    dg += std::abs(a.pixels[i + 1] - b.pixels[i + 1]);
    db += std::abs(a.pixels[i + 2] - b.pixels[i + 2]);
  }
  EXPECT_GT(dr, 1.0);
  EXPECT_GT(db, 1.0);
  EXPECT_EQ(dg, 0.0);
  EXPECT_EQ(with.exit_direction, without.exit_direction);
  // Two more traces of 3 rays: inside, out, and the entry's reflection.
  EXPECT_EQ(with.rays - with.glass_samples * 2 * 3, without.rays);
}

// ---- Total internal reflection, depth, split ---------------------------------------------------

// A glass cube turned so that the camera sees three faces: light entering one face meets the
// adjacent faces beyond the critical angle (90 - 41.8 > 41.8 degrees for ior 1.5).
Scene GlassCubeScene(float ior) {
  Scene s = BaseScene(64, 64);
  auto box = *mesh::Box({1.2, 1.2, 1.2});
  const double a = 0.6, ca = std::cos(a), sa = std::sin(a);
  for (auto* v : {&box.positions, &box.normals})
    for (auto& p : *v) p = {ca * p.x + sa * p.z, p.y, -sa * p.x + ca * p.z};
  for (auto& p : box.positions) p = {p.x, ca * p.y - sa * p.z, sa * p.y + ca * p.z};
  for (auto& p : box.normals) p = {p.x, ca * p.y - sa * p.z, sa * p.y + ca * p.z};
  s.objects.push_back(scene::MakeObject("cube", std::move(box), GlassOf(ior)));
  return s;
}

TEST(ReferenceGlass, TotalInternalReflectionIsCounted) {
  RenderSettings rs;
  rs.spp = 1;
  RaytraceStats high, one;
  const Frame f = *RenderRaytrace(GlassCubeScene(1.5f), rs, {}, nullptr, &high);
  EXPECT_TRUE(AllFinite(f));
  EXPECT_GT(high.glass_samples, 500);
  EXPECT_GT(high.tir, high.glass_samples / 4);
  EXPECT_EQ(high.shading_fallbacks, 0);  // flat faces: the smooth normal is the geometric one
  (void)*RenderRaytrace(GlassCubeScene(1.0f), rs, {}, nullptr, &one);
  EXPECT_EQ(one.tir, 0);
  EXPECT_EQ(one.glass_samples, high.glass_samples);
}

TEST(ReferenceGlass, MaxDepthStopsPathsAndIsCounted) {
  RenderSettings rs;
  rs.spp = 1;
  RaytraceOptions opt;
  opt.max_depth = 1;  // the entry only: every glass path stops at its exit
  RaytraceStats st;
  const Frame f = *RenderRaytrace(GlassSphereScene(32, 32, 3), rs, opt, nullptr, &st);
  EXPECT_TRUE(AllFinite(f));
  EXPECT_GT(st.glass_samples, 0);
  EXPECT_EQ(st.depth_exceeded, st.glass_samples);
  opt.max_depth = 2;
  (void)*RenderRaytrace(GlassSphereScene(32, 32, 3), rs, opt, nullptr, &st);
  EXPECT_EQ(st.depth_exceeded, 0);
}

TEST(ReferenceGlass, FresnelSplitConservesEnergyUnderAUniformSky) {
  // Under a uniform white sky, without absorption, every path ends in radiance 1.
  Scene s = GlassCubeScene(1.5f);
  s.environment = MakeEnv(true);
  s.objects.push_back(scene::MakeObject("ball", *mesh::Sphere(0.5, 4), GlassOf(1.7f)));
  for (auto& p : s.objects.back().mesh.positions) p += glm::dvec3(0.7, 0.4, 1.2);
  RenderSettings rs;
  rs.spp = 1;
  for (bool split : {false, true}) {
    RaytraceOptions opt;
    opt.fresnel_split = split;
    opt.split_min_weight = 1e-2;  // some branches end early, with the sky's radiance
    RaytraceStats st;
    const Frame f = *RenderRaytrace(s, rs, opt, nullptr, &st);
    double worst = 0;
    for (std::size_t i = 0; i < f.pixels.size(); ++i)
      if (i % 4 != 3) worst = std::max(worst, double(std::abs(f.pixels[i] - 1.0f)));
    EXPECT_LT(worst, 1e-5) << "split " << split;
    if (split) {
      EXPECT_GT(st.split_cutoffs, 0);
    }
  }
}

TEST(ReferenceGlass, FresnelSplitAddsInternalReflections) {
  const Scene s = GlassCubeScene(1.5f);
  RenderSettings rs;
  rs.spp = 1;
  RaytraceOptions opt;
  RaytraceStats plain, split;
  const Frame a = *RenderRaytrace(s, rs, opt, nullptr, &plain);
  opt.fresnel_split = true;
  const Frame b = *RenderRaytrace(s, rs, opt, nullptr, &split);
  EXPECT_GT(split.rays, plain.rays + plain.glass_samples);
  // The refracted path, hence the exit directions, is the same; the colours are not.
  EXPECT_EQ(plain.exit_direction, split.exit_direction);
  double diff = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) diff += std::abs(a.pixels[i] - b.pixels[i]);
  EXPECT_GT(diff, 1.0);
}

// ---- Determinism, degenerate input --------------------------------------------------------------

Scene MixedScene() {
  Glass flint;
  flint.ior = 1.62f;
  flint.abbe = 36;
  flint.attenuation_color = {0.8f, 0.9f, 0.6f};
  flint.attenuation_distance = 2;
  Scene s = GlassSphereScene(80, 60, 4, flint);
  Scene cube = GlassCubeScene(1.45f);
  auto box = cube.objects[0].mesh;
  for (auto& p : box.positions) p = 0.5 * p + glm::dvec3(0.6, 0.2, 0.6);
  s.objects.push_back(scene::MakeObject("cube", std::move(box), cube.objects[0].material));
  auto mirror = *mesh::Torus(1.4, 0.2, 48, 16);
  s.objects.push_back(scene::MakeObject("ring", std::move(mirror), Mirror{{0.9f, 0.8f, 0.7f}}));
  auto floor = *mesh::Box({6, 0.1, 6});
  for (auto& p : floor.positions) p.y -= 1.3;
  s.objects.push_back(
      scene::MakeObject("floor", std::move(floor), Diffuse{{0.5f, 0.5f, 0.5f}, {}}));
  return s;
}

TEST(ReferenceScene, BitIdenticalForAnyThreadCountAndTileSize) {
  const Scene s = MixedScene();
  const Tracer tracer = Tracer::Create(s).value();
  for (bool split : {false, true}) {
    RenderSettings rs;
    rs.spp = 4;
    rs.aov_depth = rs.aov_normal = rs.aov_id = true;
    rs.threads = 1;
    RaytraceOptions opt;
    opt.fresnel_split = split;
    RaytraceStats ref_stats;
    const Frame ref = *tracer.Render(rs, opt, nullptr, &ref_stats);
    EXPECT_TRUE(AllFinite(ref));
    EXPECT_GT(ref_stats.tir, 0);
    for (const auto& [threads, tile] : {std::pair{2, 32}, {2, 7}, {1, 1}, {0, 16}}) {
      rs.threads = threads;
      rs.tile = tile;
      RaytraceStats st;
      const Frame f = *tracer.Render(rs, opt, nullptr, &st);
      ASSERT_EQ(f.pixels.size(), ref.pixels.size());
      EXPECT_EQ(std::memcmp(f.pixels.data(), ref.pixels.data(), f.pixels.size() * sizeof(float)), 0)
          << threads << " threads, tile " << tile;
      EXPECT_EQ(st.exit_direction, ref_stats.exit_direction);
      EXPECT_EQ(st.rays, ref_stats.rays);
      EXPECT_EQ(st.tir, ref_stats.tir);
    }
  }
  // A second build gives the same image.
  RenderSettings rs;
  rs.spp = 2;
  const Frame a = *tracer.Render(rs);
  const Frame b = *RenderRaytrace(s, rs);
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0);
}

TEST(ReferenceScene, DegenerateInputGivesFiniteOutput) {
  Scene s = BaseScene(48, 40);
  // An open hemisphere-like cap (the ray enters and never meets the other side), absorbing.
  auto sphere = *mesh::Sphere(1.0, 3);
  mesh::TriangleMesh open = sphere;
  open.faces.clear();
  for (const auto& f : sphere.faces)
    if (sphere.positions[f[0]].z > 0.1) open.faces.push_back(f);
  Glass absorbing;
  absorbing.attenuation_color = {0.0f, 0.5f, 1.0f};
  absorbing.attenuation_distance = 1e-6f;
  s.objects.push_back(scene::MakeObject("open", open, absorbing));
  // Zero-area triangles, repeated vertices, zero normals, missing normals.
  mesh::TriangleMesh junk;
  junk.positions = {{-1, -1, 1.5}, {-1, -1, 1.5}, {-0.5, -0.5, 1.5},
                    {0, 0, 1.5},   {1, 1, 1.5},   {0.2, -1, 1.6}};
  junk.normals = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  junk.faces = {{0, 1, 2}, {2, 3, 4}, {0, 0, 0}, {0, 4, 5}};
  s.objects.push_back(scene::MakeObject("junk", junk, GlassOf(2.4f)));
  mesh::TriangleMesh bare = junk;
  bare.normals.clear();
  for (auto& p : bare.positions) p.z -= 2.5;
  s.objects.push_back(scene::MakeObject("bare", bare, Mirror{}));
  // Out-of-range indices and non-finite vertices are left out.
  mesh::TriangleMesh broken;
  broken.positions = {
      {0, 0, 0}, {1, 0, 0}, {std::numeric_limits<double>::quiet_NaN(), 0, 0}, {1e300, 0, 0}};
  broken.faces = {{0, 1, 7}, {0, 1, 2}, {0, 1, 3}};
  s.objects.push_back(scene::MakeObject("broken", broken, Diffuse{}));
  s.objects.push_back(scene::MakeObject("empty", mesh::TriangleMesh{}, Glass{}));
  // Odd glass constants.
  auto tiny = *mesh::Sphere(0.3, 2);
  for (auto& p : tiny.positions) p += glm::dvec3(-0.8, 0.6, 0.5);
  s.objects.push_back(scene::MakeObject("odd", tiny, GlassOf(0.0f, -3.0f)));
  const Tracer tracer = Tracer::Create(s).value();
  EXPECT_EQ(tracer.dropped_triangles(), 3);
  RenderSettings rs;
  rs.spp = 4;
  rs.aov_depth = rs.aov_normal = rs.aov_id = true;
  for (bool split : {false, true}) {
    RaytraceOptions opt;
    opt.fresnel_split = split;
    RaytraceStats st;
    const Frame f = *tracer.Render(rs, opt, nullptr, &st);
    EXPECT_TRUE(AllFinite(f));
    for (const glm::vec3& d : st.exit_direction)
      EXPECT_TRUE(std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z));
    EXPECT_GT(st.glass_samples, 0);
  }
  // Without an environment: black background and glass, ambient diffuse.
  s.environment = nullptr;
  const Frame f = *RenderRaytrace(s, rs);
  EXPECT_TRUE(AllFinite(f));
}

}  // namespace
}  // namespace lensmap::reference
