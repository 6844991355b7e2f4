// lensmap — the mesh the curvature fit sees: welding, degenerate faces, orientation of each
// component (cavities inward), normals and neighbours (steps 1 and 2 of ComputeCurvature, less
// CGAL's orientation repair, which lib/fit/curvature.cpp holds).
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "fit/curvature_steps.h"
#include "fit/rescale.h"
#include "mesh/measure.h"
#include "mesh/normals.h"

namespace lensmap::fit::detail {
namespace {

// Position of v in face f (0..2), or -1.
int CornerOf(const Face& f, std::uint32_t v) {
  return f[0] == v ? 0 : f[1] == v ? 1 : f[2] == v ? 2 : -1;
}

// How the faces around vertex a use the undirected edge {a, b}: `same` in the direction
// a -> b, `opposite` in b -> a.
struct EdgeUse {
  int same = 0, opposite = 0;
  int total() const { return same + opposite; }
};
EdgeUse UseOfEdge(const Csr& vf, const std::vector<Face>& faces, std::uint32_t a, std::uint32_t b) {
  // Scan the shorter of the two face lists (a fan's hub has thousands).
  const std::uint32_t scan = vf.size(b) < vf.size(a) ? b : a;
  EdgeUse use;
  for (const std::uint32_t* it = vf.begin(scan); it != vf.end(scan); ++it) {
    const Face& g = faces[*it];
    const int i = CornerOf(g, a);
    if (i < 0) continue;
    if (g[(i + 1) % 3] == b) ++use.same;
    if (g[(i + 2) % 3] == b) ++use.opposite;
  }
  return use;
}

// Number of fans (connected components of the link graph) of the faces around v.
int FanCount(const Csr& vf, const std::vector<Face>& faces, std::uint32_t v,
             std::vector<std::uint32_t>& link, std::vector<std::uint32_t>& parent) {
  // Link vertices: the two other corners of each face; faces join their two corners.
  link.clear();
  for (const std::uint32_t* it = vf.begin(v); it != vf.end(v); ++it) {
    const Face& g = faces[*it];
    for (std::uint32_t u : g)
      if (u != v) link.push_back(u);
  }
  std::vector<std::uint32_t> sorted = link;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  parent.resize(sorted.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto index = [&](std::uint32_t u) {
    return static_cast<std::uint32_t>(std::lower_bound(sorted.begin(), sorted.end(), u) -
                                      sorted.begin());
  };
  int components = static_cast<int>(sorted.size());
  for (std::size_t k = 0; k + 1 < link.size(); k += 2) {
    const std::uint32_t x = find(index(link[k])), y = find(index(link[k + 1]));
    if (x != y) {
      parent[x] = y;
      --components;
    }
  }
  return components;
}

// Unit area-weighted normals of the input's own vertices (before welding), zero where there is
// none: what Weld compares.
std::vector<glm::dvec3> OwnNormals(const mesh::TriangleMesh& input) {
  mesh::TriangleMesh copy;
  copy.positions = input.positions;
  copy.faces = input.faces;
  const mesh::NormalReport nr = mesh::ComputeVertexNormals(copy, mesh::NormalWeighting::area, 0);
  for (std::size_t v = 0; v < copy.normals.size(); ++v)
    if (nr.fallback[v]) copy.normals[v] = glm::dvec3(0);
  return copy.normals;
}

// The smallest extent of the faces that the fit accepts.
constexpr double kMinSpan = 1e-270;

// The connected components of the faces, joined across edges with exactly two faces: the root
// of each face's component (its lowest face index). `open[f]` = 1 when face f has a border or
// a non-manifold edge.
std::vector<std::uint32_t> FaceComponents(const std::vector<Face>& faces, const Csr& vf,
                                          std::vector<std::uint8_t>& open) {
  std::vector<std::uint32_t> comp(faces.size());
  std::iota(comp.begin(), comp.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (comp[x] != x) x = comp[x] = comp[comp[x]];
    return x;
  };
  open.assign(faces.size(), 0);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = faces[f][k], b = faces[f][(k + 1) % 3];
      std::uint32_t other = UINT32_MAX;
      int count = 0;
      // Faces on the edge: scan the shorter list, check the other end.
      const std::uint32_t scan = vf.size(b) < vf.size(a) ? b : a, end = scan == a ? b : a;
      for (const std::uint32_t* it = vf.begin(scan); it != vf.end(scan); ++it) {
        if (*it == f) continue;
        if (CornerOf(faces[*it], end) >= 0) {
          other = *it;
          ++count;
        }
      }
      if (count == 1) {
        const std::uint32_t x = find(static_cast<std::uint32_t>(f)), y = find(other);
        if (x != y) comp[std::max(x, y)] = std::min(x, y);
      } else {
        open[f] = 1;  // a border or a non-manifold edge
      }
    }
  }
  for (std::size_t f = 0; f < faces.size(); ++f) comp[f] = find(static_cast<std::uint32_t>(f));
  return comp;
}

// What decides a component's orientation.
struct Component {
  bool open = false;
  double volume6 = 0;             // 6 x signed volume against `origin`
  double kept = 0, reversed = 0;  // area of faces as in the input / reversed
  glm::dvec3 origin{0};
  bool has_origin = false;
};

// The components (indexed by root) with their volume and areas.
std::vector<Component> ComponentStats(const Repaired& r, const std::vector<std::uint32_t>& root,
                                      const std::vector<std::uint8_t>& open) {
  const std::vector<glm::dvec3>& points = r.mesh.positions;
  const std::vector<Face>& faces = r.mesh.faces;
  std::vector<Component> components(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    Component& c = components[root[f]];
    const glm::dvec3 a = points[faces[f][0]], b = points[faces[f][1]], d = points[faces[f][2]];
    if (!c.has_origin) {
      c.origin = a;
      c.has_origin = true;
    }
    c.open |= open[f] != 0;
    c.volume6 += glm::dot(a - c.origin, glm::cross(b - c.origin, d - c.origin));
    const double area = glm::length(glm::cross(b - a, d - a));
    (r.reversed[f] ? c.reversed : c.kept) += area;
  }
  return components;
}

// True when p is inside the closed surface made of `faces` of m: an odd number of crossings
// of a ray from p (in a direction unlikely to graze edges).
bool Inside(const glm::dvec3& p, const std::vector<std::uint32_t>& faces,
            const mesh::TriangleMesh& m) {
  const glm::dvec3 dir = glm::normalize(glm::dvec3(0.5773502691, 0.5776, 0.5770));
  int count = 0;
  for (std::uint32_t f : faces) {
    const glm::dvec3 p0 = m.positions[m.faces[f][0]];
    const glm::dvec3 e1 = m.positions[m.faces[f][1]] - p0, e2 = m.positions[m.faces[f][2]] - p0;
    const glm::dvec3 q = glm::cross(dir, e2);
    const double det = glm::dot(e1, q);
    if (det == 0) continue;
    const glm::dvec3 sv = p - p0;
    const double u = glm::dot(sv, q) / det;
    if (u < 0 || u > 1) continue;
    const glm::dvec3 rv = glm::cross(sv, e1);
    const double v = glm::dot(dir, rv) / det;
    if (v < 0 || u + v > 1) continue;
    if (glm::dot(e2, rv) / det > 0) ++count;
  }
  return count % 2 == 1;
}

// For each closed component (by root), how many other closed components contain it: the
// parity of a ray's crossings from one of its face centres, tested against the components
// whose bounding box holds its own (at most 5e7 triangle tests in all).
std::vector<int> NestingDepth(const Repaired& r, const std::vector<std::uint32_t>& root,
                              const std::vector<Component>& components) {
  const std::vector<glm::dvec3>& points = r.mesh.positions;
  const std::vector<Face>& faces = r.mesh.faces;
  std::vector<std::uint32_t> closed;  // roots
  std::vector<std::vector<std::uint32_t>> closed_faces(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (components[root[f]].open) continue;
    if (closed_faces[root[f]].empty()) closed.push_back(root[f]);
    closed_faces[root[f]].push_back(static_cast<std::uint32_t>(f));
  }
  std::vector<int> depth(faces.size(), 0);
  if (closed.size() <= 1) return depth;
  struct Box {
    glm::dvec3 lo{std::numeric_limits<double>::infinity()};
    glm::dvec3 hi{-std::numeric_limits<double>::infinity()};
  };
  std::vector<Box> boxes(closed.size());
  for (std::size_t c = 0; c < closed.size(); ++c)
    for (std::uint32_t f : closed_faces[closed[c]])
      for (std::uint32_t v : faces[f]) {
        boxes[c].lo = glm::min(boxes[c].lo, points[v]);
        boxes[c].hi = glm::max(boxes[c].hi, points[v]);
      }
  std::size_t budget = 50'000'000;  // triangle tests
  for (std::size_t a = 0; a < closed.size(); ++a) {
    const Face& f0 = faces[closed_faces[closed[a]].front()];
    const glm::dvec3 probe = (points[f0[0]] + points[f0[1]] + points[f0[2]]) / 3.0;
    for (std::size_t b = 0; b < closed.size(); ++b) {
      if (a == b) continue;
      const Box &ba = boxes[a], &bb = boxes[b];
      if (!(glm::all(glm::lessThanEqual(bb.lo, ba.lo)) &&
            glm::all(glm::greaterThanEqual(bb.hi, ba.hi))))
        continue;
      if (closed_faces[closed[b]].size() > budget) break;
      budget -= closed_faces[closed[b]].size();
      if (Inside(probe, closed_faces[closed[b]], r.mesh)) ++depth[closed[a]];
    }
  }
  return depth;
}

// The fit's normals cancel below this fraction of their weight (mesh::kNormalCancellation is
// coarser).
constexpr double kNormalCancellation = 1e-12;

}  // namespace

