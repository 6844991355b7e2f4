// lensmap — measuring, checking and cleaning a TriangleMesh: volume, area, bounds, edge
// topology (watertightness), welding by position, degenerate faces.
#pragma once

#include <glm/vec3.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"

namespace lensmap::mesh {

// Signed volume enclosed by the faces (divergence theorem, sum of tetrahedra against the
// bounding-box centre, so it is accurate far from the origin). Positive for a closed mesh with
// outward (CCW from outside) faces; meaningless for an open mesh. Units: length^3.
double SignedVolume(const TriangleMesh& mesh);

// Total area of the faces. Units: length^2.
double SurfaceArea(const TriangleMesh& mesh);

// Axis-aligned bounding box of the positions (referenced or not). Empty mesh: lo = +inf,
// hi = -inf (so empty() is true).
struct Bounds {
  glm::dvec3 lo;
  glm::dvec3 hi;
  bool empty() const { return !(lo.x <= hi.x); }
  glm::dvec3 size() const { return hi - lo; }
  glm::dvec3 centre() const { return 0.5 * (lo + hi); }
};
Bounds ComputeBounds(const TriangleMesh& mesh);

// Edge topology by vertex index. An undirected edge used by exactly two faces, once in each
// direction, is manifold and consistently oriented. A mesh is watertight (closed, manifold,
// consistently oriented) when every edge is. Meshes with duplicated crease vertices (Box,
// SphericalLens) are watertight only after WeldByPosition.
struct EdgeReport {
  std::size_t edges = 0;              // distinct undirected edges
  std::size_t boundary_edges = 0;     // used by one face only (a hole or an open border)
  std::size_t nonmanifold_edges = 0;  // used by three or more faces
  std::size_t misoriented_edges = 0;  // used by two faces in the same direction
  bool watertight() const {
    return edges > 0 && boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0;
  }
};
EdgeReport CheckEdges(const TriangleMesh& mesh);

// Merges vertices with bit-identical positions (+0 and -0 count as equal), keeping the first
// occurrence's index order, and remaps the faces. When the input has normals, the result's
// normals are recomputed (ComputeVertexNormals, angle-weighted) since merged crease vertices
// had different ones. Faces are kept as they are (a face may become degenerate); `uvs` and
// `uv_faces`, `file_normals` and `file_normal_faces` are carried over unchanged (face-varying,
// they index no vertex), except that a face with a vertex index out of range is dropped with
// its uv and file normal triples.
TriangleMesh WeldByPosition(const TriangleMesh& mesh);

// WeldByPosition's grouping: for each vertex, the first (lowest-index) vertex with a
// bit-identical position (+0 == -0), itself when it is the first.
std::vector<std::uint32_t> CoincidentVertices(const TriangleMesh& mesh);

// True when the face has a repeated index or (numerically) zero area: |(b-a) x (c-a)| <=
// 1e-12 * (longest edge)^2, which also covers coincident positions; at any size (no overflow or
// underflow of the squares). Indices must be in range.
bool IsDegenerateFace(const TriangleMesh& mesh, std::size_t face);

// Removes degenerate faces (IsDegenerateFace) in place, keeping the order of the others, and
// their `uv_faces` and `file_normal_faces` entries with them (each when it has one per face).
// Vertices, uvs and file normals are not touched. Returns the number of faces removed.
std::size_t RemoveDegenerateFaces(TriangleMesh& mesh);

// Number of vertices that no face references.
std::size_t CountUnreferencedVertices(const TriangleMesh& mesh);

// Checks the invariants of TriangleMesh: every index < vertex_count(), every position finite,
// `normals` empty or one per vertex and finite; `file_normals` and `file_normal_faces` both
// empty, or one triple per face with every index < file_normals.size() and every file normal
// finite (any length); `uvs` and `uv_faces` likewise. The error names `what` (e.g. a file name
// or "mesh") and the first offending face, vertex, file normal or uv.
Status CheckMesh(const TriangleMesh& mesh, const std::string& what = "mesh");

// The part of CheckMesh about positions and faces (the vertex count, finite positions, indices
// in range), for code that ignores normals and uvs.
Status CheckGeometry(const TriangleMesh& mesh, const std::string& what = "mesh");

}  // namespace lensmap::mesh
