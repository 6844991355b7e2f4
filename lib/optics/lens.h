// lensmap optics — a lens and every model of refraction through it, in the lens frame.
//
// Lens frame (lens-model.md): the optical axis is +z, light travels toward +z, surface 1 has
// its vertex at the origin and surface 2 at z = d. Curvature rho = 1/R is signed: rho > 0 when
// the centre of curvature is on the +z side of the vertex (convex toward the incoming light).
// A ray is given by its point A on the vertex plane z = 0 and its scaled direction
// s = (S, zeta), |s| = nu_out (the outside index), zeta > 0. Results give A' on the plane of the
// second vertex z = d and s' = (S', zeta'), |s'| = nu_out.
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "optics/interface.h"

// GCC's SLP vectorizer packs the 2D vectors of Procedure 4 into SSE registers and back, and
// the round trips stall on store forwarding (bench/optics_bench's core/exact/double, built with
// and without this attribute, shows it). The exact traces are compiled without it.
#if defined(__GNUC__) && !defined(__clang__)
#define LENSMAP_NO_SLP __attribute__((optimize("no-tree-slp-vectorize")))
#else
#define LENSMAP_NO_SLP
#endif

namespace lensmap::optics {

// A single lens: two spherical surfaces, a thickness and an index, in an outside medium.
template <class T>
struct Lens {
  T rho1 = 0;    // curvature of the entry surface (1/length)
  T rho2 = 0;    // curvature of the exit surface
  T d = 0;       // thickness between the vertices, d >= 0
  T nu = 1.5;    // index of the lens
  T nu_out = 1;  // index of the medium around it (1 for air)

