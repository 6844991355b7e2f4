// scene::Absorption: the one Beer-Lambert definition of both renderers (KHR_materials_volume).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "scene/material.h"

namespace lensmap::scene {
namespace {

Absorption Of(glm::vec3 color, float distance) {
  Glass g;
  g.attenuation_color = color;
  g.attenuation_distance = distance;
  return Absorption::Of(g);
}

TEST(Absorption, ZeroAbsorbsEverythingOneAndAboveNothing) {
  const Absorption a = Of({0.0f, 1.0f, 2.0f}, 0.5f);
  EXPECT_TRUE(a.absorbs);
  for (const double length : {1e-6, 0.5, 3.0}) {
    const glm::vec3 t = a.Transmittance(length);
    EXPECT_EQ(t.r, 0.0f) << length;
    EXPECT_EQ(t.g, 1.0f) << length;
    EXPECT_EQ(t.b, 1.0f) << length;  // not amplified
  }
  EXPECT_EQ(Of({-1.0f, 1.0f, 1.0f}, 0.5f).Transmittance(0.1).r, 0.0f);  // below 0: as 0
  // Nothing that absorbs: no absorption at all.
  EXPECT_FALSE(Of({1.0f, 1.5f, 1.0f}, 0.5f).absorbs);
  EXPECT_EQ(Of({1.0f, 1.5f, 1.0f}, 0.5f).Transmittance(2.0), glm::vec3(1.0f));
}

TEST(Absorption, NanColourAbsorbsNothing) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const glm::vec3 t = Of({nan, 0.5f, nan}, 1.0f).Transmittance(1.0);
  EXPECT_EQ(t.r, 1.0f);
  EXPECT_EQ(t.b, 1.0f);
  EXPECT_LT(t.g, 1.0f);
  EXPECT_FALSE(Of(glm::vec3(nan), 1.0f).absorbs);
}

TEST(Absorption, NoLengthOrNoDistanceTransmitsEverything) {
  const Absorption a = Of({0.0f, 0.2f, 0.7f}, 1.0f);
  EXPECT_EQ(a.Transmittance(0.0), glm::vec3(1.0f));
  EXPECT_EQ(a.Transmittance(-1.0), glm::vec3(1.0f));
  EXPECT_EQ(a.Transmittance(std::nan("")), glm::vec3(1.0f));
  // attenuation_distance 0 (glTF's +infinity), negative, infinite or NaN: no absorption.
  for (const float d : {0.0f, -1.0f, std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::quiet_NaN()}) {
    const Absorption none = Of({0.0f, 0.2f, 0.7f}, d);
    EXPECT_FALSE(none.absorbs) << d;
    EXPECT_EQ(none.Transmittance(5.0), glm::vec3(1.0f)) << d;
  }
  // An infinite length: the absorbing channels go to 0, the others stay.
  const glm::vec3 inf =
      Of({0.5f, 1.0f, 0.0f}, 1.0f).Transmittance(std::numeric_limits<double>::infinity());
  EXPECT_EQ(inf, glm::vec3(0.0f, 1.0f, 0.0f));
}

TEST(Absorption, BeerLambertInBetween) {
  const glm::vec3 c(0.3f, 0.8f, 0.05f);
  const float dist = 0.7f;
  const double length = 1.3;
  const glm::vec3 t = Of(c, dist).Transmittance(length);
  for (int k = 0; k < 3; ++k) {
    const double want = std::exp(std::log(double(c[k])) * length / double(dist));
    EXPECT_NEAR(t[k], want, 2e-7 * want) << k;
  }
  // At L = attenuation_distance, T is the colour.
  const glm::vec3 at = Of(c, dist).Transmittance(dist);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(at[k], c[k], 1e-7) << k;
}

}  // namespace
}  // namespace lensmap::scene
