// lensmap render — the pixel pipeline both renderers run: the settings checks, the tile loop,
// the camera samples, the surface attributes of a mesh face and the per-pixel sums.
//
// The rasterizer (render/renderer.cpp) and the exact reference (reference/raytrace.cpp) differ
// only in how a sample finds its surfaces and where its outgoing rays go; everything here is
// written once, so their frames compare pixel by pixel.
#pragma once

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>
#include <functional>

#include "core/expected.h"
#include "mesh/mesh.h"
#include "render/frame.h"
#include "render/raster.h"
#include "scene/scene.h"

namespace lensmap::render {

// What a render covers once its settings are checked: the camera and the pixel window.
struct View {
  scene::CameraFrame camera;
  Region region;
};

// Error when the scene has more than kMaxTriangles triangles.
Status CheckTriangles(const scene::Scene& scene);

// Checks a render of `scene`: the camera, spp, tile, threads, the region (inside the image, not
// empty, settings.region or the whole image), the limits of render/frame.h (samples,
// triangles), and that no textured material sits on a mesh without texture coordinates.
Expected<View> CheckSettings(const scene::Scene& scene, const RenderSettings& settings);

// The frame `view` fills: the channels of FrameChannels(settings), every value 0.
Frame MakeFrame(const View& view, const RenderSettings& settings);

// The tiles of a region, row-major, `size` pixels square (smaller at the right and the bottom).
struct TileGrid {
  TileGrid(const Region& region, int size);
  Region region;
  int size = 0, columns = 0, rows = 0;
  int count() const { return columns * rows; }
  Region Bounds(int tile) const;  // the pixels of tile `tile`
};

// Runs `prepare`, then `tile(index, bounds)` for every tile of `grid` in parallel, all inside a
// task arena of settings.threads threads (0: all cores), calling settings.progress after each
// tile. Returns the number of threads the arena had.
int RunTiles(const RenderSettings& settings, const TileGrid& grid,
             const std::function<void()>& prepare,
             const std::function<void(int, const Region&)>& tile);

// The index of pixel (px, py) of the image in a frame of `region`, row-major.
inline std::size_t PixelIndex(const Region& region, int px, int py) {
  return std::size_t(py - region.y0) * region.width() + (px - region.x0);
}

// Sample `s` of `spp` in pixel (px, py): SamplePosition snapped to the rasterizer's 1/kSubpixel
// grid, in fixed point (`fx`, `fy`) and in pixels (`x`, `y`).
struct CameraSample {
  std::int64_t fx = 0, fy = 0;
  double x = 0, y = 0;
};
inline double FromFixed(std::int64_t v) {
  return double(v) / double(kSubpixel);
}
inline CameraSample SampleAt(int px, int py, int s, int spp) {
  const glm::dvec2 u = SamplePosition(px, py, s, spp);
  CameraSample c;
  c.fx = ToFixed(px + u.x);
  c.fy = ToFixed(py + u.y);
  c.x = FromFixed(c.fx);
  c.y = FromFixed(c.fy);
  return c;
}

// Where SampleAt puts the samples of `region`'s pixels: spp 1 at the centres, more anywhere in
// the pixel (jittered; rounding may reach its far corner).
inline SampleWindow SamplesOf(const Region& region, int spp) {
  const std::int64_t centre = ToFixed(0.5);
  return {region.x0,
          region.y0,
          region.x1,
          region.y1,
          spp <= 1 ? centre : 0,
          spp <= 1 ? centre : kSubpixel};
}

// The unit camera ray through screen position (x, y) pixels.
inline glm::dvec3 ViewRay(const scene::CameraFrame& cam, double x, double y) {
  return glm::normalize(cam.RayDirection(x, y));
}

// ViewRay at `n` screen positions in fixed point (SampleAt's), into x, y and z: the same
// values bit for bit (CameraFrame::RayDirection, then glm::normalize's v * (1 / sqrt(v . v))),
// in one loop the compiler vectorises.
void ViewRays(const scene::CameraFrame& cam, const std::int64_t* fx, const std::int64_t* fy,
              std::size_t n, double* x, double* y, double* z);

// Texture footprints span the sample spacing, 1 / sqrt(spp) pixels (pbrt's scaling of camera
// ray differentials).
inline double SampleSpacing(int spp) {
  return 1.0 / std::sqrt(double(spp));
}

// v / |v|, or zero when |v| is zero or not finite.
template <class V>
V UnitOrZero(const V& v) {
  const auto l = glm::length(v);
  return l > 0 && std::isfinite(l) ? v / l : V(0);
}

// Attributes of face `face` of a mesh at barycentrics `b` (the weights of its corners 0, 1, 2).
// The unit geometric normal (b - a) x (c - a), zero for a degenerate face.
inline glm::dvec3 GeometricNormal(const mesh::TriangleMesh& mesh, std::uint32_t face) {
  const auto& f = mesh.faces[face];
  const auto& P = mesh.positions;
  return UnitOrZero(glm::cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]]));
}
// The unit normal: the interpolated vertex normals, or the geometric normal (by the winding)
// when the mesh has none or they interpolate to zero; zero when both are.
inline glm::dvec3 FaceNormal(const mesh::TriangleMesh& mesh, std::uint32_t face,
                             const glm::dvec3& b) {
  if (mesh.normals.size() == mesh.positions.size()) {
    const auto& f = mesh.faces[face];
    const auto& N = mesh.normals;
    const glm::dvec3 smooth = UnitOrZero(b.x * N[f[0]] + b.y * N[f[1]] + b.z * N[f[2]]);
    if (smooth != glm::dvec3(0)) return smooth;
  }
  return GeometricNormal(mesh, face);
}
// The texture coordinates; the mesh has them.
inline glm::dvec2 FaceUv(const mesh::TriangleMesh& mesh, std::uint32_t face, const glm::dvec3& b) {
  const auto& f = mesh.uv_faces[face];
  return b.x * mesh.uvs[f[0]] + b.y * mesh.uvs[f[1]] + b.z * mesh.uvs[f[2]];
}

