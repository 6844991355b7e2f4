// lensmap — per-vertex curvature by jet fitting (CGAL), with mesh repairs (CGAL PMP).
// This file and the others in lib/fit/ are the only ones that include CGAL.
// ComputeCurvature runs four steps: Repair (welding, degenerate faces, orientation,
// cavities), the neighbourhoods (VertexNormals, Neighbours, GatherRings), FitVertices
// (FitVertex at each vertex) and the result (ToInputNumbering, CountFlags, AddWarnings).
#include "fit/curvature.h"

#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <numbers>
#include <numeric>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wdeprecated-copy"
#include <CGAL/Eigen_matrix.h>
#include <CGAL/Eigen_vector.h>
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Simple_cartesian.h>
#include <Eigen/QR>
#pragma GCC diagnostic pop

#include "fit/rescale.h"
#include "mesh/measure.h"
#include "mesh/normals.h"

namespace lensmap::fit {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using CgalPoint = Kernel::Point_3;
using CgalVector = Kernel::Vector_3;

// SvdTraits for Monge_via_jet_fitting: least squares by column-pivoting Householder QR.
// Returns the condition number estimated from R's diagonal (|r_00| / |r_nn|).
struct QrSolverTraits {
  using FT = double;
  using Vector = CGAL::Eigen_vector<double>;
  using Matrix = CGAL::Eigen_matrix<double>;
  static FT solve(const Matrix& m, Vector& b) {
    const Eigen::ColPivHouseholderQR<Matrix::EigenType> qr(m.eigen_object());
    b.eigen_object() = qr.solve(Vector::EigenType(b.eigen_object()));
    const Eigen::Index n = std::min(qr.matrixQR().rows(), qr.matrixQR().cols());
    const double hi = std::abs(qr.matrixQR()(0, 0));
    const double lo = std::abs(qr.matrixQR()(n - 1, n - 1));
    return lo > 0 ? hi / lo : std::numeric_limits<double>::infinity();
  }
};

using MongeFitting = CGAL::Monge_via_jet_fitting<Kernel, Kernel, QrSolverTraits>;

// Monge_via_jet_fitting with the least-squares matrix filled by products instead of
// std::pow (which took 40% of the time). Fit() repeats the steps of
// Monge_via_jet_fitting::operator() of CGAL 5.5 (PCA frame, fill, solve, Monge basis) for a
// Monge degree of 2, through the class's protected members; other CGAL versions use
// operator() itself. Keeps state between the steps: one per thread.
class Fitter : public MongeFitting {
 public:
  Monge_form Fit(const std::vector<CgalPoint>& pts, int d) {
#if CGAL_VERSION_NR >= 1050500000 && CGAL_VERSION_NR < 1050600000
    const int n = static_cast<int>(pts.size());
    this->deg = d;
    this->deg_monge = 2;
    this->nb_d_jet_coeff = (d + 1) * (d + 2) / 2;
    this->nb_input_pts = n;
    Monge_form monge_form;
    monge_form.set_up(2);
    LAMatrix m(n, this->nb_d_jet_coeff);
    LAVector z(n);
    this->compute_PCA(pts.begin(), pts.end());
    FillMatrix(pts, d, m, z);
    this->solve_linear_system(m, z);
    this->compute_Monge_basis(z.vector(), monge_form);
    return monge_form;
#else
    return (*this)(pts.begin(), pts.end(), static_cast<std::size_t>(d), 2);
#endif
  }

