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
#include <numbers>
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
#include <Eigen/Cholesky>
#include <Eigen/QR>
#pragma GCC diagnostic pop

#include "fit/curvature_steps.h"
#include "fit/rescale.h"
#include "fit/sphere_fit.h"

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
using detail::TangentFrame;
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
  std::vector<glm::dvec3> pos;        // the same points
  std::vector<std::uint32_t> ids;     // the same points' indices
  std::vector<std::size_t> ring_end;  // pts[0, ring_end[k]) holds rings 0..k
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
  s.pos.assign(1, points[w]);
  s.ids.assign(1, w);
  s.ring_end.assign(1, 1);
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
        s.pos.push_back(p);
        s.ids.push_back(*it);
      }
      if (truncated) break;
    }
    s.frontier.swap(s.next);
    s.ring_end.push_back(s.pts.size());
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
  const detail::FileNormals* file_normals;  // null: positions only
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

// The end of the sphere fit's points in s.pts: whole rings, at least kSphereMinPoints points
// (when there are), then ring after ring while every normal of the ring stays within
// kSphereSpanDegrees of the vertex's `nv`.
std::size_t SpherePoints(const Scratch& s, const std::vector<glm::dvec3>& normals,
                         const glm::dvec3& nv) {
  static const double min_cos = std::cos(kSphereSpanDegrees * std::numbers::pi / 180.0);
  std::size_t end = s.ring_end.front();
  for (std::size_t k = 1; k < s.ring_end.size(); ++k) {
    const std::size_t next = s.ring_end[k];
    if (end >= kSphereMinPoints) {
      bool within = true;
      for (std::size_t i = end; i < next && within; ++i)
        within = glm::dot(normals[s.ids[i]], nv) >= min_cos;
      if (!within) break;
    }
    end = next;
  }
  return end;
}

// The Hessian (h11, h12, h22) at the vertex of the points' offsets from the fitted sphere,
// in the jet's tangent frame (v.d1, v.d2): the least-squares quadratic of the first n points of
// s.pos. False when the points do not determine it.
bool ResidualHessian(const Scratch& s, std::size_t n, const detail::SphereFit& sphere,
                     const VertexCurvature& v, double (&h)[3]) {
  if (n < 6) return false;
  const glm::dvec3 p0 = s.pos[0];
  double spread = 0;
  for (std::size_t i = 1; i < n; ++i) spread += glm::dot(s.pos[i] - p0, s.pos[i] - p0);
  const double scale = std::sqrt(spread / static_cast<double>(n - 1));
  if (!(scale > 0)) return false;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  Matrix6 m = Matrix6::Zero();
  Vector6 rhs = Vector6::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 d = (s.pos[i] - p0) / scale;
    const double x = glm::dot(d, v.d1), y = glm::dot(d, v.d2);
    const Vector6 q(1.0, x, y, 0.5 * x * x, x * y, 0.5 * y * y);
    m.selfadjointView<Eigen::Lower>().rankUpdate(q);
    rhs += q * sphere.Offset(s.pos[i]);
  }
  const Eigen::LDLT<Matrix6> ldlt(m.selfadjointView<Eigen::Lower>());
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd d = ldlt.vectorD().cwiseAbs();
  if (!(d.minCoeff() > 1e-10 * d.maxCoeff())) return false;
  const Vector6 a = ldlt.solve(rhs);
  const double s2 = scale * scale;
  h[0] = a(3) / s2;
  h[1] = a(4) / s2;
  h[2] = a(5) / s2;
  return std::isfinite(h[0]) && std::isfinite(h[1]) && std::isfinite(h[2]);
}

