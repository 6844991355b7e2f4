#include "optics/stability.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <thread>
#include <utility>

namespace lensmap::optics {
namespace {

using LD = long double;
using V3 = Vec3<LD>;

// SplitMix64: a small, portable, seeded generator (the sweep must be the same everywhere).
struct Rng {
  std::uint64_t state;
  std::uint64_t Next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  LD Uniform(LD lo, LD hi) { return lo + (hi - lo) * LD(Next() >> 11) * LD(0x1.0p-53); }
  bool Chance(LD p) { return Uniform(0, 1) < p; }
  LD Sign() { return Chance(0.5L) ? LD(-1) : LD(1); }
  LD Decades(LD lo, LD hi) { return std::pow(LD(10), Uniform(lo, hi)); }  // 10^U(lo, hi)
  int Pick(int n) { return int(Next() % std::uint64_t(n)); }
};

// The SplitMix64 finaliser, to give every random ray its own stream.
std::uint64_t Hash64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A ray in the lens frame at height h in direction angle theta from the axis, azimuth phi,
// starting on the plane z = 0 at azimuth psi.
Ray<LD> PolarRay(LD h, LD psi, LD theta, LD phi) {
  return {V3(h * std::cos(psi), h * std::sin(psi), 0),
          V3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta))};
}

// A bundle of random rays within height h_max and angle theta_max of the axis.
std::vector<Ray<LD>> Bundle(std::uint64_t seed, int n, LD h_max, LD theta_max) {
  Rng rng{seed};
  std::vector<Ray<LD>> rays;
  rays.reserve(n);
  for (int i = 0; i < n; ++i) {
    const LD h = h_max * std::sqrt(rng.Uniform(0, 1));
    rays.push_back(PolarRay(h, rng.Uniform(0, 2 * LD(M_PI)), rng.Uniform(0, theta_max),
                            rng.Uniform(0, 2 * LD(M_PI))));
  }
  return rays;
}

// ---- The random sweep -------------------------------------------------------------------------

enum class Family { lens, near_one, grazing, critical_entry, critical_exit, world };

// A curvature +-10^U(lo, hi) / L, exactly 0 one time in ten.
LD RandomCurvature(Rng& rng, LD L) {
  return rng.Chance(0.1L) ? LD(0) : rng.Sign() * rng.Decades(-12, 12) / L;
}
LD RandomThickness(Rng& rng, LD L) {
  return rng.Chance(0.1L) ? LD(0) : rng.Decades(-12, 12) * L;
}
LD RandomOutsideIndex(Rng& rng) {
  const LD fixed[] = {1, 1, 1.333L, 1.5L};
  const int k = rng.Pick(5);
  return k < 4 ? fixed[k] : rng.Uniform(1, 2.5L);
}
LD NearOneRatio(Rng& rng) {
  return rng.Chance(0.05L) ? LD(1) : 1 + rng.Sign() * rng.Decades(-12, -1);
}
LD RandomRatio(Rng& rng) {
  switch (rng.Pick(3)) {
    case 0:
      return NearOneRatio(rng);
    case 1:
      return rng.Uniform(0.5L, 1);
    default:
      return rng.Uniform(1, 4);
  }
}
// An angle to the axis (or to a normal): 0..90 degrees, near 0, grazing, or exactly 0.
LD RandomAngle(Rng& rng) {
  switch (rng.Pick(8)) {
    case 0:
      return rng.Decades(-12, 0);
    case 1:
      return LD(M_PI) / 2 - rng.Decades(-12, -1);
    case 2:
      return 0;
    default:
      return rng.Uniform(0, LD(M_PI) / 2);
  }
}

// A random lens of scale L with relative index `ratio`.
Lens<LD> RandomLens(Rng& rng, LD L, LD ratio) {
  Lens<LD> lens;
  lens.rho1 = RandomCurvature(rng, L);
  lens.rho2 = RandomCurvature(rng, L);
  lens.d = RandomThickness(rng, L);
  lens.nu_out = RandomOutsideIndex(rng);
  lens.nu = lens.nu_out * ratio;
  return lens;
}