 private:
  // As Monge_via_jet_fitting::fill_matrix: coordinates in the PCA frame with the first point
  // as origin, preconditioned by the mean |x| + |y|; row = x^(k-i) y^i / (i! (k-i)! p^k).
  void FillMatrix(const std::vector<CgalPoint>& pts, int d, LAMatrix& m, LAVector& z) {
    const CgalPoint& p0 = pts.front();
    this->translate_p0 = Aff_transformation(CGAL::TRANSLATION, CGAL::ORIGIN - p0);
    const CgalVector b0 = this->m_pca_basis[0].second, b1 = this->m_pca_basis[1].second,
                     b2 = this->m_pca_basis[2].second;
    local_.resize(pts.size());
    double precond = 0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const CgalVector v = pts[k] - p0;
      local_[k] = {v * b0, v * b1, v * b2};
      precond += std::abs(local_[k][0]) + std::abs(local_[k][1]);
    }
    precond /= 2.0 * static_cast<double>(pts.size());
    this->preconditionning = precond;
    double inv_fact[8] = {1, 1, 0.5, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040};
    double xp[8], yp[8];
    for (std::size_t row = 0; row < pts.size(); ++row) {
      const double x = local_[row][0] / precond, y = local_[row][1] / precond;
      z.set(row, local_[row][2]);
      xp[0] = yp[0] = 1;
      for (int k = 1; k <= d; ++k) {
        xp[k] = xp[k - 1] * x;
        yp[k] = yp[k - 1] * y;
      }
      for (int k = 0; k <= d; ++k)
        for (int i = 0; i <= k; ++i)
          m.set(row, static_cast<std::size_t>(k * (k + 1) / 2 + i),
                xp[k - i] * yp[i] * inv_fact[i] * inv_fact[k - i]);
    }
  }

  std::vector<std::array<double, 3>> local_;
};

// A fit with a larger condition number (of the preconditioned system) is not trusted.
constexpr double kMaxCondition = 1e10;
// Fitted and vertex normals further apart than this (cosine) flag the vertex.
constexpr double kMismatchCosine = 0.5;

using Face = std::array<std::uint32_t, 3>;

// Compressed rows: row i is items[offsets[i] .. offsets[i + 1]).
struct Csr {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> items;
  std::size_t size(std::size_t i) const { return offsets[i + 1] - offsets[i]; }
  const std::uint32_t* begin(std::size_t i) const { return items.data() + offsets[i]; }
  const std::uint32_t* end(std::size_t i) const { return items.data() + offsets[i + 1]; }
};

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

// Visitor of orient_polygon_soup: records what it found and changed (held by pointer, since
// CGAL copies the visitor).
struct RepairLog {
  std::vector<std::uint32_t> nonmanifold;                   // vertex ids (input numbering)
  std::vector<std::pair<std::size_t, std::size_t>> copies;  // (original, new index)
  std::vector<std::uint8_t> reversed;                       // per face
};
struct OrientVisitor : CGAL::Polygon_mesh_processing::Default_orientation_visitor {
  RepairLog* log = nullptr;
  void non_manifold_edge(std::size_t a, std::size_t b, std::size_t) {
    log->nonmanifold.push_back(static_cast<std::uint32_t>(a));
    log->nonmanifold.push_back(static_cast<std::uint32_t>(b));
  }
  void non_manifold_vertex(std::size_t v, std::size_t) {
    log->nonmanifold.push_back(static_cast<std::uint32_t>(v));
  }
  void duplicated_vertex(std::size_t original, std::size_t copy) {
    log->copies.emplace_back(original, copy);
  }
  void polygon_orientation_reversed(std::size_t f) { log->reversed[f] ^= 1; }
};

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
// An arbitrary unit tangent frame (t1, t2, n) for a unit n, right-handed.
void TangentFrame(const glm::dvec3& n, glm::dvec3& t1, glm::dvec3& t2) {
  const glm::dvec3 a = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  t1 = glm::normalize(glm::cross(a, n));
  t2 = glm::cross(n, t1);
}

bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

glm::dvec3 ToGlm(const CgalVector& v) {
  return {v.x(), v.y(), v.z()};
}

std::string Plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}


// --- Step 1: repair (welding, degenerate faces, orientation, cavities) ----------------------

// The mesh the fit sees, and how it maps to the input's numbering. Its points [0, welded) are
// the welded input vertices (the ones fitted); the CGAL repair may append copies of them, one
// per extra fan of a singular vertex, which are neighbours only.
struct Repaired {
  mesh::TriangleMesh mesh;               // points and faces, consistently outward; normals
  std::size_t welded = 0;                // welded input vertices
  std::vector<std::uint32_t> rep;        // input vertex -> welded vertex
  std::vector<std::uint8_t> crease;      // input vertex: kept apart on a sharp crease
  std::vector<std::uint32_t> parent_of;  // point -> the welded vertex it copies
  std::vector<std::uint8_t> reversed;    // face: its orientation was reversed
  std::vector<std::uint32_t> flags;      // welded vertex: kFlag* bits found on the way
  Csr vf;                                // faces around each point
};

