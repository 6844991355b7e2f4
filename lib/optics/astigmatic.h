// lensmap optics — the astigmatic paraxial lens: Eq. 12 and Eq. 13 with the two principal
// curvatures of each surface (a 4x4 ray-transfer matrix).
//
// A lens of two spheres bends a ray the same way in every direction around its axis; a
// cylinder (a stem, a tumbler's wall) bends it one way only. Near its vertex a surface with
// principal curvatures k1, k2 along the transverse unit directions (cos t, sin t) and
// (-sin t, cos t) is z = (1/2) A^T K A with the curvature tensor K = R(t) diag(k1, k2) R(t)^T
// (signed as rho in lens-model.md: K > 0 where the centres of curvature lie on the +z side).
// Paraxial refraction at it from n1 into n2 is S' = S + (n1 - n2) K A (Theorem 5's gamma with
// K for rho); a transfer over a gap g in index n is A' = A + (g / n) S. The two surfaces'
// principal frames may be rotated against each other, so x and y couple: the lens is a 4x4
// matrix of 2x2 blocks. With K = rho I at both surfaces every block is a multiple of I and the
// multiples are Eq. 12's alpha, beta, gamma, delta.
#pragma once

#include "optics/frame.h"
#include "optics/lens.h"

namespace lensmap::optics {

// A 2x2 matrix [[xx, xy], [yx, yy]] acting on transverse vectors.
template <class T>
struct Mat2 {
  T xx = 1, xy = 0, yx = 0, yy = 1;

  static Mat2 Scalar(T s) { return {s, T(0), T(0), s}; }
  Mat2 operator*(const Mat2& m) const {
    return {xx * m.xx + xy * m.yx, xx * m.xy + xy * m.yy, yx * m.xx + yy * m.yx,
            yx * m.xy + yy * m.yy};
  }
  Mat2 operator+(const Mat2& m) const { return {xx + m.xx, xy + m.xy, yx + m.yx, yy + m.yy}; }
  Mat2 operator-(const Mat2& m) const { return {xx - m.xx, xy - m.xy, yx - m.yx, yy - m.yy}; }
  friend Mat2 operator*(T s, const Mat2& m) { return {s * m.xx, s * m.xy, s * m.yx, s * m.yy}; }
  Vec2<T> operator*(const Vec2<T>& v) const { return {xx * v.x + xy * v.y, yx * v.x + yy * v.y}; }
  T determinant() const { return xx * yy - xy * yx; }
};

// The curvature tensor R diag(k1, k2) R^T of principal curvatures k1 along the unit transverse
// direction (c, s) and k2 along (-s, c).
template <class T>
Mat2<T> CurvatureTensor(T k1, T k2, T c, T s) {
  const T off = (k1 - k2) * c * s;
  return {k1 * c * c + k2 * s * s, off, off, k1 * s * s + k2 * c * c};
}

// A 4x4 ray-transfer matrix of 2x2 blocks: A' = a A + b S, S' = c A + d S (Eq. 5 with
// transverse vectors).
template <class T>
struct RayMatrix4 {
  Mat2<T> a{}, b = Mat2<T>::Scalar(T(0)), c = Mat2<T>::Scalar(T(0)), d{};

