// The primitives' principal curvatures in closed form (mesh/primitives.h): against values
// computed by hand, against the jet fit (fit/curvature.h) on the smooth interiors of their
// strips, through the object's transform (builder), and taken by Prepare instead of the fit.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "builder/builder.h"
#include "builder/prepare.h"
#include "fit/curvature.h"
#include "mesh/primitives.h"
#include "test_paths.h"

namespace lensmap {
namespace {

using mesh::Curvatures;
using mesh::PrincipalCurvature;
using mesh::TriangleMesh;
constexpr double kPi = std::numbers::pi;

// d1 is a unit tangent at every vertex, k1 >= k2.
void ExpectWellFormed(const TriangleMesh& m, const Curvatures& k) {
  ASSERT_EQ(k.size(), m.positions.size());
  for (std::size_t i = 0; i < k.size(); ++i) {
    ASSERT_GE(k[i].k1, k[i].k2) << i;
    ASSERT_NEAR(glm::length(k[i].d1), 1.0, 1e-12) << i;
    ASSERT_NEAR(glm::dot(k[i].d1, m.normals[i]), 0.0, 1e-12) << i;
  }
}

double Radius(const glm::dvec3& p) {
  return std::hypot(p.x, p.y);
}

TEST(AnalyticCurvature, SpheresBoxAndLensByHand) {
  Curvatures k;
  auto ico = mesh::Sphere(2.0, 3, &k);
  ASSERT_TRUE(ico);
  ExpectWellFormed(*ico, k);
  for (const PrincipalCurvature& c : k) EXPECT_TRUE(c.k1 == 0.5 && c.k2 == 0.5);
  auto uv = mesh::UvSphere(2.0, 24, 12, &k);
  ASSERT_TRUE(uv);
  ExpectWellFormed(*uv, k);
  for (const PrincipalCurvature& c : k) {
    EXPECT_NEAR(c.k1, 0.5, 1e-12);
    EXPECT_NEAR(c.k2, 0.5, 1e-12);
  }
  auto box = mesh::Box({1, 2, 3}, &k);
  ASSERT_TRUE(box);
  ExpectWellFormed(*box, k);
  for (const PrincipalCurvature& c : k) EXPECT_TRUE(c.k1 == 0 && c.k2 == 0);

  // A meniscus: surface 1 convex (rho1 > 0), surface 2 concave seen from outside (rho2 > 0).
  mesh::LensShape shape{0.4, 0.2, 0.5, 2.0, 16, 4};
  auto lens = mesh::SphericalLens(shape, &k);
  ASSERT_TRUE(lens);
  ExpectWellFormed(*lens, k);
  int rim = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 n = lens->normals[i];
    if (std::abs(n.z) < 1e-12) {  // the rim cylinder
      ++rim;
      EXPECT_NEAR(k[i].k1, 1.0, 1e-12);
      EXPECT_EQ(k[i].k2, 0.0);
    } else {
      const double expected = n.z < 0 ? 0.4 : -0.2;
      EXPECT_NEAR(k[i].k1, expected, 1e-12);
      EXPECT_NEAR(k[i].k2, expected, 1e-12);
    }
  }
  EXPECT_EQ(rim, 2 * shape.segments);
}

TEST(AnalyticCurvature, EllipsoidByHand) {
  const glm::dvec3 r(1, 2, 3);
  Curvatures k;
  auto m = mesh::Ellipsoid(r, 3, &k);
  ASSERT_TRUE(m);
  ExpectWellFormed(*m, k);
  const double abc2 = r.x * r.x * r.y * r.y * r.z * r.z;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = m->positions[i];
    // K = 1 / (a b c h^2)^2, H = (a^2 + b^2 + c^2 - |p|^2) / (2 (a b c)^2 h^3), with
    // h^2 = sum p_i^2 / radii_i^4.
    const glm::dvec3 q = p / (r * r);
    const double h = glm::length(q);
    EXPECT_NEAR(k[i].k1 * k[i].k2, 1 / (abc2 * std::pow(h, 4)), 1e-12) << i;
    EXPECT_NEAR(0.5 * (k[i].k1 + k[i].k2),
                (glm::dot(r, r) - glm::dot(p, p)) / (2 * abc2 * h * h * h), 1e-12)
        << i;
  }
  // The axis points: at (0, 0, c) the curvatures c / a^2 along x and c / b^2 along y.
  int found = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = m->positions[i];
    if (std::abs(p.x) > 1e-12 || std::abs(p.y) > 1e-12) continue;
    ++found;
    EXPECT_NEAR(k[i].k1, 3.0, 1e-12);
    EXPECT_NEAR(k[i].k2, 0.75, 1e-12);
    EXPECT_NEAR(std::abs(k[i].d1.x), 1.0, 1e-12);
  }
  EXPECT_EQ(found, 2);
}