// The smallest extent of the faces that the fit accepts.
constexpr double kMinSpan = 1e-270;

// The input errors: settings out of range, no faces, non-finite positions, indices out of
// range (mesh::CheckGeometry; normals and uvs are ignored, so not checked), more vertices
// than the repair's copies can be numbered for, and a mesh smaller than kMinSpan.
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

// Welds bit-identical positions (mesh::CoincidentVertices, as mesh::WeldByPosition) unless they
// sit on a sharp crease: coincident vertices whose own normals are more than
// kWeldCreaseDegrees apart stay apart and get `crease[i] = 1`. Unlike WeldByPosition it keeps
// the positions as they are (-0 stays -0) and builds the map, not a mesh: r.rep, r.crease and
// r.mesh.positions, welded indices in the first occurrences' order.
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

// The input's faces on the welded vertices, less the degenerate ones (mesh::IsDegenerateFace,
// or a repeated index after welding), which are counted.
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

// True when an edge is misoriented or non-manifold, or a vertex is singular (several fans).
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

// CGAL's orient_polygon_soup: a consistent orientation, singular vertices split into one copy
// per fan (appended to the points, with r.parent_of); non-manifold vertices flagged.
Status OrientWithCgal(Repaired& r, const std::string& what) {
  std::vector<glm::dvec3>& points = r.mesh.positions;
  std::vector<Face>& faces = r.mesh.faces;
  std::vector<CgalPoint> soup_points;
  soup_points.reserve(points.size());
  for (const glm::dvec3& p : points) soup_points.emplace_back(p.x, p.y, p.z);
  std::vector<std::vector<std::size_t>> soup(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) soup[f] = {faces[f][0], faces[f][1], faces[f][2]};
  RepairLog log;
  log.reversed.assign(faces.size(), 0);
  OrientVisitor visitor;
  visitor.log = &log;
  CGAL::Polygon_mesh_processing::orient_polygon_soup(soup_points, soup,
                                                     CGAL::parameters::visitor(visitor));
  if (soup.size() != faces.size())
    return Error{what + ": internal error: the orientation repair changed the face count"};
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) faces[f][k] = static_cast<std::uint32_t>(soup[f][k]);
  r.reversed = log.reversed;
  r.parent_of.resize(soup_points.size());
  std::iota(r.parent_of.begin(), r.parent_of.end(), 0u);
  points.resize(soup_points.size());
  for (const auto& [original, copy] : log.copies) {
    // A copy of a copy refers back to the welded vertex.
    r.parent_of[copy] = r.parent_of[original];
    points[copy] = points[r.parent_of[copy]];
  }
  for (std::uint32_t v : log.nonmanifold) r.flags[r.parent_of[v]] |= kFlagNonManifold;
  return OkStatus();
}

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

// Turns each connected component outward: a closed one so that its signed volume is positive,
// or negative inside an odd number of others (a cavity faces the hollow, as CGAL's
// orient_to_bound_a_volume would make it); an open one to agree with most of its input faces
// (by area).
void OrientComponentsOutward(Repaired& r) {
  std::vector<Face>& faces = r.mesh.faces;
  std::vector<std::uint8_t> open;
  const std::vector<std::uint32_t> root = FaceComponents(faces, r.vf, open);
  const std::vector<Component> components = ComponentStats(r, root, open);
  const std::vector<int> depth = NestingDepth(r, root, components);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Component& c = components[root[f]];
    const bool flip = c.open ? c.reversed > c.kept
                             : (depth[root[f]] % 2 == 0 ? c.volume6 < 0 : c.volume6 > 0);
    if (flip) {
      std::swap(faces[f][1], faces[f][2]);
      r.reversed[f] ^= 1;
    }
  }
}