// A ray on the vertex plane at height h in (0, L] (0 one time in twenty).
Ray<LD> RandomPlaneRay(Rng& rng, LD L) {
  const LD h = rng.Chance(0.05L) ? LD(0) : L * rng.Uniform(0, 1);
  return PolarRay(h, rng.Uniform(0, 2 * LD(M_PI)), RandomAngle(rng), rng.Uniform(0, 2 * LD(M_PI)));
}

// A point on the sphere of curvature rho through the origin (the near cap), at height up to
// min(L, 1/|rho|), and the unit normal there pointing toward +z, o = (-rho P, 1 - rho z).
void RandomSurfacePoint(Rng& rng, LD rho, LD L, V3& P, V3& o) {
  const LD rim = rho == 0 ? L : std::min(L, 1 / std::abs(rho));
  const LD r = rim * (rng.Chance(0.2L) ? 1 - rng.Decades(-12, 0) : rng.Uniform(0, 1));
  const LD psi = rng.Uniform(0, 2 * LD(M_PI));
  const LD rr = rho * r;
  const LD z = rho * r * r / (1 + std::sqrt(std::max(LD(0), (1 - rr) * (1 + rr))));
  P = V3(r * std::cos(psi), r * std::sin(psi), z);
  o = V3(-rho * P.x, -rho * P.y, 1 - rho * z);
  o /= length(o);
}

// A unit direction at angle a to the unit normal o, at a random azimuth, with a positive z
// component (the tangent turned upward when needed); false when there is none.
bool DirectionAtAngle(Rng& rng, const V3& o, LD a, V3& u) {
  const auto basis = LensFrame<LD>::Make(o, V3(0, 0, 0));
  const LD beta = rng.Uniform(0, 2 * LD(M_PI));
  V3 t = std::cos(beta) * basis->u + std::sin(beta) * basis->v;
  u = std::cos(a) * o + std::sin(a) * t;
  if (!(u.z > 0)) u = std::cos(a) * o - std::sin(a) * t;
  if (!(u.z > 0)) {
    t = V3(0, 0, 1) - o.z * o;
    if (!(length(t) > 0)) return false;
    u = std::cos(a) * o + std::sin(a) * (t / length(t));
  }
  return u.z > 0;
}

// The ray through P along u, given by its point on the vertex plane z = 0.
Ray<LD> RayOnVertexPlane(const V3& P, const V3& u) {
  V3 a = P - (P.z / u.z) * u;
  a.z = 0;
  return {a, u};
}

// The far side: the entry (on surface 1) of the ray that meets surface 2 of `lens` at Q going
// along v inside, traced back in long double; false when it does not come from outside.
bool TraceBack(const Lens<LD>& lens, const V3& Q, const V3& v, Ray<LD>& ray) {
  // X = Q - t v on rho1 |X|^2 - 2 X.z = 0, t > 0, on the near cap (1 - rho1 X.z > 0).
  const V3 w = -v;
  const LD a = lens.rho1, b = lens.rho1 * dot(Q, w) - w.z, c = lens.rho1 * dot(Q, Q) - 2 * Q.z;
  LD t = -1;
  if (a == 0) {
    if (b != 0) t = -c / (2 * b);
  } else {
    const LD disc = b * b - a * c;
    if (!(disc >= 0)) return false;
    const LD qq = -b - std::copysign(std::sqrt(disc), b);
    for (const LD root : {qq / a, qq != 0 ? c / qq : LD(-1)}) {
      if (root > 0 && (t < 0 || root < t) && 1 - lens.rho1 * (Q + root * w).z > 0) t = root;
    }
  }
  if (!(t > 0)) return false;
  const V3 X = Q + t * w;
  if (!(X.z <= Q.z)) return false;
  const V3 o1(-lens.rho1 * X.x, -lens.rho1 * X.y, 1 - lens.rho1 * X.z);
  const Interaction<LD> back = Refract(lens.nu * w, o1 / length(o1), lens.nu, lens.nu_out);
  if (back.status != Status::ok) return false;
  const V3 u = -back.s / length(back.s);
  if (!(u.z > 0)) return false;
  ray = RayOnVertexPlane(X, u);
  return true;
}

