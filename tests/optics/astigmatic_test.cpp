// Tests of the astigmatic paraxial lens (optics/astigmatic.h): the reduction to Eq. 12 and Eq. 13
// when both surfaces are spheres, the 4x4 product against an independent 4x4 computation, the
// symplectic determinant, the thin-lens limit, and the convergence of exact refraction at two
// osculating quadrics to the matrix for rays ever nearer the axis.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>

#include "optics/astigmatic.h"
#include "optics/quadric.h"

namespace lensmap::optics {
namespace {

using M4 = std::array<std::array<double, 4>, 4>;

// The matrix as plain 4x4 rows over (A.x, A.y, S.x, S.y).
M4 Plain(const RayMatrix4<double>& m) {
  return {{{m.a.xx, m.a.xy, m.b.xx, m.b.xy},
           {m.a.yx, m.a.yy, m.b.yx, m.b.yy},
           {m.c.xx, m.c.xy, m.d.xx, m.d.xy},
           {m.c.yx, m.c.yy, m.d.yx, m.d.yy}}};
}

M4 Multiply(const M4& p, const M4& q) {
  M4 r{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) r[i][j] += p[i][k] * q[k][j];
  return r;
}

double MaxDiff(const M4& p, const M4& q) {
  double m = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m = std::max(m, std::abs(p[i][j] - q[i][j]));
  return m;
}

// K = R diag(k1, k2) R^T written out from the rotation, independently of CurvatureTensor.
Mat2<double> Rotated(double k1, double k2, double t) {
  const double c = std::cos(t), s = std::sin(t);
  const Mat2<double> R{c, -s, s, c}, D{k1, 0, 0, k2}, Rt{c, s, -s, c};
  return R * D * Rt;
}

TEST(Astigmatic, SpheresReduceToEq12) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2, 2), pos(0.05, 1.5), idx(1.1, 1.9);
  for (int i = 0; i < 200; ++i) {
    const Lens<double> lens{u(rng), u(rng), pos(rng), idx(rng), i % 2 ? 1.0 : 1.33};
    const RayMatrix<double> m2 = ParaxialMatrix(lens);
    const AstigmaticLens<double> al{Mat2<double>::Scalar(lens.rho1),
                                    Mat2<double>::Scalar(lens.rho2),
                                    lens.d,
                                    lens.nu,
                                    lens.nu_out,
                                    lens.nu_out};
    const M4 m4 = Plain(ParaxialMatrix4(al));
    const M4 expect = {
        {{m2.a, 0, m2.b, 0}, {0, m2.a, 0, m2.b}, {m2.c, 0, m2.d, 0}, {0, m2.c, 0, m2.d}}};
    EXPECT_LT(MaxDiff(m4, expect), 1e-12);
    // The thin lens: Eq. 13's S' = S - P A in both directions.
    const M4 thin = Plain(ThinMatrix4(al));
    const double c = (lens.nu_out - lens.nu) * (lens.rho1 - lens.rho2);
    EXPECT_LT(MaxDiff(thin, {{{1, 0, 0, 0}, {0, 1, 0, 0}, {c, 0, 1, 0}, {0, c, 0, 1}}}), 1e-12);
    // Between two media, against the 2x2 series of the same surfaces.
    const double nu_after = i % 3 ? 1.0 : 1.2;
    const std::array<Surface<double>, 2> s2 = {Surface<double>{lens.rho1, lens.nu, lens.d},
                                               Surface<double>{lens.rho2, nu_after, 0}};
    const RayMatrix<double> ms = ParaxialMatrix(std::span<const Surface<double>>(s2), 1.0);
    AstigmaticLens<double> between = al;
    between.nu_before = 1.0;
    between.nu_after = nu_after;
    EXPECT_LT(
        MaxDiff(Plain(ParaxialMatrix4(between)),
                {{{ms.a, 0, ms.b, 0}, {0, ms.a, 0, ms.b}, {ms.c, 0, ms.d, 0}, {0, ms.c, 0, ms.d}}}),
        1e-12);
  }
}

