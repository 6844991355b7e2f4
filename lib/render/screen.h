// lensmap render — screen triangles: the scene's triangles projected, clipped to the view and
// set up for the rasterizer, kept in scene order.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "render/frame.h"
#include "render/raster.h"
#include "scene/scene.h"

namespace lensmap::render {

// A screen triangle: one fan piece of a clipped scene triangle. (Made in place, its corners
// left for the caller to fill.)
struct ScreenTri {
  ScreenTri() = default;
  ScreenTri(const EdgeSetup& e, std::uint32_t o, std::uint32_t f, bool back)
      : edges(e), object(o), face(f), back_facing(back) {}
  EdgeSetup edges;
  std::array<double, 3> inv_w;     // 1/w at the three corners
  std::array<glm::dvec3, 3> bary;  // corners' barycentrics in the scene triangle
  std::uint32_t object = 0;
  std::uint32_t face = 0;
  bool back_facing = false;
};

// A screen triangle's pixel box (EdgeSetup's), kept apart for binning, and whether the
// triangle is a back face of the exit layer (ExitLater's), binned for the peel only.
struct PixelBox {
  int min_x = 0, min_y = 0, max_x = -1, max_y = -1;
  bool exit_later = false;
};

// The screen triangles, built in parallel chunks and kept there; `tris` indexes them in scene
// order, `boxes` holds their pixel boxes in the same order.
struct Geometry {
  struct Part {
    std::vector<ScreenTri> tris;
    std::vector<PixelBox> boxes;
  };
  std::vector<Part> parts;
  std::vector<const ScreenTri*> tris;
  std::vector<PixelBox> boxes;
  long long scene_triangles = 0;
};

// Projects every vertex once, then sets up the triangles in parallel chunks kept in scene
// order; those with no sample of `region` in their bounding box are dropped there, and the
// back faces of the objects `cull_back` marks (CullBackFaces). The back faces of the objects
// `exit_later` marks (ExitLater; empty: none) are marked in their boxes.
Geometry BuildScreenTriangles(const scene::Scene& scene, const RenderSettings& settings,
                              const scene::CameraFrame& cam, const Region& region,
                              const std::vector<std::uint8_t>& cull_back,
                              const std::vector<std::uint8_t>& exit_later = {});

}  // namespace lensmap::render
