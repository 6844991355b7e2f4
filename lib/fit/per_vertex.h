// lensmap — writing the per-vertex curvature (CSV or PLY).
#pragma once

#include <filesystem>
#include <string>

#include "core/expected.h"
#include "fit/curvature.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

// The per-vertex columns, in order: position, outward normal, principal curvatures, mean
// curvature, kFlag* bits, then the principal directions of k1 and k2.
inline constexpr const char* kPerVertexColumns[] = {"x",   "y",   "z",   "nx",   "ny",  "nz",
                                                    "k1",  "k2",  "H",   "flag", "d1x", "d1y",
                                                    "d1z", "d2x", "d2y", "d2z"};

// The file of one row per vertex of `mesh`, in its vertex order, with `field` (from
// ComputeCurvature on `mesh`), in the format `path` names:
// - Path ending in ".ply" (any case): binary little-endian PLY 1.0, element vertex with the
//   columns as properties (double; `flag` uint), then element face (uchar count, int
//   indices) with the mesh's faces, so the file opens in mesh viewers with H as a scalar.
// - Any other path: CSV, a header line "x,y,z,nx,ny,nz,k1,k2,H,flag,d1x,...,d2z" then one
//   line per vertex, numbers in shortest round-trip form, flag as an unsigned integer.
// Error (naming the path) when the sizes do not match.
Expected<std::string> PerVertexFile(const std::filesystem::path& path,
                                    const mesh::TriangleMesh& mesh, const CurvatureField& field);

// Writes PerVertexFile to `path` as an io::OutputTransaction of one output (io/output.h).
// Errors: sizes that do not match, I/O errors (naming the path).
Status WritePerVertex(const std::filesystem::path& path, const mesh::TriangleMesh& mesh,
                      const CurvatureField& field);

}  // namespace lensmap::fit