// All the repairs, on a private copy. Error: no face left.
Expected<Repaired> Repair(const mesh::TriangleMesh& input, const std::string& what,
                          CurvatureReport& report) {
  Repaired r;
  Weld(input, r);
  report.welded_vertices = input.vertex_count() - r.welded;
  KeepUsableFaces(input, r, report);
  if (r.mesh.faces.empty())
    return Error{what + ": no usable face (all " + std::to_string(input.face_count()) +
                 " are degenerate)"};
  report.faces_used = r.mesh.faces.size();
  r.flags.assign(r.welded, 0);
  r.reversed.assign(r.mesh.faces.size(), 0);
  if (NeedsOrientationRepair(r.mesh.faces, r.welded)) {
    report.used_cgal_repair = true;
    if (Status st = OrientWithCgal(r, what); !st) return st.error();
  } else {
    r.parent_of.resize(r.welded);
    std::iota(r.parent_of.begin(), r.parent_of.end(), 0u);
  }
  r.vf = VertexFaces(r.mesh.positions.size(), r.mesh.faces);
  OrientComponentsOutward(r);
  for (std::size_t f = 0; f < r.mesh.faces.size(); ++f) {
    if (!r.reversed[f]) continue;
    ++report.reoriented_faces;
    for (std::uint32_t v : r.mesh.faces[f]) r.flags[r.parent_of[v]] |= kFlagReoriented;
  }
  return r;
}

// --- Step 2: neighbourhoods (normals, rings) -------------------------------------------------

// The fit's normals cancel below this fraction of their weight (mesh::kNormalCancellation is
// coarser).
constexpr double kNormalCancellation = 1e-12;

// Area-weighted unit normals of the repaired mesh, into r.mesh.normals. Returns per point
// whether it has none ((0, 0, 1) instead), flagged normal_fallback unless the point has no face
// (then it is isolated).
std::vector<std::uint8_t> VertexNormals(Repaired& r) {
  mesh::NormalReport nr =
      mesh::ComputeVertexNormals(r.mesh, mesh::NormalWeighting::area, kNormalCancellation);
  for (std::size_t v = 0; v < nr.fallback.size(); ++v)
    if (nr.fallback[v] && r.vf.size(v) > 0) r.flags[r.parent_of[v]] |= kFlagNormalFallback;
  return std::move(nr.fallback);
}

// The neighbours of each point (sorted, distinct); points on a border edge (used by one face)
// are flagged boundary.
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

// Per-thread buffers of the ring search.
struct Scratch {
  std::vector<std::uint32_t> stamp;  // == current: already taken
  std::uint32_t current = 0;
  std::vector<CgalPoint> pts;
  std::vector<std::uint32_t> frontier, next;
};

// The points of the rings around point w into s.pts, w first (the origin of CGAL's fitting
// frame): `settings.rings` rings, widened by up to kMaxExtraRings until there are `need`
// points, cut at kMaxNeighbourhood points. Returns kFlagWidened and kFlagTruncated as found.
std::uint32_t GatherRings(std::uint32_t w, const std::vector<glm::dvec3>& points, const Csr& nbrs,
                          const CurvatureSettings& settings, std::size_t need, Scratch& s) {
  if (s.stamp.size() != points.size()) s.stamp.assign(points.size(), 0);
  if (++s.current == 0) {
    std::fill(s.stamp.begin(), s.stamp.end(), 0);
    s.current = 1;
  }
  s.pts.clear();
  s.frontier.assign(1, w);
  s.stamp[w] = s.current;
  s.pts.emplace_back(points[w].x, points[w].y, points[w].z);
  int ring = 0;
  bool truncated = false;
  while (!s.frontier.empty() && (ring < settings.rings || s.pts.size() < need) &&
         ring < settings.rings + kMaxExtraRings && !truncated) {
    s.next.clear();
    for (std::uint32_t v : s.frontier) {
      for (const std::uint32_t* it = nbrs.begin(v); it != nbrs.end(v); ++it) {
        if (s.stamp[*it] == s.current) continue;
        if (s.pts.size() >= kMaxNeighbourhood) {
          truncated = true;  // a huge fan: keep the first points in ring order
          break;
        }
        s.stamp[*it] = s.current;
        s.next.push_back(*it);
        const glm::dvec3& p = points[*it];
        s.pts.emplace_back(p.x, p.y, p.z);
      }
      if (truncated) break;
    }
    s.frontier.swap(s.next);
    ++ring;
  }
  return (ring > settings.rings ? kFlagWidened : 0u) | (truncated ? kFlagTruncated : 0u);
}

