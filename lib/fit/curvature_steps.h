// lensmap — the steps of ComputeCurvature (lib/fit/curvature.cpp) that need no CGAL, shared
// with it (not part of the API): the mesh the fit sees (welding, degenerate faces, the
// orientation of each component, normals, neighbours; lib/fit/curvature_mesh.cpp) and the
// result in the input's numbering with its counts and warnings (lib/fit/curvature_result.cpp).
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/expected.h"
#include "fit/curvature.h"
#include "mesh/mesh.h"

namespace lensmap::fit::detail {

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
Csr VertexFaces(std::size_t n, const std::vector<Face>& faces);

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

// The input errors: settings out of range, no faces, non-finite positions, indices out of
// range (mesh::CheckGeometry; normals and uvs are ignored, so not checked), more vertices
// than the repair's copies can be numbered for, and a mesh smaller than kMinSpan.
Status CheckInput(const mesh::TriangleMesh& input, const CurvatureSettings& settings,
                  const std::string& what);

// Welds bit-identical positions (mesh::CoincidentVertices, as mesh::WeldByPosition) unless they
// sit on a sharp crease: coincident vertices whose own normals are more than
// kWeldCreaseDegrees apart stay apart and get `crease[i] = 1`. Unlike WeldByPosition it keeps
// the positions as they are (-0 stays -0) and builds the map, not a mesh: r.rep, r.crease and
// r.mesh.positions, welded indices in the first occurrences' order.
void Weld(const mesh::TriangleMesh& input, Repaired& r);

// The input's faces on the welded vertices, less the degenerate ones (mesh::IsDegenerateFace,
// or a repeated index after welding), which are counted.
void KeepUsableFaces(const mesh::TriangleMesh& input, Repaired& r, CurvatureReport& report);

// True when an edge is misoriented or non-manifold, or a vertex is singular (several fans).
bool NeedsOrientationRepair(const std::vector<Face>& faces, std::size_t vertex_count);

// Turns each connected component outward: a closed one so that its signed volume is positive,
// or negative inside an odd number of others (a cavity faces the hollow, as CGAL's
// orient_to_bound_a_volume would make it); an open one to agree with most of its input faces
// (by area).
void OrientComponentsOutward(Repaired& r);

// --- Step 2: neighbourhoods (normals, rings) -------------------------------------------------

// Area-weighted unit normals of the repaired mesh, into r.mesh.normals. Returns per point
// whether it has none ((0, 0, 1) instead), flagged normal_fallback unless the point has no face
// (then it is isolated).
std::vector<std::uint8_t> VertexNormals(Repaired& r);

// The neighbours of each point (sorted, distinct); points on a border edge (used by one face)
// are flagged boundary.
Csr Neighbours(Repaired& r);

// --- Step 3a: curvature from the file normals (lib/fit/curvature_normals.cpp) ---------------

// What the check of a welded vertex's file normal found (CurvatureReport's kinds, in order).
enum class NormalKind : std::uint8_t {
  none,        // no file normal (no file normals, or no face uses the vertex)
  ok,          // usable
  nonfinite,   // zero or not finite
  split,       // its corners disagree by more than kNormalSplitDegrees
  not_unit,    // a corner's length off 1 by more than kNormalUnitTolerance
  inward,      // against the positions' outward normal
  mismatched,  // more than kNormalMismatchDegrees off it
};

// The file normals on the welded vertices.
struct FileNormals {
  std::vector<glm::dvec3> unit;      // welded vertex: its (first corner's) normal, normalised
  std::vector<NormalKind> kind;      // welded vertex
  std::vector<std::uint8_t> usable;  // welded vertex: ok, and every face around it has ok ones
};

// Maps each input corner's file normal through the weld (r.rep) and checks it against the other
// corners of its vertex and the positions' outward normal (r.mesh.normals, not where
// `fallback`).
FileNormals CheckFileNormals(const mesh::TriangleMesh& input, const Repaired& r,
                             const std::vector<std::uint8_t>& fallback);

// The shape operator from normal differences at usable welded vertex w (Rusinkiewicz 2004):
// false when its faces give no usable tensor (then `out` is untouched).
bool CurvatureFromNormals(std::uint32_t w, const Repaired& r, const FileNormals& fn,
                          VertexCurvature& out);

// The estimator counters and the bad-normal kinds, in the input's numbering.
void CountEstimators(const std::vector<VertexCurvature>& vertices, const Repaired& r,
                     const FileNormals& fn, CurvatureReport& report);

// An arbitrary unit tangent frame (t1, t2, n) for a unit n, right-handed.
void TangentFrame(const glm::dvec3& n, glm::dvec3& t1, glm::dvec3& t2);

// --- Step 4: the result in the input's numbering, counts and warnings ------------------------

// Every input vertex gets its welded vertex's fit, flagged welded when it shares it, and crease
// instead of boundary when it was kept apart on a crease (a border by design).
std::vector<VertexCurvature> ToInputNumbering(const std::vector<VertexCurvature>& result,
                                              const Repaired& r);

// The counts of each flag in report.
void CountFlags(const std::vector<VertexCurvature>& vertices, CurvatureReport& report);

// One sentence per kind of repair or flag that occurred.
void AddWarnings(const CurvatureSettings& settings, CurvatureReport& report);

}  // namespace lensmap::fit::detail
