// lensmap — reference surfaces for the curvature fit (fit/reference_surface.h).
#include "fit/reference_surface.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Eigenvalues>
#pragma GCC diagnostic pop

namespace lensmap::fit {
namespace {

// Completes s from A, b, c: its centre and radii (A positive definite, f(centre) < 0).
void Complete(ReferenceSurface& s) {
  s.center = -0.5 * (glm::inverse(s.A) * s.b);
  const double k = -(glm::dot(s.center, s.A * s.center) + glm::dot(s.b, s.center) + s.c);
  Eigen::Matrix3d a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a(i, j) = s.A[j][i];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a, Eigen::EigenvaluesOnly);
  // Radii ascending: eigenvalues descending.
  for (int i = 0; i < 3; ++i) s.radii[i] = std::sqrt(k / eig.eigenvalues()[2 - i]);
}

double Value(const ReferenceSurface& s, const glm::dvec3& p) {
  return glm::dot(p, s.A * p) + glm::dot(s.b, p) + s.c;
}
glm::dvec3 Gradient(const ReferenceSurface& s, const glm::dvec3& p) {
  return 2.0 * (s.A * p) + s.b;
}

// Parses "X,Y,..." into exactly n finite numbers.
bool ParseNumbers(const std::string& text, std::size_t n, std::vector<double>& out) {
  out.clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (...) {
      return false;
    }
    while (used < item.size() && item[used] == ' ') ++used;
    if (used != item.size() || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return out.size() == n && (text.empty() || text.back() != ',');
}

double Median(std::vector<double>& v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

ReferenceSurface ReferenceSphere(const glm::dvec3& center, double radius) {
  ReferenceSurface s;
  s.kind = "sphere";
  s.A = glm::dmat3(1.0);
  s.b = -2.0 * center;
  s.c = glm::dot(center, center) - radius * radius;
  s.center = center;
  s.radii = glm::dvec3(radius);
  return s;
}

ReferenceSurface ReferenceEllipsoid(const glm::dvec3& center, const glm::dvec3& radii) {
  ReferenceSurface s;
  s.kind = "ellipsoid";
  s.A = glm::dmat3(1.0);
  for (int i = 0; i < 3; ++i) s.A[i][i] = 1.0 / (radii[i] * radii[i]);
  s.b = -2.0 * (s.A * center);
  s.c = glm::dot(center, s.A * center) - 1.0;
  Complete(s);
  s.center = center;
  return s;
}

Expected<ReferenceSurface> ParseReferenceSurface(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : text.substr(colon + 1);
  std::vector<double> v;
  if (kind == "sphere") {
    if (!ParseNumbers(rest, 4, v))
      return Error{"reference " + text + ": expected sphere:CX,CY,CZ,R (four finite numbers)"};
    if (!(v[3] > 0)) return Error{"reference " + text + ": the radius must be > 0"};
    return ReferenceSphere({v[0], v[1], v[2]}, v[3]);
  }
  if (kind == "ellipsoid") {
    if (!ParseNumbers(rest, 6, v))
      return Error{"reference " + text +
                   ": expected ellipsoid:CX,CY,CZ,A,B,C (six finite numbers)"};
    if (!(v[3] > 0 && v[4] > 0 && v[5] > 0))
      return Error{"reference " + text + ": the radii A, B, C must be > 0"};
    return ReferenceEllipsoid({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
  }
  return Error{"reference " + text + ": expected sphere:CX,CY,CZ,R or ellipsoid:CX,CY,CZ,A,B,C"};
}

std::optional<ReferenceSurface> RecogniseEllipsoid(const mesh::TriangleMesh& mesh,
                                                   double tolerance) {
  std::vector<std::uint8_t> used(mesh.positions.size(), 0);
  for (const auto& f : mesh.faces)
    for (std::uint32_t v : f)
      if (v < used.size()) used[v] = 1;
  glm::dvec3 mean(0);
  std::size_t n = 0;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) {
      mean += mesh.positions[i];
      ++n;
    }
  if (n < 9) return std::nullopt;
  mean /= static_cast<double>(n);
  double scale = 0;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) scale = std::max(scale, glm::length(mesh.positions[i] - mean));
  if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
  // The algebraic fit in centred, scaled coordinates q = (p - mean) / scale.
  Eigen::Matrix<double, 10, 10> m = Eigen::Matrix<double, 10, 10>::Zero();
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    const glm::dvec3 q = (mesh.positions[i] - mean) / scale;
    Eigen::Matrix<double, 10, 1> row;
    row << q.x * q.x, q.y * q.y, q.z * q.z, q.x * q.y, q.x * q.z, q.y * q.z, q.x, q.y, q.z, 1;
    m.selfadjointView<Eigen::Lower>().rankUpdate(row);
  }
  m = m.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 10, 10>> eig(m);
  if (eig.info() != Eigen::Success) return std::nullopt;
  // One null vector: the second eigenvalue well clear of zero.
  const double top = eig.eigenvalues()[9];
  if (!(eig.eigenvalues()[1] > 1e-9 * top)) return std::nullopt;
  Eigen::Matrix<double, 10, 1> u = eig.eigenvectors().col(0);
  glm::dmat3 an(u[0], u[3] / 2, u[4] / 2, u[3] / 2, u[1], u[5] / 2, u[4] / 2, u[5] / 2, u[2]);
  glm::dvec3 bn(u[6], u[7], u[8]);
  double cn = u[9];
  if (u[0] + u[1] + u[2] < 0) {
    an = -an;
    bn = -bn;
    cn = -cn;
  }
  Eigen::Matrix3d a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a(i, j) = an[j][i];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ea(a, Eigen::EigenvaluesOnly);
  if (!(ea.eigenvalues()[0] > 1e-9 * std::abs(ea.eigenvalues()[2]))) return std::nullopt;
  // Back to world coordinates: f(p) = fn((p - mean) / scale).
  ReferenceSurface s;
  s.A = an / (scale * scale);
  s.b = bn / scale - 2.0 * (an * mean) / (scale * scale);
  s.c = glm::dot(mean, an * mean) / (scale * scale) - glm::dot(bn, mean) / scale + cn;
  const glm::dvec3 centre = -0.5 * (glm::inverse(s.A) * s.b);
  if (!(Value(s, centre) < 0)) return std::nullopt;
  Complete(s);
  const double limit = tolerance * s.radii[2];
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    const glm::dvec3& p = mesh.positions[i];
    const double g = glm::length(Gradient(s, p));
    if (!(g > 0) || !(std::abs(Value(s, p)) / g <= limit)) return std::nullopt;
  }
  if (s.radii[2] - s.radii[0] <= tolerance * s.radii[2]) {
    // A sphere: its centre and the vertices' mean distance from it.
    double r = 0;
    for (std::size_t i = 0; i < used.size(); ++i)
      if (used[i]) r += glm::length(mesh.positions[i] - s.center);
    return ReferenceSphere(s.center, r / static_cast<double>(n));
  }
  return s;
}

VertexCurvature CurvatureAt(const ReferenceSurface& s, const glm::dvec3& p) {
  glm::dvec3 x = p;
  for (int step = 0; step < 3; ++step) {
    const glm::dvec3 g = Gradient(s, x);
    const double gg = glm::dot(g, g);
    if (!(gg > 0)) break;
    x -= (Value(s, x) / gg) * g;
  }
  VertexCurvature out;
  const glm::dvec3 g = Gradient(s, x);
  const double len = glm::length(g);
  if (!(len > 0)) return out;
  const glm::dvec3 n = g / len;
  const glm::dvec3 a = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 t1 = glm::normalize(glm::cross(a, n)), t2 = glm::cross(n, t1);
  // The shape operator on the tangent plane: t_i . (Hess f) t_j / |grad f|, Hess f = 2A.
  const double m11 = 2 * glm::dot(t1, s.A * t1) / len, m12 = 2 * glm::dot(t1, s.A * t2) / len,
               m22 = 2 * glm::dot(t2, s.A * t2) / len;
  const double mean = 0.5 * (m11 + m22), half = std::hypot(0.5 * (m11 - m22), m12);
  out.normal = n;
  out.k1 = mean + half;
  out.k2 = mean - half;
  out.H = mean;
  // The eigenvector of k1: (m12, k1 - m11), or (k1 - m22, m12), whichever is longer.
  glm::dvec2 e1(m12, out.k1 - m11), e2(out.k1 - m22, m12);
  glm::dvec2 e = glm::dot(e1, e1) >= glm::dot(e2, e2) ? e1 : e2;
  if (!(glm::dot(e, e) > 0)) e = {1, 0};
  out.d1 = glm::normalize(e.x * t1 + e.y * t2);
  out.d2 = glm::cross(n, out.d1);
  return out;
}

CurvatureError MeasureCurvatureError(const mesh::TriangleMesh& mesh, const CurvatureField& field,
                                     const ReferenceSurface& reference) {
  std::vector<double> eh, ek;
  const std::size_t n = std::min(mesh.positions.size(), field.vertices.size());
  for (std::size_t i = 0; i < n; ++i) {
    const VertexCurvature& v = field.vertices[i];
    if (v.flags & kUnusableMask) continue;
    const VertexCurvature r = CurvatureAt(reference, mesh.positions[i]);
    const double kmax = std::max(std::abs(r.k1), std::abs(r.k2));
    if (!(kmax > 0)) continue;
    eh.push_back(std::abs(v.H - r.H) / std::max(std::abs(r.H), 1e-300));
    ek.push_back(std::abs(v.k1 - r.k1) / kmax);
    ek.push_back(std::abs(v.k2 - r.k2) / kmax);
  }
  CurvatureError e;
  e.vertices = eh.size();
  if (eh.empty()) return e;
  e.max_H = *std::max_element(eh.begin(), eh.end());
  e.max_k = *std::max_element(ek.begin(), ek.end());
  e.median_H = Median(eh);
  e.median_k = Median(ek);
  return e;
}

}  // namespace lensmap::fit
