// lensmap — measuring, checking and cleaning a TriangleMesh.
#include "mesh/measure.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh/io_detail.h"
#include "mesh/normals.h"

namespace lensmap::mesh {

namespace {

using detail::KeyOf;
using detail::PositionKey;
using detail::PositionKeyHash;

bool InRange(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& f) {
  const std::size_t n = mesh.positions.size();
  return f[0] < n && f[1] < n && f[2] < n;
}

// CheckMesh's index check, for faces (into positions) and uv_faces (into uvs): "mesh: face 3
// uses vertex 99, out of range (8 vertices)".
Status CheckIndices(const std::vector<std::array<std::uint32_t, 3>>& faces, std::size_t count,
                    const std::string& what, const char* one, const char* many) {
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (std::uint32_t v : faces[i]) {
      if (v >= count) {
        return Error{what + ": face " + std::to_string(i) + " uses " + one + " " +
                     std::to_string(v) + ", out of range (" + std::to_string(count) + " " + many +
                     ")"};
      }
    }
  }
  return OkStatus();
}

// CheckMesh's part about the file normals: both empty, or one triple per face into finite
// normals (of any length: zero and non-unit ones are the fit's to judge).
Status CheckFileNormals(const TriangleMesh& mesh, const std::string& what) {
  const std::size_t nn = mesh.file_normals.size();
  if (mesh.file_normal_faces.empty()) {
    if (nn > 0)
      return Error{what + ": " + std::to_string(nn) + " file normals but no normal faces"};
    return OkStatus();
  }
  if (mesh.file_normal_faces.size() != mesh.faces.size()) {
    return Error{what + ": " + std::to_string(mesh.file_normal_faces.size()) +
                 " file normal faces for " + std::to_string(mesh.faces.size()) + " faces"};
  }
  if (nn > std::numeric_limits<std::uint32_t>::max()) {
    return Error{what + ": " + std::to_string(nn) + " file normals do not fit 32-bit indices"};
  }
  for (std::size_t i = 0; i < nn; ++i) {
    const glm::dvec3& v = mesh.file_normals[i];
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      return Error{what + ": file normal " + std::to_string(i) + " is not finite"};
    }
  }
  return CheckIndices(mesh.file_normal_faces, nn, what, "file normal", "file normals");
}

}  // namespace

double SignedVolume(const TriangleMesh& mesh) {
  const glm::dvec3 o = ComputeBounds(mesh).centre();
  double six_v = 0.0;
  for (const auto& f : mesh.faces) {
    if (!InRange(mesh, f)) continue;
    const glm::dvec3 a = mesh.positions[f[0]] - o;
    const glm::dvec3 b = mesh.positions[f[1]] - o;
    const glm::dvec3 c = mesh.positions[f[2]] - o;
    six_v += glm::dot(a, glm::cross(b, c));
  }
  return six_v / 6.0;
}

double SurfaceArea(const TriangleMesh& mesh) {
  double twice = 0.0;
  for (const auto& f : mesh.faces) {
    if (!InRange(mesh, f)) continue;
    const glm::dvec3& a = mesh.positions[f[0]];
    twice += glm::length(glm::cross(mesh.positions[f[1]] - a, mesh.positions[f[2]] - a));
  }
  return 0.5 * twice;
}

Bounds ComputeBounds(const TriangleMesh& mesh) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Bounds b{glm::dvec3(kInf), glm::dvec3(-kInf)};
  for (const glm::dvec3& p : mesh.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
}

