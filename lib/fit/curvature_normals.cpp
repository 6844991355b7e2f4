// lensmap — curvature from the file's normals: their checks against the positions and the
// shape operator from normal differences per triangle (Rusinkiewicz 2004, "Estimating
// curvatures and their derivatives on triangle meshes", as trimesh2's TriMesh_curvature.cc).
#include <glm/geometric.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "fit/curvature_steps.h"

namespace lensmap::fit::detail {
namespace {

bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

double CosDegrees(double degrees) {
  return std::cos(degrees * std::numbers::pi / 180.0);
}

// The Voronoi area of the corner `c` of the triangle with edges e[0] = p2 - p1, e[1] = p0 - p2,
// e[2] = p1 - p0 (Meyer et al. 2003, with the obtuse-triangle rule; trimesh2's cornerareas).
double CornerArea(const glm::dvec3 (&e)[3], int c) {
  const double area = 0.5 * glm::length(glm::cross(e[0], e[1]));
  const double l2[3] = {glm::dot(e[0], e[0]), glm::dot(e[1], e[1]), glm::dot(e[2], e[2])};
  const double ew[3] = {l2[0] * (l2[1] + l2[2] - l2[0]), l2[1] * (l2[2] + l2[0] - l2[1]),
                        l2[2] * (l2[0] + l2[1] - l2[2])};
  for (int o = 0; o < 3; ++o) {
    if (ew[o] > 0) continue;
    // Obtuse at corner o: the other two get a quarter of the triangle cut at their edge's
    // midpoint, corner o the rest.
    const int a = (o + 1) % 3, b = (o + 2) % 3;
    const double ca = -0.25 * l2[b] * area / glm::dot(e[o], e[b]);
    const double cb = -0.25 * l2[a] * area / glm::dot(e[o], e[a]);
    return c == a ? ca : c == b ? cb : area - ca - cb;
  }
  const double scale = 0.5 * area / (ew[0] + ew[1] + ew[2]);
  return scale * (ew[(c + 1) % 3] + ew[(c + 2) % 3]);
}

// The second fundamental form (ku, kuv, kv) of a face in its frame (t, b): the least-squares
// solution of II e_i = dn_i over its three edges (Rusinkiewicz 2004, eq. 4-5). False when the
// normal equations are singular.
bool FaceTensor(const glm::dvec3 (&e)[3], const glm::dvec3 (&n)[3], const glm::dvec3& t,
                const glm::dvec3& b, double (&k)[3]) {
  double w00 = 0, w01 = 0, w22 = 0, m[3] = {0, 0, 0};
  for (int j = 0; j < 3; ++j) {
    const double u = glm::dot(e[j], t), v = glm::dot(e[j], b);
    w00 += u * u;
    w01 += u * v;
    w22 += v * v;
    // Edge j runs from corner j + 1 to corner j + 2 (e[0] = p2 - p1).
    const glm::dvec3 dn = n[(j + 2) % 3] - n[(j + 1) % 3];
    const double dnu = glm::dot(dn, t), dnv = glm::dot(dn, b);
    m[0] += dnu * u;
    m[1] += dnu * v + dnv * u;
    m[2] += dnv * v;
  }
  // [w00 w01 0; w01 w00+w22 w01; 0 w01 w22] (ku kuv kv)' = m, by Cramer's rule.
  const double a = w00, c = w01, d = w22, w11 = w00 + w22;
  const double det = a * (w11 * d - c * c) - c * (c * d);
  if (!(std::abs(det) > 1e-300) || !std::isfinite(det)) return false;
  k[0] = (m[0] * (w11 * d - c * c) - c * (m[1] * d - c * m[2])) / det;
  k[1] = (a * (m[1] * d - c * m[2]) - m[0] * (c * d)) / det;
  k[2] = (a * (w11 * m[2] - c * m[1]) - c * (c * m[2]) + m[0] * (c * c)) / det;
  return std::isfinite(k[0]) && std::isfinite(k[1]) && std::isfinite(k[2]);
}

// Rotates the frame (u, v) about u x v onto the plane of normal `to` (trimesh2's
// rot_coord_sys).
void RotateFrame(glm::dvec3& u, glm::dvec3& v, const glm::dvec3& to) {
  const glm::dvec3 from = glm::cross(u, v);
  const double d = glm::dot(from, to);
  if (d <= -1) {
    u = -u;
    v = -v;
    return;
  }
  const glm::dvec3 perp = to - d * from;
  const glm::dvec3 dperp = (from + to) / (1 + d);
  u -= dperp * glm::dot(u, perp);
  v -= dperp * glm::dot(v, perp);
}

// The principal curvatures and directions of the shape operator [ku kuv; kuv kv] in the frame
// (pu, pv) of the unit normal nv, into `out` (flagged from_normals). False when not finite.
bool FromTensor(const glm::dvec3& nv, const glm::dvec3& pu, const glm::dvec3& pv, double ku,
                double kuv, double kv, VertexCurvature& out) {
  // k1 along the angle theta from pu.
  const double mean = 0.5 * (ku + kv), half = 0.5 * (ku - kv);
  const double radius = std::hypot(half, kuv);
  const double theta = 0.5 * std::atan2(kuv, half);
  VertexCurvature v;
  v.normal = nv;
  v.d1 = glm::normalize(std::cos(theta) * pu + std::sin(theta) * pv);
  v.d2 = glm::cross(nv, v.d1);
  v.k1 = mean + radius;
  v.k2 = mean - radius;
  v.H = 0.5 * (v.k1 + v.k2);
  if (!std::isfinite(v.k1) || !std::isfinite(v.k2) || !Finite(v.d1)) return false;
  v.flags = out.flags | kFlagFromNormals;
  out = v;
  return true;
}

}  // namespace

void TangentFrame(const glm::dvec3& n, glm::dvec3& t1, glm::dvec3& t2) {
  const glm::dvec3 a = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  t1 = glm::normalize(glm::cross(a, n));
  t2 = glm::cross(n, t1);
}

FileNormals CheckFileNormals(const mesh::TriangleMesh& input, const Repaired& r,
                             const std::vector<std::uint8_t>& fallback) {
  const std::size_t n = r.welded;
  FileNormals fn;
  fn.unit.assign(n, glm::dvec3(0));
  fn.kind.assign(n, NormalKind::none);
  fn.usable.assign(n, 0);
  std::vector<std::uint8_t> seen(n, 0), nonfinite(n, 0), split(n, 0), not_unit(n, 0);
  const double split_cos = CosDegrees(kNormalSplitDegrees);
  for (std::size_t f = 0; f < input.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t w = r.rep[input.faces[f][k]];
      const glm::dvec3 raw = input.file_normals[input.file_normal_faces[f][k]];
      const double len = glm::length(raw);
      if (!Finite(raw) || !(len > 0) || !std::isfinite(len)) {
        nonfinite[w] = 1;
        continue;
      }
      const glm::dvec3 unit = raw / len;
      if (std::abs(len - 1) > kNormalUnitTolerance) not_unit[w] = 1;
      if (!seen[w]) {
        seen[w] = 1;
        fn.unit[w] = unit;
      } else if (glm::dot(unit, fn.unit[w]) < split_cos) {
        split[w] = 1;
      }
    }
  const double mismatch_cos = CosDegrees(kNormalMismatchDegrees);
  for (std::size_t w = 0; w < n; ++w) {
    NormalKind& kind = fn.kind[w];
    const double d = glm::dot(fn.unit[w], r.mesh.normals[w]);
    if (nonfinite[w])
      kind = NormalKind::nonfinite;
    else if (!seen[w])
      kind = NormalKind::none;
    else if (split[w])
      kind = NormalKind::split;
    else if (not_unit[w])
      kind = NormalKind::not_unit;
    else if (!fallback[w] && d < 0)
      kind = NormalKind::inward;
    else if (!fallback[w] && d < mismatch_cos)
      kind = NormalKind::mismatched;
    else
      kind = NormalKind::ok;
  }
  for (std::size_t w = 0; w < n; ++w) {
    bool usable = fn.kind[w] == NormalKind::ok && r.vf.size(w) > 0;
    for (const std::uint32_t* it = r.vf.begin(w); usable && it != r.vf.end(w); ++it)
      for (std::uint32_t p : r.mesh.faces[*it])
        usable = usable && fn.kind[r.parent_of[p]] == NormalKind::ok;
    fn.usable[w] = usable;
  }
  return fn;
}

bool CurvatureFromNormals(std::uint32_t w, const Repaired& r, const FileNormals& fn,
                          VertexCurvature& out) {
  const glm::dvec3 nv = fn.unit[w];
  glm::dvec3 pu, pv;
  TangentFrame(nv, pu, pv);
  double ku = 0, kuv = 0, kv = 0, weight = 0;
  for (const std::uint32_t* it = r.vf.begin(w); it != r.vf.end(w); ++it) {
    const Face& face = r.mesh.faces[*it];
    glm::dvec3 p[3], n[3];
    int corner = 0;
    for (int i = 0; i < 3; ++i) {
      p[i] = r.mesh.positions[face[i]];
      n[i] = fn.unit[r.parent_of[face[i]]];
      if (face[i] == w) corner = i;
    }
    const glm::dvec3 e[3] = {p[2] - p[1], p[0] - p[2], p[1] - p[0]};
    // The face's frame: t along e[0], b in the plane, t x b the face normal.
    const glm::dvec3 t = glm::normalize(e[0]);
    const glm::dvec3 b = glm::normalize(glm::cross(glm::cross(e[0], e[1]), t));
    double k[3];
    if (!Finite(t) || !Finite(b) || !FaceTensor(e, n, t, b, k)) continue;
    const double a = CornerArea(e, corner);
    if (!(a > 0) || !std::isfinite(a)) continue;
    // The vertex frame rotated into the face's plane, the tensor read along it (trimesh2's
    // proj_curv).
    glm::dvec3 ru = pu, rv = pv;
    RotateFrame(ru, rv, glm::cross(t, b));
    const double u1 = glm::dot(ru, t), v1 = glm::dot(ru, b);
    const double u2 = glm::dot(rv, t), v2 = glm::dot(rv, b);
    ku += a * (k[0] * u1 * u1 + k[1] * (2 * u1 * v1) + k[2] * v1 * v1);
    kuv += a * (k[0] * u1 * u2 + k[1] * (u1 * v2 + u2 * v1) + k[2] * v1 * v2);
    kv += a * (k[0] * u2 * u2 + k[1] * (2 * u2 * v2) + k[2] * v2 * v2);
    weight += a;
  }
  if (!(weight > 0)) return false;
  return FromTensor(nv, pu, pv, ku / weight, kuv / weight, kv / weight, out);
}

void CountEstimators(const std::vector<VertexCurvature>& vertices, const Repaired& r,
                     const FileNormals& fn, CurvatureReport& report) {
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const std::uint32_t f = vertices[i].flags;
    if (f & kFlagFromNormals)
      ++report.from_normals;
    else if (!(f & kUnusableMask))
      ++report.from_positions;
    if (fn.kind.empty()) continue;
    switch (fn.kind[r.rep[i]]) {
      case NormalKind::nonfinite:
        ++report.normals_nonfinite;
        break;
      case NormalKind::split:
        ++report.normals_split;
        break;
      case NormalKind::not_unit:
        ++report.normals_not_unit;
        break;
      case NormalKind::inward:
        ++report.normals_inward;
        break;
      case NormalKind::mismatched:
        ++report.normals_mismatched;
        break;
      default:
        continue;
    }
    ++report.bad_normals;
  }
}

}  // namespace lensmap::fit::detail
