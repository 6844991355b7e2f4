// lensmap optics — scalar types, statuses and refraction/reflection at one interface.
//
// Depends on GLM and the standard library only. Every function is templated on the scalar
// type T (float, double, long double) and reports a Status instead of returning NaN.
// Conventions are those of docs/lens-model.md: a direction vector is scaled by the
// index of the medium it travels in (|s| = nu, Property 1).
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace lensmap::optics {

template <class T>
using Vec2 = glm::vec<2, T, glm::defaultp>;
template <class T>
using Vec3 = glm::vec<3, T, glm::defaultp>;

// What happened to a ray. Non-ok results still carry finite values (documented per function).
enum class Status : std::uint8_t {
  ok = 0,
  total_internal_reflection,  // no real refracted ray (Property 1 radicand < 0)
  miss,                       // the ray does not meet a surface (Procedure 4, q^2 < 0), or
                              // meets it beyond the lens rim
  outside_domain,             // an approximation produced no real ray (Eq. 8, |S'| > nu'),
                              // or the input cannot be placed in the lens frame
};
inline constexpr int kStatusCount = 4;

constexpr std::string_view ToString(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::total_internal_reflection:
      return "total_internal_reflection";
    case Status::miss:
      return "miss";
    case Status::outside_domain:
      return "outside_domain";
  }
  return "outside_domain";
}

// Small vector helpers that work for every T (glm's own insist on IEEE types).
template <class T>
constexpr T dot(const Vec2<T>& a, const Vec2<T>& b) {
  return a.x * b.x + a.y * b.y;
}
template <class T>
constexpr T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
T length(const Vec3<T>& a) {
  using std::sqrt;
  return sqrt(dot(a, a));
}
template <class T>
T length(const Vec2<T>& a) {
  using std::sqrt;
  return sqrt(dot(a, a));
}

// (a - b)(a + b), the form of a^2 - b^2 that does not cancel catastrophically.
template <class T>
constexpr T DiffOfSquares(T a, T b) {
  return (a - b) * (a + b);
}

// Result of an interaction at one interface: the outgoing scaled direction s'.
template <class T>
struct Interaction {
  Status status;
  Vec3<T> s;
};

// Property 1, Eqs. 1-2: refraction s' = s + Gamma o at an interface from index nu1 into nu2.
// `s` is the incident direction scaled to |s| = nu1, `o` the unit normal pointing into the
// second medium (if o.s < 0 the normal is taken the other way round). Gamma is evaluated in
// the cancellation-free form Gamma = (nu2 - nu1)(nu2 + nu1) / (sqrt(radicand) + o.s), which is
// accurate when nu2 ~ nu1 and at normal incidence. On total internal reflection the status
// says so and `s` holds the reflected direction (Eq. 3), |s| = nu1.
template <class T>
Interaction<T> Refract(const Vec3<T>& s, Vec3<T> o, T nu1, T nu2) {
  using std::sqrt;
  T c = dot(o, s);
  if (c < T(0)) {
    o = -o;
    c = -c;
  }
  const T k = DiffOfSquares(nu2, nu1);
  const T radicand = k + c * c;
  if (!(radicand >= T(0))) return {Status::total_internal_reflection, s - T(2) * c * o};
  const T denom = sqrt(radicand) + c;
  const T gamma = denom > T(0) ? k / denom : T(0);
  return {Status::ok, s + gamma * o};
}

// Property 1, Eq. 3: reflection s' = s - 2 (o.s) o; o a unit normal (either side).
template <class T>
Vec3<T> Reflect(const Vec3<T>& s, const Vec3<T>& o) {
  return s - T(2) * dot(o, s) * o;
}

// Unpolarised Fresnel reflectance of a smooth dielectric interface (no absorption): the mean
// of the s- and p-polarised reflectances,
//   r_s = (cos_i - eta cos_t) / (cos_i + eta cos_t),  r_p = (eta cos_i - cos_t) / (eta cos_i +
//   cos_t), F = (r_s^2 + r_p^2) / 2,  sin_t^2 = (1 - cos_i^2) / eta^2 (Snell),
// for light arriving at |cos_i| (clamped to [0, 1]) from index n1 onto n2, eta = n2 / n1.
// Returns 1 on total internal reflection and at grazing incidence, ((1 - eta)/(1 + eta))^2 at
// normal incidence (0.04 for eta = 1.5); eta <= 0 or NaN gives 1. Always in [0, 1]. Reciprocal:
// F(cos_i, eta) = F(cos_t, 1 / eta).
template <class T>
T FresnelDielectric(T cos_i, T eta) {
  using std::abs;
  using std::sqrt;
  if (!(eta > T(0)) || !(abs(cos_i) == abs(cos_i))) return T(1);
  const T ci = abs(cos_i) < T(1) ? abs(cos_i) : T(1);
  const T sin2_t = (T(1) - ci) * (T(1) + ci) / (eta * eta);
  if (!(sin2_t < T(1))) return T(1);
  const T ct = sqrt(T(1) - sin2_t);
  const T rs = (ci - eta * ct) / (ci + eta * ct);
  const T rp = (eta * ci - ct) / (eta * ci + ct);
  const T f = T(0.5) * (rs * rs + rp * rp);
  return f == f ? (f < T(0) ? T(0) : (f > T(1) ? T(1) : f)) : T(1);
}

}  // namespace lensmap::optics