// One attempt at drawing a ray of a family; false to draw again.
bool TrySample(Family family, Rng& rng, StabilitySample& s) {
  const LD L = rng.Decades(-9, 9);
  switch (family) {
    case Family::lens:
    case Family::near_one: {
      s.lens = RandomLens(rng, L, family == Family::lens ? RandomRatio(rng) : NearOneRatio(rng));
      s.ray = RandomPlaneRay(rng, L);
      break;
    }
    case Family::grazing:
    case Family::critical_entry: {
      const bool grazing = family == Family::grazing;
      const LD ratio = grazing
                           ? RandomRatio(rng)
                           : (rng.Chance(0.5L) ? rng.Uniform(0.5L, 1) : 1 - rng.Decades(-12, -1));
      s.lens = RandomLens(rng, L, ratio);
      V3 P, o, u;
      RandomSurfacePoint(rng, s.lens.rho1, L, P, o);
      // Grazing: 90 degrees less 10^U(-12, -1) rad; critical: asin(nu / nu_out) (1 +- 10^U(-13,
      // -2)).
      LD a = LD(M_PI) / 2 - rng.Decades(-12, -1);
      if (!grazing) {
        const LD theta_c = std::asin(ratio);
        a = theta_c * (1 + rng.Sign() * rng.Decades(-13, -2));
        if (!(a < LD(M_PI) / 2)) return false;
      }
      if (!DirectionAtAngle(rng, o, a, u)) return false;
      s.ray = RayOnVertexPlane(P, u);
      break;
    }
    case Family::critical_exit: {
      const LD ratio = rng.Chance(0.5L) ? rng.Uniform(1, 4) : 1 + rng.Decades(-12, -1);
      s.lens = RandomLens(rng, L, ratio);
      V3 P, o, v;
      RandomSurfacePoint(rng, s.lens.rho2, L, P, o);
      const LD theta_c = std::asin(1 / ratio);
      const LD a = theta_c * (1 + rng.Sign() * rng.Decades(-13, -2));
      if (!(a < LD(M_PI) / 2) || !DirectionAtAngle(rng, o, a, v)) return false;
      if (!TraceBack(s.lens, P + V3(0, 0, s.lens.d), v, s.ray)) return false;
      break;
    }
    case Family::world: {
      s.lens = RandomLens(rng, L, RandomRatio(rng));
      switch (rng.Pick(4)) {
        case 0:
          s.axis =
              V3(rng.Sign() * rng.Decades(-12, -1), rng.Sign() * rng.Decades(-12, -1), rng.Sign());
          break;
        case 1: {
          const LD phi = rng.Uniform(0, 2 * LD(M_PI));
          s.axis = V3(std::cos(phi), std::sin(phi),
                      rng.Chance(0.5L) ? LD(0) : rng.Sign() * rng.Decades(-16, -6));
          break;
        }
        default:
          s.axis = V3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      }
      if (!(length(s.axis) > 0)) return false;
      s.vertex = L * V3(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-5, 5));
      const auto frame = LensFrame<LD>::Make(s.axis, s.vertex);
      // Within 1.5 rad of the axis: from world coordinates, the point where a ray crosses the
      // vertex plane is known to eps / cos(theta) only.
      const LD h = rng.Chance(0.05L) ? LD(0) : L * rng.Uniform(0, 1);
      const LD theta = rng.Chance(0.25L) ? rng.Decades(-12, 0) : rng.Uniform(0, 1.5L);
      const Ray<LD> r = PolarRay(h, rng.Uniform(0, 2 * LD(M_PI)), std::min(theta, LD(1.5)),
                                 rng.Uniform(0, 2 * LD(M_PI)));
      s.ray = {frame->ToWorldPoint(r.origin), frame->ToWorldDirection(r.direction)};
      s.world = true;
      s.scale = std::max({L, s.lens.d, length(s.vertex)});
      return true;
    }
  }
  s.scale = std::max({L, s.lens.d, length(s.ray.origin)});
  return true;
}