  template <class U>
  Lens<U> As() const {
    return {U(rho1), U(rho2), U(d), U(nu), U(nu_out)};
  }
};

// The models, from the cheapest to the exact one.
enum class Model : std::uint8_t {
  none,      // no refraction: the ray goes straight through
  plate,     // rho1 = rho2 = 0, exact (parallel faces: a lateral shift only)
  thin,      // Eq. 13
  paraxial,  // Eq. 12, the 2x2 ray-transfer matrix of a thick lens
  exact,     // Procedure 4 at the two spheres
  mirror,    // Procedure 11: Eq. 14 reflection off the equivalent mirror, then M_xy
};
inline constexpr std::array<Model, 6> kAllModels = {Model::none,     Model::plate, Model::thin,
                                                    Model::paraxial, Model::exact, Model::mirror};

constexpr std::string_view ToString(Model m) {
  switch (m) {
    case Model::none:
      return "none";
    case Model::plate:
      return "plate";
    case Model::thin:
      return "thin";
    case Model::paraxial:
      return "paraxial";
    case Model::exact:
      return "exact";
    case Model::mirror:
      return "mirror";
  }
  return "none";
}
std::optional<Model> ModelFromString(std::string_view name);

// A transverse ray in the lens frame: A on a vertex plane, s = (S, zeta) scaled by the index.
template <class T>
struct PlaneRay {
  Status status = Status::ok;
  Vec2<T> A{};
  Vec2<T> S{};
  T zeta = 0;
};

// ---------------------------------------------------------------------------------------------
// Procedure 4: one spherical surface.

// Where a ray meets a spherical surface and how it leaves it.
template <class T>
struct SurfaceHit {
  Status status = Status::ok;
  Vec2<T> P{};  // transverse position of the hit, in the surface's vertex frame
  T z = 0;      // axial position of the hit, relative to the surface's vertex
  Vec2<T> S{};  // outgoing transverse direction, scaled by nu2
  T zeta = 0;   // outgoing axial component
};

// Procedure 4, steps 1-5, for the surface z = (rho/2)(x^2 + y^2 + z^2) through the vertex.
// The ray passes through (A, 0) with direction (S, zeta), |(S, zeta)| = nu1, zeta > 0.
// Refracts into nu2, or reflects when `reflect_only` (q' = -q). The intersection is the root
// near the vertex, in the form t = rho |A|^2 / (q + zeta - rho A.S) that has no cancellation and
// is finite as rho -> 0 (a plane through the vertex). Statuses: miss when q^2 < 0 (the line
// misses the sphere) or the near root does not exist; total_internal_reflection when
// q'^2 < 0 (then S, zeta hold the reflected direction). P and z are always finite.
template <class T>
LENSMAP_NO_SLP SurfaceHit<T> TraceSurface(T rho, const Vec2<T>& A, const Vec2<T>& S, T zeta, T nu1,
                                          T nu2, bool reflect_only = false) {
  using std::sqrt;
  SurfaceHit<T> h;
  // Step 2: q^2 = (zeta - rho A.S)^2 - (nu1 rho |A|)^2; q = o.s at the hit.
  // (Written b^2 - (nu1 rho)^2 |A|^2: factoring it as (b - r)(b + r) would need r = nu1 rho |A|
  // and its square root, and be no more accurate, r being rounded itself.)
  const T b = zeta - rho * dot(A, S);
  const T nr = nu1 * rho;
  const T q2 = b * b - nr * nr * dot(A, A);
  if (!(q2 >= T(0))) {
    h.status = Status::miss;
    h.P = A;
    return h;
  }
  const T q = sqrt(q2);
  const T denom = q + b;
  if (!(denom > T(0))) {
    // Tangent ray with b = 0 (|A| = 0 is impossible here): no near root.
    h.status = Status::miss;
    h.P = A;
    return h;
  }
  // Step 3: the near root.
  const T t = rho * dot(A, A) / denom;
  h.P = A + t * S;
  h.z = t * zeta;
  // Step 4: Gamma = q' - q, written as (nu2^2 - nu1^2)/(q' + q) for refraction.
  T gamma;
  if (reflect_only) {
    gamma = T(-2) * q;
  } else {
    const T k = DiffOfSquares(nu2, nu1);
    const T qp2 = k + q2;
    if (!(qp2 >= T(0))) {
      h.status = Status::total_internal_reflection;
      gamma = T(-2) * q;
    } else if (T(4) * (k < T(0) ? -k : k) < q2) {
      // q' ~ q (nearly equal indices): the stable form, no cancellation.
      const T sum = sqrt(qp2) + q;
      gamma = sum > T(0) ? k / sum : T(0);
    } else {
      // |q' - q| is at least a fraction of q: the direct difference loses at most a few
      // bits ((q' + q)^2 / |k| < 25 ulps for |k| >= q^2 / 4) and saves a division.
      gamma = sqrt(qp2) - q;
    }
  }
  // Step 5: inner normal o = (-rho P, 1 - rho z); Eq. 9 S' = S - rho Gamma P.
  h.S = S - rho * gamma * h.P;
  h.zeta = zeta + gamma * (T(1) - rho * h.z);
  return h;
}

// One surface of a lens system: its curvature, the index behind it, and the distance from its
// vertex to the next surface's vertex (ignored for the last surface).
template <class T>
struct Surface {
  T rho = 0;
  T nu_after = 1;
  T gap_after = 0;
};

// Builds the two-surface system of a lens.
template <class T>
std::array<Surface<T>, 2> LensSurfaces(const Lens<T>& lens) {
  return {Surface<T>{lens.rho1, lens.nu, lens.d}, Surface<T>{lens.rho2, lens.nu_out, T(0)}};
}

// Exact trace through a series of spherical surfaces (Procedure 4 applied surface after
// surface, moving the origin to the next vertex plane along the refracted ray in between).
// Input on the first vertex plane with |s| = nu_in, zeta > 0; output on the last vertex
// plane. A ray whose next hit lies before its previous one along the ray (beyond the rim, where
// the spheres cross) or that travels backward inside is a miss. On a non-ok status A, S, zeta
// hold the last finite state.
template <class T>
LENSMAP_NO_SLP PlaneRay<T> TraceExact(std::span<const Surface<T>> surfaces, T nu_in, Vec2<T> A,
                                      Vec2<T> S, T zeta) {
  PlaneRay<T> out{Status::ok, A, S, zeta};
  T nu = nu_in;
  T prev_z = T(0);  // axial position of the previous hit, relative to the current vertex
  bool first = true;
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    const Surface<T>& surf = surfaces[i];
    const SurfaceHit<T> h = TraceSurface(surf.rho, out.A, out.S, out.zeta, nu, surf.nu_after);
    if (h.status != Status::ok) {
      out.status = h.status;
      return out;
    }
    // The hit must not come before the previous hit along the ray (zeta > 0 inside).
    if (!first && h.z < prev_z) {
      out.status = Status::miss;
      return out;
    }
    first = false;
    if (!(h.zeta > T(0))) {
      out.status = i + 1 == surfaces.size() ? Status::outside_domain : Status::miss;
      return out;
    }
    // Move the origin along the refracted ray to this vertex plane, or to the next one.
    const T shift = i + 1 < surfaces.size() ? surf.gap_after : T(0);
    const T dz = shift - h.z;
    out.A = h.P + (dz / h.zeta) * h.S;
    out.S = h.S;
    out.zeta = h.zeta;
    prev_z = h.z - shift;
    nu = surf.nu_after;
  }
  return out;
}

