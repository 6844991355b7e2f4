// Reference surfaces (fit/reference_surface.h): recognition of spheres and ellipsoids in
// meshes, their curvature against the primitives' closed forms (mesh/primitives.h, computed
// independently), the error measure and the user's text.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <string>

#include "fit/reference_surface.h"
#include "mesh/primitives.h"

namespace lensmap {
namespace {

using fit::ReferenceSurface;

mesh::TriangleMesh Moved(mesh::TriangleMesh m, const glm::dvec3& by) {
  for (glm::dvec3& p : m.positions) p += by;
  return m;
}

TEST(ReferenceSurface, RecognisesOffCentreSpheresAtEverySize) {
  for (int s = 0; s <= 4; ++s) {
    auto m = mesh::Sphere(0.7, s);
    ASSERT_TRUE(m);
    const glm::dvec3 c(3.0, -1.5, 0.25);
    const auto r = fit::RecogniseEllipsoid(Moved(*m, c));
    ASSERT_TRUE(r) << "subdivisions " << s;
    EXPECT_EQ(r->kind, "sphere");
    EXPECT_NEAR(r->radii.x, 0.7, 1e-12);
    EXPECT_NEAR(glm::length(r->center - c), 0.0, 1e-12);
    const fit::VertexCurvature k = fit::CurvatureAt(*r, m->positions[3] + c);
    EXPECT_NEAR(k.k1, 1 / 0.7, 1e-10);
    EXPECT_NEAR(k.k2, 1 / 0.7, 1e-10);
    EXPECT_NEAR(glm::dot(k.normal, glm::normalize(m->positions[3])), 1.0, 1e-12);
  }
}

TEST(ReferenceSurface, EllipsoidCurvatureMatchesThePrimitivesClosedForm) {
  const glm::dvec3 radii(1.0, 0.6, 0.25);
  mesh::Curvatures exact;
  auto m = mesh::Ellipsoid(radii, 3, &exact);
  ASSERT_TRUE(m);
  const auto r = fit::RecogniseEllipsoid(*m);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, "ellipsoid");
  EXPECT_NEAR(r->radii[0], 0.25, 1e-9);
  EXPECT_NEAR(r->radii[1], 0.6, 1e-9);
  EXPECT_NEAR(r->radii[2], 1.0, 1e-9);
  const ReferenceSurface given = fit::ReferenceEllipsoid({0, 0, 0}, radii);
  for (std::size_t i = 0; i < m->positions.size(); ++i) {
    for (const ReferenceSurface* s : {&*r, &given}) {
      const fit::VertexCurvature k = fit::CurvatureAt(*s, m->positions[i]);
      ASSERT_NEAR(k.k1, exact[i].k1, 1e-7 * exact[i].k1) << i;
      ASSERT_NEAR(k.k2, exact[i].k2, 1e-7 * exact[i].k1) << i;
      ASSERT_NEAR(k.H, 0.5 * (exact[i].k1 + exact[i].k2), 1e-7 * exact[i].k1) << i;
      ASSERT_NEAR(glm::dot(k.normal, m->normals[i]), 1.0, 1e-9) << i;
      if (exact[i].k1 - exact[i].k2 > 1e-3 * exact[i].k1) {
        ASSERT_NEAR(std::abs(glm::dot(k.d1, exact[i].d1)), 1.0, 1e-6) << i;
      }
    }
  }
}

TEST(ReferenceSurface, SpheroidPoleAndEquatorByHand) {
  // x^2 + y^2 + (z / c)^2 = 1 with c = 0.25: at the pole both curvatures are c / a^2 = 0.25,
  // at the equator 1 / a = 1 along the parallel and a / c^2 = 16 along the meridian.
  const ReferenceSurface s = fit::ReferenceEllipsoid({0, 0, 0}, {1, 1, 0.25});
  const fit::VertexCurvature pole = fit::CurvatureAt(s, {0, 0, 0.25});
  EXPECT_NEAR(pole.k1, 0.25, 1e-12);
  EXPECT_NEAR(pole.k2, 0.25, 1e-12);
  const fit::VertexCurvature eq = fit::CurvatureAt(s, {1, 0, 0});
  EXPECT_NEAR(eq.k1, 16.0, 1e-9);
  EXPECT_NEAR(eq.k2, 1.0, 1e-12);
  EXPECT_NEAR(std::abs(eq.d1.z), 1.0, 1e-12);
  // A point off the surface is measured at its projection.
  const fit::VertexCurvature off = fit::CurvatureAt(s, {1.001, 0, 0});
  EXPECT_NEAR(off.k1, 16.0, 1e-6);
}

TEST(ReferenceSurface, OtherShapesAreNotRecognised) {
  auto box = mesh::Box({1, 2, 3});
  ASSERT_TRUE(box);
  EXPECT_FALSE(fit::RecogniseEllipsoid(*box));
  auto torus = mesh::Torus(1.0, 0.3, 24, 12);
  ASSERT_TRUE(torus);
  EXPECT_FALSE(fit::RecogniseEllipsoid(*torus));
  // A sphere with one vertex moved by 1e-3 of its radius is not one.
  auto m = mesh::Sphere(1.0, 2);
  ASSERT_TRUE(m);
  m->positions[5] *= 1.001;
  EXPECT_FALSE(fit::RecogniseEllipsoid(*m));
  // A flat sheet lies on many quadrics.
  mesh::TriangleMesh sheet;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) sheet.positions.push_back({i, j, 0});
  for (std::uint32_t j = 0; j < 3; ++j)
    for (std::uint32_t i = 0; i < 3; ++i) {
      const std::uint32_t a = 4 * j + i;
      sheet.faces.push_back({a, a + 1, a + 5});
      sheet.faces.push_back({a, a + 5, a + 4});
    }
  EXPECT_FALSE(fit::RecogniseEllipsoid(sheet));
}

