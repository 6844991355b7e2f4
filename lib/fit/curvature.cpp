// lensmap — per-vertex curvature by jet fitting (CGAL), with mesh repairs (CGAL PMP).
// This file and the others in lib/fit/ are the only ones that include CGAL.
// ComputeCurvature runs four steps: Repair (welding, degenerate faces, orientation,
// cavities), the neighbourhoods (VertexNormals, Neighbours, GatherRings), FitVertices
// (FitVertex at each vertex) and the result (ToInputNumbering, CountFlags, AddWarnings).
// The steps that need no CGAL are in lib/fit/curvature_mesh.cpp (the repairs but CGAL's
// orientation repair, the normals and neighbours) and lib/fit/curvature_result.cpp (the
// result), declared in lib/fit/curvature_steps.h; this file holds the CGAL ones.
#include "fit/curvature.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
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

#include "fit/curvature_steps.h"
#include "fit/rescale.h"

namespace lensmap::fit {
namespace {

using detail::AddWarnings;
using detail::CheckInput;
using detail::CountFlags;
using detail::Csr;
using detail::Face;
using detail::KeepUsableFaces;
using detail::NeedsOrientationRepair;
using detail::Neighbours;
using detail::OrientComponentsOutward;
using detail::Repaired;
using detail::ToInputNumbering;
using detail::VertexFaces;
using detail::VertexNormals;
using detail::Weld;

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
// std::pow, which would dominate the cost of the fill. Fit() repeats the steps of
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
          m.set(row, std::size_t(k) * std::size_t(k + 1) / 2 + std::size_t(i),
                xp[k - i] * yp[i] * inv_fact[i] * inv_fact[k - i]);
    }
  }

  std::vector<std::array<double, 3>> local_;
};

// A fit with a larger condition number (of the preconditioned system) is not trusted.
constexpr double kMaxCondition = 1e10;
// Fitted and vertex normals further apart than this (cosine) flag the vertex.
constexpr double kMismatchCosine = 0.5;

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

}  // namespace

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

}  // namespace lensmap::fit
