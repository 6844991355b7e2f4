// Tests of mirrors in the exact reference (lib/reference): a mirror sphere above an emissive
// plane against the analytic reflection (ray-sphere hit, reflect, ray-plane hit), two mirrors
// facing each other (max_depth bounds the bounces and is counted), and mirrors alone in the
// environment (exactly the rasterizer's shading, tint * env(reflected direction)).
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "env_test_util.h"
#include "mesh/primitives.h"
#include "optics/interface.h"
#include "reference/raytrace.h"
#include "render/pipeline.h"

namespace lensmap::reference {
namespace {

using render::Frame;
using render::RenderSettings;
using scene::Mirror;
using scene::Scene;

// A smooth, colourful environment: a function of direction.
glm::vec3 Sky(const glm::dvec3& d) {
  return glm::vec3(float(0.6 + 0.3 * d.x), float(0.5 + 0.2 * d.z), float(1.0 + 0.5 * d.y));
}

std::shared_ptr<const scene::Environment> SkyEnvironment() {
  static const std::shared_ptr<const scene::Environment> env =
      test::LatLongEnvironment(512, 256, Sky);
  return env;
}

// A quad in the plane `axis` = `at`, |other coordinates| <= half, two triangles facing
// +axis when `up`, else -axis; no normals; uv = (x, z) mapped from [-half, half] to [0, 1] for
// the y plane.
mesh::TriangleMesh Quad(int axis, double at, double half, bool up) {
  mesh::TriangleMesh m;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // (a, b, axis) right-handed
  for (const auto& [sa, sb] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    glm::dvec3 p(0);
    p[axis] = at;
    p[a] = sa * half;
    p[b] = sb * half;
    m.positions.push_back(p);
  }
  m.faces = up ? std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}}
               : std::vector<std::array<std::uint32_t, 3>>{{0, 2, 1}, {0, 3, 2}};
  for (const auto& p : m.positions)
    m.uvs.push_back({(p.x + half) / (2 * half), (p.z + half) / (2 * half)});
  m.uv_faces = m.faces;
  return m;
}

bool AllFinite(const Frame& f) {
  for (float v : f.pixels)
    if (!std::isfinite(v)) return false;
  return true;
}

glm::dvec3 PixelRgb(const Frame& f, int x, int y) {
  const float* p = &f.pixels[(std::size_t(y) * f.full_width + x) * f.channels()];
  return {p[0], p[1], p[2]};
}

float PixelAlpha(const Frame& f, int x, int y) {
  return f.pixels[(std::size_t(y) * f.full_width + x) * f.channels() + 3];
}

// The view ray of pixel (x, y)'s one sample (spp 1: the pixel centre), as both renderers cast it.
glm::dvec3 CentreRay(const scene::CameraFrame& cam, int x, int y) {
  const render::CameraSample cs = render::SampleAt(x, y, 0, 1);
  return render::ViewRay(cam, cs.x, cs.y);
}

// ---- A mirror sphere above an emissive plane ------------------------------------------------

