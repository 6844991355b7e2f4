// lensmap — triangle meshes: the data the renderer rasterizes and the fitter measures.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace lensmap::mesh {

// An indexed triangle mesh. Faces are counter-clockwise seen from outside (right-handed:
// the geometric normal (b - a) x (c - a) points out). `normals`, when present, holds one unit
// smooth shading normal per vertex (same size as `positions`).
//
// Texture coordinates are face-varying, as in OBJ (and USD's "faceVarying" primvars): `uvs`
// holds the distinct (u, v) pairs and `uv_faces`, when not empty, holds one triple of indices
// into `uvs` per face, corner for corner with `faces`. A UV seam (the same position with two
// UVs) therefore splits nothing: positions, normals and the topology the curvature fit sees
// stay shared. Convention: OpenGL/OBJ, u to the right, v up; (0, 0) is the bottom-left corner
// of a texture image, (1, 1) its top-right. Either both are empty or uv_faces.size() ==
// faces.size() with every index < uvs.size().
struct TriangleMesh {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<glm::dvec2> uvs;
  std::vector<std::array<std::uint32_t, 3>> uv_faces;
  // The normals the file gives (OBJ vn, PLY nx ny nz, glTF NORMAL), as it gives them: not
  // normalised and not checked against the positions (the curvature fit checks them, see
  // fit/curvature.h). Face-varying like the uvs: `file_normal_faces`, when not empty, holds
  // one triple of indices into `file_normals` per face, corner for corner with `faces` (a
  // per-vertex file has file_normal_faces == faces). Either both are empty (the file has no
  // normals) or file_normal_faces.size() == faces.size() with every index <
  // file_normals.size(). A transform maps them by its inverse transpose and keeps each one's
  // length. `normals` above are the shading normals, which may be derived from these.
  std::vector<glm::dvec3> file_normals;
  std::vector<std::array<std::uint32_t, 3>> file_normal_faces;

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return faces.size(); }
  bool has_uvs() const { return !uv_faces.empty(); }
  bool has_file_normals() const { return !file_normal_faces.empty(); }
};

}  // namespace lensmap::mesh
