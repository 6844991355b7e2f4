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
#include "render/lattice_lens.h"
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

TEST(RowBatch, SharedLensesAreEachLensTracedAloneBitForBit) {
  // Three objects' lenses shared by many samples (PutShared), between lenses put whole, over two
  // rows (a key's lens may change after Clear): each outcome as TraceWorldDirection's.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 120;
  RowTracer tracer(n);
  const glm::dvec3 eye(0.3, -0.2, 5);
  const int keys[3] = {};
  for (int row = 0; row < 2; ++row) {
    tracer.Clear();
    optics::Lens<double> lenses[3];
    optics::LensFrame<double> frames[3];
    for (int e = 0; e < 3; ++e) {
      lenses[e] = {1.1 * u(rng), 1.1 * u(rng), 0.3 + 0.4 * std::abs(u(rng)), 1.5, 1.0};
      frames[e] = *optics::LensFrame<double>::Make(glm::normalize(glm::dvec3(u(rng), u(rng), -2)),
                                                   glm::dvec3(u(rng), u(rng), u(rng)));
    }
    struct Want {
      optics::Lens<double> lens;
      optics::LensFrame<double> frame;
      glm::dvec3 view;
      RowTracer::Slot slot;
    };
    std::vector<Want> wants;
    const optics::Model models[] = {optics::Model::thin, optics::Model::mirror,
                                    optics::Model::exact, optics::Model::paraxial};
    for (std::size_t i = 0; i < n; ++i) {
      const int e = int(i * 7 % 5);  // 3, 4: a lens put whole
      Want w;
      w.lens = e < 3 ? lenses[e] : optics::Lens<double>{u(rng), u(rng), 0.5, 1.5, 1.0};
      w.frame = e < 3 ? frames[e] : frames[0];
      w.view = glm::normalize(-w.frame.n + 0.4 * glm::dvec3(u(rng), u(rng), u(rng)));
      const optics::Model m = models[(i / 3) % 4];
      w.slot = {std::uint32_t(i),          m,   m == optics::Model::mirror && i % 2 == 0,
                m == optics::Model::exact, 0.5, i % 3 == 0};
      if (e < 3) {
        tracer.PutShared(&keys[e], w.lens, w.frame, eye, w.view, w.slot, 0.7, 1.5);
      } else {
        tracer.Put(w.lens, w.frame, w.frame.ToLensPoint(eye), w.view, w.slot, 0.7, 1.5);
      }
      wants.push_back(w);
    }
    tracer.Trace();
    int ok = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Want& w = wants[i];
      glm::dvec3 want(0);
      optics::Status s = optics::TraceWorldDirection(
          w.lens, w.slot.model, w.frame, w.frame.ToLensPoint(eye), w.view, want, w.slot.mirrored);
      ASSERT_EQ(tracer.at(i).model_status, s) << i;
      glm::dvec3 retried(0);
      if (s != optics::Status::ok && w.slot.exact_retry &&
          optics::TraceWorldDirection(w.lens, optics::Model::paraxial, w.frame,
                                      w.frame.ToLensPoint(eye), w.view,
                                      retried) == optics::Status::ok) {
        s = optics::Status::ok;
        want = retried;
      }
      ASSERT_EQ(tracer.at(i).status, s) << i;
      EXPECT_EQ(tracer.lens(i).rho1, w.lens.rho1);
      EXPECT_EQ(tracer.axis(i), w.frame.n);
      EXPECT_EQ(tracer.F(i), w.slot.fresnel ? optics::FresnelDielectric(0.7, 1.5) : 0.0);
      if (s != optics::Status::ok) continue;
      ++ok;
      const glm::dvec3 got = tracer.direction(i);
      ASSERT_EQ(got.x, want.x) << i;
      ASSERT_EQ(got.y, want.y) << i;
      ASSERT_EQ(got.z, want.z) << i;
    }
    EXPECT_GT(ok, 60);
  }
}

