// lensmap — meshes too large or too small for the fit's arithmetic, which squares areas
// (overflow beyond sizes of about 1e77, underflow below 1e-77), are fitted scaled by a power
// of two: exact, so the result is the same as with unbounded exponents. Internal to lib/fit.
#pragma once

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "mesh/measure.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

// Bounds of the vertices that faces use (an unused vertex far away must not decide the scale).
// Indices must be in range.
inline mesh::Bounds FaceBounds(const mesh::TriangleMesh& m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  mesh::Bounds b{glm::dvec3(kInf), glm::dvec3(-kInf)};
  for (const auto& f : m.faces)
    for (std::uint32_t v : f) {
      b.lo = glm::min(b.lo, m.positions[v]);
      b.hi = glm::max(b.hi, m.positions[v]);
    }
  return b;
}

// Meshes whose faces span between 2^-kSafeExponent and 2^kSafeExponent are used as they are.
inline constexpr int kSafeExponent = 60;

// k such that the faces' vertices times 2^k span about 1, or 0 when their span is safe (or
// zero, or not finite).
inline int RescaleExponent(const mesh::TriangleMesh& m) {
  const mesh::Bounds b = FaceBounds(m);
  if (b.empty()) return 0;
  const glm::dvec3 half = 0.5 * b.hi - 0.5 * b.lo;  // no overflow
  const double span = std::max({half.x, half.y, half.z});
  if (!(span > 0) || !std::isfinite(span)) return 0;
  const int e = std::ilogb(span);
  return e > kSafeExponent || e < -kSafeExponent ? -e : 0;
}

// Positions times 2^k, faces as they are (no normals, no uvs).
inline mesh::TriangleMesh Rescaled(const mesh::TriangleMesh& m, int k) {
  mesh::TriangleMesh out;
  out.positions.reserve(m.positions.size());
  for (const glm::dvec3& p : m.positions)
    out.positions.emplace_back(std::ldexp(p.x, k), std::ldexp(p.y, k), std::ldexp(p.z, k));
  out.faces = m.faces;
  return out;
}

}  // namespace lensmap::fit
