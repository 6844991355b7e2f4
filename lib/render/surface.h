// lensmap render — the surface point of a sample: a screen triangle's attributes interpolated
// perspective-correct (position, normal, curvature, principal curvatures, texture coordinates
// and their derivatives), through planes set up once per triangle and cached per tile.
#pragma once

#include <array>
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "render/pipeline.h"
#include "render/raster.h"
#include "render/screen.h"
#include "scene/scene.h"

namespace lensmap::render {

// A point on a surface: the scene triangle's attributes at the sample, perspective-correct.
struct SurfacePoint {
  glm::dvec3 position;
  glm::dvec3 normal;  // unit, outward (the mesh's side, not flipped toward the viewer)
  double curvature = 0;
  // With principal curvatures (scene::Object::principal): k1 >= k2, the unit tangent of k1.
  bool principal = false;
  double k1 = 0, k2 = 0;
  glm::dvec3 d1{0};
  double depth = 0;     // view depth
  scene::TexCoord tex;  // with `textured` only
};

// A screen triangle's perspective-correct interpolation, set up once: with E_k a sample's edge
// values, sum_k E_k w[k] is 1/w there, and sum_k E_k a[k] is A/w for each attribute A linear in
// the scene triangle's barycentrics (position, normal, curvature), so a sample pays a dot
// product per attribute and one division for all of them. (w[k] is corner k's 1/w over twice
// the area, a[k] is w[k] times A at corner k.) The same values as weighting the vertices by the
// barycentrics to within rounding (a few ulps of double). Position and curvature are set up
// only for the objects whose samples read them (`located`: glass, and objects with a near-field
// probe); elsewhere a sample's are zero.
struct TrianglePlanes {
  std::array<double, 3> w;
  std::array<glm::dvec3, 3> position, normal;
  std::array<double, 3> curvature;
  bool smooth = false;   // the mesh has vertex normals (else the geometric one alone)
  bool located = false;  // position and curvature are set up
};
void SetupPlanes(const scene::Scene& scene, const ScreenTri& t, TrianglePlanes& p);

// Interpolates triangle `t` (its planes `p`) at edge values `e`. With `spacing` > 0 (a
// textured object) also the texture coordinates and their derivatives: with lambda_k = w_k /
// sum(w), w_k = E_k / (2A w_k^clip) the perspective-correct weights of the screen corners,
// d lambda_k / dx = (dw_k / dx - lambda_k sum(dw_j / dx)) / sum(w), exactly (no finite
// differences), scaled by `spacing` pixels. With `principal`, the principal curvatures (the
// object's, when it has them). The normal: the interpolated vertex normals, or the geometric
// normal where they interpolate to zero or the mesh has none (FaceNormal), +z if both are zero.
// (Inlined: a call per sample, and the series path's calls would keep it out of line.)
[[gnu::always_inline]] inline SurfacePoint Interpolate(const scene::Scene& scene,
                                                       const ScreenTri& t, const TrianglePlanes& p,
                                                       const std::array<std::int64_t, 3>& e,
                                                       double spacing = 0, bool principal = false) {
  double wsum = 0, cw = 0;
  glm::dvec3 pw(0), nw(0);
  for (int k = 0; k < 3; ++k) {
    const double ek = double(e[k]);
    wsum += ek * p.w[k];
    nw += ek * p.normal[k];
  }
  const double depth = 1.0 / wsum;
  SurfacePoint sp;
  sp.depth = depth;
  if (p.located) {
    for (int k = 0; k < 3; ++k) {
      const double ek = double(e[k]);
      pw += ek * p.position[k];
      cw += ek * p.curvature[k];
    }
    sp.position = pw * depth;
    sp.curvature = cw * depth;
  } else {
    sp.position = glm::dvec3(0);
  }
  sp.normal = p.smooth ? UnitOrZero(nw) : glm::dvec3(0);
  if (sp.normal == glm::dvec3(0)) {
    sp.normal = GeometricNormal(scene.objects[t.object].mesh, t.face);
    if (sp.normal == glm::dvec3(0)) sp.normal = {0, 0, 1};
  }
  const bool want_principal = principal && !scene.objects[t.object].principal.empty();
  const bool want_uv = spacing > 0 && scene.objects[t.object].mesh.has_uvs();
  if (!want_principal && !want_uv) return sp;
  // The barycentrics, as the per-sample weights of the corners (the texture's footprint takes
  // them apart): the sampler's anisotropic probe count is a step function of the footprint, so
  // the footprint keeps this form's rounding (tests/render/texture_test.cpp pins the pixels).
  const scene::Object& obj = scene.objects[t.object];
  const auto& f = obj.mesh.faces[t.face];
  const double inv_area = 1.0 / double(t.edges.area2);
  double wsum_b = 0;
  std::array<double, 3> lw;
  glm::dvec3 b(0);
  for (int k = 0; k < 3; ++k) {
    lw[k] = double(e[k]) * inv_area * t.inv_w[k];
    wsum_b += lw[k];
    b += lw[k] * t.bary[k];
  }
  b /= wsum_b;
  if (want_principal && obj.principal.size() == obj.mesh.positions.size()) {
    // Directions are lines (d1 ~ -d1): the corners' turned to agree with the first's.
    const scene::PrincipalCurvature& c0 = obj.principal[f[0]];
    sp.principal = true;
    for (int k = 0; k < 3; ++k) {
      const scene::PrincipalCurvature& c = obj.principal[f[k]];
      sp.k1 += b[k] * c.k1;
      sp.k2 += b[k] * c.k2;
      const glm::dvec3 d(c.d1);
      sp.d1 += (glm::dot(d, glm::dvec3(c0.d1)) < 0 ? -b[k] : b[k]) * d;
    }
  }
  if (want_uv) {
    // The texture coordinates at the screen triangle's corners.
    std::array<glm::dvec2, 3> corner;
    for (int k = 0; k < 3; ++k) corner[k] = FaceUv(obj.mesh, t.face, t.bary[k]);
    sp.tex.uv = FaceUv(obj.mesh, t.face, b);
    // dE_k/dx = a_k and dE_k/dy = b_k per fixed-point unit: kSubpixel per pixel.
    const double unit = double(kSubpixel) * inv_area;
    std::array<double, 3> dx, dy;
    double sx = 0, sy = 0;
    for (int k = 0; k < 3; ++k) {
      dx[k] = double(t.edges.a[k]) * unit * t.inv_w[k];
      dy[k] = double(t.edges.b[k]) * unit * t.inv_w[k];
      sx += dx[k];
      sy += dy[k];
    }
    glm::dvec2 gx(0), gy(0);
    for (int k = 0; k < 3; ++k) {
      const double lambda = lw[k] / wsum_b;
      gx += (dx[k] - lambda * sx) * corner[k];
      gy += (dy[k] - lambda * sy) * corner[k];
    }
    sp.tex.duv_dx = gx * (spacing / wsum_b);
    sp.tex.duv_dy = gy * (spacing / wsum_b);
  }
  return sp;
}

// The planes of the triangles a tile's rows shade, kept for the last ones met (direct mapped
// by index: a row meets the same few triangles sample after sample, the next row most of them
// again).
class PlaneCache {
 public:
  PlaneCache() { key_.fill(UINT32_MAX); }
  const TrianglePlanes& Get(const scene::Scene& scene, const Geometry& geo, std::uint32_t ti) {
    const std::size_t slot = ti % kSlots;
    if (key_[slot] != ti) {
      key_[slot] = ti;
      SetupPlanes(scene, *geo.tris[ti], planes_[slot]);
    }
    return planes_[slot];
  }
  // The surface point of triangle `ti` at fixed-point sample position (x, y) (Interpolate, with
  // the triangle's planes).
  [[gnu::always_inline]] SurfacePoint Surface(const scene::Scene& scene, const Geometry& geo,
                                              std::uint32_t ti, std::int64_t x, std::int64_t y,
                                              double spacing, bool principal) {
    const ScreenTri& t = *geo.tris[ti];
    return Interpolate(scene, t, Get(scene, geo, ti), EdgeValues(t.edges, x, y), spacing,
                       principal);
  }

 private:
  static constexpr std::size_t kSlots = 64;
  std::array<std::uint32_t, kSlots> key_;
  std::array<TrianglePlanes, kSlots> planes_;
};

}  // namespace lensmap::render