// Procedure 4 for a single lens, written out: surface 1, the move to the plane z = d
// (A2 = A1' + (d - z1) S1' / zeta1'), surface 2, the move back to that plane. The same
// contract as the series form above, which it equals for two surfaces.
template <class T>
LENSMAP_NO_SLP PlaneRay<T> TraceExact(const Lens<T>& lens, Vec2<T> A, Vec2<T> S, T zeta) {
  const SurfaceHit<T> h1 = TraceSurface(lens.rho1, A, S, zeta, lens.nu_out, lens.nu);
  if (h1.status != Status::ok) return {h1.status, A, S, zeta};
  if (!(h1.zeta > T(0))) return {Status::miss, A, S, zeta};
  const Vec2<T> A2 = h1.P + ((lens.d - h1.z) / h1.zeta) * h1.S;
  const SurfaceHit<T> h2 = TraceSurface(lens.rho2, A2, h1.S, h1.zeta, lens.nu, lens.nu_out);
  if (h2.status != Status::ok) return {h2.status, A2, h1.S, h1.zeta};
  // The exit hit must not lie before the entry hit along the ray (beyond the rim).
  if (h2.z < h1.z - lens.d) return {Status::miss, A2, h1.S, h1.zeta};
  if (!(h2.zeta > T(0))) return {Status::outside_domain, A2, h1.S, h1.zeta};
  return {Status::ok, h2.P - (h2.z / h2.zeta) * h2.S, h2.S, h2.zeta};
}

// ---------------------------------------------------------------------------------------------
// Paraxial models.

// A 2x2 ray-transfer matrix: A' = a A + b S, S' = c A + d S (Property 2, Eq. 5).
template <class T>
struct RayMatrix {
  T a = 1, b = 0, c = 0, d = 1;

  RayMatrix operator*(const RayMatrix& m) const {  // this after m
    return {a * m.a + b * m.c, a * m.b + b * m.d, c * m.a + d * m.c, c * m.b + d * m.d};
  }
  T determinant() const { return a * d - b * c; }
};

// Paraxial refraction at one surface of curvature rho from index n1 into n2: S' = S + (n1 - n2)
// rho A (the gamma_i of Theorem 5).
template <class T>
RayMatrix<T> RefractionMatrix(T rho, T n1, T n2) {
  return {T(1), T(0), (n1 - n2) * rho, T(1)};
}

// Transfer over a gap in a medium of index n: A' = A + (gap/n) S (the beta of Theorem 5).
template <class T>
RayMatrix<T> TransferMatrix(T gap, T n) {
  return {T(1), gap / n, T(0), T(1)};
}