  RayMatrix4 operator*(const RayMatrix4& m) const {  // this after m
    return {a * m.a + b * m.c, a * m.b + b * m.d, c * m.a + d * m.c, c * m.b + d * m.d};
  }
  // The 4x4 determinant (1: the matrices of reduced coordinates are symplectic).
  T determinant() const {
    // Block formula for [[a, b], [c, d]] with det(a) != 0 would need an inverse; expand instead.
    const T m[4][4] = {{a.xx, a.xy, b.xx, b.xy},
                       {a.yx, a.yy, b.yx, b.yy},
                       {c.xx, c.xy, d.xx, d.xy},
                       {c.yx, c.yy, d.yx, d.yy}};
    auto det3 = [&](int skip) {
      int col[3], n = 0;
      for (int j = 0; j < 4; ++j)
        if (j != skip) col[n++] = j;
      return m[1][col[0]] * (m[2][col[1]] * m[3][col[2]] - m[2][col[2]] * m[3][col[1]]) -
             m[1][col[1]] * (m[2][col[0]] * m[3][col[2]] - m[2][col[2]] * m[3][col[0]]) +
             m[1][col[2]] * (m[2][col[0]] * m[3][col[1]] - m[2][col[1]] * m[3][col[0]]);
    };
    return m[0][0] * det3(0) - m[0][1] * det3(1) + m[0][2] * det3(2) - m[0][3] * det3(3);
  }
};

// Refraction at a surface of curvature tensor K from n1 into n2: S' = S + (n1 - n2) K A.
template <class T>
RayMatrix4<T> RefractionMatrix4(const Mat2<T>& K, T n1, T n2) {
  RayMatrix4<T> m;
  m.c = (n1 - n2) * K;
  return m;
}

// Transfer over a gap in index n: A' = A + (gap / n) S.
template <class T>
RayMatrix4<T> TransferMatrix4(T gap, T n) {
  RayMatrix4<T> m;
  m.b = Mat2<T>::Scalar(gap / n);
  return m;
}

// A lens of two astigmatic surfaces (curvature tensors in the lens frame's transverse axes),
// between the media nu_before | nu | nu_after (nu_after = nu_before for a lens in one medium).
template <class T>
struct AstigmaticLens {
  Mat2<T> K1{}, K2{};
  T d = 0;
  T nu = 1.5;
  T nu_before = 1, nu_after = 1;
};

// Eq. 11-12 with tensors: G1 = (nu_before - nu) K1, G2 = (nu - nu_after) K2, beta1 = d / nu;
// alpha = I + beta1 G1, beta = beta1 I, gamma = G1 + G2 + beta1 G2 G1, delta = I + beta1 G2
// (the product of refraction, transfer, refraction; G2 G1 in that order: they need not
// commute).
template <class T>
RayMatrix4<T> ParaxialMatrix4(const AstigmaticLens<T>& lens) {
  const T beta1 = lens.d / lens.nu;
  const Mat2<T> G1 = (lens.nu_before - lens.nu) * lens.K1;
  const Mat2<T> G2 = (lens.nu - lens.nu_after) * lens.K2;
  const Mat2<T> I{};
  return {I + beta1 * G1, Mat2<T>::Scalar(beta1), G1 + G2 + beta1 * (G2 * G1), I + beta1 * G2};
}

// Eq. 13 with tensors, the thin lens (d -> 0): A' = A, S' = S - P A with the power tensor
// P = (nu - nu_before) K1 - (nu - nu_after) K2, (nu - 1)(K1 - K2) in air.
template <class T>
RayMatrix4<T> ThinMatrix4(const AstigmaticLens<T>& lens) {
  RayMatrix4<T> m;
  m.c = (lens.nu_before - lens.nu) * lens.K1 + (lens.nu - lens.nu_after) * lens.K2;
  return m;
}

// The astigmatic lens in world space (Procedure 7 with the 4x4 matrix): `paraxial` (Eq. 12) or
// `thin` (Eq. 13, A' = A); the outgoing ray on the plane z = d, its direction unit. Other
// models are outside_domain. Statuses and failure values as TraceElementWorld's.
template <class T>
Traced<T> TraceAstigmaticWorld(const AstigmaticLens<T>& lens, Model model,
                               const LensFrame<T>& frame, const Ray<T>& world_ray) {
  const Ray<T> local{frame.ToLensPoint(world_ray.origin),
                     frame.ToLensDirection(world_ray.direction)};
  const detail::Incident<T> in = detail::MakeIncident(local, lens.nu_before);
  if (!in.valid || (model != Model::paraxial && model != Model::thin)) {
    const T len = length(world_ray.direction);
    return {Status::outside_domain, world_ray.origin,
            len > T(0) ? world_ray.direction / len : frame.n};
  }
  const PlaneRay<T> r = ApplyMatrix(
      model == Model::thin ? ThinMatrix4(lens) : ParaxialMatrix4(lens), lens.nu_after, in.A, in.S);
  if (r.status != Status::ok)
    return {r.status, frame.ToWorldPoint(in.point), frame.ToWorldDirection(in.unit)};
  Vec3<T> dir(r.S.x, r.S.y, in.sign * r.zeta);
  dir /= length(dir);
  return {Status::ok, frame.ToWorldPoint(Vec3<T>(r.A.x, r.A.y, lens.d)),
          frame.ToWorldDirection(dir)};
}

}  // namespace lensmap::optics