TEST(Astigmatic, MatrixIsTheProductOfRefractionsAndTransfer) {
  // Two cylinders crossed at 35 degrees, a toric surface and a saddle: the closed form against
  // the plain 4x4 product of refraction, transfer, refraction.
  const double nu = 1.6, d = 0.4, nu_b = 1.0, nu_a = 1.33;
  const Mat2<double> K1 = Rotated(2.0, 0.0, 0.3), K2 = Rotated(-1.5, 0.7, 0.3 + 35 * M_PI / 180);
  auto refraction = [](const Mat2<double>& K, double n1, double n2) {
    M4 r = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
    r[2][0] = (n1 - n2) * K.xx;
    r[2][1] = (n1 - n2) * K.xy;
    r[3][0] = (n1 - n2) * K.yx;
    r[3][1] = (n1 - n2) * K.yy;
    return r;
  };
  const M4 transfer = {{{1, 0, d / nu, 0}, {0, 1, 0, d / nu}, {0, 0, 1, 0}, {0, 0, 0, 1}}};
  const M4 expect =
      Multiply(refraction(K2, nu, nu_a), Multiply(transfer, refraction(K1, nu_b, nu)));
  const RayMatrix4<double> m = ParaxialMatrix4(AstigmaticLens<double>{K1, K2, d, nu, nu_b, nu_a});
  EXPECT_LT(MaxDiff(Plain(m), expect), 1e-12);
  // Reduced coordinates: the matrix is symplectic, determinant 1.
  EXPECT_NEAR(m.determinant(), 1.0, 1e-12);
  // The cylinder in its own frame bends in x only: a ray in the y-z plane keeps S.x = 0.
  const AstigmaticLens<double> cyl{
      Mat2<double>{2.0, 0, 0, 0}, Mat2<double>{-2.0, 0, 0, 0}, 0.5, 1.5, 1.0, 1.0};
  const PlaneRay<double> r = ApplyMatrix(ParaxialMatrix4(cyl), 1.0, {0, 0.1}, {0, 0.05});
  EXPECT_EQ(r.S.x, 0.0);
  EXPECT_EQ(r.S.y, 0.05);
  // ... and in x it is Eq. 12 of the circle's lens.
  const RayMatrix<double> m2 = ParaxialMatrix(Lens<double>{2.0, -2.0, 0.5, 1.5, 1.0});
  const RayMatrix4<double> mc = ParaxialMatrix4(cyl);
  EXPECT_NEAR(mc.a.xx, m2.a, 1e-15);
  EXPECT_NEAR(mc.b.xx, m2.b, 1e-15);
  EXPECT_NEAR(mc.c.xx, m2.c, 1e-15);
  EXPECT_NEAR(mc.d.xx, m2.d, 1e-15);
}

TEST(Astigmatic, ThinLensIsTheLimitOfZeroThickness) {
  const Mat2<double> K1 = Rotated(1.2, -0.4, 0.5), K2 = Rotated(-0.8, 0.1, 1.4);
  const AstigmaticLens<double> thin{K1, K2, 0.0, 1.5, 1.0, 1.0};
  const M4 t = Plain(ThinMatrix4(thin));
  double prev = 1;
  for (double d = 0.1; d > 1e-4; d /= 10) {
    AstigmaticLens<double> thick = thin;
    thick.d = d;
    const double err = MaxDiff(Plain(ParaxialMatrix4(thick)), t);
    EXPECT_LT(err, 1.1 * prev / 10 + 1e-15);  // first order in d
    prev = err;
  }
  EXPECT_LT(MaxDiff(Plain(ParaxialMatrix4(thin)), t), 1e-15);
  // The power tensor is (nu - 1)(K1 - K2).
  const Mat2<double> P = 0.5 * (K1 - K2);
  EXPECT_NEAR(t[2][0], -P.xx, 1e-15);
  EXPECT_NEAR(t[2][1], -P.xy, 1e-15);
  EXPECT_NEAR(t[3][0], -P.yx, 1e-15);
  EXPECT_NEAR(t[3][1], -P.yy, 1e-15);
}

