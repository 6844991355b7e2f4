// Test helper: the exact refraction of a ray through a glass sphere centred at the origin (in,
// across the chord, out), the independent computation glass renders are measured against.
#pragma once

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <optional>

#include "optics/optics.h"

namespace lensmap::test {

// The unit direction leaving a sphere of radius R and index ior at the origin for the ray o + t d
// (d unit, outside medium of index 1); nullopt when it misses or totally reflects. cos_entry
// (when given) receives the cosine of the entry angle.
inline std::optional<glm::dvec3> AnalyticSphere(const glm::dvec3& o, const glm::dvec3& d, double R,
                                                double ior, double* cos_entry = nullptr) {
  const double b = glm::dot(o, d), c = glm::dot(o, o) - R * R, disc = b * b - c;
  if (disc < 0) return std::nullopt;
  const glm::dvec3 p1 = o + (-b - std::sqrt(disc)) * d;
  const glm::dvec3 n1 = p1 / R;
  if (cos_entry) *cos_entry = -glm::dot(d, n1);
  const auto in = optics::Refract(d, n1, 1.0, ior);  // |d| = 1 = nu_out
  if (in.status != optics::Status::ok) return std::nullopt;
  const glm::dvec3 t = in.s / ior;
  const glm::dvec3 p2 = p1 + (-2 * glm::dot(p1, t)) * t;  // the chord of a sphere at the origin
  const auto out = optics::Refract(in.s, -p2 / R, ior, 1.0);
  if (out.status != optics::Status::ok) return std::nullopt;
  return glm::normalize(out.s);
}

}  // namespace lensmap::test
