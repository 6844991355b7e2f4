// Tests of textured surfaces in the renderers: perspective-correct texture coordinates against
// an analytic ray-plane intersection, the rasterizer's exact footprints against the reference
// renderer's ray differentials, anti-aliasing at grazing angles, determinism, errors.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "env_test_util.h"
#include "reference/raytrace.h"
#include "render/renderer.h"
#include "scene/texture.h"

namespace lensmap::render {
namespace {

using namespace scene;  // the scene description the tests build

// The floor quad x in [-1, 1], y = 0, z in [-depth, 0], facing +y, with u = (x + 1) / 2 and
// v = -z / depth (v up the image = away from the camera).
mesh::TriangleMesh FloorQuad(double depth, double half_width = 1) {
  mesh::TriangleMesh m;
  m.positions = {
      {-half_width, 0, 0}, {half_width, 0, 0}, {half_width, 0, -depth}, {-half_width, 0, -depth}};
  m.normals.assign(4, glm::dvec3(0, 1, 0));
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.uv_faces = m.faces;
  return m;
}

// R ramps with u and G with v, linear between the texel centres: a lookup that gets the
// texture coordinates right reads them back from the colour.
std::shared_ptr<const Texture> RampTexture(int n) {
  std::vector<float> px(std::size_t(n) * n * 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float* p = px.data() + (std::size_t(j) * n + i) * 3;
      p[0] = float(i) / (n - 1);
      p[1] = float(n - 1 - j) / (n - 1);
      p[2] = 0;
    }
  return *Texture::Make(n, n, 3, px);
}

// The value a clamped ramp of n texels has at coordinate t.
double Ramp(double t, int n) {
  return std::clamp(t * n - 0.5, 0.0, n - 1.0) / (n - 1);
}

Emissive TexturedEmissive(std::shared_ptr<const Texture> t, TextureFilter filter) {
  Emissive e;
  e.texture.texture = std::move(t);
  e.texture.sampler.wrap_u = e.texture.sampler.wrap_v = TextureWrap::clamp;
  e.texture.sampler.filter = filter;
  return e;
}

TEST(RenderTexture, CoordinatesArePerspectiveCorrect) {
  const int n = 64;
  const double depth = 6;
  Scene scene;
  scene.camera.position = {0, 0.5, 1};
  scene.camera.look_at = {0, 0, -3};
  scene.camera.width = 96;
  scene.camera.height = 64;
  scene.camera.vfov_deg = 50;
  const auto tex = RampTexture(n);
  for (TextureFilter filter : {TextureFilter::bilinear, TextureFilter::anisotropic}) {
    scene.objects = {MakeObject("floor", FloorQuad(depth), TexturedEmissive(tex, filter))};
    RenderSettings rs;
    rs.spp = 1;  // the pixel centre
    rs.aov_uv = true;
    const Frame f = *Render(scene, rs);
    ASSERT_EQ(f.channel_names, (std::vector<std::string>{"R", "G", "B", "A", "uv.U", "uv.V"}));
    // The reference's uv AOV, from its own ray-triangle barycentrics.
    const Frame traced = *reference::RenderRaytrace(scene, rs);
    const CameraFrame cam = *MakeCameraFrame(scene.camera);
    double worst = 0, worst_uv = 0, worst_traced_uv = 0;
    int checked = 0;
    double nonlinearity = 0;  // how far v is from linear in screen y: what an affine map misses
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const glm::dvec3 d = cam.RayDirection(x + 0.5, y + 0.5);
        if (!(d.y < 0)) continue;
        const glm::dvec3 p = cam.position - (cam.position.y / d.y) * d;
        const double u = (p.x + 1) / 2, v = -p.z / depth;
        // Well inside the quad (no partial coverage) and its ramps.
        if (u < 0.05 || u > 0.95 || v < 0.02 || v > 0.95) continue;
        const float* px = f.pixels.data() + (std::size_t(y) * cam.width + x) * f.channels();
        // The rasterizer snaps vertices to 1/256 pixel, which moves the mapping by at most
        // about that much: the bound is the ramps' change over 1/128 pixel (from the analytic
        // mapping one pixel away), plus float rounding.
        const glm::dvec3 dn = cam.RayDirection(x + 1.5, y + 1.5);
        const glm::dvec3 q = cam.position - (cam.position.y / dn.y) * dn;
        const double slope = std::max(std::abs(Ramp((q.x + 1) / 2, n) - Ramp(u, n)),
                                      std::abs(Ramp(-q.z / depth, n) - Ramp(v, n)));
        const double bound = slope / 128 + 2e-6;
        const double e = std::max(std::abs(px[0] - Ramp(u, n)), std::abs(px[1] - Ramp(v, n)));
        worst = std::max(worst, e / bound);
        // The uv AOV: the coordinates themselves, under the same snapping bound.
        const double uv_slope = std::abs((q.x + 1) / 2 - u) + std::abs(-q.z / depth - v);
        const double uv_bound = uv_slope / 128 + 1e-6;
        worst_uv =
            std::max(worst_uv, std::max(std::abs(px[4] - u), std::abs(px[5] - v)) / uv_bound);
        const float* tp =
            traced.pixels.data() + (std::size_t(y) * cam.width + x) * traced.channels();
        worst_traced_uv =
            std::max(worst_traced_uv,
                     std::max(std::abs(tp[4] - u), std::abs(tp[5] - v)) / (1e-6 + 1e-6 * uv_slope));
        ++checked;
        if (x == cam.width / 2) {
          const glm::dvec3 d0 = cam.RayDirection(x + 0.5, y - 0.5),
                           d1 = cam.RayDirection(x + 0.5, y + 1.5);
          if (d0.y < 0 && d1.y < 0) {
            const double v0 = (cam.position.z - (cam.position.y / d0.y) * d0.z) / -depth;
            const double v1 = (cam.position.z - (cam.position.y / d1.y) * d1.z) / -depth;
            nonlinearity = std::max(nonlinearity, std::abs(v - 0.5 * (v0 + v1)));
          }
        }
      }
    EXPECT_GT(checked, 1000);
    EXPECT_LT(worst, 1.0) << "filter " << int(filter);
    EXPECT_LT(worst_uv, 1.0);
    EXPECT_LT(worst_traced_uv, 1.0);  // no snapping in the ray tracer: float rounding only
    // The test can tell: v's second difference over one pixel, what an affine (screen-linear)
    // mapping would get wrong, is far above the bound.
    EXPECT_GT(nonlinearity, 1e-3);
  }
}

// A checkerboard of `cells` x `cells` squares on a texture of n x n texels, 0.1 and 0.9.
std::shared_ptr<const Texture> Checker(int n, int cells) {
  std::vector<float> px(std::size_t(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      px[std::size_t(j) * n + i] = ((i * cells / n + j * cells / n) % 2) ? 0.9f : 0.1f;
  return *Texture::Make(n, n, 1, px);
}

Scene GrazingChecker(TextureFilter filter) {
  Scene scene;
  scene.camera.position = {0, 0.15, 0.5};
  scene.camera.look_at = {0, 0, -4};
  scene.camera.width = 128;
  scene.camera.height = 64;
  scene.camera.vfov_deg = 40;
  Emissive e;
  e.texture.texture = Checker(512, 64);
  e.texture.sampler.filter = filter;
  e.texture.sampler.scale = {20, 4};  // repeated: 1280 x 256 squares on 40 x 40 units
  scene.objects = {MakeObject("floor", FloorQuad(40, 20), e)};
  return scene;
}

TEST(RenderTexture, FootprintsMatchTheReferenceRayDifferentials) {
  // The rasterizer differentiates the perspective-correct interpolation exactly; the reference
  // renderer intersects offset rays with the face's plane. The same filter then reads the
  // same levels, so the images agree to the finite differences' error.
  const Scene scene = GrazingChecker(TextureFilter::anisotropic);
  RenderSettings rs;
  rs.spp = 4;
  const Frame raster = *Render(scene, rs);
  const Frame traced = *reference::RenderRaytrace(scene, rs);
  ASSERT_EQ(raster.pixels.size(), traced.pixels.size());
  double sum = 0, worst = 0;
  int count = 0;
  for (std::size_t i = 0; i < raster.pixels.size(); i += raster.channels()) {
    if (raster.pixels[i + 3] < 1 || traced.pixels[i + 3] < 1) continue;  // edges: coverage
    const double e = std::abs(raster.pixels[i] - traced.pixels[i]);
    sum += e;
    worst = std::max(worst, e);
    ++count;
  }
  EXPECT_GT(count, 3000);
  EXPECT_LT(sum / count, 1e-3);  // measured 3.1e-4
  EXPECT_LT(worst, 0.01);        // measured 2.7e-3
}

TEST(RenderTexture, GrazingCheckerboardDoesNotAlias) {
  // Near the horizon hundreds of squares fall into one pixel: a filtered lookup gives their
  // mean (0.5); level 0 alone (bilinear) gives noise. Rows whose pixels cover many squares
  // are compared by their spread.
  RenderSettings rs;
  rs.spp = 1;
  auto spread = [&](TextureFilter filter) {
    const Frame f = *Render(GrazingChecker(filter), rs);
    const int w = f.full_width;
    double worst = 0;
    for (int y = 0; y < f.full_height; ++y) {
      double lo = 1, hi = 0;
      int covered = 0;
      for (int x = w / 4; x < 3 * w / 4; ++x) {
        const float* px = f.pixels.data() + (std::size_t(y) * w + x) * f.channels();
        if (px[3] < 1) continue;
        lo = std::min(lo, double(px[0]));
        hi = std::max(hi, double(px[0]));
        ++covered;
      }
      if (covered < w / 2) continue;
      // Only the far rows: their pixels cover many squares (a row of 128 pixels sees at least
      // 8 squares per pixel once the floor is 13 units away).
      const CameraFrame cam = *MakeCameraFrame(GrazingChecker(filter).camera);
      const glm::dvec3 d = cam.RayDirection(w / 2.0, y + 0.5);
      if (!(d.y < 0) || -cam.position.y / d.y * -d.z < 13) continue;
      worst = std::max(worst, hi - lo);
    }
    return worst;
  };
  EXPECT_LT(spread(TextureFilter::anisotropic), 0.12);
  EXPECT_LT(spread(TextureFilter::trilinear), 0.12);
  EXPECT_GT(spread(TextureFilter::bilinear), 0.5);
}

TEST(RenderTexture, DiffuseTextureMultipliesTheAlbedo) {
  Scene scene;
  scene.camera.position = {0, 2, 1};
  scene.camera.look_at = {0, 0, -2};
  scene.camera.width = 32;
  scene.camera.height = 24;
  scene.environment =
      test::LatLongEnvironment(64, 32, [](glm::dvec3 d) { return glm::vec3(1 + d.y, 1, 2 - d.x); });
  std::vector<float> grey(4 * 4, 0.5f);
  Diffuse textured;
  textured.color = glm::vec3(0.8f, 0.6f, 0.4f);
  textured.texture.texture = *Texture::Make(4, 4, 1, grey);
  Diffuse plain;
  plain.color = textured.color * 0.5f;
  RenderSettings rs;
  scene.objects = {MakeObject("floor", FloorQuad(6), textured)};
  const Frame a = *Render(scene, rs);
  scene.objects = {MakeObject("floor", FloorQuad(6), plain)};
  const Frame b = *Render(scene, rs);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  double lit = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    EXPECT_NEAR(a.pixels[i], b.pixels[i], 1e-6 * (1 + b.pixels[i]));
    lit = std::max(lit, double(a.pixels[i]));
  }
  EXPECT_GT(lit, 0.1);
}

TEST(RenderTexture, BitIdenticalForAnyThreadCountAndTileSize) {
  const Scene scene = GrazingChecker(TextureFilter::anisotropic);
  RenderSettings rs;
  rs.spp = 4;
  rs.threads = 1;
  rs.tile = 64;
  const Frame ref = *Render(scene, rs);
  for (auto [threads, tile] : {std::pair{2, 7}, std::pair{2, 32}, std::pair{1, 5}}) {
    rs.threads = threads;
    rs.tile = tile;
    const Frame f = *Render(scene, rs);
    ASSERT_EQ(f.pixels.size(), ref.pixels.size());
    EXPECT_EQ(std::memcmp(f.pixels.data(), ref.pixels.data(), f.pixels.size() * sizeof(float)), 0)
        << threads << " threads, tile " << tile;
  }
}

TEST(RenderTexture, TextureWithoutCoordinatesIsAnError) {
  Scene scene = GrazingChecker(TextureFilter::anisotropic);
  scene.objects[0].mesh.uvs.clear();
  scene.objects[0].mesh.uv_faces.clear();
  auto f = Render(scene, RenderSettings{});
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.error().message,
            "object \"floor\": its material has a texture but its mesh has no texture "
            "coordinates");
  EXPECT_FALSE(reference::RenderRaytrace(scene, RenderSettings{}).ok());
}

}  // namespace
}  // namespace lensmap::render