// --- Step 3: fit (CGAL Monge jet fitting per vertex) -----------------------------------------

// What every vertex's fit reads.
struct FitInput {
  const Repaired& r;
  const Csr& nbrs;
  const std::vector<std::uint8_t>& fallback;  // per point: no usable normal
  const CurvatureSettings& settings;
};

// The fit at welded vertex w; the vertex normal and a tangent frame (curvature 0) when the
// vertex is isolated, its neighbourhood too small or the fit ill-conditioned.
VertexCurvature FitVertex(std::uint32_t w, const FitInput& in, Scratch& s, Fitter& fitter) {
  VertexCurvature out;
  std::uint32_t flags = in.r.flags[w];
  const glm::dvec3& nv = in.r.mesh.normals[w];
  out.normal = nv;
  TangentFrame(out.normal, out.d1, out.d2);
  if (in.r.vf.size(w) == 0) {
    out.flags = flags | kFlagIsolated;
    return out;
  }
  if (in.fallback[w]) flags |= kFlagNormalFallback;
  const std::size_t need = RequiredPoints(in.settings.degree);
  flags |= GatherRings(w, in.r.mesh.positions, in.nbrs, in.settings, need, s);
  if (s.pts.size() < need) {
    out.flags = flags | kFlagTooFewPoints;
    return out;
  }
  // Orient along the inward normal so that convex curvature is positive.
  Fitter::Monge_form mf = fitter.Fit(s.pts, in.settings.degree);
  const double condition = fitter.condition_number();
  mf.comply_wrt_given_normal(CgalVector(-nv.x, -nv.y, -nv.z));
  const double k1 = mf.coefficients()[0], k2 = mf.coefficients()[1];
  glm::dvec3 n = -ToGlm(mf.normal_direction());
  glm::dvec3 d1 = ToGlm(mf.maximal_principal_direction());
  const bool finite = std::isfinite(k1) && std::isfinite(k2) && Finite(n) && Finite(d1);
  if (!(condition <= kMaxCondition) || !finite || !(glm::length(n) > 0.5) ||
      !(glm::length(d1) > 0.5)) {
    out.flags = flags | kFlagFitFailed;
    return out;
  }
  n = glm::normalize(n);
  d1 = glm::normalize(d1 - glm::dot(d1, n) * n);
  if (glm::dot(n, nv) < kMismatchCosine && !in.fallback[w]) flags |= kFlagNormalMismatch;
  out.normal = n;
  out.d1 = d1;
  out.d2 = glm::cross(n, d1);
  out.k1 = k1;
  out.k2 = k2;
  out.H = 0.5 * (k1 + k2);
  out.flags = flags;
  return out;
}

// Fits every welded vertex in parallel (TBB, settings.threads), reporting progress.
std::vector<VertexCurvature> FitVertices(const FitInput& in) {
  const std::size_t count = in.r.welded;
  std::vector<VertexCurvature> result(count);
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const auto& progress = in.settings.progress;
  auto fit_range = [&](const tbb::blocked_range<std::size_t>& range) {
    Scratch& s = scratch.local();
    Fitter fitter;  // one per task: it keeps state between the steps of a fit
    for (std::size_t w = range.begin(); w != range.end(); ++w)
      result[w] = FitVertex(static_cast<std::uint32_t>(w), in, s, fitter);
    const std::size_t now = done.fetch_add(range.size()) + range.size();
    if (progress && progress_mutex.try_lock()) {
      progress(now, count);
      progress_mutex.unlock();
    }
  };
  const tbb::blocked_range<std::size_t> all(0, count, 256);
  if (in.settings.threads > 0) {
    tbb::task_arena arena(in.settings.threads);
    arena.execute([&] { tbb::parallel_for(all, fit_range); });
  } else {
    tbb::parallel_for(all, fit_range);
  }
  if (progress) progress(count, count);
  return result;
}

