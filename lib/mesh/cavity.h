// lensmap mesh — a hollow mesh's cavity: whether a mesh wraps one, and the points of its
// surface in a grid that answers "is any within r of p" (the series of lenses' thin shells).
#pragma once

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace lensmap::mesh {

// Points in a uniform grid (about 4 a cell), for whether any lies within a distance of a
// point: a hollow object's cavity's surface.
class PointGrid {
 public:
  PointGrid() = default;
  explicit PointGrid(std::vector<glm::dvec3> points) {
    if (points.empty()) return;
    lo_ = hi_ = points[0];
    for (const glm::dvec3& p : points) lo_ = glm::min(lo_, p), hi_ = glm::max(hi_, p);
    const glm::dvec3 ext = glm::max(hi_ - lo_, glm::dvec3(1e-12));
    const double volume = ext.x * ext.y * ext.z;
    cell_ = std::max(std::cbrt(volume * 4 / double(points.size())),
                     std::max({ext.x, ext.y, ext.z}) / 256);
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, int(std::ceil(ext[k] / cell_)));
    start_.assign(std::size_t(n_[0]) * n_[1] * n_[2] + 1, 0);
    for (const glm::dvec3& p : points) ++start_[Cell(p) + 1];
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    points_.resize(points.size());
    std::vector<std::uint32_t> next(start_.begin(), start_.end() - 1);
    for (const glm::dvec3& p : points) points_[next[Cell(p)]++] = p;
  }
  // Of the points within `r` of `around`, the nearest to `p`, if any.
  std::optional<glm::dvec3> Nearest(const glm::dvec3& p, const glm::dvec3& around,
                                    double r) const {
    if (points_.empty() || !(r > 0)) return std::nullopt;
    glm::ivec3 a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = std::max(0, int(std::floor((around[k] - r - lo_[k]) / cell_)));
      b[k] = std::min(n_[k] - 1, int(std::floor((around[k] + r - lo_[k]) / cell_)));
      if (a[k] > b[k]) return std::nullopt;
    }
    double best2 = std::numeric_limits<double>::infinity();
    std::optional<glm::dvec3> best;
    for (int z = a.z; z <= b.z; ++z)
      for (int y = a.y; y <= b.y; ++y)
        for (int x = a.x; x <= b.x; ++x) {
          const std::size_t c = (std::size_t(z) * n_[1] + y) * n_[0] + x;
          for (std::uint32_t i = start_[c]; i < start_[c + 1]; ++i) {
            const glm::dvec3& q = points_[i];
            const double d2 = glm::dot(q - p, q - p);
            if (d2 < best2 && glm::dot(q - around, q - around) < r * r) best2 = d2, best = q;
          }
        }
    return best;
  }
  // Whether some point lies within `r` of the segment from `a` to `b`. (Visited in steps of a
  // cell along the segment, the cells within r and half a step of each: a long diagonal
  // segment's bounding box holds far more cells.)
  bool NearSegment(const glm::dvec3& a, const glm::dvec3& b, double r) const {
    if (points_.empty() || !(r > 0)) return false;
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const int steps = std::max(1, int(std::ceil(std::sqrt(len2) / cell_)));
    const double reach = r + 0.5 * std::sqrt(len2) / steps;
    for (int k = 0; k <= steps; ++k) {
      const glm::dvec3 at = a + (double(k) / steps) * ab;
      glm::ivec3 c0, c1;
      bool empty = false;
      for (int d = 0; d < 3; ++d) {
        c0[d] = std::max(0, int(std::floor((at[d] - reach - lo_[d]) / cell_)));
        c1[d] = std::min(n_[d] - 1, int(std::floor((at[d] + reach - lo_[d]) / cell_)));
        empty = empty || c0[d] > c1[d];
      }
      if (empty) continue;
      for (int z = c0.z; z <= c1.z; ++z)
        for (int y = c0.y; y <= c1.y; ++y)
          for (int x = c0.x; x <= c1.x; ++x) {
            const std::size_t c = (std::size_t(z) * n_[1] + y) * n_[0] + x;
            for (std::uint32_t i = start_[c]; i < start_[c + 1]; ++i) {
              const glm::dvec3 ap = points_[i] - a;
              const double t = len2 > 0 ? std::clamp(glm::dot(ap, ab) / len2, 0.0, 1.0) : 0.0;
              const glm::dvec3 d = ap - t * ab;
              if (glm::dot(d, d) < r * r) return true;
            }
          }
    }
    return false;
  }

 private:
  std::size_t Cell(const glm::dvec3& p) const {
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int((p[k] - lo_[k]) / cell_), 0, n_[k] - 1);
    return (std::size_t(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
  }
  glm::dvec3 lo_{0}, hi_{0};
  double cell_ = 1;
  int n_[3] = {0, 0, 0};
  std::vector<std::uint32_t> start_;
  std::vector<glm::dvec3> points_;
};

// Whether a mesh wraps a cavity, open or closed: at least a tenth of its vertices concave
// (mean curvature below -1 / the bounding box's diagonal) and, of up to 64 of those spread over
// the mesh, at least a quarter whose normal ray (leaving the surface, into the air) meets the
// mesh again, across the cavity. (A concave lens, or a solid with a concave waist, faces the
// open: not hollow.) Cost: 64 rays against every triangle, once per mesh (builder::Prepare). Returns points
// on the cavity's surface when it does (over its concave triangles, those with a concave
// corner, about diag / 256 apart, at most 64 per edge and 2^21 in all: a long band of a
// revolution has vertices only at its ends), nothing otherwise.
std::vector<glm::dvec3> CavitySurface(const TriangleMesh& mesh, std::span<const float> curvature);
// The spacing of those points for a mesh whose bounding box has diagonal `diag`.
inline double CavitySpacing(double diag) { return diag / 256; }

}  // namespace lensmap::mesh