TEST(AnalyticCurvature, TorusEquatorsByHand) {
  const double R = 1.0, r = 0.25;
  Curvatures k;
  auto m = mesh::Torus(R, r, 24, 12, &k);
  ASSERT_TRUE(m);
  ExpectWellFormed(*m, k);
  int outer = 0, inner = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = m->positions[i];
    EXPECT_NEAR(k[i].k1, 1 / r, 1e-12);
    // d1 runs round the tube: in the plane of the axis.
    EXPECT_NEAR(glm::dot(k[i].d1, glm::normalize(glm::dvec3(-p.y, p.x, 0))), 0.0, 1e-12);
    if (std::abs(p.z) > 1e-12) continue;
    if (Radius(p) > R) {
      ++outer;
      EXPECT_NEAR(k[i].k2, 1 / (R + r), 1e-12);
    } else {
      ++inner;
      EXPECT_NEAR(k[i].k2, -1 / (R - r), 1e-12);
    }
  }
  EXPECT_EQ(outer, 24);
  EXPECT_EQ(inner, 24);
}

TEST(AnalyticCurvature, RevolutionBandsByHand) {
  // A frustum: bottom disc r = 2, cone band up to r = 1 at z = 2, top disc; then a cylinder.
  Curvatures k;
  auto cone = mesh::Revolution({{0, 0}, {2, 0}, {1, 2}, {0, 2}}, 16, 30.0, &k);
  ASSERT_TRUE(cone);
  ExpectWellFormed(*cone, k);
  const glm::dvec2 n = glm::dvec2(2, 1) / std::sqrt(5.0);  // the band's normal in (r, z)
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = cone->positions[i], nv = cone->normals[i];
    if (std::abs(nv.z) == 1) {  // the discs
      EXPECT_EQ(k[i].k1, 0.0);
      EXPECT_EQ(k[i].k2, 0.0);
    } else {
      EXPECT_NEAR(k[i].k1, n.x / Radius(p), 1e-12);
      EXPECT_EQ(k[i].k2, 0.0);
      EXPECT_NEAR(std::abs(k[i].d1.z), 0.0, 1e-12);  // along the parallel
    }
  }
  auto cylinder = mesh::Revolution({{0, 0}, {0.5, 0}, {0.5, 3}, {0, 3}}, 16, 30.0, &k);
  ASSERT_TRUE(cylinder);
  for (std::size_t i = 0; i < k.size(); ++i) {
    if (std::abs(cylinder->normals[i].z) == 1) continue;
    EXPECT_NEAR(k[i].k1, 2.0, 1e-12);
    EXPECT_EQ(k[i].k2, 0.0);
  }
  // A smooth profile sampled on a circle: the circle's curvature, the pole's too.
  std::vector<glm::dvec2> arc;
  for (int i = 0; i <= 10; ++i) {
    const double a = kPi * i / 10;
    arc.push_back({1.5 * std::sin(a), -1.5 * std::cos(a)});
  }
  arc.front().x = arc.back().x = 0;
  auto ball = mesh::Revolution(arc, 16, 30.0, &k);
  ASSERT_TRUE(ball);
  for (const PrincipalCurvature& c : k) {
    EXPECT_NEAR(c.k1, 1 / 1.5, 1e-12);
    EXPECT_NEAR(c.k2, 1 / 1.5, 1e-12);
  }
}