// Eq. 11-12, paraxial thick lens: beta1 = d/nu, gamma1 = (nu_out - nu) rho1,
// gamma2 = (nu - nu_out) rho2; alpha = beta1 gamma1 + 1, beta = beta1,
// gamma = gamma1 beta1 gamma2 + gamma1 + gamma2, delta = beta1 gamma2 + 1 (alpha delta - beta
// gamma = 1). With nu_out = 1 this is Eq. 12 as written in the paper.
template <class T>
RayMatrix<T> ParaxialMatrix(const Lens<T>& lens) {
  const T beta1 = lens.d / lens.nu;
  const T gamma1 = (lens.nu_out - lens.nu) * lens.rho1;
  const T gamma2 = (lens.nu - lens.nu_out) * lens.rho2;
  return {beta1 * gamma1 + T(1), beta1, gamma1 * beta1 * gamma2 + gamma1 + gamma2,
          beta1 * gamma2 + T(1)};
}

// The paraxial matrix of a series of surfaces (Fig. 9): refraction and transfer matrices
// multiplied in order.
template <class T>
RayMatrix<T> ParaxialMatrix(std::span<const Surface<T>> surfaces, T nu_in) {
  RayMatrix<T> m;
  T nu = nu_in;
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    m = RefractionMatrix(surfaces[i].rho, nu, surfaces[i].nu_after) * m;
    nu = surfaces[i].nu_after;
    if (i + 1 < surfaces.size()) m = TransferMatrix(surfaces[i].gap_after, nu) * m;
  }
  return m;
}

// Eq. 8: the axial component of a direction of length nu from its transverse part,
// zeta = +sqrt(nu^2 - |S|^2). outside_domain (zeta = 0) when |S| > nu.
template <class T>
Status AxialFromTransverse(const Vec2<T>& S, T nu, T& zeta) {
  using std::sqrt;
  const T r = nu * nu - dot(S, S);
  if (!(r >= T(0))) {
    zeta = T(0);
    return Status::outside_domain;
  }
  zeta = sqrt(r);
  return Status::ok;
}

// Applies a ray-transfer matrix and completes the direction with Eq. 8. (Any matrix of
// A' = a A + b S, S' = c A + d S: RayMatrix, or astigmatic.h's 4x4 of 2x2 blocks.)
template <class T, class Matrix>
PlaneRay<T> ApplyMatrix(const Matrix& m, T nu_out, const Vec2<T>& A, const Vec2<T>& S) {
  PlaneRay<T> out;
  out.A = m.a * A + m.b * S;
  out.S = m.c * A + m.d * S;
  out.status = AxialFromTransverse(out.S, nu_out, out.zeta);
  return out;
}

// Eq. 12, paraxial thick lens.
template <class T>
PlaneRay<T> TraceParaxial(const Lens<T>& lens, const Vec2<T>& A, const Vec2<T>& S) {
  return ApplyMatrix(ParaxialMatrix(lens), lens.nu_out, A, S);
}

// Eq. 13, thin lens: S' = (nu_out - nu)(rho1 - rho2) A + S, i.e. S' = S - P A with the
// lensmaker's power P = (nu - nu_out)(rho1 - rho2). The thickness is neglected: A' = A.
template <class T>
PlaneRay<T> TraceThin(const Lens<T>& lens, const Vec2<T>& A, const Vec2<T>& S) {
  PlaneRay<T> out;
  out.A = A;
  out.S = S + (lens.nu_out - lens.nu) * (lens.rho1 - lens.rho2) * A;
  out.status = AxialFromTransverse(out.S, lens.nu_out, out.zeta);
  return out;
}

// Theorem 10: the curvature of the mirror equivalent to the thin lens,
// 2 rho_m = (nu_out - nu)(rho1 - rho2) (Eq. 15 when rho_m = rho1).
template <class T>
T MirrorCurvature(const Lens<T>& lens) {
  return T(0.5) * (lens.nu_out - lens.nu) * (lens.rho1 - lens.rho2);
}

