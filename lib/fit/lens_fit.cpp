// lensmap — the lens of a whole object from its fitted curvature.
#include "fit/lens_fit.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#include <Eigen/Eigenvalues>
#pragma GCC diagnostic pop

#include "fit/rescale.h"
#include "mesh/measure.h"

namespace lensmap::fit {
namespace {

using glm::dvec3;

bool Finite(const dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string Vec(const dvec3& v) {
  std::ostringstream s;
  s.precision(6);
  s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return s.str();
}

// Makes the largest-magnitude component positive.
dvec3 Canonical(dvec3 v) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(v[i]) > std::abs(v[k])) k = i;
  return v[k] < 0 ? -v : v;
}

// One crossing of the axis line with a triangle.
struct Hit {
  double t = 0;  // along the axis from `through`
  std::uint32_t face = 0;
  double b[3] = {0, 0, 0};  // barycentric weights of the face's corners
  double side = 0;          // axis . outward normal: < 0 entering, > 0 leaving
  double inner = 0;         // smallest barycentric weight (how far inside the triangle)
};

}  // namespace

PrincipalFrame SurfacePrincipalFrame(const mesh::TriangleMesh& m) {
  if (const int k = RescaleExponent(m); k != 0) {
    // The moments square areas: computed at 2^k times the size (the area and variances may
    // still overflow or underflow when scaled back).
    PrincipalFrame pf = SurfacePrincipalFrame(Rescaled(m, k));
    pf.centroid = dvec3(std::ldexp(pf.centroid.x, -k), std::ldexp(pf.centroid.y, -k),
                        std::ldexp(pf.centroid.z, -k));
    for (double& v : pf.variances) v = std::ldexp(v, -2 * k);
    pf.area = std::ldexp(pf.area, -2 * k);
    return pf;
  }
  PrincipalFrame pf;
  // First and second moments of each triangle (exact for a uniform density):
  // integral of p = A (a + b + c) / 3, of p p^T = A/12 (sum_i v_i v_i^T + s s^T), s = a + b + c.
  double area = 0;
  dvec3 first(0);
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  const mesh::Bounds bounds = FaceBounds(m);
  const dvec3 o = bounds.empty() ? dvec3(0) : bounds.centre();  // for accuracy far away
  for (const auto& f : m.faces) {
    const dvec3 a = m.positions[f[0]] - o, b = m.positions[f[1]] - o, c = m.positions[f[2]] - o;
    const double A = 0.5 * glm::length(glm::cross(b - a, c - a));
    if (!(A > 0)) continue;
    const dvec3 s = a + b + c;
    area += A;
    first += A * s / 3.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        second(i, j) += A / 12.0 * (a[i] * a[j] + b[i] * b[j] + c[i] * c[j] + s[i] * s[j]);
  }
  pf.area = area;
  if (!(area > 0)) {
    pf.centroid = o;
    return pf;
  }
  const dvec3 mean = first / area;
  pf.centroid = o + mean;
  Eigen::Matrix3d cov = second / area;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cov(i, j) -= mean[i] * mean[j];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  for (int k = 0; k < 3; ++k) {  // Eigen sorts the eigenvalues in increasing order
    const auto v = eig.eigenvectors().col(k);
    pf.axes[k] = Canonical(glm::normalize(dvec3(v(0), v(1), v(2))));
    pf.variances[k] = std::max(0.0, eig.eigenvalues()(k));
  }
  return pf;
}

