// Tests of lib/optics against independent computations: a textbook vector Snell tracer in
// long double (ray-sphere quadratic, unit vectors, the naive refraction formula), analytic
// cases, and the properties the paper states.
#include <gtest/gtest.h>

#include <glm/mat3x3.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "optics/batch.h"
#include "optics/optics.h"
#include "optics/stability.h"

namespace lensmap::optics {
namespace {

using LD = long double;

// ---- An independent reference tracer (textbook, long double) --------------------------------

struct RefRay {
  bool ok = false;
  Vec3<LD> p;  // a point of the ray
  Vec3<LD> d;  // unit direction
};

// Intersects the ray with the surface whose vertex is at z = zv and curvature rho, taking the
// hit on the cap nearest the vertex; refracts from n1 into n2 with the naive Snell formula.
RefRay RefSurface(const RefRay& in, LD rho, LD zv, LD n1, LD n2) {
  RefRay out;
  LD t;
  Vec3<LD> normal;  // unit, facing against the incident direction
  if (rho == 0) {
    if (in.d.z == 0) return out;
    t = (zv - in.p.z) / in.d.z;
    normal = Vec3<LD>(0, 0, -1);
  } else {
    const LD R = 1 / rho;
    const Vec3<LD> c(0, 0, zv + R);
    const Vec3<LD> oc = in.p - c;
    const LD b = dot(oc, in.d);
    const LD cc = dot(oc, oc) - R * R;
    const LD disc = b * b - cc;
    if (disc < 0) return out;
    const LD t1 = -b - std::sqrt(disc), t2 = -b + std::sqrt(disc);
    // The cap near the vertex: the hit whose z is closer to zv.
    const LD z1 = in.p.z + t1 * in.d.z, z2 = in.p.z + t2 * in.d.z;
    t = std::abs(z1 - zv) < std::abs(z2 - zv) ? t1 : t2;
    const Vec3<LD> hit = in.p + t * in.d;
    normal = (hit - c) / std::abs(R);
    if (dot(normal, in.d) > 0) normal = -normal;
  }
  const Vec3<LD> hit = in.p + t * in.d;
  const LD eta = n1 / n2;
  const LD cos_i = -dot(normal, in.d);
  const LD sin2_t = eta * eta * (1 - cos_i * cos_i);
  if (sin2_t > 1) return out;
  out.d = eta * in.d + (eta * cos_i - std::sqrt(1 - sin2_t)) * normal;
  out.d /= length(out.d);
  out.p = hit;
  out.ok = true;
  return out;
}

// The whole lens; the result is placed on the plane z = d.
RefRay RefLens(const Lens<LD>& lens, const Vec3<LD>& origin, const Vec3<LD>& dir) {
  RefRay r{true, origin, dir / length(dir)};
  r = RefSurface(r, lens.rho1, 0, lens.nu_out, lens.nu);
  if (!r.ok) return r;
  r = RefSurface(r, lens.rho2, lens.d, lens.nu, lens.nu_out);
  if (!r.ok) return r;
  r.p = r.p + ((lens.d - r.p.z) / r.d.z) * r.d;
  return r;
}

// ---- Seeded random rays ---------------------------------------------------------------------

struct Rng {
  std::uint64_t s;
  double Uniform(double lo, double hi) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * double(s >> 11) * 0x1.0p-53;
  }
};

template <class T>
Ray<T> RandomRay(Rng& rng, double h_max, double theta_max) {
  const double h = h_max * std::sqrt(rng.Uniform(0, 1)), psi = rng.Uniform(0, 2 * M_PI);
  const double th = rng.Uniform(0, theta_max), ph = rng.Uniform(0, 2 * M_PI);
  return {Vec3<T>(T(h * std::cos(psi)), T(h * std::sin(psi)), T(0)),
          Vec3<T>(T(std::sin(th) * std::cos(ph)), T(std::sin(th) * std::sin(ph)), T(std::cos(th)))};
}

template <class A, class B>
double Dist(const Vec3<A>& a, const Vec3<B>& b) {
  return double(length(Vec3<LD>(a) - Vec3<LD>(b)));
}

const Lens<double> kLenses[] = {
    {0.5, -0.5, 0.4, 1.5, 1},     // biconvex
    {-0.4, 0.3, 0.1, 1.6, 1},     // biconcave (Fig. 1)
    {0.6, 0.3, 0.3, 1.5, 1},      // meniscus
    {0.0, 0.0, 0.5, 1.5, 1},      // plate
    {0.3, -0.2, 0.5, 1.33, 1.1},  // another outside medium
    {0.25, -0.25, 0.4, 2.42, 1},  // diamond
};

// ---- Property 1 -----------------------------------------------------------------------------

template <class T>
void CheckSnell(double tol) {
  Rng rng{7};
  int tir = 0;
  for (int i = 0; i < 2000; ++i) {
    const T nu1 = T(rng.Uniform(0.8, 2.5)), nu2 = T(rng.Uniform(0.8, 2.5));
    Vec3<T> o(T(rng.Uniform(-1, 1)), T(rng.Uniform(-1, 1)), T(rng.Uniform(-1, 1)));
    o /= length(o);
    Vec3<T> s(T(rng.Uniform(-1, 1)), T(rng.Uniform(-1, 1)), T(rng.Uniform(-1, 1)));
    s *= nu1 / length(s);
    const Interaction<T> r = Refract(s, o, nu1, nu2);
    const auto tangential = [&](const Vec3<T>& v) { return v - dot(v, o) * o; };
    if (r.status == Status::total_internal_reflection) {
      ++tir;
      // Snell would need sin(theta_t) > 1; the reflected ray is returned.
      EXPECT_GT(double(length(tangential(s))), double(nu2) * (1 - tol));
      EXPECT_NEAR(double(length(r.s)), double(nu1), tol * 4);
      EXPECT_NEAR(double(dot(r.s, o)), -double(dot(s, o)), tol * 4);
      continue;
    }
    ASSERT_EQ(r.status, Status::ok);
    EXPECT_NEAR(double(length(r.s)), double(nu2), tol * 4) << i;    // |s'| = nu2
    EXPECT_LT(Dist(tangential(r.s), tangential(s)), tol * 4) << i;  // nu1 sin = nu2 sin
    EXPECT_GE(double(dot(r.s, o) * dot(s, o)), 0.0) << i;           // same side
  }
  EXPECT_GT(tir, 50);  // the sample does exercise total internal reflection
}

TEST(OpticsInterface, SnellInvariantsHoldToRoundingFloat) {
  CheckSnell<float>(1e-6);
}
TEST(OpticsInterface, SnellInvariantsHoldToRoundingDouble) {
  CheckSnell<double>(1e-14);
}

TEST(OpticsInterface, StableFormNearEqualIndices) {
  // nu2 = nu1 (1 + 1e-12) at normal incidence: the naive form cancels, the stable one does not.
  const double nu1 = 1.5, nu2 = 1.5 * (1 + 1e-12);
  const Vec3<double> s(0, 0, nu1), o(0, 0, 1);
  const Interaction<double> r = Refract(s, o, nu1, nu2);
  ASSERT_EQ(r.status, Status::ok);
  const LD exact = std::sqrt(LD(nu2) * nu2 - LD(nu1) * nu1 + LD(nu1) * nu1) - LD(nu1);
  EXPECT_NEAR(double((LD(r.s.z) - nu1) / exact), 1.0, 1e-3);
}

TEST(OpticsInterface, ReflectionLaw) {
  Rng rng{9};
  for (int i = 0; i < 500; ++i) {
    Vec3<double> o(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    o /= length(o);
    const Vec3<double> s(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const Vec3<double> r = Reflect(s, o);
    EXPECT_NEAR(length(r), length(s), 1e-14);
    EXPECT_NEAR(dot(r, o), -dot(s, o), 1e-14);
    EXPECT_LT(Dist(r - dot(r, o) * o, s - dot(s, o) * o), 1e-14);
  }
}

// ---- Procedure 4 against the independent tracer ---------------------------------------------

template <class T>
void CheckExactAgainstReference(double tol) {
  for (const Lens<double>& lens_d : kLenses) {
    const Lens<T> lens = lens_d.As<T>();
    const Lens<LD> lens_ld = lens_d.As<LD>();
    Rng rng{11};
    int ok = 0;
    for (int i = 0; i < 400; ++i) {
      const Ray<T> ray = RandomRay<T>(rng, 1.0, 0.4);
      const Traced<T> t = Trace(lens, Model::exact, ray);
      const RefRay ref = RefLens(lens_ld, Vec3<LD>(ray.origin), Vec3<LD>(ray.direction));
      if (!ref.ok) {
        EXPECT_NE(t.status, Status::ok) << "ray " << i;
        continue;
      }
      // Rays the reference traces but whose hits lie beyond the rim are misses for us.
      if (t.status == Status::miss) continue;
      ASSERT_EQ(t.status, Status::ok) << "ray " << i;
      ++ok;
      EXPECT_LT(Dist(t.direction, ref.d), tol) << "ray " << i;
      EXPECT_LT(Dist(t.origin, ref.p), tol * 10) << "ray " << i;
    }
    EXPECT_GT(ok, 300) << "rho1 " << lens_d.rho1;
  }
}

TEST(OpticsExact, MatchesIndependentTracerDouble) {
  CheckExactAgainstReference<double>(1e-12);
}
TEST(OpticsExact, MatchesIndependentTracerFloat) {
  CheckExactAgainstReference<float>(2e-5);
}
TEST(OpticsExact, MatchesIndependentTracerLongDouble) {
  CheckExactAgainstReference<LD>(1e-15);
}

TEST(OpticsExact, FloatAgreesWithDouble) {
  Rng rng{13};
  const Lens<double> lens = kLenses[0];
  for (int i = 0; i < 1000; ++i) {
    const Ray<double> rd = RandomRay<double>(rng, 0.9, 0.3);
    const Ray<float> rf{Vec3<float>(rd.origin), Vec3<float>(rd.direction)};
    const Traced<double> td = Trace(lens, Model::exact, rd);
    const Traced<float> tf = Trace(lens.As<float>(), Model::exact, rf);
    ASSERT_EQ(td.status, tf.status);
    if (td.status != Status::ok) continue;
    EXPECT_LT(Dist(tf.direction, td.direction), 1e-5);
    EXPECT_LT(Dist(tf.origin, td.origin), 1e-5);
  }
}

TEST(OpticsExact, ReversibleBackwardTrace) {
  // Tracing the outgoing ray backward through the reversed lens returns the input ray. The
  // reversed lens, seen in its own frame (z -> d - z), has rho1' = -rho2, rho2' = -rho1.
  for (const Lens<double>& lens : kLenses) {
    const Lens<double> rev{-lens.rho2, -lens.rho1, lens.d, lens.nu, lens.nu_out};
    Rng rng{17};
    for (int i = 0; i < 300; ++i) {
      const Ray<double> ray = RandomRay<double>(rng, 0.8, 0.3);
      const Traced<double> t = Trace(lens, Model::exact, ray);
      if (t.status != Status::ok) continue;
      const Ray<double> back{Vec3<double>(t.origin.x, t.origin.y, 0),
                             Vec3<double>(-t.direction.x, -t.direction.y, t.direction.z)};
      const Traced<double> b = Trace(rev, Model::exact, back);
      ASSERT_EQ(b.status, Status::ok) << i;
      const Vec3<double> u = ray.direction / length(ray.direction);
      EXPECT_LT(Dist(b.direction, Vec3<double>(-u.x, -u.y, u.z)), 1e-12) << i;
      EXPECT_NEAR(b.origin.x, ray.origin.x, 1e-12);
      EXPECT_NEAR(b.origin.y, ray.origin.y, 1e-12);
    }
  }
}

TEST(OpticsExact, IndexOneLeavesEveryRayUnchanged) {
  for (Model m :
       {Model::exact, Model::paraxial, Model::thin, Model::plate, Model::mirror, Model::none}) {
    const Lens<double> lens{0.7, -0.3, 0.5, 1.0, 1.0};
    Rng rng{19};
    for (int i = 0; i < 200; ++i) {
      const Ray<double> ray = RandomRay<double>(rng, 0.8, 0.4);
      const Traced<double> t = Trace(lens, m, ray);
      ASSERT_EQ(t.status, Status::ok);
      EXPECT_LT(Dist(t.direction, ray.direction), 1e-15) << ToString(m);
      if (m == Model::thin || m == Model::mirror) continue;  // thin: A' = A by definition
      if (m == Model::paraxial) continue;  // paraxial transfer: A' = A + d S (sin, not tan)
      const Vec3<double> straight = ray.origin + (lens.d / ray.direction.z) * ray.direction;
      EXPECT_LT(Dist(t.origin, straight), 1e-14) << ToString(m);
    }
  }
}

TEST(OpticsExact, PlateGivesUndeviatedRayWithLateralShift) {
  const double d = 0.7, nu = 1.5;
  for (Model m : {Model::plate, Model::exact}) {
    const Lens<double> plate{0, 0, d, nu, 1};
    for (int k = 0; k < 89; ++k) {
      const double theta = k * M_PI / 180;
      const Ray<double> ray{{0.2, -0.1, 0}, {std::sin(theta), 0, std::cos(theta)}};
      const Traced<double> t = Trace(plate, m, ray);
      ASSERT_EQ(t.status, Status::ok);
      EXPECT_LT(Dist(t.direction, ray.direction), 1e-15);  // closed form: unchanged
      // Snell: sin(theta_t) = sin(theta) / nu; the ray crosses the plate at theta_t.
      const double theta_t = std::asin(std::sin(theta) / nu);
      EXPECT_NEAR(t.origin.x, 0.2 + d * std::tan(theta_t), 1e-14) << k;
      EXPECT_NEAR(t.origin.y, -0.1, 1e-15);
      EXPECT_EQ(t.origin.z, d);
    }
  }
}

TEST(OpticsExact, StatusesAreReportedNeverNaN) {
  // Beyond the rim of a sphere of radius 1: a miss.
  const Lens<double> ball{1, -1, 2, 1.5, 1};
  Traced<double> t = Trace(ball, Model::exact, Ray<double>{{1.5, 0, 0}, {0, 0, 1}});
  EXPECT_EQ(t.status, Status::miss);
  EXPECT_TRUE(std::isfinite(t.origin.x) && std::isfinite(t.direction.z));
  // An air bubble in water-like glass: past the critical angle at entry, no refracted ray.
  const Lens<double> bubble{0, 0, 0.5, 1.0, 1.5};
  const double theta = std::asin(1 / 1.5) + 1e-3;
  t = Trace(bubble, Model::exact, Ray<double>{{0, 0, 0}, {std::sin(theta), 0, std::cos(theta)}});
  EXPECT_EQ(t.status, Status::total_internal_reflection);
  // A paraxial model pushed outside its domain.
  const Lens<double> strong{50, -50, 0.01, 1.5, 1};
  t = Trace(strong, Model::paraxial, Ray<double>{{0.5, 0, 0}, {0, 0, 1}});
  EXPECT_EQ(t.status, Status::outside_domain);
  // A direction parallel to the vertex plane cannot be placed on it.
  t = Trace(ball, Model::exact, Ray<double>{{0, 0, 0}, {1, 0, 0}});
  EXPECT_EQ(t.status, Status::outside_domain);
  EXPECT_TRUE(std::isfinite(t.direction.x));
}

TEST(OpticsExact, NegativeAxialComponentFollowsProcedure3) {
  // A ray with zeta < 0 is traced mirrored in z and its outgoing axial sign restored.
  const Lens<double> lens = kLenses[0];
  Rng rng{23};
  for (int i = 0; i < 100; ++i) {
    const Ray<double> ray = RandomRay<double>(rng, 0.8, 0.3);
    const Ray<double> flipped{ray.origin, {ray.direction.x, ray.direction.y, -ray.direction.z}};
    const Traced<double> a = Trace(lens, Model::exact, ray);
    const Traced<double> b = Trace(lens, Model::exact, flipped);
    ASSERT_EQ(a.status, b.status);
    EXPECT_EQ(b.direction.z, -a.direction.z);
    EXPECT_EQ(b.direction.x, a.direction.x);
    EXPECT_EQ(b.origin.x, a.origin.x);
  }
}

// ---- Paraxial and thin lens -----------------------------------------------------------------

TEST(OpticsParaxial, Eq12EqualsMatrixComposition) {
  for (const Lens<double>& lens : kLenses) {
    const RayMatrix<double> eq12 = ParaxialMatrix(lens);
    const auto surfaces = LensSurfaces(lens);
    const RayMatrix<double> comp =
        ParaxialMatrix<double>(std::span<const Surface<double>>(surfaces), lens.nu_out);
    EXPECT_NEAR(eq12.a, comp.a, 1e-15);
    EXPECT_NEAR(eq12.b, comp.b, 1e-15);
    EXPECT_NEAR(eq12.c, comp.c, 1e-15);
    EXPECT_NEAR(eq12.d, comp.d, 1e-15);
    EXPECT_NEAR(eq12.determinant(), 1.0, 1e-15);  // alpha delta - beta gamma = 1
    if (lens.nu_out == 1) {
      // Eq. 12 exactly as the paper writes it for air.
      const double nu = lens.nu, d = lens.d, r1 = lens.rho1, r2 = lens.rho2;
      EXPECT_NEAR(eq12.a, (d / nu) * (1 - nu) * r1 + 1, 1e-15);
      EXPECT_NEAR(eq12.b, d / nu, 1e-15);
      EXPECT_NEAR(eq12.c, (1 - nu) * (r1 - r2) - (nu - 1) * (nu - 1) * (d / nu) * r1 * r2, 1e-15);
      EXPECT_NEAR(eq12.d, 1 + (d / nu) * (nu - 1) * r2, 1e-15);
    }
  }
}

// Least-squares slope of log(err) against log(x).
double LogSlope(const std::vector<double>& x, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = double(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double lx = std::log(x[i]), ly = std::log(err[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST(OpticsParaxial, ErrorAgainstExactFallsAsHCubed) {
  for (const Lens<double>& lens : kLenses) {
    if (lens.rho1 == 0 && lens.rho2 == 0) continue;  // a plate: the error is in tan vs sin only
    std::vector<double> hs, errs;
    for (double h = 0.2; h > 2e-3; h /= 1.6) {
      // Ray height h and slope proportional to h: every second-order term scales as h^2.
      double worst = 0;
      for (int k = 0; k < 8; ++k) {
        const double psi = k * 0.7, slope = 0.3 * h * std::cos(k * 1.3);
        Ray<LD> ray{{LD(h * std::cos(psi)), LD(h * std::sin(psi)), 0},
                    {LD(slope * std::cos(k * 2.1)), LD(slope * std::sin(k * 2.1)), 1}};
        const Traced<LD> ex = Trace(lens.As<LD>(), Model::exact, ray);
        const Traced<LD> px = Trace(lens.As<LD>(), Model::paraxial, ray);
        ASSERT_EQ(ex.status, Status::ok);
        ASSERT_EQ(px.status, Status::ok);
        worst = std::max({worst, Dist(ex.direction, px.direction), Dist(ex.origin, px.origin)});
      }
      hs.push_back(h);
      errs.push_back(worst);
    }
    const double slope = LogSlope(hs, errs);
    EXPECT_NEAR(slope, 3.0, 0.15) << "rho1 " << lens.rho1 << " rho2 " << lens.rho2;
  }
}

TEST(OpticsThin, ErrorAgainstParaxialFallsAsThicknessVanishes) {
  const Lens<double> base{0.5, -0.4, 0, 1.5, 1};
  Rng rng{29};
  std::vector<Ray<double>> rays;
  for (int i = 0; i < 50; ++i) rays.push_back(RandomRay<double>(rng, 0.2, 0.05));
  std::vector<double> ds, errs;
  for (double d = 0.5; d > 1e-4; d /= 3) {
    Lens<double> lens = base;
    lens.d = d;
    double worst = 0;
    for (const Ray<double>& r : rays) {
      const Traced<double> th = Trace(lens, Model::thin, r), px = Trace(lens, Model::paraxial, r);
      worst = std::max(worst, Dist(th.direction, px.direction));
    }
    ds.push_back(d);
    errs.push_back(worst);
  }
  EXPECT_NEAR(LogSlope(ds, errs), 1.0, 0.05);  // linear in d
  Lens<double> zero = base;
  for (const Ray<double>& r : rays) {  // d = 0: thin and paraxial agree to rounding
    EXPECT_LT(
        Dist(Trace(zero, Model::thin, r).direction, Trace(zero, Model::paraxial, r).direction),
        1e-15);
  }
}

TEST(OpticsThin, LensmakerPower) {
  // S' = S - P A with P = (nu - 1)(rho1 - rho2): an axis-parallel ray at height h crosses the
  // axis at the focal distance 1/P.
  const Lens<double> lens{0.5, -0.5, 0, 1.5, 1};
  const double P = (lens.nu - 1) * (lens.rho1 - lens.rho2);
  const Traced<double> t = Trace(lens, Model::thin, Ray<double>{{0.01, 0, 0}, {0, 0, 1}});
  const double focal = -t.origin.x / (t.direction.x / t.direction.z);
  EXPECT_NEAR(focal, 1 / P, 1e-4 / P);
}

// ---- Procedure 11: the mirror identity --------------------------------------------------------

TEST(OpticsMirror, MirroredReflectionEqualsThinLensInWorldSpace) {
  Rng rng{31};
  for (int f = 0; f < 20; ++f) {
    const Vec3<double> axis(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const Vec3<double> vertex(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    const auto frame = LensFrame<double>::Make(axis, vertex);
    ASSERT_TRUE(frame);
    const Lens<double> lens{rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0.2, rng.Uniform(1.1, 2), 1};
    // M_n = I - 2 n n^T as a matrix, built here independently of the library.
    const Vec3<double> n = frame->n;
    glm::dmat3 M(1.0);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) M[c][r] -= 2 * n[r] * n[c];
    EXPECT_NEAR(glm::determinant(M), -1.0, 1e-14);
    // The equivalent mirror: 2 rho_m = (1 - nu)(rho1 - rho2).
    const double rho_m = 0.5 * (1 - lens.nu) * (lens.rho1 - lens.rho2);
    for (int i = 0; i < 50; ++i) {
      const Ray<double> local = RandomRay<double>(rng, 0.5, 0.3);
      const Ray<double> world{frame->ToWorldPoint(local.origin),
                              frame->ToWorldDirection(local.direction)};
      // Eq. 14 reflection in the lens frame, taken to world space: r.
      const Vec2<double> A(local.origin.x, local.origin.y), S(local.direction.x, local.direction.y);
      const Vec2<double> Sr = 2 * rho_m * A + S;
      const Vec3<double> r_local(Sr.x, Sr.y, -std::sqrt(1 - dot(Sr, Sr)));
      const Vec3<double> r = frame->ToWorldDirection(r_local);
      const Vec3<double> mirrored = M * r;
      const Traced<double> thin = TraceWorld(lens, Model::thin, *frame, world);
      const Traced<double> mirror = TraceWorld(lens, Model::mirror, *frame, world);
      ASSERT_EQ(thin.status, Status::ok);
      ASSERT_EQ(mirror.status, Status::ok);
      EXPECT_LT(Dist(mirrored, thin.direction), 1e-13);
      EXPECT_LT(Dist(mirror.direction, thin.direction), 1e-13);
    }
  }
}

TEST(OpticsMirror, Eq15MirrorOnTheFirstSurface) {
  // With rho2 = rho1 (nu + 1)/(nu - 1) the equivalent mirror is surface 1 itself.
  const double nu = 1.5, rho1 = 0.3;
  const Lens<double> lens{rho1, rho1 * (nu + 1) / (nu - 1), 0, nu, 1};
  EXPECT_NEAR(MirrorCurvature(lens), rho1, 1e-15);
}

// ---- Procedure 3: frames ----------------------------------------------------------------------

TEST(OpticsFrame, OrthonormalRightHandedAndRoundTrips) {
  Rng rng{37};
  for (int i = 0; i < 1000; ++i) {
    Vec3<double> axis(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    if (i < 6) axis = Vec3<double>(0, 0, 0), axis[i % 3] = (i < 3 ? 1 : -1);  // the axes
    const auto f = LensFrame<double>::Make(axis, {1, 2, 3});
    ASSERT_TRUE(f);
    EXPECT_NEAR(length(f->u), 1, 1e-15);
    EXPECT_NEAR(length(f->v), 1, 1e-15);
    EXPECT_NEAR(dot(f->u, f->v), 0, 1e-15);
    EXPECT_NEAR(dot(f->u, f->n), 0, 1e-15);
    const Vec3<double> c(f->u.y * f->v.z - f->u.z * f->v.y, f->u.z * f->v.x - f->u.x * f->v.z,
                         f->u.x * f->v.y - f->u.y * f->v.x);
    EXPECT_LT(Dist(c, f->n), 1e-15);  // u x v = n
    const Vec3<double> p(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-5, 5));
    EXPECT_LT(Dist(f->ToWorldPoint(f->ToLensPoint(p)), p), 1e-14);
  }
  EXPECT_FALSE(LensFrame<double>::Make({0, 0, 0}, {0, 0, 0}));
}

TEST(OpticsFrame, WorldTraceEqualsLensFrameTrace) {
  Rng rng{41};
  const Lens<double> lens = kLenses[2];
  const auto f = LensFrame<double>::Make({0.3, -0.8, 0.5}, {2, -1, 4});
  for (Model m : kAllModels) {
    for (int i = 0; i < 50; ++i) {
      const Ray<double> local = RandomRay<double>(rng, 0.5, 0.3);
      const Traced<double> a = Trace(lens, m, local);
      const Traced<double> b = TraceWorld(
          lens, m, *f, {f->ToWorldPoint(local.origin), f->ToWorldDirection(local.direction)});
      ASSERT_EQ(a.status, b.status);
      EXPECT_LT(Dist(f->ToWorldDirection(a.direction), b.direction), 1e-14) << ToString(m);
      EXPECT_LT(Dist(f->ToWorldPoint(a.origin), b.origin), 1e-13) << ToString(m);
    }
  }
}

// The renderer's direction-only trace is TraceWorld's direction to the bit, for every model and
// every lens, rays that miss or fail included (the same status), and for `mirror` with the
// equivalent mirror it is ReflectEquivalentMirror's r; a failed trace leaves `out` untouched.
TEST(OpticsFrame, DirectionOnlyTraceIsTraceWorldsDirectionBitForBit) {
  Rng rng{43};
  const auto f = LensFrame<double>::Make({-0.4, 0.7, 0.6}, {1, 3, -2});
  int ok = 0, failed = 0;
  for (const Lens<double>& lens : kLenses) {
    for (Model m : kAllModels) {
      for (int i = 0; i < 200; ++i) {
        // Wide apertures and angles: some rays miss or leave no real ray.
        const Ray<double> local = RandomRay<double>(rng, 1.5, 0.9);
        const Ray<double> world{f->ToWorldPoint(local.origin),
                                f->ToWorldDirection(local.direction)};
        const Traced<double> t = TraceWorld(lens, m, *f, world);
        const Vec3<double> untouched(7, 8, 9);
        Vec3<double> d = untouched;
        const Status s =
            TraceWorldDirection(lens, m, *f, f->ToLensPoint(world.origin), world.direction, d);
        ASSERT_EQ(s, t.status) << ToString(m);
        if (s != Status::ok) {
          EXPECT_EQ(d, untouched);
          ++failed;
          continue;
        }
        ++ok;
        EXPECT_EQ(d.x, t.direction.x) << ToString(m);
        EXPECT_EQ(d.y, t.direction.y) << ToString(m);
        EXPECT_EQ(d.z, t.direction.z) << ToString(m);
        if (m == Model::mirror) {
          const Traced<double> r = ReflectEquivalentMirror(lens, *f, world);
          Vec3<double> e;
          ASSERT_EQ(TraceWorldDirection(lens, m, *f, f->ToLensPoint(world.origin), world.direction,
                                        e, /*equivalent_mirror=*/true),
                    r.status);
          EXPECT_EQ(e, r.direction);
        }
      }
    }
  }
  EXPECT_GT(ok, 1000);
  EXPECT_GT(failed, 10);  // (the failing paths are exercised)
}

// The batched trace (columns, several lanes wide) is TraceWorldDirection, to the bit: every
// model (exact's plates, misses beyond the rim and total internal reflections included), each ray
// through its own lens and frame, failing rays included (the same status), at lengths that leave
// vector tails and cross the chunks.
TEST(OpticsBatch, ColumnsTraceAsTraceWorldDirectionBitForBit) {
  Rng rng{47};
  for (std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(64), std::size_t(203)}) {
    for (Model m : kAllModels) {
      for (bool eq : {false, true}) {
        if (eq && m != Model::mirror) continue;
        std::vector<Lens<double>> lenses(n);
        std::vector<LensFrame<double>> frames(n);
        std::vector<Vec3<double>> origins(n), dirs(n);
        std::vector<double> col[20];
        for (auto& v : col) v.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          Lens<double> l = kLenses[i % std::size(kLenses)];
          l.rho1 *= rng.Uniform(0.5, 2);   // (every lens its own)
          if (i % 9 == 4) l.nu_out = 1.8;  // denser outside: a plate reflects totally
          lenses[i] = l;
          frames[i] = *LensFrame<double>::Make(
              {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0.1, 1)},
              {rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2)});
          const Ray<double> local = RandomRay<double>(rng, 1.5, 1.0);
          origins[i] = local.origin + Vec3<double>(0, 0, rng.Uniform(-3, -0.5));
          dirs[i] = frames[i].ToWorldDirection(local.direction) * rng.Uniform(0.5, 2);
          if (i % 17 == 5) dirs[i] = Vec3<double>(0);                  // no direction
          if (i % 23 == 7) dirs[i] = frames[i].u + 0.0 * frames[i].n;  // along the vertex plane
          const double v[20] = {l.rho1,        l.rho2,        l.d,           l.nu,
                                l.nu_out,      frames[i].u.x, frames[i].u.y, frames[i].u.z,
                                frames[i].v.x, frames[i].v.y, frames[i].v.z, frames[i].n.x,
                                frames[i].n.y, frames[i].n.z, origins[i].x,  origins[i].y,
                                origins[i].z,  dirs[i].x,     dirs[i].y,     dirs[i].z};
          for (int k = 0; k < 20; ++k) col[k][i] = v[k];
        }
        std::vector<double> ox(n), oy(n), oz(n);
        std::vector<std::int64_t> st(n);
        DirectionColumns c;
        const double** in[20] = {&c.rho1, &c.rho2, &c.d,  &c.nu, &c.nu_out, &c.ux, &c.uy,
                                 &c.uz,   &c.vx,   &c.vy, &c.vz, &c.nx,     &c.ny, &c.nz,
                                 &c.ox,   &c.oy,   &c.oz, &c.wx, &c.wy,     &c.wz};
        for (int k = 0; k < 20; ++k) *in[k] = col[k].data();
        c.out_x = ox.data();
        c.out_y = oy.data();
        c.out_z = oz.data();
        c.status = st.data();
        TraceDirections(m, eq, n, c);
        int failed = 0;
        for (std::size_t i = 0; i < n; ++i) {
          Vec3<double> e(0);
          const Status s = TraceWorldDirection(lenses[i], m, frames[i], origins[i], dirs[i], e, eq);
          ASSERT_EQ(std::int64_t(s), st[i]) << ToString(m) << " " << i;
          if (s != Status::ok) {
            ++failed;
            continue;
          }
          EXPECT_EQ(ox[i], e.x) << ToString(m) << " " << i;
          EXPECT_EQ(oy[i], e.y) << ToString(m) << " " << i;
          EXPECT_EQ(oz[i], e.z) << ToString(m) << " " << i;
        }
        if (n == 203) {
          EXPECT_GT(failed, 0) << ToString(m);
        }
      }
    }
  }
}

// The batched trace of rays sharing one lens, frame and origin (`shared`: entry 0 of their
// columns, as an object's own lens) is TraceWorldDirection, to the bit, under every model, at
// lengths that leave vector tails and cross the chunks (exact spreads the lens over a chunk).
TEST(OpticsBatch, SharedLensColumnsTraceAsTraceWorldDirectionBitForBit) {
  Rng rng{48};
  int ok = 0, failed = 0;
  for (std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(64), std::size_t(203)}) {
    for (Model m : kAllModels) {
      for (bool eq : {false, true}) {
        if (eq && m != Model::mirror) continue;
        for (const Lens<double>& l : kLenses) {
          const LensFrame<double> frame = *LensFrame<double>::Make(
              {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0.1, 1)},
              {rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2)});
          const Vec3<double> origin(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5),
                                    rng.Uniform(-3, -0.5));
          const double lens[17] = {l.rho1,    l.rho2,    l.d,       l.nu,      l.nu_out,  frame.u.x,
                                   frame.u.y, frame.u.z, frame.v.x, frame.v.y, frame.v.z, frame.n.x,
                                   frame.n.y, frame.n.z, origin.x,  origin.y,  origin.z};
          std::vector<Vec3<double>> dirs(n);
          std::vector<double> wx(n), wy(n), wz(n), ox(n), oy(n), oz(n);
          std::vector<std::int64_t> st(n);
          for (std::size_t i = 0; i < n; ++i) {
            // Rays at up to 80 degrees off the axis, toward the lens and away, some beyond its rim.
            const Vec3<double> local(rng.Uniform(-2.5, 2.5), rng.Uniform(-2.5, 2.5),
                                     i % 11 == 3 ? -0.5 : 1.0);
            dirs[i] = frame.ToWorldDirection(local);
            wx[i] = dirs[i].x;
            wy[i] = dirs[i].y;
            wz[i] = dirs[i].z;
          }
          DirectionColumns c;
          const double** in[17] = {&c.rho1, &c.rho2, &c.d,  &c.nu, &c.nu_out, &c.ux,
                                   &c.uy,   &c.uz,   &c.vx, &c.vy, &c.vz,     &c.nx,
                                   &c.ny,   &c.nz,   &c.ox, &c.oy, &c.oz};
          for (int k = 0; k < 17; ++k) *in[k] = &lens[k];
          c.wx = wx.data();
          c.wy = wy.data();
          c.wz = wz.data();
          c.out_x = ox.data();
          c.out_y = oy.data();
          c.out_z = oz.data();
          c.status = st.data();
          TraceDirections(m, eq, n, c, true);
          for (std::size_t i = 0; i < n; ++i) {
            Vec3<double> e(0);
            const Status s = TraceWorldDirection(l, m, frame, origin, dirs[i], e, eq);
            ASSERT_EQ(std::int64_t(s), st[i]) << ToString(m) << " " << i;
            if (s != Status::ok) {
              ++failed;
              continue;
            }
            ++ok;
            EXPECT_EQ(ox[i], e.x) << ToString(m) << " " << i;
            EXPECT_EQ(oy[i], e.y) << ToString(m) << " " << i;
            EXPECT_EQ(oz[i], e.z) << ToString(m) << " " << i;
          }
        }
      }
    }
  }
  EXPECT_GT(ok, 1000);
  EXPECT_GT(failed, 10);  // (the failing paths are exercised)
}