TEST(ReferenceSurface, ErrorOfAFieldAgainstItsReference) {
  auto m = mesh::Sphere(2.0, 2);
  ASSERT_TRUE(m);
  fit::CurvatureField field;
  field.vertices.resize(m->positions.size());
  for (fit::VertexCurvature& v : field.vertices) v.k1 = v.k2 = v.H = 0.5;
  field.vertices[0].H = 0.55;  // 10% off in H
  field.vertices[0].k1 = 0.6;  // 20% off in k1
  field.vertices[1].flags = fit::kFlagFitFailed;
  field.vertices[1].H = 7;  // unusable: not counted
  const fit::CurvatureError e =
      fit::MeasureCurvatureError(*m, field, fit::ReferenceSphere({0, 0, 0}, 2.0));
  EXPECT_EQ(e.vertices, m->positions.size() - 1);
  EXPECT_NEAR(e.max_H, 0.1, 1e-12);
  EXPECT_NEAR(e.max_k, 0.2, 1e-12);
  EXPECT_NEAR(e.median_H, 0.0, 1e-12);
}

TEST(ReferenceSurface, ParsesTheUsersText) {
  auto s = fit::ParseReferenceSurface("sphere:0,0,1,2.5");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->kind, "sphere");
  EXPECT_DOUBLE_EQ(s->radii.x, 2.5);
  auto e = fit::ParseReferenceSurface("ellipsoid:0,0,0,1,1,0.25");
  ASSERT_TRUE(e);
  EXPECT_DOUBLE_EQ(e->radii[0], 0.25);
  for (const std::string bad : {"sphere:0,0,1", "sphere:0,0,1,-2", "sphere:0,0,1,2,", "cube:1",
                                "ellipsoid:0,0,0,1,0,1", "sphere:0,0,x,1", "sphere:0,0,0,inf"}) {
    auto r = fit::ParseReferenceSurface(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace lensmap
