#include "gltf/animation.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace lensmap::gltf {
namespace {

// glTF 2.0 Appendix C's slerp: along the shorter arc (b negated when the dot product is
// negative); nearly equal quaternions linearly.
glm::dvec4 Slerp(const glm::dvec4& a, const glm::dvec4& b, double u) {
  const double d = glm::dot(a, b);
  const double sign = d < 0 ? -1 : 1;
  const double c = std::min(std::abs(d), 1.0);
  if (1 - c < 1e-12) return a + u * (sign * b - a);
  const double angle = std::acos(c), s = std::sin(angle);
  return (std::sin((1 - u) * angle) / s) * a + (sign * std::sin(u * angle) / s) * b;
}

}  // namespace

glm::dvec4 Sample(const Sampler& s, double time) {
  const bool cubic = s.interpolation == Interpolation::cubic_spline;
  const std::size_t stride = cubic ? 3 : 1, at = cubic ? 1 : 0;
  auto value = [&](std::size_t k) { return s.values[k * stride + at]; };
  const std::vector<double>& t = s.times;
  if (!(time > t.front())) return value(0);
  if (time >= t.back()) return value(t.size() - 1);
  const std::size_t k = std::size_t(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
  if (time == t[k] || s.interpolation == Interpolation::step) return value(k);
  const double dt = t[k + 1] - t[k], u = (time - t[k]) / dt;
  const glm::dvec4 a = value(k), b = value(k + 1);
  if (s.interpolation == Interpolation::linear)
    return s.rotation ? Slerp(a, b, u) : a + u * (b - a);
  // The cubic Hermite basis (Appendix C): out-tangent of k, in-tangent of k + 1.
  const double u2 = u * u, u3 = u2 * u;
  const glm::dvec4 p = (2 * u3 - 3 * u2 + 1) * a + (dt * (u3 - 2 * u2 + u)) * s.values[3 * k + 2] +
                       (-2 * u3 + 3 * u2) * b + (dt * (u3 - u2)) * s.values[3 * (k + 1)];
  if (!s.rotation) return p;
  const double len = glm::length(p);
  return len > 0 ? p / len : p;
}

glm::dmat4 TrsMatrix(const glm::dvec3& t, const glm::dvec4& r, const glm::dvec3& s) {
  glm::dquat q(r.w, r.x, r.y, r.z);
  const double len = glm::length(q);
  q = len > 0 ? q / len : glm::dquat(0, 0, 0, 0);
  glm::dmat4 m = len > 0 ? glm::mat4_cast(q) : glm::dmat4(0.0);
  for (int c = 0; c < 3; ++c) m[c] *= s[c];
  m[3] = glm::dvec4(t, 1);
  return m;
}

glm::dmat4 LocalAt(const NodeTransform& n, const std::vector<Sampler>& samplers, double time) {
  if (!n.animated()) return n.local;
  auto at = [&](int k) { return Sample(samplers[std::size_t(n.samplers[std::size_t(k)])], time); };
  const glm::dvec3 t = n.samplers[0] >= 0 ? glm::dvec3(at(0)) : n.translation;
  const glm::dvec4 r = n.samplers[1] >= 0 ? at(1) : n.rotation;
  const glm::dvec3 s = n.samplers[2] >= 0 ? glm::dvec3(at(2)) : n.scale;
  return TrsMatrix(t, r, s);
}

}  // namespace lensmap::gltf
