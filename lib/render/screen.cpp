#include "render/screen.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "render/pipeline.h"

namespace lensmap::render {

using scene::CameraFrame;
using scene::Scene;

namespace {

// A mesh vertex seen by the camera: inside every clip plane, snapped to the screen (the guard
// band keeps it within 30 bits), or outside (x = kOutside: the triangles at it are clipped).
struct ScreenVertex {
  static constexpr std::int32_t kOutside = INT32_MIN;
  std::int32_t x = kOutside, y = 0;
  bool inside() const { return x != kOutside; }
  FixedPoint Fixed() const { return {x, y}; }
};

// Whether a fixed-point triangle is wound as a back face (SetupTriangle's `back_facing`, from
// the same cross product).
inline bool WoundBack(const std::array<FixedPoint, 3>& v) {
  return (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[1].y - v[0].y) * (v[2].x - v[0].x) > 0;
}

// Pixel coordinates and 1/w of a clip-space point in front of the camera.
glm::dvec2 ToScreen(const CameraFrame& cam, const glm::dvec4& p, double& inv_w) {
  inv_w = 1 / p.w;
  return {(p.x * inv_w * 0.5 + 0.5) * cam.width, (0.5 - p.y * inv_w * 0.5) * cam.height};
}

}  // namespace

Geometry BuildScreenTriangles(const Scene& scene, const RenderSettings& settings,
                              const CameraFrame& cam, const Region& region,
                              const std::vector<std::uint8_t>& cull_back,
                              const std::vector<std::uint8_t>& exit_later) {
  Geometry g;
  const double guard = 2 * kGuardBand / std::max(cam.width, cam.height);
  const SampleWindow window = SamplesOf(region, settings.spp);
  // The visible objects; their faces numbered in scene order, objects[j]'s from first[j].
  std::vector<std::uint32_t> objects;
  std::vector<std::size_t> first = {0};
  std::vector<std::vector<ScreenVertex>> vertices(scene.objects.size());
  std::vector<std::vector<double>> inv_ws(scene.objects.size());  // 1/w of the inside ones
  for (std::uint32_t o = 0; o < scene.objects.size(); ++o) {
    if (settings.Hidden(o)) continue;
    const mesh::TriangleMesh& m = scene.objects[o].mesh;
    objects.push_back(o);
    first.push_back(first.back() + m.faces.size());
    std::vector<ScreenVertex>& sv = vertices[o];
    std::vector<double>& iw = inv_ws[o];
    sv.resize(m.positions.size());
    iw.resize(m.positions.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sv.size(), 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const glm::dvec4 c = cam.ToClip(m.positions[i]);
        if (!InsideClip(c, cam.near, guard)) continue;
        const FixedPoint p = ToFixed(ToScreen(cam, c, iw[i]));
        sv[i].x = std::int32_t(p.x);
        sv[i].y = std::int32_t(p.y);
      }
    });
  }
  const std::size_t total = first.back();
  g.scene_triangles = (long long)total;
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (total + kChunk - 1) / kChunk;
  std::vector<Geometry::Part>& parts = g.parts;
  parts.resize(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    Geometry::Part& out = parts[c];
    const std::size_t begin = c * kChunk, end = std::min(total, begin + kChunk);
    out.tris.reserve(end - begin);
    out.boxes.reserve(end - begin);
    std::size_t j =
        std::size_t(std::upper_bound(first.begin(), first.end(), begin) - first.begin()) - 1;
    for (std::size_t i = begin; i < end; ++i) {
      while (i >= first[j + 1]) ++j;
      const std::uint32_t o = objects[j], f = std::uint32_t(i - first[j]);
      const mesh::TriangleMesh& m = scene.objects[o].mesh;
      const auto& face = m.faces[f];
      // Sets up a triangle; if it is kept, `corners(t)` gives its corners' 1/w and barycentrics.
      // (The back faces of an object that drops them are known before the setup.)
      auto emit = [&](const std::array<FixedPoint, 3>& p, auto&& corners) {
        if (cull_back[o] && WoundBack(p)) return;
        EdgeSetup e;
        bool back_facing = false;
        if (!SetupTriangle(p, window, e, back_facing)) return;
        corners(out.tris.emplace_back(e, o, f, back_facing));
        out.boxes.push_back({e.min_x, e.min_y, e.max_x, e.max_y,
                             back_facing && !exit_later.empty() && exit_later[o]});
      };
      const ScreenVertex &v0 = vertices[o][face[0]], &v1 = vertices[o][face[1]],
                         &v2 = vertices[o][face[2]];
      if (v0.inside() && v1.inside() && v2.inside()) {
        emit({v0.Fixed(), v1.Fixed(), v2.Fixed()}, [&](ScreenTri& t) {
          for (int k = 0; k < 3; ++k) {
            t.inv_w[k] = inv_ws[o][face[k]];
            t.bary[k] = glm::dvec3(k == 0, k == 1, k == 2);
          }
        });
        continue;
      }
      const ClipPolygon poly =
          ClipTriangle({cam.ToClip(m.positions[face[0]]), cam.ToClip(m.positions[face[1]]),
                        cam.ToClip(m.positions[face[2]])},
                       cam.near, guard);
      std::array<FixedPoint, 9> screen;
      std::array<double, 9> inv_w;
      for (int k = 0; k < poly.count; ++k)
        screen[k] = ToFixed(ToScreen(cam, poly.v[k].clip, inv_w[k]));
      for (int k = 1; k + 1 < poly.count; ++k)
        emit({screen[0], screen[k], screen[k + 1]}, [&](ScreenTri& t) {
          const int idx[3] = {0, k, k + 1};
          for (int j = 0; j < 3; ++j) {
            t.inv_w[j] = inv_w[idx[j]];
            t.bary[j] = poly.v[idx[j]].bary;
          }
        });
    }
  });
  std::vector<std::size_t> offset(chunks + 1, 0);
  for (std::size_t c = 0; c < chunks; ++c) offset[c + 1] = offset[c] + parts[c].tris.size();
  g.tris.resize(offset[chunks]);
  g.boxes.resize(offset[chunks]);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    for (std::size_t i = 0; i < parts[c].tris.size(); ++i)
      g.tris[offset[c] + i] = &parts[c].tris[i];
    std::copy(parts[c].boxes.begin(), parts[c].boxes.end(),
              g.boxes.begin() + std::ptrdiff_t(offset[c]));
  });
  return g;
}

}  // namespace lensmap::render
