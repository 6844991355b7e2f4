// lensmap optics — Procedure 3: the lens frame and world space, 3D rays in and out.
#pragma once

#include <cmath>
#include <optional>

#include "optics/lens.h"

namespace lensmap::optics {

// A ray in 3D: a point and a direction (any non-zero length).
template <class T>
struct Ray {
  Vec3<T> origin{};
  Vec3<T> direction{};
};

// An outgoing ray: in the lens frame `origin` lies on the second vertex plane z = d and
// `direction` is unit length. On a non-ok status both are finite (the input ray's direction
// and its point on the first vertex plane, or the last finite state).
template <class T>
struct Traced {
  Status status = Status::ok;
  Vec3<T> origin{};
  Vec3<T> direction{};
};

// A lens frame in world space: unit optical axis n (light toward +n), the first vertex, and
// two unit vectors u, v completing a right-handed orthonormal basis (u x v = n).
template <class T>
struct LensFrame {
  Vec3<T> u{1, 0, 0}, v{0, 1, 0}, n{0, 0, 1};
  Vec3<T> vertex{};

  // A frame for any non-zero, finite axis; nullopt otherwise. The basis is the branch-free
  // construction of Duff et al. 2017, continuous except across n.z = 0.
  static std::optional<LensFrame> Make(const Vec3<T>& axis, const Vec3<T>& vertex) {
    using std::copysign;
    const T len = length(axis);
    if (!(len > T(0)) || !std::isfinite(static_cast<double>(len))) return std::nullopt;
    LensFrame f;
    f.n = axis / len;
    f.vertex = vertex;
    const T sign = copysign(T(1), f.n.z);
    const T a = T(-1) / (sign + f.n.z);
    const T b = f.n.x * f.n.y * a;
    f.u = Vec3<T>(T(1) + sign * f.n.x * f.n.x * a, sign * b, -sign * f.n.x);
    f.v = Vec3<T>(b, sign + f.n.y * f.n.y * a, -f.n.y);
    return f;
  }