TEST(ReferenceMirror, SphereAbovePlaneSeesTheAnalyticPlaneHit) {
  // The plane y = 0, |x|, |z| <= kHalf, emits (u, v, 0.25) with (u, v) the position mapped to
  // [0, 1]^2: a 16 x 16 texture holding its texel centres' coordinates, read bilinearly, so
  // the emission is exactly linear in the position inside the outer half texel.
  constexpr double kHalf = 4, kRadius = 1;
  constexpr int kTexels = 16;
  const glm::dvec3 centre(0, 1.3, 0);
  const glm::vec3 tint(0.9f, 0.8f, 0.7f);
  std::vector<float> texels;
  for (int j = 0; j < kTexels; ++j)
    for (int i = 0; i < kTexels; ++i)
      texels.insert(texels.end(), {(i + 0.5f) / kTexels, 1 - (j + 0.5f) / kTexels, 0.25f});
  scene::Emissive glow;
  glow.texture.texture = *scene::Texture::Make(kTexels, kTexels, 3, texels);
  glow.texture.sampler.filter = scene::TextureFilter::bilinear;
  glow.texture.sampler.wrap_u = glow.texture.sampler.wrap_v = scene::TextureWrap::clamp;

  Scene s;
  s.camera.position = {0, 2.4, 4.5};
  s.camera.look_at = {0, 1.1, 0};
  s.camera.width = 64;
  s.camera.height = 64;
  s.camera.vfov_deg = 32;
  s.environment = SkyEnvironment();
  auto ball = *mesh::Sphere(kRadius, 6);
  for (auto& p : ball.positions) p += centre;
  s.objects.push_back(scene::MakeObject("ball", std::move(ball), Mirror{tint}));
  s.objects.push_back(scene::MakeObject("plane", Quad(1, 0.0, kHalf, true), glow));

  RenderSettings rs;
  rs.spp = 1;
  RaytraceStats stats;
  const Frame f = *RenderRaytrace(s, rs, {}, nullptr, &stats);
  ASSERT_TRUE(AllFinite(f));
  const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);

  // Tolerance: the mesh is an icosphere of 81920 faces (edges ~0.016 rad) whose hit points
  // lie up to ~5e-5 inside the true sphere and whose interpolated normals are slightly off;
  // measured: 1e-4 at most on the plane and in the sky. Rims (|cos| < 0.3) and grazing plane
  // hits are skipped.
  constexpr double kTolerance = 5e-4;
  int plane_pixels = 0, sky_pixels = 0;
  double plane_err = 0, sky_err = 0;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      const glm::dvec3 v = CentreRay(cam, x, y);
      // The true sphere along the view ray.
      const glm::dvec3 oc = cam.position - centre;
      const double b = glm::dot(oc, v), disc = b * b - (glm::dot(oc, oc) - kRadius * kRadius);
      if (!(disc > 0)) continue;
      const glm::dvec3 p = cam.position + (-b - std::sqrt(disc)) * v;
      const glm::dvec3 n = (p - centre) / kRadius;
      if (-glm::dot(v, n) < 0.3) continue;
      ASSERT_EQ(PixelAlpha(f, x, y), 1.0f) << x << " " << y;
      const glm::dvec3 r = optics::Reflect(v, n);
      glm::dvec3 want;
      if (r.y < -0.2) {
        const glm::dvec3 q = p + (-p.y / r.y) * r;  // the plane hit
        if (std::abs(q.x) > kHalf - 0.5 || std::abs(q.z) > kHalf - 0.5) continue;
        want = glm::dvec3(tint) *
               glm::dvec3((q.x + kHalf) / (2 * kHalf), (q.z + kHalf) / (2 * kHalf), 0.25);
        ++plane_pixels;
      } else if (r.y > 0.05) {
        want = glm::dvec3(tint) * glm::dvec3(scene::EnvironmentRadiance(s, r));
        ++sky_pixels;
      } else {
        continue;
      }
      const glm::dvec3 got = PixelRgb(f, x, y);
      const double err =
          std::max({std::abs(got.x - want.x), std::abs(got.y - want.y), std::abs(got.z - want.z)});
      double& worst = r.y < 0 ? plane_err : sky_err;
      worst = std::max(worst, err);
      EXPECT_LE(err, kTolerance) << "pixel " << x << " " << y << ": got " << got.x << " " << got.y
                                 << " " << got.z << ", want " << want.x << " " << want.y << " "
                                 << want.z;
    }
  std::printf("mirror sphere over a plane: %d plane pixels (max error %.3g), %d sky (%.3g)\n",
              plane_pixels, plane_err, sky_pixels, sky_err);
  EXPECT_GT(plane_pixels, 200);
  EXPECT_GT(sky_pixels, 200);
  EXPECT_EQ(stats.depth_exceeded, 0);
}

// ---- Two mirrors facing each other ------------------------------------------------------------