TEST(AnalyticCurvature, WineGlassStripsByHand) {
  const mesh::WineGlassShape g;
  Curvatures k;
  auto m = mesh::WineGlass(g, &k);
  ASSERT_TRUE(m);
  ExpectWellFormed(*m, k);
  const double R = g.bowl_radius, Ri = R - g.wall, zc = g.BowlCentreZ();
  const double lip = kPi / 2 + g.lip_degrees * kPi / 180;
  const glm::dvec2 lip_normal(std::cos(lip), std::sin(lip));
  int lip_band = 0, outer = 0, inner = 0, stem = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = m->positions[i], nv = m->normals[i];
    const double r = Radius(p);
    const glm::dvec2 n(r > 0 ? (nv.x * p.x + nv.y * p.y) / r : 0.0, nv.z);
    const glm::dvec3 radial = p - glm::dvec3(0, 0, zc);
    const double d = glm::length(radial);
    if (glm::length(n - lip_normal) < 1e-9) {
      // The lip band, a flat cone: no meridional curvature, n_r / r along the parallel.
      ++lip_band;
      EXPECT_EQ(k[i].k1, 0.0);
      EXPECT_NEAR(k[i].k2, lip_normal.x / r, 1e-12);
    } else if (std::abs(d - R) < 1e-9 && glm::length(nv - radial / d) < 1e-9) {
      // The bowl's outside, a sphere (its strip's end rings, whose normals are their
      // segments', excluded).
      ++outer;
      EXPECT_NEAR(k[i].k1, 1 / R, 1e-9);
      EXPECT_NEAR(k[i].k2, 1 / R, 1e-9);
    } else if (std::abs(d - Ri) < 1e-9 && glm::length(nv + radial / d) < 1e-9) {
      ++inner;  // the bowl's inside, a cavity (its lip ring excluded)
      EXPECT_NEAR(k[i].k1, -1 / Ri, 1e-9);
      EXPECT_NEAR(k[i].k2, -1 / Ri, 1e-9);
    } else if (std::abs(r - g.stem_radius) < 1e-12 && std::abs(n.x - 1) < 1e-12) {
      ++stem;
      EXPECT_NEAR(k[i].k1, 1 / g.stem_radius, 1e-12);
      EXPECT_EQ(k[i].k2, 0.0);
    }
  }
  EXPECT_EQ(lip_band, 2 * g.segments);
  EXPECT_EQ(outer, (g.arc_points - 2) * g.segments);
  EXPECT_EQ(inner, (g.arc_points - 2) * g.segments + 1);
  EXPECT_EQ(stem, 2 * g.segments);
}

// The fit agrees with the analytic values on the smooth interiors: at every vertex further
// than `margin` from any crease (a position held by two vertices) and from the axis, |k - fit|
// <= tolerance * max(|k1|, |k2|) for k1 and k2, and d1 within 10 degrees where k1 - k2 is more
// than a fifth of max(|k1|, |k2|). Returns the vertices compared.
int ExpectFitAgrees(const TriangleMesh& m, const Curvatures& k, double margin, double tolerance) {
  auto field = fit::ComputeCurvature(m);
  EXPECT_TRUE(field);
  if (!field) return 0;
  std::vector<glm::dvec3> creases;
  {
    std::vector<glm::dvec3> sorted = m.positions;
    auto less = [](const glm::dvec3& a, const glm::dvec3& b) {
      return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z < b.z;
    };
    std::sort(sorted.begin(), sorted.end(), less);
    for (std::size_t i = 1; i < sorted.size(); ++i)
      if (sorted[i] == sorted[i - 1]) creases.push_back(sorted[i]);
  }
  int compared = 0;
  double worst = 0;
  for (std::size_t i = 0; i < k.size(); ++i) {
    const glm::dvec3 p = m.positions[i];
    if (margin > 0 && Radius(p) < margin) continue;
    bool near = false;
    for (const glm::dvec3& c : creases) near = near || glm::length(p - c) < margin;
    if (near) continue;
    ++compared;
    const fit::VertexCurvature& f = field->vertices[i];
    const double scale = std::max(std::abs(k[i].k1), std::abs(k[i].k2));
    worst = std::max({worst, std::abs(f.k1 - k[i].k1) / scale, std::abs(f.k2 - k[i].k2) / scale});
    EXPECT_NEAR(f.k1, k[i].k1, tolerance * scale) << i;
    EXPECT_NEAR(f.k2, k[i].k2, tolerance * scale) << i;
    if (k[i].k1 - k[i].k2 > 0.2 * std::max(std::abs(k[i].k1), std::abs(k[i].k2))) {
      EXPECT_GT(std::abs(glm::dot(f.d1, k[i].d1)), std::cos(10 * kPi / 180)) << i;
    }
  }
  std::printf("  %d vertices compared, worst |k - fit| / scale %.2e\n", compared, worst);
  return compared;
}