EdgeReport CheckEdges(const TriangleMesh& mesh) {
  // Every directed edge as (min, max, direction), sorted, then counted per undirected edge.
  struct Half {
    std::uint32_t lo, hi;
    bool forward;  // lo -> hi
  };
  std::vector<Half> halves;
  halves.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = f[k], b = f[(k + 1) % 3];
      halves.push_back({std::min(a, b), std::max(a, b), a < b});
    }
  }
  std::sort(halves.begin(), halves.end(),
            [](const Half& x, const Half& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  EdgeReport r;
  for (std::size_t i = 0; i < halves.size();) {
    std::size_t j = i, forward = 0;
    while (j < halves.size() && halves[j].lo == halves[i].lo && halves[j].hi == halves[i].hi) {
      forward += halves[j].forward ? 1 : 0;
      ++j;
    }
    const std::size_t uses = j - i;
    ++r.edges;
    if (uses == 1) {
      ++r.boundary_edges;
    } else if (uses > 2) {
      ++r.nonmanifold_edges;
    } else if (forward != 1) {
      ++r.misoriented_edges;
    }
    i = j;
  }
  return r;
}

std::vector<std::uint32_t> CoincidentVertices(const TriangleMesh& mesh) {
  std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> index;
  index.reserve(mesh.positions.size());
  std::vector<std::uint32_t> first(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    first[i] =
        index.try_emplace(KeyOf(mesh.positions[i]), static_cast<std::uint32_t>(i)).first->second;
  return first;
}

TriangleMesh WeldByPosition(const TriangleMesh& mesh) {
  TriangleMesh out;
  const std::vector<std::uint32_t> first = CoincidentVertices(mesh);
  std::vector<std::uint32_t> remap(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    if (first[i] == i) {
      remap[i] = static_cast<std::uint32_t>(out.positions.size());
      out.positions.push_back(mesh.positions[i] + 0.0);
    } else {
      remap[i] = remap[first[i]];
    }
  }
  // Face-varying uvs and file normals are untouched by welding: the seams and the creases stay.
  const bool uvs = mesh.uv_faces.size() == mesh.faces.size() && !mesh.uv_faces.empty();
  const bool file_normals =
      mesh.file_normal_faces.size() == mesh.faces.size() && !mesh.file_normal_faces.empty();
  if (uvs) out.uvs = mesh.uvs;
  if (file_normals) out.file_normals = mesh.file_normals;
  out.faces.reserve(mesh.faces.size());
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    const auto& f = mesh.faces[i];
    if (!InRange(mesh, f)) continue;
    out.faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
    if (uvs) out.uv_faces.push_back(mesh.uv_faces[i]);
    if (file_normals) out.file_normal_faces.push_back(mesh.file_normal_faces[i]);
  }
  if (!mesh.normals.empty()) ComputeVertexNormals(out);
  return out;
}

bool IsDegenerateFace(const TriangleMesh& mesh, std::size_t face) {
  const auto& f = mesh.faces[face];
  if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return true;
  const glm::dvec3& a = mesh.positions[f[0]];
  const glm::dvec3& b = mesh.positions[f[1]];
  const glm::dvec3& c = mesh.positions[f[2]];
  glm::dvec3 ab = b - a, ac = c - a, bc = c - b;
  // Far from unit size the squares below overflow or underflow: scale by a power of two
  // (exact, so the answer is the one of unbounded exponents).
  const double big =
      std::max({std::abs(ab.x), std::abs(ab.y), std::abs(ab.z), std::abs(ac.x), std::abs(ac.y),
                std::abs(ac.z), std::abs(bc.x), std::abs(bc.y), std::abs(bc.z)});
  if (big > 0 && std::isfinite(big) && std::abs(std::ilogb(big)) > 60) {
    const int k = -std::ilogb(big);
    for (glm::dvec3* e : {&ab, &ac, &bc})
      for (int i = 0; i < 3; ++i) (*e)[i] = std::ldexp((*e)[i], k);
  }
  const double longest2 = std::max({glm::dot(ab, ab), glm::dot(ac, ac), glm::dot(bc, bc)});
  const double cross = glm::length(glm::cross(ab, ac));
  return !(cross > 1e-12 * longest2);
}

std::size_t RemoveDegenerateFaces(TriangleMesh& mesh) {
  const bool uvs = mesh.uv_faces.size() == mesh.faces.size();
  const bool file_normals = mesh.file_normal_faces.size() == mesh.faces.size();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    if (IsDegenerateFace(mesh, i)) continue;
    if (uvs) mesh.uv_faces[kept] = mesh.uv_faces[i];
    if (file_normals) mesh.file_normal_faces[kept] = mesh.file_normal_faces[i];
    mesh.faces[kept++] = mesh.faces[i];
  }
  const std::size_t removed = mesh.faces.size() - kept;
  mesh.faces.resize(kept);
  if (uvs) mesh.uv_faces.resize(kept);
  if (file_normals) mesh.file_normal_faces.resize(kept);
  return removed;
}

std::size_t CountUnreferencedVertices(const TriangleMesh& mesh) {
  std::vector<char> used(mesh.positions.size(), 0);
  for (const auto& f : mesh.faces) {
    for (std::uint32_t i : f) {
      if (i < used.size()) used[i] = 1;
    }
  }
  return static_cast<std::size_t>(std::count(used.begin(), used.end(), 0));
}

Status CheckGeometry(const TriangleMesh& mesh, const std::string& what) {
  const std::size_t n = mesh.positions.size();
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    return Error{what + ": " + std::to_string(n) + " vertices do not fit 32-bit indices"};
  }
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3& p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return Error{what + ": vertex " + std::to_string(i) + " has a non-finite coordinate"};
    }
  }
  return CheckIndices(mesh.faces, n, what, "vertex", "vertices");
}

Status CheckMesh(const TriangleMesh& mesh, const std::string& what) {
  if (Status s = CheckGeometry(mesh, what); !s) return s;
  const std::size_t n = mesh.positions.size();
  if (!mesh.normals.empty()) {
    if (mesh.normals.size() != n) {
      return Error{what + ": " + std::to_string(mesh.normals.size()) + " normals for " +
                   std::to_string(n) + " vertices"};
    }
    for (std::size_t i = 0; i < n; ++i) {
      const glm::dvec3& v = mesh.normals[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
        return Error{what + ": normal " + std::to_string(i) + " is not finite"};
      }
    }
  }
  if (Status s = CheckFileNormals(mesh, what); !s) return s;
  // Texture coordinates: both empty, or one uv triple per face into finite uvs.
  const std::size_t nt = mesh.uvs.size();
  if (mesh.uv_faces.empty()) {
    if (nt > 0) {
      return Error{what + ": " + std::to_string(nt) + " uvs but no uv faces"};
    }
    return OkStatus();
  }
  if (mesh.uv_faces.size() != mesh.faces.size()) {
    return Error{what + ": " + std::to_string(mesh.uv_faces.size()) + " uv faces for " +
                 std::to_string(mesh.faces.size()) + " faces"};
  }
  if (nt > std::numeric_limits<std::uint32_t>::max()) {
    return Error{what + ": " + std::to_string(nt) + " uvs do not fit 32-bit indices"};
  }
  for (std::size_t i = 0; i < nt; ++i) {
    if (!std::isfinite(mesh.uvs[i].x) || !std::isfinite(mesh.uvs[i].y)) {
      return Error{what + ": uv " + std::to_string(i) + " is not finite"};
    }
  }
  return CheckIndices(mesh.uv_faces, nt, what, "uv", "uvs");
}

}  // namespace lensmap::mesh