// The batched Fresnel factor is FresnelDielectric's, to the bit: grazing to normal incidence
// from either side, into denser and rarer media (total internal reflection), and the cases it
// returns 1 for (cos_i beyond 1, NaN, eta <= 0), at lengths that leave vector tails.
TEST(OpticsBatch, FresnelColumnsAreFresnelDielectricBitForBit) {
  Rng rng{5};
  std::vector<double> cos_i, eta;
  for (int i = 0; i < 997; ++i) {
    cos_i.push_back(rng.Uniform(-1.2, 1.2));
    eta.push_back(i % 3 == 0 ? 1 / rng.Uniform(1.0, 2.5) : rng.Uniform(1.0, 2.5));
  }
  const double specials[][2] = {{1, 1.5},   {0, 1.5},   {-1, 1.5},      {1, 1},    {0.3, 1},
                                {2, 1.5},   {NAN, 1.5}, {0.5, 0},       {0.5, -1}, {0.5, NAN},
                                {0.1, 0.5}, {0.9, 0.5}, {INFINITY, 1.5}};
  for (const auto& sp : specials) {
    cos_i.push_back(sp[0]);
    eta.push_back(sp[1]);
  }
  int total = 0;
  for (std::size_t n : {std::size_t(1), std::size_t(7), cos_i.size()}) {
    std::vector<double> out(n, -1);
    FresnelColumns(n, cos_i.data(), eta.data(), out.data());
    for (std::size_t i = 0; i < n; ++i) {
      const double want = FresnelDielectric(cos_i[i], eta[i]);
      ASSERT_EQ(std::memcmp(&out[i], &want, sizeof want), 0)
          << n << " " << i << ": " << cos_i[i] << " " << eta[i] << " " << out[i] << " " << want;
      total += n == cos_i.size() && want == 1.0;
    }
  }
  EXPECT_GT(total, 50);  // (the cases returning 1, total reflection among them, occur)
}

