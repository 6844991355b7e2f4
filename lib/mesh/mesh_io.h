// lensmap — reading and writing triangle meshes: OBJ, OFF, PLY and STL, with our own parsers
// (GLM and the standard library only).
//
// Reading:
// - The format comes from the file's extension, case-insensitive: .obj, .off, .ply, .stl.
// - Polygons are fan-triangulated (v0, vi, vi+1); the result is an indexed TriangleMesh.
//   Colours and materials in the file are ignored.
// - Normals (OBJ vn, PLY nx ny nz) become the face-varying `file_normals` and
//   `file_normal_faces`, triangulated with their faces, as written (not normalised; the
//   curvature fit judges them). A file without them, or where only some faces have them (one
//   warning counting those without), gives none. The shading normals `normals` are the file's,
//   normalised (UseFileNormals), when every vertex has one file normal (all the corners that use
//   it carry the same value; always so in PLY); else (split normals: flat shading, creases) they
//   are computed (ComputeVertexNormals, angle-weighted), as for a file without normals. A zero
//   file normal (or one too small or large to normalise) gives its vertex the computed normal
//   and one warning counting them; it stays in file_normals as written.
// - Texture coordinates (OBJ vt, PLY u v or texcoord) become the face-varying `uvs` and
//   `uv_faces`, triangulated with their faces; positions stay welded by their index (a UV seam
//   splits no vertex). A file without them gives empty uvs and uv_faces. Values are kept as
//   written (OBJ and PLY share the OpenGL convention, v up).
// - Repairs, counted in MeshReport: degenerate faces (a repeated index or zero area, see
//   IsDegenerateFace) are removed; unreferenced vertices are kept (indices stay as in the file)
//   but counted; STL corners are welded by exact position into shared vertices.
// - Errors name the file and the place: "line N" in text files (OBJ, OFF, ASCII PLY and STL),
//   "byte N" (offset from the start of the file) in binary ones, and what is wrong: a missing
//   or unreadable file, an unknown extension, a bad header, a truncated file, a malformed
//   number, an index out of range, a non-finite coordinate, no faces, a limit exceeded.
// - ReadLimits are checked before allocating: against the header's counts where the format has
//   them (OFF, PLY, binary STL), as elements arrive otherwise (OBJ, ASCII STL). Reservations
//   are also capped by what the file's size could hold, so a lying header cannot make the
//   reader allocate much more than the file's size.
//
// Format notes:
// - OBJ: `v x y z [w]` (w and vertex colours ignored); `vt u [v [w]]` (v defaults to 0, w
//   ignored); `f` corners `i`, `i/t`, `i//n`, `i/t/n`, all of a face with a `t` or none,
//   negative indices relative to the vertices (texture coordinates) read so far, forward
//   references allowed; a face with fewer than 3 corners is an error (polylines are `l`). When
//   only some faces have texture coordinates, the others get one added uv (0, 0) and the
//   report one warning counting them; `vt` lines that no face uses are dropped with a warning.
//   `vn x y z` (exactly 3 finite numbers); corners name them as `i//n` or `i/t/n`, all of a
//   face with an `n` or none, negative and forward indices as for `t`; `vn` lines that no face
//   uses are dropped with a warning. `vp o g s usemtl mtllib l p` and other keywords are ignored
//   (unknown ones give one warning each). Comments `#`, lines continued with a trailing `\`.
// - OFF: header `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`... (or none, the counts first);
//   counts `nv nf [ne]`; per vertex x y z then anything (normals, colours) ignored; per face
//   n i1..in then anything (a colour) ignored. `#` comments. Faces with n < 3 are skipped
//   with a warning (counted as degenerate). 4D/nD and binary OFF are refused.
// - PLY: ascii, binary_little_endian, binary_big_endian 1.0. Element `vertex` with scalar
//   properties x, y, z of any type, optionally normals nx, ny, nz of any type (all three, else
//   none; one per vertex, so file_normal_faces = faces) and a texture coordinate pair, the
//   first present of `u v`, `s t`, `texture_u texture_v`, `texture_s texture_t` (others
//   skipped); element `face` with a list property `vertex_indices` or `vertex_index` (any
//   count and index types) and optionally a list `texcoord` of u v per corner (MeshLab's and
//   Assimp's face-varying form; its length must be twice the corner count; it wins over
//   per-vertex pairs); other properties skipped; other elements skipped with a warning. Faces
//   with fewer than 3 indices are skipped with a warning (counted as degenerate).
// - STL: binary when the size is exactly 84 + 50 n (n the header's triangle count), ASCII when
//   the file starts with `solid` and looks like text. Facet normals are ignored. OFF and STL
//   have no texture coordinates and no file normals.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"