// --- Step 4: the result in the input's numbering, counts and warnings ------------------------

// Every input vertex gets its welded vertex's fit, flagged welded when it shares it, and crease
// instead of boundary when it was kept apart on a crease (a border by design).
std::vector<VertexCurvature> ToInputNumbering(const std::vector<VertexCurvature>& result,
                                              const Repaired& r) {
  std::vector<std::uint32_t> group(r.welded, 0);
  for (std::uint32_t w : r.rep) ++group[w];
  std::vector<VertexCurvature> vertices(r.rep.size());
  for (std::size_t i = 0; i < r.rep.size(); ++i) {
    VertexCurvature& v = vertices[i];
    v = result[r.rep[i]];
    if (group[r.rep[i]] > 1) v.flags |= kFlagWelded;
    if (r.crease[i]) v.flags = (v.flags | kFlagCrease) & ~kFlagBoundary;
  }
  return vertices;
}

void CountFlags(const std::vector<VertexCurvature>& vertices, CurvatureReport& report) {
  for (const VertexCurvature& v : vertices) {
    const std::uint32_t f = v.flags;
    report.nonmanifold_vertices += (f & kFlagNonManifold) != 0;
    report.boundary_vertices += (f & kFlagBoundary) != 0;
    report.crease_vertices += (f & kFlagCrease) != 0;
    report.truncated_vertices += (f & kFlagTruncated) != 0;
    report.isolated_vertices += (f & kFlagIsolated) != 0;
    report.widened_vertices += (f & kFlagWidened) != 0;
    report.too_few_points += (f & kFlagTooFewPoints) != 0;
    report.fit_failed += (f & kFlagFitFailed) != 0;
    report.normal_fallbacks += (f & kFlagNormalFallback) != 0;
    report.normal_mismatches += (f & kFlagNormalMismatch) != 0;
    report.flagged_vertices += (f & ~kInformationalMask) != 0;
  }
}

// One sentence per kind of repair or flag that occurred.
void AddWarnings(const CurvatureSettings& settings, CurvatureReport& report) {
  auto& warn = report.warnings;
  if (report.degenerate_faces)
    warn.push_back(Plural(report.degenerate_faces, "degenerate face", "degenerate faces") +
                   " ignored");
  if (report.welded_vertices)
    warn.push_back(Plural(report.welded_vertices, "vertex", "vertices") +
                   " share a position with another one and were welded for the fit");
  if (report.reoriented_faces)
    warn.push_back(Plural(report.reoriented_faces, "face", "faces") +
                   " had an inconsistent or inward orientation and were reversed for the fit");
  if (report.nonmanifold_vertices)
    warn.push_back(
        Plural(report.nonmanifold_vertices, "non-manifold vertex", "non-manifold vertices") +
        " (flag nonmanifold): fitted on one sheet only");
  if (report.isolated_vertices)
    warn.push_back(Plural(report.isolated_vertices, "isolated vertex", "isolated vertices") +
                   " (no face): no curvature (flag isolated)");
  if (report.too_few_points)
    warn.push_back(Plural(report.too_few_points, "vertex has", "vertices have") +
                   " too small a neighbourhood for a degree-" + std::to_string(settings.degree) +
                   " fit (" + std::to_string(RequiredPoints(settings.degree)) +
                   " points): no curvature (flag too_few_points)");
  if (report.fit_failed)
    warn.push_back(Plural(report.fit_failed, "vertex", "vertices") +
                   ": ill-conditioned fit (e.g. collinear neighbours): no curvature (flag "
                   "fit_failed)");
  if (report.truncated_vertices)
    warn.push_back(Plural(report.truncated_vertices, "vertex has", "vertices have") +
                   " a neighbourhood of more than " + std::to_string(kMaxNeighbourhood) +
                   " points (very high valence): cut to the first ones (flag truncated)");
  if (report.normal_fallbacks)
    warn.push_back(Plural(report.normal_fallbacks, "vertex has", "vertices have") +
                   " no usable normal: orientation arbitrary (flag normal_fallback)");
  if (report.boundary_vertices)
    warn.push_back(Plural(report.boundary_vertices, "vertex lies", "vertices lie") +
                   " on an open border: one-sided fit (flag boundary)");
}

}  // namespace

