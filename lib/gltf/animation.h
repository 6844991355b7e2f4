// lensmap gltf — node animation: glTF's samplers (STEP, LINEAR, CUBICSPLINE) of a node's
// translation, rotation and scale, and a node's local matrix at a time.
#pragma once

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace lensmap::gltf {

enum class Interpolation { step, linear, cubic_spline };

// One animation sampler of a translation or scale (x, y, z, 0) or a rotation (a quaternion
// x, y, z, w): times in seconds (>= 0, strictly increasing), values a key, CUBICSPLINE's three
// a key as glTF stores them (in-tangent, value, out-tangent).
struct Sampler {
  Interpolation interpolation = Interpolation::linear;
  bool rotation = false;
  std::vector<double> times;
  std::vector<glm::dvec4> values;
};

// The sampler's value at `time` (glTF 2.0, Appendix C): at a key time the key's value exactly,
// before the first and after the last key the end values held; between keys k and k+1, with
// u = (time - t_k) / (t_k+1 - t_k):
// - STEP: v_k;
// - LINEAR: v_k + u (v_k+1 - v_k), for a rotation the spherical linear interpolation of the
//   quaternions along the shorter arc;
// - CUBICSPLINE: the cubic Hermite curve through v_k and v_k+1 with the tangents
//   (t_k+1 - t_k) b_k (key k's out-tangent) and (t_k+1 - t_k) a_k+1 (key k+1's in-tangent); a
//   rotation normalised.
glm::dvec4 Sample(const Sampler& sampler, double time);

// A node's local transform: its matrix, and the translation, rotation and scale it is made of
// (a node given by "matrix" is never animated).
struct NodeTransform {
  std::size_t node = 0;  // an index into the file's nodes
  glm::dmat4 local{1.0};
  glm::dvec3 translation{0}, scale{1};
  glm::dvec4 rotation{0, 0, 0, 1};  // x, y, z, w
  // The samplers (indices into Asset::samplers) of its translation, rotation and scale; -1: the
  // node's own value.
  std::array<int, 3> samplers = {-1, -1, -1};
  bool animated() const { return samplers[0] >= 0 || samplers[1] >= 0 || samplers[2] >= 0; }
};

// T R S, the rotation normalised (a zero rotation gives zero columns).
glm::dmat4 TrsMatrix(const glm::dvec3& translation, const glm::dvec4& rotation,
                     const glm::dvec3& scale);

// The node's local matrix at `time`: `local` itself when it is not animated.
glm::dmat4 LocalAt(const NodeTransform& node, const std::vector<Sampler>& samplers, double time);

}  // namespace lensmap::gltf
