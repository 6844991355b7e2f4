// Tests of a row's batches (render/row_batch.h): RowTracer's columns against one lens at a time
// (TraceWorldDirection, the paraxial retry of an object's lens under exact, Fresnel), RowLookups
// against one lookup at a time, and DeferredGlass's sum.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "env_test_util.h"
#include "optics/frame.h"
#include "optics/interface.h"
#include "render/row_batch.h"

namespace lensmap::render {
namespace {

TEST(RowBatch, RowTracerIsEachLensTracedAloneBitForBit) {
  // Lenses of every model, some mirrored, some retried, in runs and interleaved, with rays
  // that miss or reflect totally under exact: each outcome as TraceWorldDirection's (and, where
  // exact fails and the lens is retried, the paraxial matrix's), every bit.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 300;
  RowTracer tracer(n);
  struct Put {
    optics::Lens<double> lens;
    optics::LensFrame<double> frame;
    glm::dvec3 eye, view;
    RowTracer::Slot slot;
    double cos_i, eta;
  };
  std::vector<Put> puts;
  const optics::Model models[] = {optics::Model::thin, optics::Model::paraxial,
                                  optics::Model::exact, optics::Model::mirror,
                                  optics::Model::plate};
  for (std::size_t i = 0; i < n; ++i) {
    Put p;
    p.lens = {1.2 * u(rng), 1.2 * u(rng), 0.2 + 0.5 * std::abs(u(rng)), 1.5, 1.0};
    const glm::dvec3 axis = glm::normalize(glm::dvec3(u(rng), u(rng), 1.5));
    p.frame = *optics::LensFrame<double>::Make(axis, glm::dvec3(u(rng), u(rng), u(rng)));
    p.view = glm::normalize(axis + 0.6 * glm::dvec3(u(rng), u(rng), u(rng)));
    p.eye = p.frame.ToLensPoint(glm::dvec3(0, 0, 4));
    const optics::Model m = models[(i / 7 + i % 3) % 5];
    p.slot = {std::uint32_t(i),
              m,
              m == optics::Model::mirror && i % 2 == 0,
              m == optics::Model::exact && i % 4 != 1,
              0.1 * double(i),
              i % 3 != 0};
    p.cos_i = std::abs(u(rng));
    p.eta = 1.5;
    tracer.Put(p.lens, p.frame, p.eye, p.view, p.slot, p.cos_i, p.eta);
    puts.push_back(p);
  }
  tracer.Trace();
  ASSERT_EQ(tracer.size(), n);
  int retried = 0, failed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Put& p = puts[i];
    const RowTracer::Slot& l = tracer.at(i);
    EXPECT_EQ(l.sample, std::uint32_t(i));
    glm::dvec3 want(0);
    const optics::Status s = optics::TraceWorldDirection(p.lens, p.slot.model, p.frame, p.eye,
                                                         p.view, want, p.slot.mirrored);
    ASSERT_EQ(l.model_status, s) << i;
    optics::Status final = s;
    if (s != optics::Status::ok && p.slot.exact_retry) {
      glm::dvec3 d;
      if (optics::TraceWorldDirection(p.lens, optics::Model::paraxial, p.frame, p.eye, p.view, d) ==
          optics::Status::ok) {
        final = optics::Status::ok;
        want = d;
        ++retried;
      }
    }
    ASSERT_EQ(l.status, final) << i;
    failed += final != optics::Status::ok;
    if (final == optics::Status::ok) {
      const glm::dvec3 got = tracer.direction(i);
      ASSERT_EQ(got.x, want.x) << i;
      ASSERT_EQ(got.y, want.y) << i;
      ASSERT_EQ(got.z, want.z) << i;
    }
    EXPECT_EQ(tracer.view(i), p.view);
    EXPECT_EQ(tracer.lens(i).rho1, p.lens.rho1);
    EXPECT_EQ(tracer.frame(i).n, p.frame.n);
    EXPECT_EQ(tracer.F(i), p.slot.fresnel ? optics::FresnelDielectric(p.cos_i, p.eta) : 0.0);
  }
  EXPECT_GT(retried, 0);  // the retry and the failures are exercised
  EXPECT_GT(failed, 0);
}

TEST(RowBatch, RowLookupsAreOneLookupAtATime) {
  const auto a = test::LatLongEnvironment(64, 32, [](const glm::dvec3& d) {
    return glm::vec3(float(0.5 + 0.5 * d.x), float(1.0 + d.y * d.y), float(2.0 - d.z));
  });
  auto b = std::make_shared<scene::Environment>(*a);
  b->rotation = glm::dmat3(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, 1));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  RowLookups lookups;
  for (int row = 0; row < 3; ++row) {  // cleared and reused, as a tile's rows do
    lookups.Clear();
    std::vector<std::uint64_t> handles;
    std::vector<std::pair<const scene::Environment*, glm::vec3>> asked;
    for (int i = 0; i < 100; ++i) {
      const scene::Environment* map = (i * 7 + row) % 3 ? a.get() : b.get();
      const glm::vec3 dir(u(rng), u(rng), u(rng));
      handles.push_back(lookups.Add(map, dir));
      asked.push_back({map, dir});
    }
    lookups.Run();
    for (std::size_t i = 0; i < handles.size(); ++i) {
      const glm::vec3 want = asked[i].first->Lookup(asked[i].second);
      const glm::vec3 got = lookups.Radiance(handles[i]);
      ASSERT_EQ(got.r, want.r);
      ASSERT_EQ(got.g, want.g);
      ASSERT_EQ(got.b, want.b);
    }
  }
}

TEST(RowBatch, DeferredGlassCombinesFresnelDispersionAndAbsorption) {
  DeferredGlass dg;
  dg.channels = 3;
  dg.F = 0.25;
  dg.absorbs = true;
  dg.transmittance = {0.5f, 1.0f, 0.25f};
  EXPECT_EQ(dg.count(), 4);
  const glm::vec3 L[4] = {{1, 9, 9}, {9, 2, 9}, {9, 9, 4}, {8, 8, 8}};
  const glm::vec3 c = dg.Resolve(L);
  EXPECT_FLOAT_EQ(c.r, 0.25f * 8 + 0.75f * 0.5f);
  EXPECT_FLOAT_EQ(c.g, 0.25f * 8 + 0.75f * 2.0f);
  EXPECT_FLOAT_EQ(c.b, 0.25f * 8 + 0.75f * 1.0f);
  dg.F = 0;
  EXPECT_EQ(dg.count(), 3);
}

}  // namespace
}  // namespace lensmap::render