// The incidence conditioning of a hit (Procedure 4, step 2): q^2 = b^2 - (nu1 rho |A|)^2
// cancels toward grazing incidence on a curved surface, so for an O(eps) change of the
// (rounded) incident ray q is off by eps b^2 / q: the hit t = rho |A|^2 / (q + b) by eps b / q
// relative and the outgoing direction by eps b^2 / (q nu1) (~ eps / cos(theta_i) on a
// sphere). On a plane (b = q) it is 1.
LD IncidenceCondition(LD rho, const Vec2<LD>& A, const Vec2<LD>& S, LD zeta, LD nu1) {
  const LD b = zeta - rho * dot(A, S);
  const LD q2 = b * b - nu1 * nu1 * rho * rho * dot(A, A);
  if (!(q2 > 0) || !(b > 0)) return LD(1e30);
  return b / std::sqrt(q2) * std::max(LD(1), b / nu1);
}

// The lever of the move of a refracted ray back or on to a vertex plane, q' / zeta' (q' = o.s'):
// a ray leaving nearly parallel to the plane meets it at a point known relatively to
// eps nu / zeta' only. Where the normal is the axis (a plane) it is 1: kappa counts it.
LD VertexPlaneLever(LD rho, const SurfaceHit<LD>& h) {
  const LD qp = -rho * dot(h.P, h.S) + (1 - rho * h.z) * h.zeta;
  return std::abs(qp) / h.zeta;
}

// How far the exact trace of the ray (rounded to double) is conditioned beyond kappa: the max
// over the surfaces it meets of its incidence conditioning and of its position conditioning
// |rho| M, M the largest length the hit is computed from: the input origin and |A| on the
// vertex plane (and the vertex for world rays), then the first hit and the transfer to the
// second vertex plane per unit of direction error, max(d, |z1|) nu / zeta1'. The hit is known
// to eps M only, so the outgoing direction is off by about eps |rho| M (a tiny sphere met far
// from where the ray crosses its vertex plane, a strong surface far behind the first). And
// the levers of the moves to the vertex planes after each surface.
LD ExtraCondition(const StabilitySample& s) {
  Ray<LD> local{V3(Vec3<double>(s.ray.origin)), V3(Vec3<double>(s.ray.direction))};
  LD M = length(local.origin);
  if (s.world) {
    const auto frame = LensFrame<LD>::Make(s.axis, s.vertex);
    local = {frame->ToLensPoint(local.origin), frame->ToLensDirection(local.direction)};
    M = std::max(M, length(s.vertex));
  }
  const detail::Incident<LD> in = detail::MakeIncident(local, s.lens.nu_out);
  if (!in.valid) return 0;
  const Lens<LD>& lens = s.lens;
  const SurfaceHit<LD> h1 = TraceSurface(lens.rho1, in.A, in.S, in.zeta, lens.nu_out, lens.nu);
  if (h1.status == Status::miss) return 0;
  M = std::max(M, length(in.A));
  const LD c = std::max(std::abs(lens.rho1) * M,
                        IncidenceCondition(lens.rho1, in.A, in.S, in.zeta, lens.nu_out));
  if (h1.status != Status::ok || !(h1.zeta > 0)) return c;
  const Vec2<LD> A2 = h1.P + ((lens.d - h1.z) / h1.zeta) * h1.S;
  const SurfaceHit<LD> h2 = TraceSurface(lens.rho2, A2, h1.S, h1.zeta, lens.nu, lens.nu_out);
  if (h2.status == Status::miss) return c;
  M = std::max({M, length(h1.P), std::max(lens.d, std::abs(h1.z)) * lens.nu / h1.zeta});
  LD c2 = std::max({c, std::abs(lens.rho2) * M,
                    IncidenceCondition(lens.rho2, A2, h1.S, h1.zeta, lens.nu),
                    VertexPlaneLever(lens.rho1, h1)});
  if (h2.status == Status::ok && h2.zeta > 0) c2 = std::max(c2, VertexPlaneLever(lens.rho2, h2));
  return c2;
}

// Rays are drawn again (from the same stream) while ExtraCondition exceeds this: the bound
// eps * kappa does not hold for them, in any algorithm working in double from rounded
// intermediates.
constexpr LD kMaxExtraCondition = 16;