// Faces around each vertex, in face order.
Csr VertexFaces(std::size_t n, const std::vector<Face>& faces) {
  Csr c;
  c.offsets.assign(n + 1, 0);
  for (const Face& f : faces)
    for (std::uint32_t v : f) ++c.offsets[v + 1];
  for (std::size_t i = 0; i < n; ++i) c.offsets[i + 1] += c.offsets[i];
  c.items.resize(c.offsets[n]);
  std::vector<std::uint32_t> fill(c.offsets.begin(), c.offsets.end() - 1);
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (std::uint32_t v : faces[f]) c.items[fill[v]++] = static_cast<std::uint32_t>(f);
  return c;
}

Status CheckInput(const mesh::TriangleMesh& input, const CurvatureSettings& settings,
                  const std::string& what) {
  if (Status st = ValidateSettings(settings); !st) return Error{what + ": " + st.error().message};
  if (input.faces.empty()) return Error{what + ": the mesh has no faces"};
  if (Status st = mesh::CheckGeometry(input, what); !st) return st;
  if (input.vertex_count() >= std::numeric_limits<std::uint32_t>::max() / 2)
    return Error{what + ": too many vertices"};
  // Below this, curvature (1/length) scaled back from a rescaled fit could overflow.
  const mesh::Bounds b = FaceBounds(input);
  const double span = std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z});
  if (span > 0 && span < kMinSpan) {
    std::ostringstream s;
    s << what << ": the mesh is too small to fit: its faces span " << span << " (at least "
      << kMinSpan << " needed; scale it up)";
    return Error{s.str()};
  }
  return OkStatus();
}