// The positions estimator at welded vertex w: the jet's normal, directions and k1 - k2 around
// the mean curvature of the algebraic sphere fit (exact on spheres, where the jet is biased by
// its neighbourhood's span); the jet alone where the sphere fit fails, or for the jet estimator.
VertexCurvature PositionsVertex(std::uint32_t w, const FitInput& in, Scratch& s, Fitter& fitter) {
  VertexCurvature out = FitVertex(w, in, s, fitter);
  if (in.settings.estimator == CurvatureEstimator::jet || (out.flags & kUnusableMask)) return out;
  const std::size_t n = SpherePoints(s, in.r.mesh.normals, in.r.mesh.normals[w]);
  const detail::SphereFit sphere =
      detail::FitAlgebraicSphere(s.pos.data(), n, s.pos[0], out.normal);
  if (!sphere.ok) return out;
  double residual[3];
  if (!ResidualHessian(s, n, sphere, out, residual)) {
    const double half = 0.5 * (out.k1 - out.k2);
    out.k1 = sphere.curvature + half;
    out.k2 = sphere.curvature - half;
    out.H = 0.5 * (out.k1 + out.k2);
    return out;
  }
  // The shape operator: the sphere's, less the Hessian of the offset (outward) from it.
  const double t11 = sphere.curvature - residual[0], t12 = -residual[1],
               t22 = sphere.curvature - residual[2];
  const double mean = 0.5 * (t11 + t22), half = 0.5 * (t11 - t22);
  const double radius = std::hypot(half, t12), theta = 0.5 * std::atan2(t12, half);
  const glm::dvec3 d1 = glm::normalize(std::cos(theta) * out.d1 + std::sin(theta) * out.d2);
  if (!Finite(d1) || !std::isfinite(mean + radius)) return out;
  out.d1 = d1;
  out.d2 = glm::cross(out.normal, d1);
  out.k1 = mean + radius;
  out.k2 = mean - radius;
  out.H = 0.5 * (out.k1 + out.k2);
  return out;
}

// The fit at welded vertex w by the estimator that applies there.
VertexCurvature EstimateVertex(std::uint32_t w, const FitInput& in, Scratch& s, Fitter& fitter) {
  const detail::FileNormals* fn = in.file_normals;
  if (fn && fn->usable[w]) {
    VertexCurvature v;
    v.flags = in.r.flags[w];
    if (detail::CurvatureFromNormals(w, in.r, *fn, v)) return v;
  }
  VertexCurvature v = PositionsVertex(w, in, s, fitter);
  if (fn && fn->kind[w] != detail::NormalKind::ok && fn->kind[w] != detail::NormalKind::none)
    v.flags |= kFlagBadNormal;
  return v;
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
      result[w] = EstimateVertex(static_cast<std::uint32_t>(w), in, s, fitter);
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
  const bool wants_normals = settings.estimator == CurvatureEstimator::automatic ||
                             settings.estimator == CurvatureEstimator::normals;
  if (settings.estimator == CurvatureEstimator::normals && !input.has_file_normals())
    return Error{what +
                 ": the estimator 'normals' needs the file's normals (OBJ vn, PLY nx ny nz, glTF "
                 "NORMAL); the mesh has none"};
  CurvatureField field;
  field.rings = settings.rings;
  field.degree = settings.degree;
  field.estimator = settings.estimator;
  CurvatureReport& report = field.report;
  report.vertices = input.vertex_count();
  report.faces = input.face_count();
  Expected<Repaired> repaired = Repair(input, what, report);
  if (!repaired) return repaired.error();
  Repaired& r = *repaired;
  const std::vector<std::uint8_t> fallback = VertexNormals(r);
  const Csr nbrs = Neighbours(r);
  detail::FileNormals file_normals;
  if (wants_normals && input.has_file_normals())
    file_normals = detail::CheckFileNormals(input, r, fallback);
  const detail::FileNormals* fn = file_normals.kind.empty() ? nullptr : &file_normals;
  field.vertices = ToInputNumbering(FitVertices({r, nbrs, fallback, settings, fn}), r);
  CountFlags(field.vertices, report);
  detail::CountEstimators(field.vertices, r, file_normals, report);
  AddWarnings(settings, report);
  return field;
}

}  // namespace lensmap::fit