// The lens and frame rounded to double, as the ray is to each precision: the double run and
// its reference then see the same inputs.
void RoundInputsToBinary64(StabilitySample& s) {
  s.lens = s.lens.As<double>().As<LD>();
  s.axis = V3(Vec3<double>(s.axis));
  s.vertex = V3(Vec3<double>(s.vertex));
}

StabilitySample RandomSample(Family family, std::uint64_t seed, std::size_t i) {
  Rng rng{Hash64(Hash64(seed ^ (std::uint64_t(family) << 56)) + i)};
  StabilitySample s;
  for (int attempt = 0; attempt < 64; ++attempt) {
    s = StabilitySample{};
    if (!TrySample(family, rng, s)) continue;
    RoundInputsToBinary64(s);
    if (ExtraCondition(s) <= kMaxExtraCondition) return s;
  }
  s = StabilitySample{};  // (never in practice) a plain ray through a random lens
  TrySample(Family::lens, rng, s);
  return s;
}

std::string Fmt(LD x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", double(x));
  return buf;
}

}  // namespace

std::vector<StabilityCase> StabilityCases() {
  std::vector<StabilityCase> cases;
  const LD pi = LD(M_PI);
  const Lens<LD> biconvex{LD(0.5), LD(-0.5), LD(0.4), LD(1.5), LD(1)};

  // Grazing incidence on a plate, 0 to 90 degrees (90 exactly cannot enter).
  {
    StabilityCase c{"grazing_plate", {0, 0, 1, 1.5, 1}, {}, 1};
    for (int i = 0; i <= 180; ++i) {
      const LD theta = (pi / 2) * LD(i) / 180;
      c.rays.push_back(PolarRay(0.3L, 0, theta, 0));
    }
    for (int k = 1; k <= 12; ++k)
      c.rays.push_back(PolarRay(0.3L, 0, pi / 2 - std::pow(10.0L, -k), 0));
    cases.push_back(std::move(c));
  }
  // Grazing incidence on a sphere: axis-parallel rays approaching the rim (incidence -> 90).
  {
    StabilityCase c{"grazing_sphere", {1, -1, 1.5, 1.5, 1}, {}, 1};
    for (int k = 0; k <= 14; ++k) {
      const LD h = 1 - std::pow(10.0L, -k) * 0.5L;
      c.rays.push_back(PolarRay(h, 0.3L, 0, 0));
      c.rays.push_back(PolarRay(h, 1.1L, 1e-3L, 0.2L));
    }
    cases.push_back(std::move(c));
  }
  // Critical angle at the entry of a low-index lens (an air bubble in glass: the lens index is
  // 1, the outside 1.5): rays at and within 1e-12 (relative) of the critical angle.
  for (const LD rho : {LD(0), LD(0.2)}) {
    StabilityCase c{"critical_angle_" + std::string(rho == 0 ? "plate" : "sphere"),
                    {rho, -rho, 0.5, 1, 1.5},
                    {},
                    1};
    const LD theta_c = std::asin(LD(1) / LD(1.5));
    for (int k = 4; k <= 13; ++k) {
      for (const LD sgn : {LD(-1), LD(1)}) {
        c.rays.push_back(PolarRay(0, 0, theta_c * (1 + sgn * std::pow(10.0L, -k)), 0.4L));
      }
    }
    c.rays.push_back(PolarRay(0, 0, theta_c, 0.4L));
    cases.push_back(std::move(c));
  }
  // Indices, including nu = 1 (no interface) and just above it, and below 1.
  for (const LD nu : {LD(1), LD(1) + LD(1e-9), LD(1.0001), LD(1.5), LD(2.42), LD(4), LD(0.75)}) {
    Lens<LD> lens = biconvex;
    lens.nu = nu;
    cases.push_back({"index_" + Fmt(nu), lens, Bundle(11, 200, 0.8L, 0.35L), 1});
  }
  // Curvature relative to the ray height h = 1: rho h from 0 and +-1e-12 to +-1e6.
  for (const LD rh : {LD(0), LD(1e-12), LD(1e-6), LD(1e-3), LD(0.5), LD(1), LD(1e3), LD(1e6)}) {
    for (const LD sgn : {LD(1), LD(-1)}) {
      if (rh == 0 && sgn < 0) continue;
      const LD rho = sgn * rh;
      cases.push_back(
          {"curvature_" + Fmt(rho), {rho, -rho, 0.2, 1.5, 1}, Bundle(23, 120, 1, 0.2L), 1});
    }
  }
  // Thickness from 0 to 1e6 (h ~ 1).
  for (const LD d : {LD(0), LD(1e-6), LD(1), LD(1e3), LD(1e6)}) {
    cases.push_back({"thickness_" + Fmt(d),
                     {0.1, -0.05, d, 1.5, 1},
                     Bundle(37, 120, 1, 0.1L),
                     std::max(LD(1), d)});
  }
  // Rays tangent to the first sphere (R = 1) and beyond its rim.
  {
    StabilityCase c{"tangent_and_rim", {1, -1, 2, 1.5, 1}, {}, 1};
    for (const LD h : {LD(1) - LD(1e-12), LD(1), LD(1) + LD(1e-12), LD(1.5), LD(10)}) {
      c.rays.push_back(PolarRay(h, 0.7L, 0, 0));
    }
    // Oblique rays grazing the sphere's silhouette.
    for (int k = 0; k <= 10; ++k) c.rays.push_back(PolarRay(0.9L, 0, 0.3L + 0.05L * k, pi));
    cases.push_back(std::move(c));
  }
  // Concentric surfaces: a ball lens (both centres at z = 1) and a concentric meniscus.
  cases.push_back({"concentric_ball", {1, -1, 2, 1.5, 1}, Bundle(41, 200, 0.9L, 0.3L), 1});
  cases.push_back(
      {"concentric_meniscus", {1, LD(1) / LD(0.8), 0.2, 1.5, 1}, Bundle(43, 200, 0.6L, 0.2L), 1});
  // Every length scaled by 1e-6 and by 1e6.
  for (const LD s : {LD(1e-6), LD(1e6)}) {
    Lens<LD> lens = biconvex;
    lens.rho1 /= s;
    lens.rho2 /= s;
    lens.d *= s;
    std::vector<Ray<LD>> rays = Bundle(53, 200, 0.8L, 0.35L);
    for (Ray<LD>& r : rays) r.origin *= s;
    cases.push_back({"scaled_" + Fmt(s), lens, std::move(rays), s});
  }
  // World-frame rays about random axes and vertices (Procedure 3 round trips).
  {
    Rng rng{61};
    for (int k = 0; k < 3; ++k) {
      StabilityCase c{"world_frame_" + std::to_string(k), biconvex, {}, 1};
      c.world = true;
      c.axis = V3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      c.vertex = V3(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-5, 5));
      const auto frame = LensFrame<LD>::Make(c.axis, c.vertex);
      for (const Ray<LD>& r : Bundle(71 + k, 100, 0.8L, 0.35L)) {
        c.rays.push_back({frame->ToWorldPoint(r.origin), frame->ToWorldDirection(r.direction)});
      }
      c.scale = 5;
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

std::vector<StabilityCase> RandomStabilityCases(std::uint64_t seed, std::size_t rays_per_case) {
  const std::pair<const char*, Family> families[] = {
      {"RandomLens", Family::lens},
      {"random_near_one", Family::near_one},
      {"random_grazing", Family::grazing},
      {"random_critical_entry", Family::critical_entry},
      {"random_critical_exit", Family::critical_exit},
      {"random_world", Family::world}};
  std::vector<StabilityCase> cases;
  for (const auto& [name, family] : families) {
    StabilityCase c;
    c.name = name;
    c.count = rays_per_case;
    c.draw = [family = family, seed](std::size_t i) { return RandomSample(family, seed, i); };
    cases.push_back(std::move(c));
  }
  return cases;
}

namespace {

template <class T>
bool Finite3(const Vec3<T>& v) {
  return std::isfinite(double(v.x)) && std::isfinite(double(v.y)) && std::isfinite(double(v.z));
}

template <class T>
Traced<T> RunOne(const StabilitySample& s, const Lens<T>& lens, const LensFrame<T>* frame,
                 Model model, const Ray<T>& ray) {
  if (!s.world) return Trace(lens, model, ray);
  return TraceWorld(lens, model, *frame, ray);
}

// The conditioning of an exact trace of this ray: kappa = max(1, max over the two
// refractions of 1/cos^2(theta_t)), theta_t the angle of the refracted ray to the normal. Near
// the critical angle the outgoing ray (and, inside, the transfer to the next vertex plane)
// changes by O(kappa) for an O(1) relative change of an intermediate, so no algorithm in
// precision eps can do better than about eps * kappa.
LD ExactCondition(const StabilitySample& c, const Ray<LD>& ray) {
  Ray<LD> local = ray;
  if (c.world) {
    const auto frame = LensFrame<LD>::Make(c.axis, c.vertex);
    local = {frame->ToLensPoint(ray.origin), frame->ToLensDirection(ray.direction)};
  }
  const detail::Incident<LD> in = detail::MakeIncident(local, c.lens.nu_out);
  if (!in.valid) return 1;
  LD kappa = 1;
  const auto surfaces = LensSurfaces(c.lens);
  Vec2<LD> A = in.A, S = in.S;
  LD zeta = in.zeta, nu = c.lens.nu_out;
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    const SurfaceHit<LD> h = TraceSurface(surfaces[i].rho, A, S, zeta, nu, surfaces[i].nu_after);
    if (h.status != Status::ok) break;
    // q' = o.s' with the inner normal o = (-rho P, 1 - rho z).
    const LD rho = surfaces[i].rho;
    const LD qp = -rho * dot(h.P, h.S) + (1 - rho * h.z) * h.zeta;
    const LD cos_t = qp / surfaces[i].nu_after;
    kappa = std::max(kappa, cos_t > 0 ? 1 / (cos_t * cos_t) : LD(1e30));
    if (!(h.zeta > 0)) break;
    A = h.P + ((surfaces[i].gap_after - h.z) / h.zeta) * h.S;
    S = h.S;
    zeta = h.zeta;
    nu = surfaces[i].nu_after;
  }
  return kappa;
}

// What one ray gave under one model in one precision.
struct Outcome {
  enum Kind : std::uint8_t { compared, non_finite, mismatch, not_ok };
  Kind kind = not_ok;
  Status status = Status::ok;
  double error = 0;
  double kappa = 1;  // exact model only
};

constexpr int kModels = int(kAllModels.size());
constexpr int kRowsPerCase = 2 * kModels;  // row m * 2 + p: model m, precision p (float, double)

// Every model in precision T on one sample (the same inputs for T and the reference: the ray
// rounded to T; the lens and frame are the sample's own, rounded to T for T).
template <class T>
void Evaluate(const StabilitySample& s, int p, Outcome* out) {
  const Ray<T> rt{Vec3<T>(s.ray.origin), Vec3<T>(s.ray.direction)};
  const Ray<LD> rl{V3(rt.origin), V3(rt.direction)};
  const Lens<T> lens = s.lens.As<T>();
  std::optional<LensFrame<T>> frame;
  std::optional<LensFrame<LD>> frame_ld;
  if (s.world) {
    frame = LensFrame<T>::Make(Vec3<T>(s.axis), Vec3<T>(s.vertex));
    frame_ld = LensFrame<LD>::Make(s.axis, s.vertex);
  }
  for (int m = 0; m < kModels; ++m) {
    Outcome& o = out[m * 2 + p];
    const Model model = kAllModels[m];
    const Traced<T> t = RunOne<T>(s, lens, frame ? &*frame : nullptr, model, rt);
    const Traced<LD> ref = RunOne<LD>(s, s.lens, frame_ld ? &*frame_ld : nullptr, model, rl);
    o.status = t.status;
    if (!Finite3(t.origin) || !Finite3(t.direction) || !Finite3(ref.origin) ||
        !Finite3(ref.direction)) {
      o.kind = Outcome::non_finite;
    } else if (t.status != ref.status) {
      o.kind = Outcome::mismatch;
    } else if (t.status != Status::ok) {
      o.kind = Outcome::not_ok;
    } else {
      o.kind = Outcome::compared;
      const LD dir_err = length(V3(t.direction) - ref.direction);
      const LD scale = std::max(s.scale, length(ref.origin));
      const LD org_err = length(V3(t.origin) - ref.origin) / scale;
      o.error = double(std::max(dir_err, org_err));
      if (model == Model::exact) o.kappa = double(ExactCondition(s, rl));
    }
  }
}

void Accumulate(const Outcome& o, long long index, StabilityRow& row, std::vector<double>& errors) {
  row.rays++;
  row.status_counts[int(o.status)]++;
  if (o.kind == Outcome::non_finite) row.non_finite++;
  if (o.kind == Outcome::mismatch) row.status_mismatches++;
  if (o.kind != Outcome::compared) return;
  if (row.model == Model::exact) {
    row.max_condition = std::max(row.max_condition, o.kappa);
    if (o.error / o.kappa > row.max_scaled_error || row.worst_ray < 0) {
      row.max_scaled_error = o.error / o.kappa;
      row.worst_ray = index;
    }
  } else if (errors.empty() || o.error > row.max_error) {
    row.max_error = o.error;
    row.worst_ray = index;
  }
  errors.push_back(o.error);
}

void Finish(StabilityRow& row, std::vector<double>& errors) {
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    row.max_error = errors.back();
    const std::size_t n = errors.size();
    row.median_error = n % 2 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  }
  if (row.model == Model::exact && row.precision == "double") row.bound = kExactDoubleBound;
  row.passed = row.non_finite == 0 && (row.bound == 0 || row.max_scaled_error <= row.bound);
}

// One case: its rays evaluated in blocks, each block split over `threads` threads, and reduced
// in ray order (so the report is the same on any number of threads).
void RunCase(const StabilityCase& c, unsigned threads, StabilityReport& report) {
  std::array<StabilityRow, kRowsPerCase> rows;
  std::array<std::vector<double>, kRowsPerCase> errors;
  for (int k = 0; k < kRowsPerCase; ++k) {
    rows[k].name = c.name;
    rows[k].model = kAllModels[k / 2];
    rows[k].precision = k % 2 ? "double" : "float";
  }
  constexpr std::size_t kBlock = 1 << 14;
  std::vector<Outcome> outcomes;
  const std::size_t n = c.size();
  for (std::size_t start = 0; start < n; start += kBlock) {
    const std::size_t m = std::min(kBlock, n - start);
    outcomes.assign(m * kRowsPerCase, Outcome{});
    const auto work = [&](std::size_t lo, std::size_t hi) {
      for (std::size_t i = lo; i < hi; ++i) {
        const StabilitySample s = c.Sample(start + i);
        Evaluate<float>(s, 0, &outcomes[i * kRowsPerCase]);
        Evaluate<double>(s, 1, &outcomes[i * kRowsPerCase]);
      }
    };
    const std::size_t parts = std::min<std::size_t>(threads, (m + 255) / 256);
    std::vector<std::thread> pool;
    for (std::size_t k = 1; k < parts; ++k)
      pool.emplace_back(work, m * k / parts, m * (k + 1) / parts);
    work(0, parts > 1 ? m / parts : m);
    for (std::thread& t : pool) t.join();
    for (std::size_t i = 0; i < m; ++i) {
      for (int k = 0; k < kRowsPerCase; ++k)
        Accumulate(outcomes[i * kRowsPerCase + k], (long long)start + (long long)i, rows[k],
                   errors[k]);
    }
  }
  report.rays += (long long)n;
  for (int k = 0; k < kRowsPerCase; ++k) {
    Finish(rows[k], errors[k]);
    report.non_finite += rows[k].non_finite;
    report.passed = report.passed && rows[k].passed;
    report.rows.push_back(std::move(rows[k]));
  }
}

}  // namespace

StabilityReport RunStability(const std::vector<StabilityCase>& cases, int threads,
                             const std::function<void(std::size_t, std::size_t)>& progress) {
  StabilityReport report;
  const unsigned n =
      threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    RunCase(cases[i], n, report);
    if (progress) progress(i + 1, cases.size());
  }
  return report;
}

}  // namespace lensmap::optics