// Tolerances: the fit's own bias (degree 2, 3 rings), which grows with the edge length over
// the radius of curvature: 1.6% on the icosphere, up to 7.5% on the vase's tightest bends.
TEST(AnalyticCurvature, AgreesWithTheFitAwayFromCreases) {
  Curvatures k;
  {
    SCOPED_TRACE("icosphere");
    auto m = mesh::Sphere(1.0, 4, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 0.0, 0.03), 2000);
  }
  {
    SCOPED_TRACE("ellipsoid");
    auto m = mesh::Ellipsoid({1.0, 1.5, 2.0}, 4, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 0.0, 0.06), 2000);
  }
  {
    SCOPED_TRACE("torus");
    auto m = mesh::Torus(1.0, 0.3, 96, 48, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 0.0, 0.06), 4000);
  }
  {
    SCOPED_TRACE("wine glass");
    auto m = mesh::WineGlass({}, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 1.0, 0.04), 1000);
  }
  {
    SCOPED_TRACE("lens");
    mesh::LensShape shape{0.3, -0.2, 1.5, 4.0, 64, 16};
    auto m = mesh::SphericalLens(shape, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 0.5, 0.02), 500);
  }
  {
    SCOPED_TRACE("vase");  // a smooth profile of varying curvature, both signs
    std::vector<glm::dvec2> profile;
    for (int i = 0; i <= 60; ++i) {
      const double z = 4.0 * i / 60;
      profile.push_back({1.0 + 0.4 * std::sin(1.5 * z), z});
    }
    profile.insert(profile.begin(), {0, 0});
    auto m = mesh::Revolution(profile, 96, 30.0, &k);
    ASSERT_TRUE(m);
    EXPECT_GT(ExpectFitAgrees(*m, k, 0.5, 0.1), 3000);
  }
}

// An object built with `transform` and glass with lens = local.
builder::ObjectSource LocalGlass(const builder::Primitive& primitive, const glm::dmat4& transform) {
  builder::ObjectSource o;
  o.name = "glass";
  o.mesh = primitive;
  o.transform = transform;
  scene::Glass g;
  g.lens = scene::LensSource::local;
  o.material = g;
  return o;
}