  Vec3<T> ToLensDirection(const Vec3<T>& w) const { return {dot(w, u), dot(w, v), dot(w, n)}; }
  Vec3<T> ToLensPoint(const Vec3<T>& p) const { return ToLensDirection(p - vertex); }
  Vec3<T> ToWorldDirection(const Vec3<T>& l) const { return l.x * u + l.y * v + l.z * n; }
  Vec3<T> ToWorldPoint(const Vec3<T>& l) const { return vertex + ToWorldDirection(l); }
};

// The mirror matrix of Procedure 11 applied to a vector: M_n r = r - 2 (n.r) n, n unit.
template <class T>
Vec3<T> MirrorAboutAxis(const Vec3<T>& n, const Vec3<T>& r) {
  return r - T(2) * dot(n, r) * n;
}

namespace detail {

// The incident ray in the transverse form of the lens frame, with the sign of its axial
// component (Procedure 3: the models take zeta > 0; a ray with zeta < 0 is traced mirrored in
// z and its outgoing axial component is multiplied by that sign).
template <class T>
struct Incident {
  bool valid = false;
  T sign = 1;
  Vec2<T> A{};
  Vec2<T> S{};
  T zeta = 0;
  Vec3<T> unit{};   // unit incident direction
  Vec3<T> point{};  // the ray's point on the plane z = 0 (or the input origin if none)
};

template <class T>
Incident<T> MakeIncident(const Ray<T>& ray, T nu_out) {
  using std::abs;
  Incident<T> in;
  in.point = ray.origin;
  const T len = length(ray.direction);
  if (!(len > T(0))) return in;
  in.unit = ray.direction / len;
  if (in.unit.z == T(0)) return in;  // parallel to the vertex plane: no point on it
  in.sign = in.unit.z < T(0) ? T(-1) : T(1);
  // Move the origin along the ray to the plane z = 0 (Eq. 4 with a on the vertex plane).
  const Vec3<T> a = ray.origin - (ray.origin.z / in.unit.z) * in.unit;
  in.point = Vec3<T>(a.x, a.y, T(0));
  in.A = Vec2<T>(a.x, a.y);
  in.S = nu_out * Vec2<T>(in.unit.x, in.unit.y);
  in.zeta = nu_out * abs(in.unit.z);
  in.valid = true;
  return in;
}

}  // namespace detail

// Procedure 7 in the lens frame: places the ray on the vertex plane, runs the model, and
// rebuilds the 3D outgoing ray (Procedure 3). `ray` is in the lens frame; its direction need
// not be unit length; a ray parallel to the vertex plane is outside_domain.
template <class T>
Traced<T> Trace(const Lens<T>& lens, Model model, const Ray<T>& ray) {
  const detail::Incident<T> in = detail::MakeIncident(ray, lens.nu_out);
  if (!in.valid) {
    const T len = length(ray.direction);
    return {Status::outside_domain, ray.origin,
            len > T(0) ? ray.direction / len : Vec3<T>(T(0), T(0), T(1))};
  }
  const PlaneRay<T> r = TraceModel(lens, model, in.A, in.S, in.zeta);
  if (r.status != Status::ok) return {r.status, in.point, in.unit};
  const T inv = T(1) / lens.nu_out;
  Vec3<T> dir(r.S.x * inv, r.S.y * inv, in.sign * r.zeta * inv);
  dir /= length(dir);  // |s'| = nu_out up to rounding; make it unit to the last bit we can
  return {Status::ok, Vec3<T>(r.A.x, r.A.y, lens.d), dir};
}

// Procedure 11, steps (i)-(ii): the world direction r of the view ray reflected off the mirror
// equivalent to the thin lens (Theorem 10: 2 rho_m = (nu_out - nu)(rho1 - rho2), Eq. 14 with
// the axial component negative). The refracted ray is then s' = M_n r, M_n = I - 2 n n^T:
// which is why an environment map mirrored once about the lens axis, env'(r) = env(M_n r),
// turns the refraction lookup into this reflection lookup. `origin` is the point of the
// incident ray on the vertex plane (world space).
template <class T>
Traced<T> ReflectEquivalentMirror(const Lens<T>& lens, const LensFrame<T>& frame,
                                  const Ray<T>& world_ray) {
  const Ray<T> local{frame.ToLensPoint(world_ray.origin),
                     frame.ToLensDirection(world_ray.direction)};
  const detail::Incident<T> in = detail::MakeIncident(local, lens.nu_out);
  if (!in.valid) {
    const T len = length(world_ray.direction);
    return {Status::outside_domain, world_ray.origin,
            len > T(0) ? world_ray.direction / len : frame.n};
  }
  const PlaneRay<T> r = ReflectParaxial(MirrorCurvature(lens), lens.nu_out, in.A, in.S);
  if (r.status != Status::ok) {
    return {r.status, frame.ToWorldPoint(in.point), frame.ToWorldDirection(in.unit)};
  }
  const T inv = T(1) / lens.nu_out;
  return {Status::ok, frame.ToWorldPoint(in.point),
          frame.ToWorldDirection(Vec3<T>(r.S.x * inv, r.S.y * inv, in.sign * r.zeta * inv))};
}

// The same in world space: the ray is taken into the frame, traced, and brought back. For
// `mirror`, the refracted direction is obtained with reflection machinery as in Procedure 11:
// the reflected world direction r off the equivalent mirror, then s' = M_n r (Theorem 10).
template <class T>
Traced<T> TraceWorld(const Lens<T>& lens, Model model, const LensFrame<T>& frame,
                     const Ray<T>& world_ray) {
  if (model == Model::mirror) {
    const Traced<T> r = ReflectEquivalentMirror(lens, frame, world_ray);
    if (r.status != Status::ok) return r;
    Vec3<T> dir = MirrorAboutAxis(frame.n, r.direction);
    dir /= length(dir);
    // The thin lens neglects the thickness: the outgoing point is A on the plane z = d.
    const Vec3<T> a = frame.ToLensPoint(r.origin);
    return {Status::ok, frame.ToWorldPoint(Vec3<T>(a.x, a.y, lens.d)), dir};
  }
  const Ray<T> local{frame.ToLensPoint(world_ray.origin),
                     frame.ToLensDirection(world_ray.direction)};
  const Traced<T> t = Trace(lens, model, local);
  return {t.status, frame.ToWorldPoint(t.origin), frame.ToWorldDirection(t.direction)};
}

// TraceWorld's outgoing direction alone, for a renderer that looks it up at infinity: the ray's
// origin given in the lens frame (`local_origin` = frame.ToLensPoint(origin), which a renderer
// forms once per lens for its eye), the outgoing point not formed. The same operations in the
// same order as TraceWorld, so the same bits (tested). For `mirror` with `equivalent_mirror`,
// ReflectEquivalentMirror's r instead of s' = M_n r: the direction to look up in the map
// mirrored about the axis (Procedure 11). On a non-ok status `out` is left as it was.
template <class T>
Status TraceWorldDirection(const Lens<T>& lens, Model model, const LensFrame<T>& frame,
                           const Vec3<T>& local_origin, const Vec3<T>& world_direction,
                           Vec3<T>& out, bool equivalent_mirror = false) {
  const detail::Incident<T> in = detail::MakeIncident(
      Ray<T>{local_origin, frame.ToLensDirection(world_direction)}, lens.nu_out);
  if (!in.valid) return Status::outside_domain;
  const T inv = T(1) / lens.nu_out;
  if (model == Model::mirror) {
    // Procedure 11, steps (i)-(ii), then s' = M_n r (Theorem 10), as TraceWorld.
    const PlaneRay<T> r = ReflectParaxial(MirrorCurvature(lens), lens.nu_out, in.A, in.S);
    if (r.status != Status::ok) return r.status;
    const Vec3<T> reflected =
        frame.ToWorldDirection(Vec3<T>(r.S.x * inv, r.S.y * inv, in.sign * r.zeta * inv));
    if (equivalent_mirror) {
      out = reflected;
    } else {
      out = MirrorAboutAxis(frame.n, reflected);
      out /= length(out);
    }
    return Status::ok;
  }
  const PlaneRay<T> r = TraceModel(lens, model, in.A, in.S, in.zeta);
  if (r.status != Status::ok) return r.status;
  Vec3<T> dir(r.S.x * inv, r.S.y * inv, in.sign * r.zeta * inv);
  dir /= length(dir);
  out = frame.ToWorldDirection(dir);
  return Status::ok;
}

// One element of a series of lenses (Fig. 9) between two media: surface 1 (curvature rho1,
// from nu_before into nu), surface 2 at distance d (rho2, from nu into nu_after), in the frame
// `frame`. With nu_after == nu_before this is TraceWorld of the lens {rho1, rho2, d, nu,
// nu_before}, exactly. Otherwise the models on the two-surface system: exact (Procedure 4
// surface after surface), paraxial (the product of the Eq. 12 refraction and transfer
// matrices), thin (the same with d = 0: A' = A), mirror (no equivalent mirror joins two media:
// as thin), plate (two planes, exactly), none (straight to the plane z = d).
template <class T>
Traced<T> TraceElementWorld(T rho1, T rho2, T d, T nu_before, T nu, T nu_after, Model model,
                            const LensFrame<T>& frame, const Ray<T>& world_ray) {
  if (nu_after == nu_before)
    return TraceWorld(Lens<T>{rho1, rho2, d, nu, nu_before}, model, frame, world_ray);
  const Ray<T> local{frame.ToLensPoint(world_ray.origin),
                     frame.ToLensDirection(world_ray.direction)};
  const detail::Incident<T> in = detail::MakeIncident(local, nu_before);
  if (!in.valid) {
    const T len = length(world_ray.direction);
    return {Status::outside_domain, world_ray.origin,
            len > T(0) ? world_ray.direction / len : frame.n};
  }
  const bool flat = model == Model::plate || model == Model::none;
  const std::array<Surface<T>, 2> surfaces = {
      Surface<T>{flat ? T(0) : rho1, nu, model == Model::thin || model == Model::mirror ? T(0) : d},
      Surface<T>{flat ? T(0) : rho2, nu_after, T(0)}};
  PlaneRay<T> r;
  switch (model) {
    case Model::exact:
    case Model::plate:
      r = TraceExact(std::span<const Surface<T>>(surfaces), nu_before, in.A, in.S, in.zeta);
      break;
    case Model::none:
      r = {Status::ok, in.A + (d / in.zeta) * in.S, in.S, in.zeta};
      break;
    default:
      r = ApplyMatrix(ParaxialMatrix(std::span<const Surface<T>>(surfaces), nu_before), nu_after,
                      in.A, in.S);
  }
  if (r.status != Status::ok)
    return {r.status, frame.ToWorldPoint(in.point), frame.ToWorldDirection(in.unit)};
  const T out_nu = model == Model::none ? nu_before : nu_after;
  Vec3<T> dir(r.S.x / out_nu, r.S.y / out_nu, in.sign * r.zeta / out_nu);
  dir /= length(dir);
  return {Status::ok, frame.ToWorldPoint(Vec3<T>(r.A.x, r.A.y, d)), frame.ToWorldDirection(dir)};
}

}  // namespace lensmap::optics