void Weld(const mesh::TriangleMesh& input, Repaired& r) {
  const std::size_t n = input.vertex_count();
  const std::vector<std::uint32_t> same = mesh::CoincidentVertices(input);
  // first[i]: the vertex that i is welded to (itself when it is the first of its cluster).
  std::vector<std::uint32_t> first(n);
  std::iota(first.begin(), first.end(), 0u);
  r.crease.assign(n, 0);
  bool repeats = false;
  for (std::size_t i = 0; i < n && !repeats; ++i) repeats = same[i] != i;
  if (repeats) {
    // The clusters of a position, in index order: a list from its first vertex through `next`.
    // Each vertex joins the first cluster with a close normal (or either normal unknown).
    const std::vector<glm::dvec3> own = OwnNormals(input);
    const double min_cos = std::cos(kWeldCreaseDegrees * std::numbers::pi / 180.0);
    constexpr std::uint32_t kEnd = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> next(n, kEnd), last(n), clusters(n, 1);
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t g = same[i];
      last[i] = i;
      if (g == i) continue;
      for (std::uint32_t c = g; c != kEnd; c = next[c]) {
        const double d = glm::dot(own[i], own[c]);
        if (d >= min_cos || own[i] == glm::dvec3(0) || own[c] == glm::dvec3(0)) {
          first[i] = c;
          break;
        }
      }
      if (first[i] != i) continue;
      next[last[g]] = i;
      last[g] = i;
      ++clusters[g];
    }
    for (std::size_t i = 0; i < n; ++i) r.crease[i] = clusters[same[i]] > 1;
  }
  r.rep.assign(n, 0);
  r.mesh.positions.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (first[i] == i) {
      r.rep[i] = static_cast<std::uint32_t>(r.mesh.positions.size());
      r.mesh.positions.push_back(input.positions[i]);
    } else {
      r.rep[i] = r.rep[first[i]];
    }
  }
  r.welded = r.mesh.positions.size();
}

