// The batched per-tile paths of the renderer give the one-by-one values bit for bit: the sample
// positions of a tile (SamplePositions against SampleAt), the coverage of runs of samples
// (CoverageMask against Covers), the view rays (ViewRays against
// ViewRay) and the environment lookups (Environment::LookupMany against Lookup), for lat-long
// maps in every convention and cube maps, rotated or not, with 1, 3 and 4 channels.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "envmap/layout.h"
#include "render/frame.h"
#include "render/pipeline.h"
#include "render/raster.h"
#include "scene/environment.h"

namespace lensmap {
namespace {

TEST(BatchPaths, SamplePositionsAreSampleAts) {
  for (int spp : {1, 2, 3, 4, 5, 8, 9, 16}) {
    const int x0 = 37, y0 = 5, x1 = 37 + 13, y1 = 5 + 7;
    std::vector<std::int64_t> fx(std::size_t(13) * 7 * spp), fy(fx.size());
    render::SamplePositions(x0, y0, x1, y1, spp, fx.data(), fy.data());
    std::size_t k = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        for (int s = 0; s < spp; ++s, ++k) {
          const render::CameraSample c = render::SampleAt(x, y, s, spp);
          ASSERT_EQ(fx[k], c.fx) << spp << " " << x << " " << y << " " << s;
          ASSERT_EQ(fy[k], c.fy) << spp << " " << x << " " << y << " " << s;
        }
  }
}

// Triangles of both windings with vertices on a coarse fixed-point lattice, and samples on the
// same lattice: many lie exactly on an edge or a vertex, where the top-left rule decides.
TEST(BatchPaths, CoverageMaskIsCovers) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::int64_t> V(0, 40), S(-4, 44);
  const std::int64_t step = render::kSubpixel / 4;
  int covered = 0, on_edge = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::array<render::FixedPoint, 3> v;
    for (auto& p : v) p = {V(rng) * step, V(rng) * step};
    render::EdgeSetup s;
    bool back = false;
    if (!render::SetupTriangle(v, render::SampleWindow{}, s, back)) continue;
    for (int n : {1, 5, 8, 31, 63, 64}) {
      std::vector<std::int64_t> x(static_cast<std::size_t>(n)), y(x.size());
      for (int i = 0; i < n; ++i) x[i] = S(rng) * step, y[i] = S(rng) * step;
      const std::uint64_t mask = render::CoverageMask(s, x.data(), y.data(), n);
      // (Each form at every length: the wide one is AVX-512 where the machine has it.)
      ASSERT_EQ(render::CoverageMaskPortable(s, x.data(), y.data(), n), mask);
      ASSERT_EQ(render::CoverageMaskWide(s, x.data(), y.data(), n), mask);
      for (int i = 0; i < n; ++i) {
        std::array<std::int64_t, 3> e;
        const bool c = render::Covers(s, x[i], y[i], e);
        ASSERT_EQ(bool(mask >> i & 1), c) << trial << " " << n << " " << i;
        covered += c;
        const auto ev = render::EdgeValues(s, x[i], y[i]);
        on_edge += ev[0] == 0 || ev[1] == 0 || ev[2] == 0;
      }
      if (n < 64) {
        EXPECT_EQ(mask >> n, 0u);  // nothing past the run
      }
    }
  }
  // The cases the test is for occur: covered samples, and samples on an edge.
  EXPECT_GT(covered, 1000);
  EXPECT_GT(on_edge, 200);
}

TEST(BatchPaths, ViewRaysAreViewRays) {
  scene::Camera c;
  c.position = {0.3, -1.2, 5};
  c.look_at = {1, 0.5, -2};
  c.up = {0.1, 1, 0.2};
  c.vfov_deg = 63;
  c.width = 1000;
  c.height = 700;
  const scene::CameraFrame cam = *scene::MakeCameraFrame(c);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> X(0, 1000 * render::kSubpixel),
      Y(0, 700 * render::kSubpixel);
  const std::size_t n = 1001;
  std::vector<std::int64_t> fx(n), fy(n);
  for (std::size_t k = 0; k < n; ++k) fx[k] = X(rng), fy[k] = Y(rng);
  std::vector<double> x(n), y(n), z(n);
  render::ViewRays(cam, fx.data(), fy.data(), n, x.data(), y.data(), z.data());
  for (std::size_t k = 0; k < n; ++k) {
    const glm::dvec3 want =
        render::ViewRay(cam, render::FromFixed(fx[k]), render::FromFixed(fy[k]));
    ASSERT_EQ(x[k], want.x) << k;
    ASSERT_EQ(y[k], want.y) << k;
    ASSERT_EQ(z[k], want.z) << k;
  }
}

// Random texels (sharp: every bit of the weights shows).
void FillRandom(std::vector<float>& pixels, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 10);
  for (float& v : pixels) v = u(rng);
}

void ExpectLookupManyIsLookup(const scene::Environment& env) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g;
  std::vector<glm::vec3> dirs(300);
  for (auto& d : dirs) d = glm::vec3(g(rng), g(rng), g(rng));
  dirs[0] = {0, 1, 0};  // the poles and the seam
  dirs[1] = {0, -1, 0};
  dirs[2] = {0, 0, -1};
  dirs[3] = {-1e-7f, 0.3f, -1};
  std::vector<glm::vec3> got(dirs.size());
  env.LookupMany(dirs.data(), int(dirs.size()), got.data());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const glm::vec3 want = env.Lookup(dirs[i]);
    ASSERT_EQ(got[i].r, want.r) << i;
    ASSERT_EQ(got[i].g, want.g) << i;
    ASSERT_EQ(got[i].b, want.b) << i;
  }
  // In place.
  env.LookupMany(dirs.data(), int(dirs.size()), dirs.data());
  for (std::size_t i = 0; i < dirs.size(); ++i) ASSERT_EQ(dirs[i], got[i]) << i;
}

TEST(BatchPaths, LookupManyIsLookup) {
  std::mt19937 rng(5);
  const glm::dmat3 turn(glm::dvec3(0.36, 0.48, -0.8), glm::dvec3(-0.8, 0.6, 0),
                        glm::dvec3(0.48, 0.64, 0.6));
  for (int channels : {1, 3, 4}) {
    for (const glm::dmat3& rotation : {glm::dmat3(1.0), turn}) {
      for (auto conv : {envmap::LatLongConvention::exr, envmap::LatLongConvention::cmft,
                        envmap::LatLongConvention::oiio_zup, envmap::LatLongConvention::blender}) {
        envmap::LatLongMap m;
        m.width = 64;
        m.height = 32;
        m.channels = channels;
        m.pixels.resize(std::size_t(64) * 32 * channels);
        FillRandom(m.pixels, rng);
        const auto env = *scene::MakeEnvironment(std::move(m), rotation, 1.5f, conv);
        SCOPED_TRACE("lat-long, channels " + std::to_string(channels));
        ExpectLookupManyIsLookup(*env);
      }
      envmap::CubeMap c;
      c.size = 16;
      c.channels = channels;
      for (auto& face : c.faces) {
        face.resize(std::size_t(16) * 16 * channels);
        FillRandom(face, rng);
      }
      const auto env = *scene::MakeEnvironment(std::move(c), rotation, 0.5f);
      SCOPED_TRACE("cube, channels " + std::to_string(channels));
      ExpectLookupManyIsLookup(*env);
    }
  }
}

}  // namespace
}  // namespace lensmap
