// lensmap — smooth per-vertex shading normals for a TriangleMesh.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mesh/mesh.h"

namespace lensmap::mesh {

// How the face normals around a vertex are weighted when they are averaged.
enum class NormalWeighting {
  area,   // by the face's area: simple, biased toward large faces
  angle,  // by the face's corner angle at the vertex: independent of how a face is split
};

// What ComputeVertexNormals did.
struct NormalReport {
  // Vertices that got the fallback normal (0, 0, 1): isolated vertices, vertices whose faces
  // all have zero area, and vertices whose weighted face normals cancel (a two-sided sheet).
  std::size_t fallback_vertices = 0;
  std::vector<std::uint8_t> fallback;  // per vertex: 1 where the fallback was used
};

// The weighted normals around a vertex cancel when their sum is no longer than this fraction
// of their total weight.
inline constexpr double kNormalCancellation = 1e-9;

// Replaces `mesh.normals` with one unit normal per vertex: the weighted average of the unit
// geometric normals (b - a) x (c - a) of the faces around it (for area: the normalised sum of
// the cross products themselves). Never NaN: a vertex with nothing to average (see
// NormalReport; `cancellation` as kNormalCancellation) gets (0, 0, 1) and is counted. Faces
// with an index out of range, zero area or a non-finite cross product are ignored (CheckMesh
// reports bad indices). Cost O(V + F).
NormalReport ComputeVertexNormals(TriangleMesh& mesh,
                                  NormalWeighting weighting = NormalWeighting::angle,
                                  double cancellation = kNormalCancellation);

// What UseFileNormals did.
struct FileNormalReport {
  bool used = false;                // the shading normals come from the file's normals
  std::size_t split_vertices = 0;   // vertices whose corners carry different file normals
  std::size_t zero_vertices = 0;    // with `used`: vertices whose file normal has no direction
  std::vector<std::uint8_t> taken;  // with `used`: per vertex, 1 where the file's normal is
};

// The shading normals from the file's normals (TriangleMesh::file_normals), where they are one
// per vertex: when every corner that uses a vertex carries the same file normal (by value, so
// a file that repeats one vn per corner counts; always true for per-vertex formats), each
// vertex's `normals` entry becomes that normal divided by its length (kept bit for bit when its
// length is 1 to rounding, so written unit normals read back unchanged). A normal that is
// zero, or too small or too large to divide by its length, leaves the vertex's entry as it
// was (the computed normal: call ComputeVertexNormals first) and is counted. When some vertex
// has split normals (a flat-shaded or creased mesh), or the mesh has no file normals,
// `normals` is left as it is (split_vertices counts them). Unused vertices keep theirs. Faces
// and file normal faces must be in range (CheckMesh). Cost O(V + F).
FileNormalReport UseFileNormals(TriangleMesh& mesh);

}  // namespace lensmap::mesh
