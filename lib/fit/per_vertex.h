// lensmap — writing the per-vertex curvature (CSV or PLY) and other files atomically.
#pragma once

#include <filesystem>
#include <string_view>

#include "core/expected.h"
#include "fit/curvature.h"
#include "mesh/mesh.h"

namespace lensmap::fit {

// The per-vertex columns, in order: position, outward normal, principal curvatures, mean
// curvature, VertexFlag bits, then the principal directions of k1 and k2.
inline constexpr const char* kPerVertexColumns[] = {"x",   "y",   "z",   "nx",   "ny",  "nz",
                                                    "k1",  "k2",  "H",   "flag", "d1x", "d1y",
                                                    "d1z", "d2x", "d2y", "d2z"};

// Writes one row per vertex of `mesh`, in its vertex order, with `field` (from
// ComputeCurvature on `mesh`).
// - Path ending in ".ply" (any case): binary little-endian PLY 1.0, element vertex with the
//   columns as properties (double; `flag` uint), then element face (uchar count, int
//   indices) with the mesh's faces, so the file opens in mesh viewers with H as a scalar.
// - Any other path: CSV, a header line "x,y,z,nx,ny,nz,k1,k2,H,flag,d1x,...,d2z" then one
//   line per vertex, numbers in shortest round-trip form, flag as an unsigned integer.
// Written to a temporary file beside `path`, then renamed over it. Errors: sizes that do
// not match, I/O errors (naming the path).
Status WritePerVertex(const std::filesystem::path& path, const mesh::TriangleMesh& mesh,
                      const CurvatureField& field);

// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so
// readers never see a partial file. The error names the path.
Status WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace lensmap::fit