// The colour of an opaque object seen along unit `view` with the unit normal `n` facing the
// viewer (scene::ShadeOpaqueColor, with `tc` when the mesh has texture coordinates).
glm::vec3 ShadeOpaqueObject(const scene::Scene& scene, const scene::Object& obj,
                            const glm::dvec3& view, const glm::dvec3& n, const scene::TexCoord& tc);

// What a sample that met a surface adds to its pixel.
struct SurfaceSample {
  glm::vec3 color{0};
  glm::vec3 normal{0};  // the shading normal, facing the camera
  float depth = 0;      // view depth
  int object = 0;       // object index
};

// One pixel's samples as they come in; Store writes the pixel.
class PixelAccumulator {
 public:
  // A sample that met no surface: the environment along unit `view`, black without one.
  void AddBackground(const scene::Scene& scene, const glm::dvec3& view) {
    if (scene.environment) sums_.color += scene.environment->Lookup(glm::vec3(view));
  }
  // A sample that met no surface, with the radiance along it (AddBackground's, looked up
  // beforehand).
  void AddRadiance(const glm::vec3& radiance) { sums_.color += radiance; }
  // A sample that met a surface; the nearest (the first of equals) gives the depth and id.
  void AddSurface(const SurfaceSample& s) {
    sums_.color += s.color;
    sums_.normal += s.normal;
    sums_.coverage += 1;
    if (sums_.depth == 0 || s.depth < sums_.depth) {
      sums_.depth = s.depth;
      sums_.id = s.object + 1;
    }
  }
  // Its texture coordinates, for the uv AOV.
  void AddUv(const glm::dvec2& uv) {
    sums_.uv += uv;
    sums_.uv_samples += 1;
  }
  // A glass sample: the lens it used (d, rho1, rho2), whether it fell back.
  void AddGlass(const glm::vec3& lens, bool fell_back, int layers) {
    sums_.layers += float(layers);
    sums_.glass += 1;
    sums_.lens += lens;
    sums_.fell_back += fell_back ? 1.0f : 0.0f;
  }
  bool any_glass() const { return sums_.glass > 0; }
  // Writes the pixel (px, py) into `frame` (StorePixel).
  void Store(const RenderSettings& settings, Frame& frame, int px, int py) const {
    StorePixel(settings, sums_,
               frame.pixels.data() + PixelIndex(frame.region, px, py) * frame.channels());
  }

 private:
  PixelSums sums_;
};

}  // namespace lensmap::render