namespace {

// The unit optical axis into lens.axis: the given one, or the thinnest principal axis of the
// surface (`pf`, lens.automatic_axis set; a warning when it is not distinct).
Status ChooseAxis(const LensFitSettings& settings, const PrincipalFrame& pf,
                  const std::string& what, FittedLens& lens) {
  if (settings.axis) {
    dvec3 a = *settings.axis;
    double l = glm::length(a);
    if (Finite(a) && (!(l > 0) || !std::isfinite(l))) {
      // Its square overflows or underflows: scale it first.
      a /= std::max({std::abs(a.x), std::abs(a.y), std::abs(a.z)});
      l = glm::length(a);
    }
    if (!Finite(a) || !(l > 0) || !std::isfinite(l))
      return Error{what + ": the axis must be a finite non-zero vector"};
    lens.axis = a / l;
  } else {
    lens.automatic_axis = true;
    lens.axis = pf.axes[0];
    if (!Finite(lens.axis) || !Finite(pf.centroid) || !(pf.area > 0))
      return Error{what + ": the mesh is degenerate: " +
                   (pf.area > 0 ? std::string("its principal axes cannot be computed")
                                : std::string("its faces have no area")) +
                   "; give --axis"};
    if (pf.variances[1] - pf.variances[0] <= 0.01 * pf.variances[1])
      lens.warnings.push_back(
          "the object has no distinct thinnest axis (principal variances within 1%): the "
          "automatic axis " +
          Vec(lens.axis) + " is one of several; give --axis");
  }
  return OkStatus();
}

// Every crossing of the line og + t a with a triangle of g (edges and corners included), in
// order along the line.
std::vector<Hit> AxisHits(const mesh::TriangleMesh& g, const CurvatureField& field, const dvec3& og,
                          const dvec3& a) {
  constexpr double kEdge = 1e-9;
  std::vector<Hit> hits;
  for (std::size_t f = 0; f < g.face_count(); ++f) {
    const auto& tri = g.faces[f];
    const dvec3 p0 = g.positions[tri[0]], p1 = g.positions[tri[1]], p2 = g.positions[tri[2]];
    // Moller-Trumbore for a line (t of any sign).
    const dvec3 e1 = p1 - p0, e2 = p2 - p0, q = glm::cross(a, e2);
    const double det = glm::dot(e1, q);
    const double area2 = glm::length(glm::cross(e1, e2));
    if (!(std::abs(det) > 1e-14 * area2)) continue;  // parallel to the triangle
    const dvec3 s = og - p0;
    const double u = glm::dot(s, q) / det;
    const dvec3 r = glm::cross(s, e1);
    const double v = glm::dot(a, r) / det;
    if (u < -kEdge || v < -kEdge || u + v > 1 + kEdge) continue;
    Hit h;
    h.t = glm::dot(e2, r) / det;
    h.face = static_cast<std::uint32_t>(f);
    h.b[0] = 1 - u - v;
    h.b[1] = u;
    h.b[2] = v;
    h.inner = std::min({h.b[0], h.b[1], h.b[2]});
    // Outward normal: the fitted normals (consistently outward after the repairs), not the
    // file's winding, which may be inconsistent.
    dvec3 n(0);
    for (int j = 0; j < 3; ++j) n += std::max(h.b[j], 0.0) * field.vertices[tri[j]].normal;
    h.side = glm::dot(a, n);
    hits.push_back(h);
  }
  std::sort(hits.begin(), hits.end(),
            [](const Hit& x, const Hit& y) { return x.t != y.t ? x.t < y.t : x.face < y.face; });
  return hits;
}

// The hits of one crossing merged (a shared edge or corner is hit by several triangles), within
// 1e-9 of `scale` along the line; crossings that touch the surface and turn back counted in
// `grazing` and left out.
std::vector<Hit> MergeCrossings(const std::vector<Hit>& hits, double scale, std::size_t& grazing) {
  std::vector<Hit> crossings;
  grazing = 0;
  for (std::size_t k = 0; k < hits.size();) {
    std::size_t e = k + 1;
    while (e < hits.size() && hits[e].t - hits[k].t <= 1e-9 * scale) ++e;
    int enter = 0, leave = 0;
    std::size_t best_in = k, best_out = k;
    for (std::size_t j = k; j < e; ++j) {
      if (hits[j].side < 0) {
        if (!enter++ || hits[j].inner > hits[best_in].inner) best_in = j;
      } else {
        if (!leave++ || hits[j].inner > hits[best_out].inner) best_out = j;
      }
    }
    if (enter && leave) {
      ++grazing;  // touches the surface and turns back (a silhouette): no crossing
    } else {
      crossings.push_back(hits[enter ? best_in : best_out]);
    }
    k = e;
  }
  return crossings;
}

// Curvature at a crossing: barycentric mean of H over the usable corners (`usable` false when
// none is); `flags` the corners' flags.
double CurvatureAt(const Hit& h, const mesh::TriangleMesh& m, const CurvatureField& field,
                   std::uint32_t& flags, bool& usable) {
  double sum = 0, w = 0;
  flags = 0;
  for (int k = 0; k < 3; ++k) {
    const VertexCurvature& v = field.vertices[m.faces[h.face][k]];
    flags |= v.flags;
    if (v.flags & kUnusableMask) continue;
    const double b = std::max(h.b[k], 0.0) + 1e-12;
    sum += b * v.H;
    w += b;
  }
  usable = w > 0;
  return usable ? sum / w : 0.0;
}

// Pairs each entry with the next exit into lens.elements: the line is origin + t a, t in units
// of 2^-shift. Returns the crossings left without a partner.
std::size_t PairCrossings(const std::vector<Hit>& crossings, const mesh::TriangleMesh& m,
                          const CurvatureField& field, const dvec3& origin, const dvec3& a,
                          int shift, FittedLens& lens) {
  auto length_of = [&](double t) { return std::ldexp(t, -shift); };  // t in g's units
  std::size_t unpaired = 0;
  double previous_exit = 0;
  for (std::size_t k = 0; k < crossings.size(); ++k) {
    if (crossings[k].side >= 0) {
      ++unpaired;  // an exit without an entry
      continue;
    }
    if (k + 1 >= crossings.size() || crossings[k + 1].side < 0) {
      ++unpaired;  // an entry followed by another entry, or by nothing
      continue;
    }
    const Hit& in = crossings[k];
    const Hit& out = crossings[k + 1];
    LensElement el;
    el.vertex1 = origin + length_of(in.t) * a;
    el.vertex2 = origin + length_of(out.t) * a;
    el.d = length_of(out.t - in.t);
    el.face1 = in.face;
    el.face2 = out.face;
    bool ok1 = false, ok2 = false;
    const double h1 = CurvatureAt(in, m, field, el.flags1, ok1);
    const double h2 = CurvatureAt(out, m, field, el.flags2, ok2);
    el.rho1 = h1;   // convex at the entry (H > 0): centre on the +axis side
    el.rho2 = -h2;  // convex at the exit: centre on the -axis side
    if (!ok1 || !ok2)
      lens.warnings.push_back("element " + std::to_string(lens.elements.size() + 1) +
                              ": no usable curvature at the " + (!ok1 ? "entry" : "exit") +
                              " point (flagged vertices): taken as flat");
    el.gap = lens.elements.empty() ? 0.0 : length_of(in.t - previous_exit);
    previous_exit = out.t;
    lens.elements.push_back(el);
    ++k;
  }
  return unpaired;
}

}  // namespace