namespace lensmap::mesh {

enum class MeshFormat { unknown, obj, off, ply, stl };

// "obj", "off", "ply", "stl" or "unknown".
std::string_view MeshFormatName(MeshFormat format);

// The format named by a path's extension (case-insensitive), unknown otherwise.
MeshFormat MeshFormatFromPath(const std::filesystem::path& path);

struct ReadLimits {
  std::size_t max_vertices = 50'000'000;  // vertices in the mesh (after STL welding)
  std::size_t max_faces = 50'000'000;     // triangles, after fan triangulation
  bool compute_normals = true;            // fill TriangleMesh::normals (file_normals always)
};

// What a reader found and repaired.
struct MeshReport {
  MeshFormat format = MeshFormat::unknown;
  std::string encoding;              // "ascii", "binary", "binary_little_endian", ...
  std::size_t vertices = 0;          // vertices in the result
  std::size_t polygons = 0;          // faces as written in the file (any corner count)
  std::size_t triangles = 0;         // after fan triangulation, before repairs
  std::size_t degenerate_faces = 0;  // triangles removed, plus polygons with < 3 corners
  std::size_t unreferenced_vertices = 0;
  std::size_t welded_corners = 0;     // STL: corners merged into an earlier vertex
  std::size_t normal_fallbacks = 0;   // vertices given the fallback normal (0, 0, 1)
  std::vector<std::string> warnings;  // one sentence each, for the user
};

// Reads a mesh file (format from the extension). `report`, when given, receives the counts
// and warnings (also on error: what was known by then).
Expected<TriangleMesh> ReadMesh(const std::filesystem::path& path, const ReadLimits& limits = {},
                                MeshReport* report = nullptr);

// Parses a mesh from memory; `name` stands for the file in messages. ReadMesh reads the file
// and calls this.
Expected<TriangleMesh> ParseMesh(std::string_view bytes, MeshFormat format, const std::string& name,
                                 const ReadLimits& limits = {}, MeshReport* report = nullptr);

struct WriteOptions {
  bool binary = false;  // PLY: binary_little_endian instead of ascii (STL is always binary)
  bool normals = true;  // write the file normals, else `mesh.normals` (OBJ vn, PLY nx ny nz)
};

// Writes a mesh: OBJ, OFF (positions and faces only) or PLY (double coordinates, uchar/int
// face lists) with coordinates in shortest round-trip form, so reading it back gives
// bit-identical positions, uvs and normals; STL binary (float coordinates: lossy; facet normals
// are the geometric ones). Normals (WriteOptions::normals): the file normals when the mesh has
// them (OBJ: face-varying, `v//vn` corners naming file_normal_faces; PLY: only when one per
// vertex, file_normal_faces == faces), else the shading normals (`vn` indexed like `v`, PLY
// nx ny nz), reading back as the same file_normals (and so the same shading normals). UVs: OBJ `vt`
// lines and `v/vt` (`v/vt/vn`) corners, reading back as the same uvs and uv_faces; PLY per-vertex
// `u v` doubles when uv_faces == faces with one uv per vertex, else a face list `texcoord` (uchar
// double, u v per corner), reading back as one uv per corner (the same values, unshared); OFF and
// STL drop them. Writes a temporary file in the same folder, then renames it over `path`, so a
// failed write leaves no partial file. Errors: unknown extension, CheckMesh failures, I/O errors.
Status WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh,
                 const WriteOptions& options = {});

}  // namespace lensmap::mesh