// Theorem 9, Eq. 14: paraxial reflection off one sphere of curvature rho,
// S_r' = 2 rho A + S, with its axial component negative (Eq. 8 with the minus sign).
template <class T>
PlaneRay<T> ReflectParaxial(T rho, T nu, const Vec2<T>& A, const Vec2<T>& S) {
  PlaneRay<T> out;
  out.A = A;
  out.S = T(2) * rho * A + S;
  out.status = AxialFromTransverse(out.S, nu, out.zeta);
  out.zeta = -out.zeta;
  return out;
}

// Exact reflection off one sphere (Procedure 4 with q' = -q), the per-ray cost of a plain
// reflection-map lookup that the refraction models are measured against.
template <class T>
PlaneRay<T> ReflectExact(T rho, T nu, const Vec2<T>& A, const Vec2<T>& S, T zeta) {
  const SurfaceHit<T> h = TraceSurface(rho, A, S, zeta, nu, nu, /*reflect_only=*/true);
  return {h.status, h.P, h.S, h.zeta};
}

// A parallel-faced plate (rho1 = rho2 = 0, Procedure 4 with planes, as the paper notes after
// it): the transverse direction is unchanged at both faces, so the ray leaves parallel to the
// incident one, shifted by d S / zeta1 with zeta1 = sqrt((nu^2 - nu_out^2) + zeta^2) the axial
// component inside. Written in closed form so that a grazing ray, whose inside path lies at the
// critical angle, keeps its exact outgoing direction.
template <class T>
PlaneRay<T> TracePlate(const Lens<T>& lens, const Vec2<T>& A, const Vec2<T>& S, T zeta) {
  using std::sqrt;
  const T radicand = DiffOfSquares(lens.nu, lens.nu_out) + zeta * zeta;
  if (!(radicand > T(0))) return {Status::total_internal_reflection, A, S, zeta};
  return {Status::ok, A + (lens.d / sqrt(radicand)) * S, S, zeta};
}

// No refraction: the ray carried straight to the plane z = d.
template <class T>
PlaneRay<T> TraceNone(const Lens<T>& lens, const Vec2<T>& A, const Vec2<T>& S, T zeta) {
  return {Status::ok, A + (lens.d / zeta) * S, S, zeta};
}

// Procedure 11 in the lens frame: the Eq. 14 reflection off the equivalent mirror
// (Theorem 10), mirrored in the plane z = 0 (M_xy): the axial component changes sign back.
template <class T>
PlaneRay<T> TraceMirror(const Lens<T>& lens, const Vec2<T>& A, const Vec2<T>& S) {
  PlaneRay<T> r = ReflectParaxial(MirrorCurvature(lens), lens.nu_out, A, S);
  r.zeta = -r.zeta;
  return r;
}

// The model dispatcher, in the lens frame (zeta > 0). For `mirror` the lens-frame result is
// M_xy applied to the Eq. 14 reflection off the equivalent mirror; the world-space form with
// M_n is in frame.h.
template <class T>
PlaneRay<T> TraceModel(const Lens<T>& lens, Model model, const Vec2<T>& A, const Vec2<T>& S,
                       T zeta) {
  switch (model) {
    case Model::none:
      return TraceNone(lens, A, S, zeta);
    case Model::plate:
      return TracePlate(lens, A, S, zeta);
    case Model::thin:
      return TraceThin(lens, A, S);
    case Model::paraxial:
      return TraceParaxial(lens, A, S);
    case Model::exact:
      if (lens.rho1 == T(0) && lens.rho2 == T(0)) return TracePlate(lens, A, S, zeta);
      return TraceExact(lens, A, S, zeta);
    case Model::mirror:
      return TraceMirror(lens, A, S);
  }
  return {Status::outside_domain, A, S, zeta};
}

}  // namespace lensmap::optics