TEST(AnalyticCurvature, FollowsSimilarityTransformsOnly) {
  const builder::Primitive torus = builder::TorusSpec{1.0, 0.3, 96, 48};
  const glm::dmat3 rotation(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(1, 2, 3))));
  builder::SceneBuilder b;
  ASSERT_TRUE(b.SetCamera({}));
  // Uniform scale, rotated and moved; the same mirrored; a non-uniform scale; opaque; a mesh
  // file (fitted, as before).
  const glm::dvec3 t(0.5, -2, 3);
  for (const glm::dvec3& scale : {glm::dvec3(2), glm::dvec3(2, -2, 2), glm::dvec3(1, 1, 2)})
    ASSERT_TRUE(b.AddObject(LocalGlass(torus, builder::ComposeTransform(t, rotation, scale))));
  builder::ObjectSource opaque = LocalGlass(torus, glm::dmat4(1.0));
  opaque.material = scene::Diffuse{};
  ASSERT_TRUE(b.AddObject(opaque));
  builder::ObjectSource file = LocalGlass(torus, glm::dmat4(1.0));
  file.mesh = builder::MeshFile{std::string(LENSMAP_SOURCE_DIR) + "/data/meshes/icosphere.obj"};
  ASSERT_TRUE(b.AddObject(file));
  scene::Scene s = b.Take();
  auto& o = s.objects;
  for (int i : {2, 3, 4}) EXPECT_TRUE(o[i].analytic_principal.empty()) << i;
  for (int i : {0, 1}) {
    SCOPED_TRACE(i);
    const auto& k = o[i].analytic_principal;
    ASSERT_EQ(k.size(), o[i].mesh.positions.size());
    for (std::size_t v = 0; v < k.size(); ++v) {
      EXPECT_NEAR(k[v].k1, 1 / 0.6, 1e-6);
      EXPECT_NEAR(glm::dot(glm::dvec3(k[v].d1), o[i].mesh.normals[v]), 0.0, 1e-6);
    }
    // The signs and the directions as the fit finds them on the transformed mesh.
    auto field = fit::ComputeCurvature(o[i].mesh);
    ASSERT_TRUE(field);
    for (std::size_t v = 0; v < k.size(); ++v) {
      const fit::VertexCurvature& f = field->vertices[v];
      EXPECT_NEAR(f.k1, k[v].k1, 0.05 * k[v].k1) << v;
      EXPECT_NEAR(f.k2, k[v].k2, 0.05 * k[v].k1) << v;
      EXPECT_GT(std::abs(glm::dot(f.d1, glm::dvec3(k[v].d1))), 0.98) << v;
    }
  }
  // Prepare moves them in; the non-uniform one is fitted.
  const scene::RenderModel paraxial = scene::RenderModel::paraxial;
  ASSERT_TRUE(builder::Prepare(s, {&paraxial, 1}));
  for (int i : {0, 1, 2, 4}) {
    ASSERT_EQ(o[i].curvature.size(), o[i].mesh.positions.size());
    ASSERT_EQ(o[i].principal.size(), o[i].mesh.positions.size());
    EXPECT_TRUE(o[i].analytic_principal.empty());
  }
  for (std::size_t v = 0; v < o[0].curvature.size(); ++v) {
    const scene::PrincipalCurvature& k = o[0].principal[v];
    EXPECT_EQ(o[0].curvature[v], 0.5f * (k.k1 + k.k2));
  }
}

TEST(AnalyticCurvature, PrepareTakesItAtTheWineGlassCreases) {
  // The fit welds the lip band's crease copies into the bowl's and fits across the crease;
  // the analytic values keep each strip's own: the lip band's H = n_r / 2r.
  const mesh::WineGlassShape g;
  builder::SceneBuilder b;
  ASSERT_TRUE(b.SetCamera({}));
  ASSERT_TRUE(b.AddObject(LocalGlass(g, glm::dmat4(1.0))));
  scene::Scene s = b.Take();
  const scene::RenderModel exact = scene::RenderModel::exact;
  ASSERT_TRUE(builder::Prepare(s, {&exact, 1}));
  const scene::Object& o = s.objects[0];
  ASSERT_EQ(o.curvature.size(), o.mesh.positions.size());
  const double lip = kPi / 2 + g.lip_degrees * kPi / 180;
  const glm::dvec2 lip_normal(std::cos(lip), std::sin(lip));
  int lip_band = 0;
  for (std::size_t i = 0; i < o.curvature.size(); ++i) {
    const glm::dvec3 p = o.mesh.positions[i], nv = o.mesh.normals[i];
    const double r = Radius(p);
    if (r == 0 || glm::length(glm::dvec2((nv.x * p.x + nv.y * p.y) / r, nv.z) - lip_normal) > 1e-9)
      continue;
    ++lip_band;
    EXPECT_NEAR(o.curvature[i], 0.5 * lip_normal.x / r, 1e-6) << i;
  }
  EXPECT_EQ(lip_band, 2 * g.segments);
}

}  // namespace
}  // namespace lensmap
