// lensmap — triangle meshes: the data the renderer rasterizes and the fitter measures.
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace lensmap::mesh {

// An indexed triangle mesh. Faces are counter-clockwise seen from outside (right-handed:
// the geometric normal (b - a) x (c - a) points out). `normals`, when present, holds one unit
// smooth shading normal per vertex (same size as `positions`).
struct TriangleMesh {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;
  std::vector<std::array<std::uint32_t, 3>> faces;

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t face_count() const { return faces.size(); }
};

}  // namespace lensmap::mesh