TEST(RowBatch, LatticeLensesAreLocalLensBitForBit) {
  // Entry and exit points of every case of the lattice of lenses: spheres (convex, concave,
  // meniscus), flat surfaces on one side or both, concentric spheres, exits before the entry
  // (a negative thickness), grazing views, in runs between lenses put whole (Put): each lens,
  // frame, lens path, fallback and outgoing direction as LocalLens and TraceWorldDirection's,
  // every bit.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 400;
  RowTracer tracer(n);
  const glm::dvec3 eye(0.2, 0.5, 4);
  struct Want {
    bool lattice;
    SurfacePoint in, out;
    glm::dvec3 view;
    optics::Model model;
  };
  std::vector<Want> wants;
  const optics::Model models[] = {optics::Model::thin, optics::Model::paraxial,
                                  optics::Model::exact, optics::Model::mirror};
  for (std::size_t i = 0; i < n; ++i) {
    Want w;
    w.model = models[(i / 5) % 4];
    w.lattice = i % 11 != 3;
    const glm::dvec3 c(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    const double R = 0.5 + 0.7 * std::abs(u(rng));
    const glm::dvec3 d1 = glm::normalize(glm::dvec3(u(rng), u(rng), 1.5));
    const glm::dvec3 d2 = glm::normalize(glm::dvec3(u(rng), u(rng), -1.5));
    w.in.position = c + R * d1;
    w.in.normal = d1;
    w.in.curvature = 1 / R;
    const int kind = int(i % 6);
    const glm::dvec3 c2 = kind == 3 ? c + glm::dvec3(1e-4, 0, 0) : c + glm::dvec3(u(rng), 0, 0);
    w.out.position = c2 + R * d2;
    w.out.normal = d2;
    w.out.curvature = kind == 4 ? -1 / (3 * R) : 1 / R;
    if (kind == 1) w.in.curvature = 1e-9;                 // flat entry
    if (kind == 2) w.in.curvature = w.out.curvature = 0;  // both flat
    if (kind == 5) std::swap(w.in, w.out);                // the exit before the entry
    w.view = glm::normalize(0.5 * (w.in.position + w.out.position) - eye +
                            glm::dvec3(0.2 * u(rng), 0.2 * u(rng), 0));
    const RowTracer::Slot slot{std::uint32_t(i), w.model, false, false, 0.25, i % 2 == 0};
    SampleLens sl;
    if (!w.lattice && LocalLens(w.in, w.out, w.view, 1.5, sl, nullptr)) w.lattice = true;
    if (w.lattice) {
      tracer.PutLattice(w.in.position, w.in.normal, w.in.curvature, w.out.position, w.out.normal,
                        w.out.curvature, 1.5, eye, w.view, slot, 0.5, 1.5);
    } else {
      tracer.Put(sl.lens, sl.frame, sl.frame.ToLensPoint(eye), w.view, slot, 0.5, 1.5);
    }
    wants.push_back(w);
  }
  tracer.Trace();
  int failed = 0, ok = 0, flat = 0, concentric = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Want& w = wants[i];
    SampleLens sl;
    TileCounters counters;
    const std::optional<Fallback> fb = LocalLens(w.in, w.out, w.view, 1.5, sl, &counters);
    const std::int64_t code = tracer.lens_code(i);
    if (!w.lattice) {
      ASSERT_EQ(code, 0);
    } else {
      ASSERT_EQ(bool(code & optics::kSphereLensFlat), counters.lens_paths[int(LensPath::flat)] > 0)
          << i;
      ASSERT_EQ(bool(code & optics::kSphereLensConcentric),
                counters.lens_paths[int(LensPath::concentric)] > 0)
          << i;
      ASSERT_EQ(bool(code & optics::kSphereLensNegativeThickness),
                fb == Fallback::negative_thickness)
          << i;
      ASSERT_EQ(bool(code & optics::kSphereLensOutsideDomain), fb == Fallback::outside_domain) << i;
      flat += bool(code & optics::kSphereLensFlat);
      concentric += bool(code & optics::kSphereLensConcentric);
    }
    if (fb) {
      ++failed;
      continue;
    }
    const optics::Lens<double> lens = tracer.lens(i);
    ASSERT_EQ(lens.rho1, sl.lens.rho1) << i;
    ASSERT_EQ(lens.rho2, sl.lens.rho2) << i;
    ASSERT_EQ(lens.d, sl.lens.d) << i;
    const optics::LensFrame<double> f = tracer.frame(i);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(f.u[k], sl.frame.u[k]) << i;
      ASSERT_EQ(f.v[k], sl.frame.v[k]) << i;
      ASSERT_EQ(f.n[k], sl.frame.n[k]) << i;
    }
    glm::dvec3 want(0);
    const optics::Status s = optics::TraceWorldDirection(sl.lens, w.model, sl.frame,
                                                         sl.frame.ToLensPoint(eye), w.view, want);
    ASSERT_EQ(tracer.at(i).status, s) << i;
    if (s != optics::Status::ok) continue;
    ++ok;
    const glm::dvec3 got = tracer.direction(i);
    ASSERT_EQ(got.x, want.x) << i;
    ASSERT_EQ(got.y, want.y) << i;
    ASSERT_EQ(got.z, want.z) << i;
  }
  // Every case is exercised.
  EXPECT_GT(failed, 10);
  EXPECT_GT(ok, 100);
  EXPECT_GT(flat, 50);
  EXPECT_GT(concentric, 20);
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
