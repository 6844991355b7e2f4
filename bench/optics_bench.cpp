// ns per ray for every refraction model against a plain reflection, float and double.
//
// Two levels: the lens-frame core (the transverse form every model uses, Procedures 4 and 3's
// Eq. 8), and full 3D rays in world space (frame in, model, frame out). Baselines: the
// exact reflection off one sphere (Procedure 4 with q' = -q) and the paraxial reflection of
// Eq. 14, in the same frame and form; in 3D, a reflection-map direction r = d - 2 (d.n) n.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "optics/optics.h"

namespace {

using namespace lensmap::optics;

constexpr int kRays = 4096;

template <class T>
struct Bundle {
  std::vector<Vec2<T>> A, S;
  std::vector<T> zeta;
  std::vector<Ray<T>> world;
  std::vector<Vec3<T>> normals;
  LensFrame<T> frame;
  Lens<T> lens{T(0.5), T(-0.4), T(0.3), T(1.5), T(1)};

  Bundle() {
    std::uint64_t s = 12345;
    auto uni = [&](double lo, double hi) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      return lo + (hi - lo) * double(s >> 11) * 0x1.0p-53;
    };
    frame = *LensFrame<T>::Make(Vec3<T>(T(0.2), T(0.9), T(-0.3)), Vec3<T>(T(1), T(2), T(3)));
    for (int i = 0; i < kRays; ++i) {
      const double h = 0.8 * std::sqrt(uni(0, 1)), psi = uni(0, 6.283), th = uni(0, 0.3),
                   ph = uni(0, 6.283);
      const Vec3<T> o(T(h * std::cos(psi)), T(h * std::sin(psi)), T(0));
      const Vec3<T> d(T(std::sin(th) * std::cos(ph)), T(std::sin(th) * std::sin(ph)),
                      T(std::cos(th)));
      A.push_back({o.x, o.y});
      S.push_back({d.x, d.y});
      zeta.push_back(d.z);
      world.push_back({frame.ToWorldPoint(o), frame.ToWorldDirection(d)});
      Vec3<T> n(T(uni(-1, 1)), T(uni(-1, 1)), T(uni(-1, 1)));
      normals.push_back(n / length(n));
    }
  }
};

template <class T>
const Bundle<T>& SharedBundle() {
  static const Bundle<T> b;
  return b;
}

// ---- Lens-frame core ------------------------------------------------------------------------

// One model's function, called directly: the model is chosen per object, not per ray.
template <class T, class F>
void BM_CoreFn(benchmark::State& state, F&& fn) {
  const Bundle<T>& b = SharedBundle<T>();
  for (auto _ : state) {
    for (int i = 0; i < kRays; ++i) {
      PlaneRay<T> r = fn(b, i);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * kRays);
}

template <class T>
void BM_Core(benchmark::State& state, Model model) {
  switch (model) {
    case Model::none:
      return BM_CoreFn<T>(state, [](const Bundle<T>& b, int i) {
        return TraceNone(b.lens, b.A[i], b.S[i], b.zeta[i]);
      });
    case Model::plate:
      return BM_CoreFn<T>(state, [](const Bundle<T>& b, int i) {
        return TracePlate(b.lens, b.A[i], b.S[i], b.zeta[i]);
      });
    case Model::thin:
      return BM_CoreFn<T>(
          state, [](const Bundle<T>& b, int i) { return TraceThin(b.lens, b.A[i], b.S[i]); });
    case Model::paraxial:
      return BM_CoreFn<T>(
          state, [](const Bundle<T>& b, int i) { return TraceParaxial(b.lens, b.A[i], b.S[i]); });
    case Model::exact:
      return BM_CoreFn<T>(state, [](const Bundle<T>& b, int i) {
        return TraceExact(b.lens, b.A[i], b.S[i], b.zeta[i]);
      });
    case Model::mirror:
      return BM_CoreFn<T>(
          state, [](const Bundle<T>& b, int i) { return TraceMirror(b.lens, b.A[i], b.S[i]); });
  }
}

template <class T>
void BM_CoreReflectSphere(benchmark::State& state) {
  const Bundle<T>& b = SharedBundle<T>();
  for (auto _ : state) {
    for (int i = 0; i < kRays; ++i) {
      PlaneRay<T> r = ReflectExact(b.lens.rho1, b.lens.nu_out, b.A[i], b.S[i], b.zeta[i]);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * kRays);
}

template <class T>
void BM_CoreReflectEq14(benchmark::State& state) {
  const Bundle<T>& b = SharedBundle<T>();
  for (auto _ : state) {
    for (int i = 0; i < kRays; ++i) {
      PlaneRay<T> r = ReflectParaxial(b.lens.rho1, b.lens.nu_out, b.A[i], b.S[i]);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * kRays);
}

// ---- Full 3D rays in world space --------------------------------------------------------------

template <class T>
void BM_World(benchmark::State& state, Model model) {
  const Bundle<T>& b = SharedBundle<T>();
  for (auto _ : state) {
    for (int i = 0; i < kRays; ++i) {
      Traced<T> t = TraceWorld(b.lens, model, b.frame, b.world[i]);
      benchmark::DoNotOptimize(t);
    }
  }
  state.SetItemsProcessed(state.iterations() * kRays);
}

template <class T>
void BM_WorldReflectVector(benchmark::State& state) {
  const Bundle<T>& b = SharedBundle<T>();
  for (auto _ : state) {
    for (int i = 0; i < kRays; ++i) {
      Vec3<T> r = Reflect(b.world[i].direction, b.normals[i]);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(state.iterations() * kRays);
}

template <class T>
void RegisterAll(const char* precision) {
  const std::string p = precision;
  for (Model m : kAllModels) {
    benchmark::RegisterBenchmark(("core/" + std::string(ToString(m)) + "/" + p).c_str(),
                                 [m](benchmark::State& st) { BM_Core<T>(st, m); });
  }
  benchmark::RegisterBenchmark(("core/reflect_sphere/" + p).c_str(), BM_CoreReflectSphere<T>);
  benchmark::RegisterBenchmark(("core/reflect_eq14/" + p).c_str(), BM_CoreReflectEq14<T>);
  for (Model m : kAllModels) {
    benchmark::RegisterBenchmark(("world/" + std::string(ToString(m)) + "/" + p).c_str(),
                                 [m](benchmark::State& st) { BM_World<T>(st, m); });
  }
  benchmark::RegisterBenchmark(("world/reflect_vector/" + p).c_str(), BM_WorldReflectVector<T>);
}

}  // namespace

int main(int argc, char** argv) {
  RegisterAll<float>("float");
  RegisterAll<double>("double");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