void KeepUsableFaces(const mesh::TriangleMesh& input, Repaired& r, CurvatureReport& report) {
  std::vector<Face>& faces = r.mesh.faces;
  faces.reserve(input.face_count());
  for (std::size_t f = 0; f < input.face_count(); ++f) {
    const auto& in = input.faces[f];
    const Face w{r.rep[in[0]], r.rep[in[1]], r.rep[in[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2] || mesh::IsDegenerateFace(input, f)) {
      ++report.degenerate_faces;
      continue;
    }
    faces.push_back(w);
  }
}

bool NeedsOrientationRepair(const std::vector<Face>& faces, std::size_t vertex_count) {
  const Csr vf = VertexFaces(vertex_count, faces);
  std::atomic<bool> bad{false};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<std::uint32_t> link, parent;
                      for (std::size_t v = r.begin(); v != r.end(); ++v) {
                        if (bad.load(std::memory_order_relaxed)) return;
                        const auto vv = static_cast<std::uint32_t>(v);
                        for (const std::uint32_t* it = vf.begin(v); it != vf.end(v); ++it) {
                          const Face& g = faces[*it];
                          const std::uint32_t b = g[(CornerOf(g, vv) + 1) % 3];
                          const EdgeUse use = UseOfEdge(vf, faces, vv, b);
                          const EdgeUse back = UseOfEdge(vf, faces, b, vv);
                          if (use.same > 1 || use.total() > 2 || back.total() > 2) bad = true;
                        }
                        if (vf.size(v) > 0 && FanCount(vf, faces, vv, link, parent) != 1)
                          bad = true;
                      }
                    });
  return bad.load();
}

void OrientComponentsOutward(Repaired& r) {
  std::vector<Face>& faces = r.mesh.faces;
  std::vector<std::uint8_t> open;
  const std::vector<std::uint32_t> root = FaceComponents(faces, r.vf, open);
  const std::vector<Component> components = ComponentStats(r, root, open);
  const std::vector<int> depth = NestingDepth(r, root, components);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Component& c = components[root[f]];
    const bool flip =
        c.open ? c.reversed > c.kept : (depth[root[f]] % 2 == 0 ? c.volume6 < 0 : c.volume6 > 0);
    if (flip) {
      std::swap(faces[f][1], faces[f][2]);
      r.reversed[f] ^= 1;
    }
  }
}

std::vector<std::uint8_t> VertexNormals(Repaired& r) {
  mesh::NormalReport nr =
      mesh::ComputeVertexNormals(r.mesh, mesh::NormalWeighting::area, kNormalCancellation);
  for (std::size_t v = 0; v < nr.fallback.size(); ++v)
    if (nr.fallback[v] && r.vf.size(v) > 0) r.flags[r.parent_of[v]] |= kFlagNormalFallback;
  return std::move(nr.fallback);
}

Csr Neighbours(Repaired& r) {
  const std::size_t point_count = r.mesh.positions.size();
  const std::vector<Face>& faces = r.mesh.faces;
  Csr nbrs;
  nbrs.offsets.assign(point_count + 1, 0);
  std::vector<std::uint8_t> border(point_count, 0);
  std::vector<std::vector<std::uint32_t>> rows(point_count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, point_count, 4096),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t v = range.begin(); v != range.end(); ++v) {
                        std::vector<std::uint32_t>& row = rows[v];
                        for (const std::uint32_t* it = r.vf.begin(v); it != r.vf.end(v); ++it)
                          for (std::uint32_t u : faces[*it])
                            if (u != v) row.push_back(u);
                        std::sort(row.begin(), row.end());
                        row.erase(std::unique(row.begin(), row.end()), row.end());
                        const auto vv = static_cast<std::uint32_t>(v);
                        for (std::uint32_t u : row) {
                          if (UseOfEdge(r.vf, faces, vv, u).total() == 1) {
                            border[v] = 1;
                            break;
                          }
                        }
                      }
                    });
  for (std::size_t v = 0; v < point_count; ++v) {
    nbrs.offsets[v + 1] = nbrs.offsets[v] + static_cast<std::uint32_t>(rows[v].size());
    if (border[v]) r.flags[r.parent_of[v]] |= kFlagBoundary;
  }
  nbrs.items.resize(nbrs.offsets[point_count]);
  for (std::size_t v = 0; v < point_count; ++v)
    std::copy(rows[v].begin(), rows[v].end(), nbrs.items.begin() + nbrs.offsets[v]);
  return nbrs;
}

}  // namespace lensmap::fit::detail