Expected<FittedLens> FitLens(const mesh::TriangleMesh& m, const CurvatureField& field,
                             const LensFitSettings& settings, const std::string& what) {
  if (m.faces.empty()) return Error{what + ": the mesh has no faces"};
  if (field.vertices.size() != m.vertex_count())
    return Error{what + ": the curvature has " + std::to_string(field.vertices.size()) +
                 " vertices, the mesh " + std::to_string(m.vertex_count())};
  if (!(settings.nu > 0) || !std::isfinite(settings.nu))
    return Error{what + ": the index of refraction must be a finite number > 0"};

  FittedLens lens;
  lens.nu = settings.nu;
  // A mesh too large or too small for the arithmetic (which squares areas) is measured at 2^shift
  // times its size (g), and crossed from the point of the line nearest its centre.
  const int shift = RescaleExponent(m);
  const mesh::TriangleMesh scaled = shift ? Rescaled(m, shift) : mesh::TriangleMesh{};
  const mesh::TriangleMesh& g = shift ? scaled : m;
  const PrincipalFrame pf = SurfacePrincipalFrame(g);  // in g's units
  if (Status st = ChooseAxis(settings, pf, what, lens); !st) return st.error();
  const dvec3 centroid(std::ldexp(pf.centroid.x, -shift), std::ldexp(pf.centroid.y, -shift),
                       std::ldexp(pf.centroid.z, -shift));
  lens.through = settings.through ? *settings.through : centroid;
  if (!Finite(lens.through))
    return Error{what + (settings.through ? ": the axis point must be finite"
                                          : ": the mesh is degenerate: its centroid is not "
                                            "finite; give --through")};
  const dvec3 a = lens.axis, o = lens.through;

  dvec3 origin = o, og = o;
  if (shift) {
    const mesh::Bounds b = FaceBounds(m);
    const dvec3 c = 0.5 * b.lo + 0.5 * b.hi;  // no overflow
    origin = o + glm::dot(c - o, a) * a;
    og = dvec3(std::ldexp(origin.x, shift), std::ldexp(origin.y, shift),
               std::ldexp(origin.z, shift));
  }

  const mesh::Bounds bounds = FaceBounds(g);
  const double scale = std::max(glm::length(bounds.size()), 1e-300);
  const std::vector<Hit> hits = AxisHits(g, field, og, a);
  std::size_t grazing = 0;
  const std::vector<Hit> crossings = MergeCrossings(hits, scale, grazing);
  lens.crossings = crossings.size();
  if (crossings.empty())
    return Error{what + ": the optical axis through " + Vec(o) + " along " + Vec(a) +
                 " misses the object"};
  if (grazing)
    lens.warnings.push_back("the axis grazes the surface at " + std::to_string(grazing) +
                            " point(s); ignored");

  const std::size_t unpaired = PairCrossings(crossings, m, field, origin, a, shift, lens);
  if (lens.elements.empty())
    return Error{what + ": the optical axis along " + Vec(a) + " crosses the surface " +
                 std::to_string(crossings.size()) +
                 " time(s) but never enters and then leaves it (open or inside-out surface?)"};
  if (unpaired)
    lens.warnings.push_back(std::to_string(unpaired) +
                            " crossing(s) of the axis have no partner (an open surface or "
                            "flipped faces along the axis); ignored");
  if (lens.elements.size() > 1)
    lens.warnings.push_back("the axis crosses the surface " + std::to_string(crossings.size()) +
                            " times: a system of " + std::to_string(lens.elements.size()) +
                            " lenses; \"lens\" is the first, all are in \"lens.elements\"");
  return lens;
}

}  // namespace lensmap::fit