TEST(ReferenceMirror, FacingMirrorsStopAtMaxDepth) {
  // Mirrors at z = -1 (facing +z) and z = +1 (facing -z), the camera between them looking at
  // the first: every ray bounces between them, its z component flipping at each bounce. After
  // max_depth bounces the next mirror ends the path with tint * env(its reflection), so a
  // pixel is tint^(D + 1) * env(vx, vy, (-1)^(D + 1) vz).
  Scene s;
  s.camera.position = {0, 0, 0};
  s.camera.look_at = {0, 0, -1};
  s.camera.width = 16;
  s.camera.height = 12;
  s.camera.vfov_deg = 2;  // after 1024 bounces the rays have moved < 100 sideways
  s.environment = SkyEnvironment();
  const glm::vec3 tint(1.0f, 0.99f, 0.9f);
  s.objects.push_back(scene::MakeObject("back", Quad(2, -1.0, 1000, true), Mirror{tint}));
  s.objects.push_back(scene::MakeObject("front", Quad(2, 1.0, 1000, false), Mirror{tint}));
  const Tracer tracer = Tracer::Create(s).value();
  const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);
  const long long pixels = 16 * 12;
  for (int depth : {1, 2, 5, 1024}) {
    RenderSettings rs;
    rs.spp = 1;
    RaytraceOptions opt;
    opt.max_depth = depth;
    RaytraceStats st;
    const Frame f = *tracer.Render(rs, opt, nullptr, &st);
    ASSERT_TRUE(AllFinite(f)) << depth;
    EXPECT_EQ(st.rays, pixels * (depth + 1)) << depth;  // the camera ray and D reflected ones
    EXPECT_EQ(st.depth_exceeded, pixels) << depth;
    EXPECT_EQ(st.shading_fallbacks, 0) << depth;
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 16; ++x) {
        glm::dvec3 d = CentreRay(cam, x, y);
        if ((depth + 1) % 2 == 1) d.z = -d.z;
        const glm::dvec3 env(scene::EnvironmentRadiance(s, d));
        const glm::dvec3 got = PixelRgb(f, x, y);
        for (int k = 0; k < 3; ++k) {
          const double want = std::pow(double(tint[k]), depth + 1) * env[k];
          // float products of D + 1 tints: relative rounding ~(D + 1) * 6e-8.
          EXPECT_NEAR(got[k], want, 1e-4 * want + 1e-30) << depth << " " << x << " " << y;
        }
      }
  }
}

// ---- Mirrors alone: the rasterizer's shading, exactly --------------------------------------

TEST(ReferenceMirror, AloneEqualsTintTimesTheReflectedEnvironmentExactly) {
  // A mirror cube (flat, axis-aligned normals) seen across a corner, and a quad seen from
  // behind (either side reflects, about the normal facing the viewer): every reflected ray
  // escapes, so each pixel is tint * env(Reflect(v, n)) to the bit, n the normal AOV.
  const glm::vec3 tint(0.9f, 0.75f, 0.6f);
  for (int which = 0; which < 2; ++which) {
    Scene s;
    s.camera.position = {2.5, 2.0, 3.5};
    s.camera.look_at = {0, 0, 0};
    s.camera.width = 48;
    s.camera.height = 40;
    s.environment = SkyEnvironment();
    if (which == 0) {
      s.objects.push_back(scene::MakeObject("cube", *mesh::Box({1.5, 1.5, 1.5}), Mirror{tint}));
    } else {
      s.objects.push_back(scene::MakeObject("quad", Quad(2, 0.0, 1.0, false), Mirror{tint}));
    }
    RenderSettings rs;
    rs.spp = 1;
    rs.aov_normal = true;
    RaytraceStats st;
    const Frame f = *RenderRaytrace(s, rs, {}, nullptr, &st);
    const scene::CameraFrame cam = *scene::MakeCameraFrame(s.camera);
    long long hits = 0;
    for (int y = 0; y < s.camera.height; ++y)
      for (int x = 0; x < s.camera.width; ++x) {
        if (PixelAlpha(f, x, y) == 0) continue;
        ++hits;
        const float* px = &f.pixels[(std::size_t(y) * f.full_width + x) * f.channels()];
        const glm::dvec3 n(px[4], px[5], px[6]);  // the normal AOV: axis-aligned, exact
        const glm::dvec3 v = CentreRay(cam, x, y);
        ASSERT_LT(glm::dot(n, v), 0) << which << " " << x << " " << y;
        const glm::vec3 want = tint * scene::EnvironmentRadiance(s, optics::Reflect(v, n));
        EXPECT_EQ(px[0], want.r) << which << " " << x << " " << y;
        EXPECT_EQ(px[1], want.g) << which << " " << x << " " << y;
        EXPECT_EQ(px[2], want.b) << which << " " << x << " " << y;
      }
    EXPECT_GT(hits, 300) << which;
    EXPECT_EQ(st.rays, static_cast<long long>(s.camera.width) * s.camera.height + hits) << which;
    EXPECT_EQ(st.depth_exceeded, 0) << which;
    EXPECT_EQ(st.shading_fallbacks, 0) << which;
  }
}

}  // namespace
}  // namespace lensmap::reference
