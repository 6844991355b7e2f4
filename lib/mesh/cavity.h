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

// Points on a surface, each with the surface's unit normal there (empty: none known).
struct SurfaceSamples {
  std::vector<glm::dvec3> points, normals;
  bool empty() const { return points.empty(); }
};

// Points in a uniform grid (about 4 a cell), for whether any lies within a distance of a
// point, and with normals which side of their surface a point is on: a hollow object's
// cavity's surface.
class PointGrid {
 public:
  PointGrid() = default;
  explicit PointGrid(std::vector<glm::dvec3> points)
      : PointGrid(SurfaceSamples{std::move(points), {}}) {}
  // (Normals: one per point, or none.)
  explicit PointGrid(SurfaceSamples samples) {
    std::vector<glm::dvec3>& points = samples.points;
    if (points.empty()) return;
    const bool normals = samples.normals.size() == points.size();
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
    ids_.resize(points.size());
    if (normals) normals_.resize(points.size());
    std::vector<std::uint32_t> next(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const std::uint32_t at = next[Cell(points[i])]++;
      points_[at] = points[i];
      ids_[at] = std::uint32_t(i);
      if (normals) normals_[at] = samples.normals[i];
    }
  }
  // Calls f(index in the order given, point) for the points within `r` of `p`.
  template <class F>
  void Within(const glm::dvec3& p, double r, F&& f) const {
    Cells(p, r, [&](std::uint32_t i) {
      const glm::dvec3 d = points_[i] - p;
      if (glm::dot(d, d) < r * r) f(ids_[i], points_[i]);
      return true;
    });
  }
  // Of the points within `r` of `around`, the nearest to `p`, if any.
  std::optional<glm::dvec3> Nearest(const glm::dvec3& p, const glm::dvec3& around, double r) const {
    double best2 = std::numeric_limits<double>::infinity();
    std::optional<glm::dvec3> best;
    Cells(around, r, [&](std::uint32_t i) {
      const glm::dvec3& q = points_[i];
      const double d2 = glm::dot(q - p, q - p);
      if (d2 < best2 && glm::dot(q - around, q - around) < r * r) best2 = d2, best = q;
      return true;
    });
    return best;
  }
  // Whether the segment from `a` to `b` reaches the side of the surface the normals point to
  // (a hollow object's cavity, past its inner wall), rather than only passing near it: some
  // point along it, in steps of at most r, within `r` of the points and on the normals' side
  // of each point within its nearest's distance plus r / 2 (near an edge, of both faces': a
  // path beneath a cavity's floor, up to its corner, stays out). False without normals, and
  // for a segment not finite or over 2^24 steps long.
  bool Enters(const glm::dvec3& a, const glm::dvec3& b, double r) const {
    const glm::dvec3 ab = b - a;
    const double len = glm::length(ab);
    if (normals_.empty() || !(r > 0) || !(len < r * double(1 << 24))) return false;
    const int steps = std::max(1, int(std::ceil(len / r)));
    // The points within r of a step: their squared distance and whether the step is on their
    // normal's side (the first kKept; the rest visited again).
    struct Near {
      double d2;
      bool beyond;
    };
    constexpr int kKept = 128;
    Near near[kKept];
    for (int k = 0; k <= steps; ++k) {
      const glm::dvec3 at = a + (double(k) / steps) * ab;
      int count = 0, seen = 0;
      double near2 = r * r;
      Cells(at, r, [&](std::uint32_t i) {
        const glm::dvec3 d = at - points_[i];
        const double d2 = glm::dot(d, d);
        if (d2 < r * r) {
          near2 = std::min(near2, d2);
          if (count < kKept) near[count++] = {d2, glm::dot(d, normals_[i]) > 0};
          ++seen;
        }
        return true;
      });
      if (seen == 0) continue;
      const double within = std::sqrt(near2) + 0.5 * r, within2 = within * within;
      bool beyond = true;
      for (int i = 0; i < count && beyond; ++i) beyond = near[i].d2 >= within2 || near[i].beyond;
      if (beyond && seen > count)
        Cells(at, r, [&](std::uint32_t i) {
          const glm::dvec3 d = at - points_[i];
          beyond = glm::dot(d, d) >= within2 || glm::dot(d, normals_[i]) > 0;
          return beyond;
        });
      if (beyond) return true;
    }
    return false;
  }

 private:
  std::size_t Cell(const glm::dvec3& p) const {
    int c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int((p[k] - lo_[k]) / cell_), 0, n_[k] - 1);
    return (std::size_t(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
  }
  // Calls visit(i) for the points (sorted order) in the cells within `r` of `p` (a box of
  // cells), until it returns false.
  template <class F>
  void Cells(const glm::dvec3& p, double r, F&& visit) const {
    if (points_.empty() || !(r > 0)) return;
    glm::ivec3 a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = std::max(0, int(std::floor((p[k] - r - lo_[k]) / cell_)));
      b[k] = std::min(n_[k] - 1, int(std::floor((p[k] + r - lo_[k]) / cell_)));
      if (a[k] > b[k]) return;
    }
    for (int z = a.z; z <= b.z; ++z)
      for (int y = a.y; y <= b.y; ++y)
        for (int x = a.x; x <= b.x; ++x) {
          const std::size_t c = (std::size_t(z) * n_[1] + y) * n_[0] + x;
          for (std::uint32_t i = start_[c]; i < start_[c + 1]; ++i)
            if (!visit(i)) return;
        }
  }
  glm::dvec3 lo_{0}, hi_{0};
  double cell_ = 1;
  int n_[3] = {0, 0, 0};
  std::vector<std::uint32_t> start_;
  std::vector<glm::dvec3> points_, normals_;
  std::vector<std::uint32_t> ids_;
};

// Whether a mesh wraps a cavity, open or closed: at least a tenth of its vertices concave
// (mean curvature below -1 / the bounding box's diagonal) and, of up to 64 of those spread over
// the mesh, at least a quarter whose normal ray (leaving the surface, into the air) meets the
// mesh again, across the cavity. (A concave lens, or a solid with a concave waist, faces the
// open: not hollow.) Cost: 64 rays against every triangle, once per mesh (builder::Prepare).
// Returns points on the cavity's surface when it does, nothing otherwise: over its concave
// triangles (those with a concave corner) and the triangles joined to them whose corners are
// neither convex nor shared with a convex vertex (a tumbler's flat floor, not its rim), about
// diag / 256 apart, at most 64 per edge and 2^21 in all (a long band of a revolution has
// vertices only at its ends), each with its triangle's normal (the glass's outward normal,
// into the cavity).
SurfaceSamples CavitySurface(const TriangleMesh& mesh, std::span<const float> curvature);
// The spacing of those points for a mesh whose bounding box has diagonal `diag`.
inline double CavitySpacing(double diag) {
  return diag / 256;
}

}  // namespace lensmap::mesh