// ---- Lens systems (Fig. 9) --------------------------------------------------------------------

TEST(OpticsSystem, TwoLensesInSeriesEqualChainedSingleTraces) {
  const Lens<double> l1{0.5, -0.5, 0.3, 1.5, 1}, l2{0.2, -0.6, 0.2, 1.7, 1};
  const double gap = 0.8;
  const Surface<double> system[] = {
      {l1.rho1, l1.nu, l1.d}, {l1.rho2, 1, gap}, {l2.rho1, l2.nu, l2.d}, {l2.rho2, 1, 0}};
  const RayMatrix<double> m_sys = ParaxialMatrix<double>(system, 1.0);
  const RayMatrix<double> m_chain =
      ParaxialMatrix(l2) * TransferMatrix(gap, 1.0) * ParaxialMatrix(l1);
  EXPECT_NEAR(m_sys.a, m_chain.a, 1e-14);
  EXPECT_NEAR(m_sys.b, m_chain.b, 1e-14);
  EXPECT_NEAR(m_sys.c, m_chain.c, 1e-14);
  EXPECT_NEAR(m_sys.d, m_chain.d, 1e-14);
  Rng rng{43};
  for (int i = 0; i < 200; ++i) {
    const Ray<double> r = RandomRay<double>(rng, 0.3, 0.1);
    const Vec3<double> u = r.direction / length(r.direction);
    const PlaneRay<double> s =
        TraceExact<double>(system, 1.0, {r.origin.x, r.origin.y}, {u.x, u.y}, u.z);
    const Traced<double> t1 = Trace(l1, Model::exact, r);
    ASSERT_EQ(s.status, Status::ok);
    ASSERT_EQ(t1.status, Status::ok);
    // Carry the first lens's output across the gap onto the second lens's vertex plane.
    const Ray<double> mid{{t1.origin.x, t1.origin.y, -gap}, t1.direction};
    const Traced<double> t2 = Trace(l2, Model::exact, mid);
    ASSERT_EQ(t2.status, Status::ok);
    EXPECT_NEAR(s.A.x, t2.origin.x, 1e-13);
    EXPECT_NEAR(s.A.y, t2.origin.y, 1e-13);
    EXPECT_NEAR(s.S.x, t2.direction.x, 1e-13);
    EXPECT_NEAR(s.S.y, t2.direction.y, 1e-13);
  }
}