TEST(Astigmatic, ExactRefractionAtQuadricsConvergesToTheMatrix) {
  // Surface 1: vertex at the origin, outward normal -z (facing the light), principal curvatures
  // 1.6 and 0.3 with k1 along 20 degrees; surface 2: vertex at z = d, outward normal +z,
  // curvatures 0.9 and -0.5 with k1 along 75 degrees (the frames rotated against each other).
  // Traced exactly at the quadrics (optics/quadric.h), the outgoing ray's A' on the plane z = d
  // and S' differ from the 4x4 matrix's by O(h^3) for rays at height h and angle ~h.
  const double d = 0.35, nu = 1.5;
  const double t1 = 20 * M_PI / 180, t2 = 75 * M_PI / 180;
  const auto q1 = OsculatingQuadric<double>::Make({0, 0, 0}, {0, 0, -1}, 1.6, 0.3,
                                                  {std::cos(t1), std::sin(t1), 0});
  const auto q2 = OsculatingQuadric<double>::Make({0, 0, d}, {0, 0, 1}, 0.9, -0.5,
                                                  {std::cos(t2), std::sin(t2), 0});
  // Convex toward the light (outward normal against +z) is positive (rho's sign).
  const AstigmaticLens<double> lens{CurvatureTensor(1.6, 0.3, std::cos(t1), std::sin(t1)),
                                    -1.0 * CurvatureTensor(0.9, -0.5, std::cos(t2), std::sin(t2)),
                                    d,
                                    nu,
                                    1.0,
                                    1.0};
  const RayMatrix4<double> m = ParaxialMatrix4(lens);
  // The same lens with both surfaces' mean curvature (spheres) is first-order wrong.
  const AstigmaticLens<double> spheres{
      Mat2<double>::Scalar(0.95), Mat2<double>::Scalar(-0.2), d, nu, 1.0, 1.0};
  const RayMatrix4<double> ms = ParaxialMatrix4(spheres);
  double prev = 0;
  for (double h = 0.08; h > 0.001; h /= 2) {
    const Vec2<double> A = h * Vec2<double>(0.6, -0.8), S = h * Vec2<double>(-0.3, 0.45);
    const double zeta = std::sqrt(1 - dot(S, S));
    const Vec3<double> dir(S.x, S.y, zeta);
    const Vec3<double> o = Vec3<double>(A.x, A.y, 0) - 0.5 * dir;
    const QuadricTraced<double> t = TraceQuadrics(q1, q2, 1.0, nu, 1.0, o, dir);
    ASSERT_EQ(t.status, Status::ok);
    const Vec2<double> S_exact(t.direction.x, t.direction.y);
    const Vec2<double> A_exact =
        Vec2<double>(t.origin.x, t.origin.y) + ((d - t.origin.z) / t.direction.z) * S_exact;
    const PlaneRay<double> p = ApplyMatrix(m, 1.0, A, S);
    ASSERT_EQ(p.status, Status::ok);
    const double err = length(p.S - S_exact) + length(p.A - A_exact);
    EXPECT_LT(err, 2 * h * h * h);
    if (prev > 0) {
      EXPECT_LT(err, prev / 6);  // (third order: 1/8 a halving)
    }
    prev = err;
    // The spheres of the mean curvatures: an error of first order.
    const PlaneRay<double> q = ApplyMatrix(ms, 1.0, A, S);
    EXPECT_GT(length(q.S - S_exact), 0.1 * h);
  }
}

}  // namespace
}  // namespace lensmap::optics