Status ValidateSettings(const CurvatureSettings& s) {
  if (s.rings < kMinRings || s.rings > kMaxRings)
    return Error{"rings: " + std::to_string(s.rings) + " is out of range [" +
                 std::to_string(kMinRings) + ", " + std::to_string(kMaxRings) + "]"};
  if (s.degree < kMinDegree || s.degree > kMaxDegree)
    return Error{"degree: " + std::to_string(s.degree) + " is out of range [" +
                 std::to_string(kMinDegree) + ", " + std::to_string(kMaxDegree) + "]"};
  if (s.threads < 0) return Error{"threads: must be >= 0"};
  return OkStatus();
}

const std::vector<std::pair<std::uint32_t, std::string>>& AllFlags() {
  static const std::vector<std::pair<std::uint32_t, std::string>> kFlags = {
      {kFlagIsolated, "isolated"},
      {kFlagNonManifold, "nonmanifold"},
      {kFlagBoundary, "boundary"},
      {kFlagWidened, "widened"},
      {kFlagTooFewPoints, "too_few_points"},
      {kFlagFitFailed, "fit_failed"},
      {kFlagNormalFallback, "normal_fallback"},
      {kFlagNormalMismatch, "normal_mismatch"},
      {kFlagReoriented, "reoriented"},
      {kFlagWelded, "welded"},
      {kFlagCrease, "crease"},
      {kFlagTruncated, "truncated"},
  };
  return kFlags;
}

std::vector<std::string> FlagNames(std::uint32_t flags) {
  std::vector<std::string> names;
  for (const auto& [bit, name] : AllFlags())
    if (flags & bit) names.push_back(name);
  return names;
}

Expected<CurvatureField> ComputeCurvature(const mesh::TriangleMesh& input,
                                          const CurvatureSettings& settings,
                                          const std::string& what) {
  if (Status st = CheckInput(input, settings, what); !st) return st.error();
  if (const int k = RescaleExponent(input); k != 0) {
    // Fitted at 2^k times the size: curvature is 2^k times the true one.
    Expected<CurvatureField> scaled = ComputeCurvature(Rescaled(input, k), settings, what);
    if (scaled)
      for (VertexCurvature& v : scaled->vertices) {
        v.k1 = std::ldexp(v.k1, k);
        v.k2 = std::ldexp(v.k2, k);
        v.H = std::ldexp(v.H, k);
      }
    return scaled;
  }
  CurvatureField field;
  field.rings = settings.rings;
  field.degree = settings.degree;
  CurvatureReport& report = field.report;
  report.vertices = input.vertex_count();
  report.faces = input.face_count();
  Expected<Repaired> repaired = Repair(input, what, report);
  if (!repaired) return repaired.error();
  Repaired& r = *repaired;
  const std::vector<std::uint8_t> fallback = VertexNormals(r);
  const Csr nbrs = Neighbours(r);
  field.vertices = ToInputNumbering(FitVertices({r, nbrs, fallback, settings}), r);
  CountFlags(field.vertices, report);
  AddWarnings(settings, report);
  return field;
}

CurvatureStats MeanCurvatureStats(const CurvatureField& field) {
  std::vector<double> h;
  h.reserve(field.vertices.size());
  for (const VertexCurvature& v : field.vertices)
    if (!(v.flags & kUnusableMask)) h.push_back(v.H);
  CurvatureStats s;
  s.count = h.size();
  if (h.empty()) return s;
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  s.min = *lo;
  s.max = *hi;
  const std::size_t mid = h.size() / 2;
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(mid), h.end());
  s.median = h[mid];
  if (h.size() % 2 == 0) {
    const double below = *std::max_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (s.median + below);
  }
  return s;
}

}  // namespace lensmap::fit