// ---- Dispersion -------------------------------------------------------------------------------

TEST(OpticsDispersion, CauchyFitMatchesGltfClosedForm) {
  for (const double nd : {1.33, 1.5, 1.7, 2.42}) {
    for (const double V : {20.0, 35.0, 58.0, 90.0}) {
      const CauchyFit fit = CauchyFromAbbe(nd, V);
      EXPECT_NEAR(fit.Index(kLambdad), nd, 1e-12);
      EXPECT_NEAR(fit.Index(kLambdaF) - fit.Index(kLambdaC), (nd - 1) / V, 1e-12);
      for (double lambda = 400; lambda <= 700; lambda += 25) {
        // KHR_materials_dispersion: max(nd + (nd - 1)/V (523655/lambda^2 - 1.5168), 1).
        const double gltf =
            std::max(nd + (nd - 1) / V * (523655 / (lambda * lambda) - 1.5168), 1.0);
        EXPECT_NEAR(fit.Index(lambda), gltf, 2e-5 * (nd - 1) / V * 100);
      }
    }
  }
  const auto rgb = RgbIndices(1.5, 58);
  EXPECT_LT(rgb[0], rgb[1]);
  EXPECT_LT(rgb[1], rgb[2]);
  EXPECT_EQ(RgbIndices(1.5, 0)[0], 1.5);  // no dispersion
  const auto spec = SpectralIndices(1.5, 40, 16);
  ASSERT_EQ(spec.size(), 16u);
  for (std::size_t i = 1; i < spec.size(); ++i) EXPECT_LT(spec[i].index, spec[i - 1].index);
}

