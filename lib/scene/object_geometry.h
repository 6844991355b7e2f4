// lensmap scene — what the renderer reads of an object's world-space mesh beyond its triangles
// that depends on the mesh alone: its bounds, and for the exact model's surface lookups
// (render::SurfaceAt) its vertices in a grid and its triangles' edge lengths. Found once by the
// preparation (builder::Prepare) for every frame and probe face a scene renders; a renderer
// finds it itself for an object without it.
#pragma once

#include <memory>

#include "mesh/cavity.h"
#include "mesh/measure.h"
#include "mesh/mesh.h"

namespace lensmap::scene {

struct ObjectGeometry {
  mesh::Bounds bounds;  // empty for a mesh without vertices
  bool finite = true;   // every position finite (the bounds then hold the whole mesh)
  // With a vertex grid: the vertices, the mean of the triangles' shortest edges and 1.5 times
  // the mean of their longest.
  std::shared_ptr<const mesh::PointGrid> vertices;  // null: not found
  double edge = 0, reach = 0;
};

// The bounds, and the vertex grid and edges when `vertex_grid`.
ObjectGeometry MakeObjectGeometry(const mesh::TriangleMesh& mesh, bool vertex_grid);

}  // namespace lensmap::scene