// ---- The stability sweep ----------------------------------------------------------------------

TEST(OpticsStability, SweepHasNoNonFiniteAndMeetsTheExactBound) {
  const StabilityReport report = RunStability(StabilityCases());
  EXPECT_EQ(report.non_finite, 0);
  for (const StabilityRow& r : report.rows) {
    EXPECT_TRUE(r.passed) << r.name << " " << ToString(r.model) << " " << r.precision
                          << " max_error " << r.max_error;
  }
  EXPECT_TRUE(report.passed);
  EXPECT_GT(report.rows.size(), 400u);
}

TEST(OpticsStability, RandomSweepIsSeededAndMeetsTheExactBound) {
  const std::vector<StabilityCase> cases = RandomStabilityCases(5, 2000);
  ASSERT_EQ(cases.size(), 6u);
  // The same ray for the same seed and index, another for another seed.
  const StabilitySample a = cases[3].Sample(17), b = RandomStabilityCases(5, 2000)[3].Sample(17);
  const StabilitySample c = RandomStabilityCases(6, 2000)[3].Sample(17);
  EXPECT_EQ(a.ray.direction, b.ray.direction);
  EXPECT_EQ(a.lens.rho1, b.lens.rho1);
  EXPECT_NE(a.ray.direction, c.ray.direction);
  const StabilityReport one = RunStability(cases, 1);
  const StabilityReport two = RunStability(cases, 2);
  EXPECT_EQ(one.rays, 6 * 2000);
  EXPECT_EQ(one.non_finite, 0);
  EXPECT_TRUE(one.passed);
  ASSERT_EQ(one.rows.size(), two.rows.size());
  for (std::size_t i = 0; i < one.rows.size(); ++i) {
    EXPECT_EQ(one.rows[i].max_error, two.rows[i].max_error) << one.rows[i].name;
    EXPECT_EQ(one.rows[i].status_counts, two.rows[i].status_counts) << one.rows[i].name;
  }
}

}  // namespace
}  // namespace lensmap::optics
