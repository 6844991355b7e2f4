#include "render/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <thread>

#include <glm/geometric.hpp>

#include "core/clock.h"
#include "core/text.h"
#include "envmap/sample.h"
#include "envmap/transform.h"
#include "mesh/cavity.h"
#include "mesh/measure.h"
#include "optics/astigmatic.h"
#include "optics/batch.h"
#include "optics/dispersion.h"
#include "optics/frame.h"
#include "optics/quadric.h"
#include "render/pipeline.h"
#include "render/raster.h"

namespace lensmap::render {

using scene::CameraFrame;
using scene::Glass;
using scene::LensSource;
using scene::Object;
using scene::Environment;
using scene::ObjectLens;
using scene::RenderModel;
using scene::Scene;
using scene::TexCoord;

// ---- Rendering --------------------------------------------------------------------------------

namespace {

// A screen triangle: one fan piece of a clipped scene triangle.
struct ScreenTri {
  EdgeSetup edges;
  std::array<double, 3> inv_w;      // 1/w at the three corners
  std::array<glm::dvec3, 3> bary;   // corners' barycentrics in the scene triangle
  std::uint32_t object = 0;
  std::uint32_t face = 0;
  bool back_facing = false;
};

// A screen triangle's pixel box (EdgeSetup's), kept apart for binning.
struct PixelBox {
  int min_x = 0, min_y = 0, max_x = -1, max_y = -1;
};

// The screen triangles, built in parallel chunks and kept there (copying them into one array
// was a serial pass over 264 bytes a triangle); `tris` indexes them in scene order, `boxes`
// holds their pixel boxes in the same order.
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

// A mesh vertex seen by the camera: inside every clip plane, snapped to the screen (the guard
// band keeps it within 30 bits), or outside (x = kOutside: the triangles at it are clipped).
struct ScreenVertex {
  static constexpr std::int32_t kOutside = INT32_MIN;
  std::int32_t x = kOutside, y = 0;
  bool inside() const { return x != kOutside; }
  FixedPoint Fixed() const { return {x, y}; }
};

// Pixel coordinates and 1/w of a clip-space point in front of the camera.
glm::dvec2 ToScreen(const CameraFrame& cam, const glm::dvec4& p, double& inv_w) {
  inv_w = 1 / p.w;
  return {(p.x * inv_w * 0.5 + 0.5) * cam.width, (0.5 - p.y * inv_w * 0.5) * cam.height};
}

// Projects every vertex once, then sets up the triangles in parallel chunks kept in scene
// order; those with no sample of `region` in their bounding box are dropped there, and the
// back faces of the objects `cull_back` marks (CullBackFaces).
Geometry BuildScreenTriangles(const Scene& scene, const RenderSettings& settings,
                              const CameraFrame& cam, const Region& region,
                              const std::vector<std::uint8_t>& cull_back) {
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
    std::size_t j = std::size_t(std::upper_bound(first.begin(), first.end(), begin) -
                                first.begin()) - 1;
    for (std::size_t i = begin; i < end; ++i) {
      while (i >= first[j + 1]) ++j;
      const std::uint32_t o = objects[j], f = std::uint32_t(i - first[j]);
      const mesh::TriangleMesh& m = scene.objects[o].mesh;
      const auto& face = m.faces[f];
      // Sets up a triangle; if it is kept, `corners(t)` gives its corners' 1/w and barycentrics.
      auto emit = [&](const std::array<FixedPoint, 3>& p, auto&& corners) {
        EdgeSetup e;
        bool back_facing = false;
        if (!SetupTriangle(p, window, e, back_facing) || (back_facing && cull_back[o])) return;
        corners(out.tris.emplace_back(ScreenTri{e, {}, {}, o, f, back_facing}));
        out.boxes.push_back({e.min_x, e.min_y, e.max_x, e.max_y});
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
      const ClipPolygon poly = ClipTriangle(
          {cam.ToClip(m.positions[face[0]]), cam.ToClip(m.positions[face[1]]),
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
    std::copy(parts[c].boxes.begin(), parts[c].boxes.end(), g.boxes.begin() + offset[c]);
  });
  return g;
}

// A shaded sample: what every surface adds to its pixel, and a glass sample's lens.
struct Shaded : SurfaceSample {
  // Glass samples only.
  bool glass = false;
  bool fell_back = false;
  glm::vec3 lens{0};  // d, rho1, rho2 of the lens used
  glm::vec3 direction{0};  // the refracted direction (the d line's with dispersion)
  int layers = 1;          // glass surfaces along the view ray (the lens.layers AOV)
};

// Per-tile counters, summed after the tiles (integers: the sum does not depend on the order).
struct TileCounters {
  long long samples = 0;
  std::array<long long, kFallbackCount> fallbacks{};
  long long probe_lookups = 0, probe_hits = 0, probe_unconverged = 0;
  long long series_samples = 0, series_cut = 0;
  void Count(Fallback f) { fallbacks[int(f)]++; }
};

// The radiance arriving along the ray from `p` in direction `dir` (need not be unit): the
// object's near-field probe when it has one (counted), else the environment at infinity.
glm::vec3 NearFieldRadiance(const Scene& scene, const Object& obj, const glm::dvec3& p,
                            const glm::dvec3& dir, TileCounters& counters) {
  if (!obj.probe) return scene::EnvironmentRadiance(scene, dir);
  counters.probe_lookups++;
  const scene::ProbeLookup l = scene::TraceProbe(*obj.probe, p, dir);
  switch (l.hit) {
    case scene::ProbeHit::surface: counters.probe_hits++; return l.radiance;
    case scene::ProbeHit::unconverged: counters.probe_unconverged++; return l.radiance;
    case scene::ProbeHit::environment: break;
  }
  return scene::EnvironmentRadiance(scene, dir);
}

// A point on a surface: the scene triangle's attributes at the sample, perspective-correct.
struct SurfacePoint {
  glm::dvec3 position;
  glm::dvec3 normal;  // unit, outward (the mesh's side, not flipped toward the viewer)
  double curvature = 0;
  // With principal curvatures (scene::Object::principal): k1 >= k2, the unit tangent of k1.
  bool principal = false;
  double k1 = 0, k2 = 0;
  glm::dvec3 d1{0};
  double depth = 0;  // view depth
  TexCoord tex;      // with `textured` only
};

// A screen triangle's perspective-correct interpolation, set up once: with E_k a sample's edge
// values, sum_k E_k w[k] is 1/w there, and sum_k E_k a[k] is A/w for each attribute A linear in
// the scene triangle's barycentrics (position, normal, curvature), so a sample pays a dot
// product per attribute and one division for all of them, where it paid a division per
// barycentric and per normal component (per_sample mirror -4%, glass -3%). (w[k] is corner k's
// 1/w over twice the area, a[k] is w[k] times A at corner k.) The same values as weighting
// the vertices by the barycentrics to within rounding (a few ulps of double): the bundled
// scenes' renders keep every bit of their float pixels.
struct TrianglePlanes {
  std::array<double, 3> w;
  std::array<glm::dvec3, 3> position, normal;
  std::array<double, 3> curvature;
  bool smooth = false;  // the mesh has vertex normals (else the geometric one alone)
};
void SetupPlanes(const Scene& scene, const ScreenTri& t, TrianglePlanes& p) {
  const Object& obj = scene.objects[t.object];
  const auto& f = obj.mesh.faces[t.face];
  const auto& P = obj.mesh.positions;
  const auto& N = obj.mesh.normals;
  const auto& C = obj.curvature;
  p.smooth = N.size() == P.size();
  const bool curved = C.size() == P.size();
  const double inv_area = 1.0 / double(t.edges.area2);
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& b = t.bary[k];
    const double w = inv_area * t.inv_w[k];
    p.w[k] = w;
    p.position[k] = w * (b.x * P[f[0]] + b.y * P[f[1]] + b.z * P[f[2]]);
    p.normal[k] = p.smooth ? w * (b.x * N[f[0]] + b.y * N[f[1]] + b.z * N[f[2]]) : glm::dvec3(0);
    p.curvature[k] = curved ? w * (b.x * C[f[0]] + b.y * C[f[1]] + b.z * C[f[2]]) : 0.0;
  }
}

// Interpolates triangle `t` (its planes `p`) at edge values `e`. With `spacing` > 0 (a
// textured object) also the texture coordinates and their derivatives: with lambda_k = w_k /
// sum(w), w_k = E_k / (2A w_k^clip) the perspective-correct weights of the screen corners,
// d lambda_k / dx = (dw_k / dx - lambda_k sum(dw_j / dx)) / sum(w), exactly (no finite
// differences), scaled by `spacing` pixels. With `principal`, the principal curvatures (the
// object's, when it has them). The normal: the interpolated vertex normals, or the geometric
// normal where they interpolate to zero or the mesh has none (FaceNormal), +z if both are zero.
// (Inlined: a call per sample, and the series path's calls would keep it out of line.)
[[gnu::always_inline]] inline SurfacePoint Interpolate(const Scene& scene, const ScreenTri& t,
                                                       const TrianglePlanes& p,
                                                       const std::array<std::int64_t, 3>& e,
                                                       double spacing = 0,
                                                       bool principal = false) {
  double wsum = 0, cw = 0;
  glm::dvec3 pw(0), nw(0);
  for (int k = 0; k < 3; ++k) {
    const double ek = double(e[k]);
    wsum += ek * p.w[k];
    pw += ek * p.position[k];
    nw += ek * p.normal[k];
    cw += ek * p.curvature[k];
  }
  const double depth = 1.0 / wsum;
  SurfacePoint sp;
  sp.depth = depth;
  sp.position = pw * depth;
  sp.curvature = cw * depth;
  sp.normal = p.smooth ? UnitOrZero(nw) : glm::dvec3(0);
  if (sp.normal == glm::dvec3(0)) {
    sp.normal = GeometricNormal(scene.objects[t.object].mesh, t.face);
    if (sp.normal == glm::dvec3(0)) sp.normal = {0, 0, 1};
  }
  const bool want_principal = principal && !scene.objects[t.object].principal.empty();
  const bool want_uv = spacing > 0 && scene.objects[t.object].mesh.has_uvs();
  if (!want_principal && !want_uv) return sp;
  // The barycentrics, as the per-sample weights of the corners (the texture's footprint takes
  // them apart): the sampler's anisotropic probe count is a step of the footprint, and last-bit
  // changes of it moved 0.12% of the glTF demo's floor pixels by up to 2%.
  const Object& obj = scene.objects[t.object];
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
  const TrianglePlanes& Get(const Scene& scene, const Geometry& geo, std::uint32_t ti) {
    const std::size_t slot = ti % kSlots;
    if (key_[slot] != ti) {
      key_[slot] = ti;
      SetupPlanes(scene, *geo.tris[ti], planes_[slot]);
    }
    return planes_[slot];
  }
  // The surface point of triangle `ti` at fixed-point sample position (x, y) (Interpolate, with
  // the triangle's planes).
  [[gnu::always_inline]] SurfacePoint Surface(const Scene& scene, const Geometry& geo,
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

// Shades an opaque surface (diffuse, mirror, emissive) seen along unit `view`.
Shaded ShadeOpaque(const Scene& scene, const Object& obj, const SurfacePoint& sp,
                   const glm::dvec3& view, bool back_facing, TileCounters& counters) {
  // Seen from behind: shade the side that faces the camera.
  const glm::dvec3 n = back_facing ? -sp.normal : sp.normal;
  Shaded s;
  s.depth = float(sp.depth);
  s.normal = glm::vec3(n);
  const auto* mirror = std::get_if<scene::Mirror>(&obj.material);
  if (mirror && obj.probe) {
    // Property 1 (Eq. 3), looked up from the surface point in the near field.
    s.color = mirror->tint *
              NearFieldRadiance(scene, obj, sp.position, optics::Reflect(view, n), counters);
  } else {
    s.color = ShadeOpaqueObject(scene, obj, view, n, sp.tex);
  }
  return s;
}

// The lens of one glass sample.
struct SampleLens {
  optics::Lens<double> lens;
  optics::LensFrame<double> frame;
};

// The lattice of lenses (Section 2): the osculating spheres at the entry and the exit, the
// axis through both centres, the vertices where it meets them, d between the vertices. Flat
// surfaces (centre at infinity) make the axis follow their normal; concentric spheres leave it
// free (then: through the centre, along the ray). Returns the fallback when no lens exists;
// counts the degenerate cases in `counters` unless null. (Inlined, as Interpolate.)
[[gnu::always_inline]] inline std::optional<Fallback> LocalLens(
    const SurfacePoint& in, const SurfacePoint& out, const glm::dvec3& view, double ior,
    SampleLens& result, TileCounters* counters, bool concentric_radial = false) {
  const double chord = glm::length(out.position - in.position);
  const double scale = std::max(chord, 1e-12);
  const bool flat1 = std::abs(in.curvature) * scale < 1e-6;
  const bool flat2 = std::abs(out.curvature) * scale < 1e-6;
  const glm::dvec3 c1 = flat1 ? glm::dvec3(0) : in.position - in.normal / in.curvature;
  const glm::dvec3 c2 = flat2 ? glm::dvec3(0) : out.position - out.normal / out.curvature;
  const double r1 = flat1 ? 0 : 1 / std::abs(in.curvature);
  const double r2 = flat2 ? 0 : 1 / std::abs(out.curvature);
  auto oriented = [&](glm::dvec3 a) { return glm::dot(a, view) < 0 ? -a : a; };
  glm::dvec3 a, through;
  if (flat1 && flat2) {
    if (counters) counters->Count(Fallback::flat);
    a = oriented(in.normal);
    through = in.position;
  } else if (flat1 || flat2) {
    if (counters) counters->Count(Fallback::flat);
    a = oriented(flat1 ? in.normal : out.normal);
    through = flat1 ? c2 : c1;
  } else {
    const glm::dvec3 between = c2 - c1;
    const double len = glm::length(between);
    // Centres closer than 1% of the smaller radius: the axis through them is ill-defined
    // (a tessellated sphere puts its two fitted centres about 1e-3 R apart).
    if (len < 1e-2 * std::min(r1, r2)) {
      if (counters) counters->Count(Fallback::concentric);
      // (In a series, for the thick models: the radius through the entry point, so that a wall
      // of a hollow sphere, met anywhere, has its vertices in order; exact tracing does not
      // depend on the choice. The thin lens neglects the thickness: on that axis the ray would
      // meet it at A = 0 and not bend, so it keeps the axis along the ray.)
      a = concentric_radial ? oriented(in.normal) : view;
      through = concentric_radial ? c1 : 0.5 * (c1 + c2);
    } else {
      a = oriented(between / len);
      through = c1;
    }
  }
  // The vertex of a surface: the axis point on its sphere nearest the surface point, or the
  // axis's crossing with its tangent plane when flat.
  auto vertex = [&](const SurfacePoint& sp, bool flat, const glm::dvec3& c, double r) {
    if (flat) {
      const double den = glm::dot(a, sp.normal);
      const double t = std::abs(den) > 1e-12 ? glm::dot(sp.position - through, sp.normal) / den
                                             : glm::dot(sp.position - through, a);
      return through + t * a;
    }
    const double side = glm::dot(sp.position - c, a) >= 0 ? 1.0 : -1.0;
    return c + side * r * a;
  };
  const glm::dvec3 v1 = vertex(in, flat1, c1, r1), v2 = vertex(out, flat2, c2, r2);
  const double d = glm::dot(v2 - v1, a);
  if (!(d >= 0)) return Fallback::negative_thickness;
  // Signed curvature: rho > 0 when the centre lies on the +axis side of the vertex.
  const double rho1 = flat1 ? 0 : (glm::dot(c1 - v1, a) > 0 ? 1 : -1) / r1;
  const double rho2 = flat2 ? 0 : (glm::dot(c2 - v2, a) > 0 ? 1 : -1) / r2;
  const auto frame = optics::LensFrame<double>::Make(a, v1);
  if (!frame) return Fallback::outside_domain;
  result.lens = {rho1, rho2, d, ior, 1.0};
  result.frame = *frame;
  return std::nullopt;
}

Fallback FromStatus(optics::Status s) {
  switch (s) {
    case optics::Status::total_internal_reflection: return Fallback::tir;
    case optics::Status::miss: return Fallback::miss;
    default: return Fallback::outside_domain;
  }
}

optics::Model ToOptics(RenderModel m) { return optics::Model(int(m)); }

// A surface point whose principal curvatures differ by more than a quarter of the larger
// magnitude: one sphere misrepresents it (a cylinder's mean-curvature sphere bends too little
// around it and too much along it), so the exact model refracts at its osculating quadric.
bool Astigmatic(const SurfacePoint& sp) {
  return sp.principal &&
         std::abs(sp.k1 - sp.k2) > 0.25 * std::max(std::abs(sp.k1), std::abs(sp.k2));
}

// Whether any vertex of the object is astigmatic (decided once per render).
bool AnyAstigmatic(const Object& obj) {
  for (const scene::PrincipalCurvature& c : obj.principal)
    if (std::abs(c.k1 - c.k2) > 0.25f * std::max(std::abs(c.k1), std::abs(c.k2))) return true;
  return false;
}

optics::OsculatingQuadric<double> QuadricAt(const SurfacePoint& sp) {
  return optics::OsculatingQuadric<double>::Make(sp.position, sp.normal, sp.k1, sp.k2, sp.d1);
}

// Total internal reflections followed inside one lens under the exact model at quadrics (a
// thin wall guides light). Measured with analytic curvature, over the pixels crossing 4+
// surfaces: the wine glass 2.08 degrees without, 1.96 with 1 or 3; the glass of water 3.08 and
// 1.58.
constexpr int kGuidedBounces = 3;

// A series element under the exact model, where both peeled points have principal
// curvatures: at their osculating quadrics (optics/quadric.h), each met anywhere in the right
// sense (the bent ray meets glass behind glass away from where the straight view ray did),
// where the lens of two spheres is traced near its vertices. nullopt: the spheres' lens.
// (Measured on two balls in a row, exact: 40.5 dB with quadrics, 23.5 with the spheres'
// lenses; on the wine glass's four walls, with fitted curvature, 2.46 degrees against 2.35.)
std::optional<optics::QuadricTraced<double>> TraceSeriesQuadrics(
    const SurfacePoint& in, const SurfacePoint& out, RenderModel model, double nu_before,
    double nu, double nu_after, const glm::dvec3& o, const glm::dvec3& dir,
    const optics::Extent<double>* extent) {
  if (model != RenderModel::exact || !in.principal || !out.principal) return std::nullopt;
  return optics::TraceQuadrics(QuadricAt(in), QuadricAt(out), nu_before, nu, nu_after, o, dir,
                               kGuidedBounces, extent);
}

// The paraxial and thin models where a surface is astigmatic: the lens of the two points'
// osculating quadrics, each one's curvature tensor in the lens frame's transverse axes, traced
// with the 4x4 matrix (optics/astigmatic.h; counted `quadric`). Its axis generalises the
// lattice of lenses' line through the two centres to a common normal of the quadrics: from a
// first line, kAxisSteps times the line along the mean of the quadrics' normals where it meets
// them, through the middle of those normal lines' closest points (for two spheres, their
// centres' line after one step; for a cylinder, a line across its axis). The first line: the
// ray; with `radial`, the first quadric's normal line where the ray meets it (the ray enters at
// the vertex; measured better for paraxial at a cylinder, 3.17 degrees against 6.76 on a glass
// rod, and at a hollow object's walls in a series). The vertices: where the last line meets the
// quadrics. nullopt where the normals there still differ by more than about 8 degrees (no
// common normal near: a lens's flat face and its cylindrical rim), for the spheres' lens.
// `lens`: the lens AOV's d and the tensors' mean curvatures.
constexpr int kAxisSteps = 3;
constexpr double kAxisNormals = 0.99;

struct AstigmaticTraced {
  std::optional<Fallback> failed;
  optics::Traced<double> t;
  double d = 0;
  glm::vec3 lens{0};
};

std::optional<AstigmaticTraced> TraceAstigmatic(const SurfacePoint& in, const SurfacePoint& out,
                                                RenderModel model, double nu_before, double nu,
                                                double nu_after, const glm::dvec3& o,
                                                const glm::dvec3& dir, bool radial) {
  AstigmaticTraced r;
  const optics::OsculatingQuadric<double> q1 = QuadricAt(in), q2 = QuadricAt(out);
  // The line's crossings of the quadrics: into the first, out of the second (as TraceQuadrics).
  const double chord = glm::length(out.position - in.position);
  optics::QuadricHit<double> h1, h2;
  auto meet = [&](const glm::dvec3& through, const glm::dvec3& a) {
    const double reach = 2 * (chord + glm::length(through - in.position)) + 1e-9;
    h1 = optics::Intersect(q1, through - reach * a, a, false);
    if (h1.status != optics::Status::ok) return false;
    h2 = optics::Intersect(q2, h1.point, a, true);
    return h2.status == optics::Status::ok;
  };
  glm::dvec3 axis = glm::normalize(dir), through = o;
  if (radial) {
    // The normal line where the ray's line meets the first quadric (the peeled point's if
    // not). (From behind: a paraxial ray's point lies on a vertex plane, maybe past it.)
    const double back = 2 * (chord + glm::length(o - in.position));
    const optics::QuadricHit<double> h = optics::Intersect(q1, o - back * axis, axis, false);
    const bool hit = h.status == optics::Status::ok;
    through = hit ? h.point : in.position;
    axis = hit ? -h.normal : (glm::dot(in.normal, axis) < 0 ? -in.normal : in.normal);
  }
  if (!meet(through, axis)) {
    r.failed = Fallback::miss;
    return r;
  }
  for (int k = 0; k < kAxisSteps; ++k) {
    // The normal lines at the crossings; the next line: their mean direction, through the
    // middle of their closest points (of the crossings where they are parallel).
    const glm::dvec3 m1 = glm::dot(h1.normal, axis) < 0 ? -h1.normal : h1.normal;
    const glm::dvec3 m2 = glm::dot(h2.normal, axis) < 0 ? -h2.normal : h2.normal;
    const glm::dvec3 w = h1.point - h2.point;
    const double b = glm::dot(m1, m2), den = 1 - b * b;
    glm::dvec3 mid = 0.5 * (h1.point + h2.point);
    if (den > 1e-12) {
      const double e = glm::dot(m1, w), f = glm::dot(m2, w);
      const double s = (b * f - e) / den, t = (f - b * e) / den;
      mid = 0.5 * (h1.point + s * m1 + h2.point + t * m2);
    }
    const glm::dvec3 next = glm::normalize(m1 + m2);
    const optics::QuadricHit<double> keep1 = h1, keep2 = h2;
    if (!meet(mid, next)) {
      h1 = keep1;
      h2 = keep2;
      break;
    }
    axis = next;
  }
  if (glm::dot(h1.normal, h2.normal) > -kAxisNormals) return std::nullopt;
  const glm::dvec3 v1 = h1.point, v2 = h2.point;
  const auto frame = optics::LensFrame<double>::Make(axis, v1);
  if (!frame) {
    r.failed = Fallback::outside_domain;
    return r;
  }
  const double d = glm::dot(v2 - v1, axis);
  if (!(d >= 0)) {
    r.failed = Fallback::negative_thickness;
    return r;
  }
  // K = R diag(k1, k2) R^T, signed as rho: convex toward the incoming light is positive (the
  // entry's outward normal faces the light, the exit's looks away from it).
  auto tensor = [&](const optics::OsculatingQuadric<double>& q, double sign) {
    double c = glm::dot(q.d1, frame->u), s = glm::dot(q.d1, frame->v);
    const double len = std::hypot(c, s);
    c = len > 1e-12 ? c / len : 1.0;
    s = len > 1e-12 ? s / len : 0.0;
    return sign * optics::CurvatureTensor(q.k1, q.k2, c, s);
  };
  const optics::AstigmaticLens<double> lens{tensor(q1, 1.0), tensor(q2, -1.0), d, nu, nu_before,
                                            nu_after};
  r.t = optics::TraceAstigmaticWorld(lens, ToOptics(model), *frame, optics::Ray<double>{o, dir});
  if (r.t.status != optics::Status::ok) {
    r.failed = FromStatus(r.t.status);
    return r;
  }
  r.d = d;
  r.lens = glm::vec3(float(d), float(0.5 * (lens.K1.xx + lens.K1.yy)),
                     float(0.5 * (lens.K2.xx + lens.K2.yy)));
  return r;
}

// Whether the paraxial or thin model takes the astigmatic lens for these two points.
bool UsesAstigmaticLens(RenderModel model, const SurfacePoint& a, const SurfacePoint& b) {
  return (model == RenderModel::paraxial || model == RenderModel::thin) && a.principal &&
         b.principal && (Astigmatic(a) || Astigmatic(b));
}


// How the rasterizer treats an object, decided once per render.
struct ObjectSetup {
  const Glass* glass = nullptr;  // null: opaque
  const scene::Mirror* mirror = nullptr;
  RenderModel model = RenderModel::paraxial;
  // The second layer (the exit surface) only for what reads it: the lattice of lenses, and
  // the straight-through models' absorption over the chord. A per-object lens carries its own
  // thickness, so such objects cost one layer, as a mirror does.
  bool needs_exit = false;
  bool textured = false;                    // interpolates texture coordinates
  optics::LensFrame<double> object_frame;   // a per-object lens's frame
  scene::Absorption absorption;
  glm::dvec3 lo{0}, hi{0};                  // glass: the bounding box (series of lenses)
  // Glass with local curvature around a cavity (mesh::CavitySurface: a wine glass's bowl, a
  // tumbler), and the cavity's surface (scene::Object::cavity).
  std::shared_ptr<const mesh::PointGrid> cavity;  // null: not hollow
  bool hollow() const { return cavity != nullptr; }
  double cavity_spacing = 0;  // between the cavity's points (mesh::CavitySpacing)
  // With principal curvatures, the samples interpolate them: exact (the quadrics: `quadrics`),
  // and paraxial and thin on an object with an astigmatic vertex (the astigmatic lens).
  bool principal = false;
  bool quadrics = false;
  const Object* object = nullptr;  // glass: the object
  // With `quadrics`, unless a lone convex solid: the object's vertices in a grid, for the
  // surface where a bent ray crosses an osculating quadric far from its point (SurfaceAt).
  std::shared_ptr<const mesh::PointGrid> vertices;
  double edge = 0;   // the mean of the triangles' shortest edges
  double reach = 0;  // 1.5 times the mean of their longest edges
};

// cos 1 degree. (Measured, exact: at 0.5, 1 and 2 degrees the glass of water 30.08, 30.36 and
// 30.34 dB, the wine glass's bowl 1.02, 1.03 and 1.15 degrees; replacing every crossing far
// from met's point, 30.56 dB and 1.04 degrees, 36.8 dB on the bowl against 38.7.)
constexpr double kSurfaceAgrees = 0.99984769515639;

// The osculating quadric of the surface of `os`'s object (or `other`'s) at a crossing `at`, with
// outward normal `normal`, of the quadric `met`, where `at` lies more than two short edges
// (ObjectSetup::edge) from met's point: that of the vertex nearest `at` whose normal is within
// about 45 degrees of the crossing's (of a crease's split vertices, the face's side met),
// within a ball of twice, 4, 8... times that edge, up to ObjectSetup::reach. nullopt near
// met's point, with no such vertex, or where met's normal agrees with that quadric's within a
// degree.
std::optional<optics::OsculatingQuadric<double>> SurfaceAt(
    const ObjectSetup& os, const ObjectSetup* other, const optics::OsculatingQuadric<double>& met,
    const glm::dvec3& at, const glm::dvec3& normal) {
  const double reach = std::max(os.reach, other ? other->reach : 0.0);
  if (!os.vertices || !(os.edge > 0) || !(reach < std::numeric_limits<double>::infinity()) ||
      !(glm::length(at - met.p) > 2 * os.edge))
    return std::nullopt;
  double best2 = std::numeric_limits<double>::infinity();
  const ObjectSetup* from = nullptr;
  std::uint32_t best = 0;
  // (In growing balls: a long band's vertices lie only at its ends.)
  for (double r = 2 * os.edge; !from; r *= 2) {
    const bool last = !(r < reach);
    for (const ObjectSetup* s : {&os, other}) {
      if (!s || !s->vertices) continue;
      const Object& obj = *s->object;
      s->vertices->Within(at, std::min(r, s->reach), [&](std::uint32_t v, const glm::dvec3& p) {
        const double d2 = glm::dot(p - at, p - at);
        if (d2 < best2 && glm::dot(obj.mesh.normals[v], normal) > 0.7)
          best2 = d2, best = v, from = s;
      });
    }
    if (last) break;
  }
  if (!from) return std::nullopt;
  const Object& obj = *from->object;
  const scene::PrincipalCurvature& c = obj.principal[best];
  const auto q = optics::OsculatingQuadric<double>::Make(
      obj.mesh.positions[best], obj.mesh.normals[best], double(c.k1), double(c.k2),
      glm::dvec3(c.d1));
  // Where the vertex's quadric's normal at `at` (its gradient there) agrees with met's, met
  // stands for the surface there too (a sphere's every vertex has the same): kept.
  const glm::dvec3 l = q.Local(at - q.p);
  const glm::dvec3 g = q.World(glm::dvec3(q.k1 * l.x, q.k2 * l.y, q.k3 * l.z + 1));
  if (glm::dot(g, normal) > kSurfaceAgrees * glm::length(g)) return std::nullopt;
  return q;
}

// The extent of a lens between surfaces of `a`'s and `b`'s objects: their bounding boxes'
// union, and their surfaces (SurfaceAt).
optics::Extent<double> ExtentOf(const ObjectSetup& a, const ObjectSetup& b) {
  optics::Extent<double> e{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi), nullptr};
  if (a.vertices || b.vertices)
    e.surface = [pa = &a, pb = &b](const optics::OsculatingQuadric<double>& met,
                                   const glm::dvec3& at, const glm::dvec3& normal) {
      return SurfaceAt(*pa, pa == pb ? nullptr : pb, met, at, normal);
    };
  return e;
}

// The osculating quadric of a wall's inner surface, parallel to the outer surface at `sp` at
// the depth w (principal radii shortened by w, seen from the glass: concave), its outward normal
// into the cavity. nullopt where w is not finite or reaches a centre of curvature.
std::optional<optics::OsculatingQuadric<double>> InnerWall(const SurfacePoint& sp, double w) {
  if (!std::isfinite(w) || !sp.principal || !(sp.k1 * w < 0.9) || !(sp.k2 * w < 0.9))
    return std::nullopt;
  return optics::OsculatingQuadric<double>::Make(sp.position - w * sp.normal, -sp.normal,
                                                 -sp.k1 / (1 - sp.k1 * w),
                                                 -sp.k2 / (1 - sp.k2 * w), sp.d1);
}

// A thin shell's chord under exact (a hollow object's wall met near its silhouette): the wall's
// inner surface taken parallel to the entry's quadric at the wall's thickness there (the
// distance to the cavity's surface, marched inward along the normal to where cavity points
// are near, up to `path`). Where it reflects the refracted ray totally, the ray leaves
// through the outer surface again: that ray; nullopt where the ray enters the cavity (a thin
// shell indeed) or no inner surface is found. (Measured on the glass of water, exact: 2.34
// degrees and 26.0 dB, from 5.12 and 24.4; the wine glass 2.18 and 26.0 from 3.65 and 24.1.)
// (Out of line: rare, and kept off the single lens's path.)
[[gnu::noinline]] std::optional<optics::QuadricTraced<double>> GuidedThroughWall(
    const ObjectSetup& setup, const SurfacePoint& in, double path, double nu,
    const glm::dvec3& eye, const glm::dvec3& view) {
  double w = std::numeric_limits<double>::infinity();
  const double step = setup.cavity_spacing, reach = 3 * step;
  for (double t = reach; t < path && step > 0; t += reach) {
    const auto c = setup.cavity->Nearest(in.position, in.position - t * in.normal, reach);
    if (!c) continue;
    w = glm::length(*c - in.position);
    break;
  }
  const auto inner = InnerWall(in, w);
  if (!inner) return std::nullopt;
  const optics::QuadricTraced<double> t =
      optics::TraceQuadrics(QuadricAt(in), *inner, 1.0, nu, 1.0, eye, view, kGuidedBounces);
  if (t.status != optics::Status::ok || !t.back) return std::nullopt;
  return t;
}

// The exact model's exit point A' on the second sphere (Procedure 4), from the outgoing ray
// that TraceWorld places on the exit vertex plane: the line's crossing of the sphere nearest that
// plane. A flat second surface, or a line that misses the sphere by rounding, keeps the plane's
// point.
glm::dvec3 ExitOnSecondSphere(const SampleLens& sl, const optics::Traced<double>& t) {
  if (sl.lens.rho2 == 0) return t.origin;
  const double r = 1 / sl.lens.rho2;  // signed: the centre at z = d + r on the axis
  const glm::dvec3 c = sl.frame.ToWorldPoint({0, 0, sl.lens.d + r});
  const glm::dvec3 oc = t.origin - c;
  const double b = glm::dot(oc, t.direction);
  const double disc = b * b - (glm::dot(oc, oc) - r * r);
  if (!(disc >= 0)) return t.origin;
  const double root = std::sqrt(disc);
  const double u0 = -b - root, u1 = -b + root;
  const double u = std::abs(u0) < std::abs(u1) ? u0 : u1;
  return std::isfinite(u) ? t.origin + u * t.direction : t.origin;
}

// The lenses of spheres a row's glass samples leave to trace after the row is shaded: the
// square roots and divisions of one sample's model form a chain longer than the core's window
// over the shading code around it, so that traced there the core waits on it; one loop over the
// row's lenses overlaps consecutive samples' chains, and runs them as columns several lanes wide
// (optics::TraceDirections: TraceWorldDirection's bits). Measured step by step on per_sample
// (1280x960 at 4 spp): paraxial and thin about 17%, exact about 24% less time than one lens at
// a time inside the shading, the same bits. A lens's inputs go straight into the columns
// (Put); a transpose from one record per lens cost 3% of a glass render. Columns of one tile,
// made on its first lens (most tiles have none) and reused row after row.
class RowTracer {
 public:
  // What a lens decides besides its columns, and the outcome (Trace).
  struct Slot {
    optics::Model model = optics::Model::none;
    bool mirrored = false;     // looks up r in the object's mirrored map (Procedure 11)
    bool exact_retry = false;  // an object's lens under exact: paraxial where exact fails
    double fallback_thickness = 0;  // Beer-Lambert's path where no ray traces
    bool fresnel = false;           // Fresnel's factor F wanted (RowTracer::F)
    optics::Status status = optics::Status::ok, exact_status = optics::Status::ok;
  };

  explicit RowTracer(std::size_t capacity) : capacity_(capacity) {}

  void Clear() { n_ = 0; }
  std::size_t size() const { return n_; }

  // Leaves lens `lens` in `frame` to trace for the ray from `local_eye` (in the lens frame)
  // along world `view`, and Fresnel's factor at the entry (cos_i, eta) when what.fresnel, as
  // lens size() - 1.
  void Put(const optics::Lens<double>& lens, const optics::LensFrame<double>& frame,
           const glm::dvec3& local_eye, const glm::dvec3& view, const Slot& what, double cos_i,
           double eta) {
    if (!columns_) Allocate();
    const std::size_t i = n_++;
    const double v[kInputs + 2] = {
        lens.rho1,   lens.rho2,   lens.d,    lens.nu,   lens.nu_out, frame.u.x,   frame.u.y,
        frame.u.z,   frame.v.x,   frame.v.y, frame.v.z, frame.n.x,   frame.n.y,   frame.n.z,
        local_eye.x, local_eye.y, local_eye.z, view.x,  view.y,      view.z,      cos_i,
        what.fresnel ? eta : 0.0};
    double* at = columns_.get() + i;
#pragma GCC unroll 22
    for (int k = 0; k < kInputs + 2; ++k) at[k * capacity_] = v[k];
    slots_[i] = what;
  }

  // Traces every lens put since Clear: runs of one model at a time as columns, then, for an
  // object's lens under exact, the paraxial matrix where exact has no ray (as ShadeGlass).
  [[gnu::noinline]] void Trace() {
    for (std::size_t a = 0; a < n_;) {
      const optics::Model model = slots_[a].model;
      const bool mirrored = slots_[a].mirrored;
      std::size_t b = a + 1;
      while (b < n_ && slots_[b].model == model && slots_[b].mirrored == mirrored) ++b;
      optics::TraceDirections(model, mirrored, b - a, ColumnsFrom(a));
      for (std::size_t i = a; i < b; ++i) {
        Slot& l = slots_[i];
        l.status = l.exact_status = optics::Status(status_[i]);
        if (l.status != optics::Status::ok && l.exact_retry) {
          glm::dvec3 d;
          l.status = optics::TraceWorldDirection(lens(i), optics::Model::paraxial, frame(i),
                                                 Column3(14, i), Column3(17, i), d);
          if (l.status == optics::Status::ok) {
            Out(0)[i] = d.x;
            Out(1)[i] = d.y;
            Out(2)[i] = d.z;
          } else {
            l.status = l.exact_status;
          }
        }
      }
      a = b;
    }
    // Fresnel's factors (eta 0 where none is wanted: FresnelDielectric's 1, dropped by F).
    optics::FresnelColumns(n_, Column(kInputs), Column(kInputs + 1), Out(3));
  }

  // Lens i: what was put, its outcome, its outgoing world direction (where the status is ok).
  const Slot& at(std::size_t i) const { return slots_[i]; }
  glm::dvec3 direction(std::size_t i) const { return {Out(0)[i], Out(1)[i], Out(2)[i]}; }
  // Fresnel's factor at its entry (ShadeGlass's), 0 where not wanted.
  double F(std::size_t i) const { return slots_[i].fresnel ? Out(3)[i] : 0.0; }
  optics::Lens<double> lens(std::size_t i) const {
    return {Column(0)[i], Column(1)[i], Column(2)[i], Column(3)[i], Column(4)[i]};
  }
  optics::LensFrame<double> frame(std::size_t i) const {
    optics::LensFrame<double> f;
    f.u = Column3(5, i);
    f.v = Column3(8, i);
    f.n = Column3(11, i);
    return f;
  }

 private:
  static constexpr int kInputs = 20;
  void Allocate() {
    columns_ = std::make_unique_for_overwrite<double[]>((kInputs + 6) * capacity_);
    status_ = std::make_unique_for_overwrite<std::int64_t[]>(capacity_);
    slots_ = std::make_unique<Slot[]>(capacity_);
  }
  const double* Column(int k) const { return columns_.get() + k * capacity_; }
  glm::dvec3 Column3(int k, std::size_t i) const {
    return {Column(k)[i], Column(k + 1)[i], Column(k + 2)[i]};
  }
  double* Out(int k) const { return columns_.get() + (kInputs + 2 + k) * capacity_; }
  // The columns from lens a on.
  optics::DirectionColumns ColumnsFrom(std::size_t a) const {
    optics::DirectionColumns c;
    const double** in[kInputs] = {&c.rho1, &c.rho2, &c.d,  &c.nu, &c.nu_out, &c.ux, &c.uy,
                                  &c.uz,   &c.vx,   &c.vy, &c.vz, &c.nx,     &c.ny, &c.nz,
                                  &c.ox,   &c.oy,   &c.oz, &c.wx, &c.wy,     &c.wz};
    for (int k = 0; k < kInputs; ++k) *in[k] = Column(k) + a;
    c.out_x = Out(0) + a;
    c.out_y = Out(1) + a;
    c.out_z = Out(2) + a;
    c.status = status_.get() + a;
    return c;
  }

  std::size_t capacity_, n_ = 0;
  // The 20 input columns, Fresnel's cos_i and eta, then the 3 outputs and F.
  std::unique_ptr<double[]> columns_;
  std::unique_ptr<std::int64_t[]> status_;
  std::unique_ptr<Slot[]> slots_;
};

// The lookups of a glass sample in the environment at infinity, left to the caller to make
// (in a batch): the transmitted directions (one per channel with dispersion), the reflected
// one when F > 0, and how they combine (Resolve: ShadeGlass's sum, made there too when it
// looks up itself).
struct DeferredGlass {
  // Where ShadeGlass may leave its lens of spheres to trace with the rest of the row (the
  // caller's RowTracer, as its last lens), or none; whether it did.
  RowTracer* tracer = nullptr;
  bool traced_later = false;
  std::array<glm::vec3, 3> transmitted;
  std::array<const Environment*, 3> transmitted_in{};  // the scene's map, or a pre-mirrored one
  glm::vec3 reflected{0};
  int channels = 1;  // transmitted lookups: 3 with dispersion
  double F = 0;
  bool absorbs = false;
  glm::vec3 transmittance{1};
  // The lookups in order: the transmitted ones, then the reflected one when F > 0.
  int count() const { return channels + (F > 0 ? 1 : 0); }
  glm::vec3 Direction(int i) const { return i < channels ? transmitted[i] : reflected; }
  const Environment* Map(int i, const Environment* scene_map) const {
    return i < channels ? transmitted_in[i] : scene_map;
  }
  // The colour from the radiance L[i] along Direction(i).
  glm::vec3 Resolve(const glm::vec3* L) const {
    glm::vec3 t = channels == 3 ? glm::vec3(L[0].r, L[1].g, L[2].b) : L[0];
    if (absorbs) t *= transmittance;
    return F > 0 ? float(F) * L[channels] + float(1 - F) * t : t;
  }
};

// Shades a glass sample: Fresnel at the entry with the true normal, mixed with the refracted
// lookup through the sample's lens (per channel with dispersion), Beer-Lambert over the lens
// thickness. A sample whose lens or ray does not exist falls back to the straight ray and is
// counted. With a near-field probe both lookups start from a point: the reflected one from the
// entry, the refracted one from the exit point A' of the model (exact: on the second sphere;
// paraxial: Eq. 12's A' on the exit vertex plane; thin and mirror: A on that plane; none and
// fallbacks: the exit surface point, or the entry without one).
// With `defer` (the scene has an environment): where every lookup is in a map at infinity
// (no probe), fills it and returns the sample without its colour, defer->channels > 0;
// otherwise looks up itself and sets defer->channels = 0.
Shaded ShadeGlass(const Scene& scene, const Object& obj, const ObjectSetup& setup,
                  const SurfacePoint& in, const SurfacePoint* out, const glm::dvec3& view,
                  const glm::dvec3& eye, TileCounters& counters,
                  DeferredGlass* defer = nullptr) {
  const Glass& g = *setup.glass;
  const RenderModel model = setup.model;
  Shaded s;
  s.glass = true;
  s.layers = out ? 2 : 1;
  s.depth = float(in.depth);
  s.normal = glm::vec3(in.normal);
  counters.samples++;
  if (defer) defer->traced_later = false;
  const double cos_i = -glm::dot(view, in.normal);
  const glm::dvec3 refl = optics::Reflect(view, in.normal);

  const bool dispersion = g.abbe > 0;
  const std::array<double, 3> iors =
      dispersion ? optics::RgbIndices(g.ior, g.abbe)
                 : std::array<double, 3>{double(g.ior), double(g.ior), double(g.ior)};
  // Absorption's path length: the lens's d once traced; before that (and for fallbacks) the
  // per-object lens's d, or the chord to the exit surface.
  double thickness = g.lens != LensSource::local ? g.object_lens.d
                     : out                       ? glm::length(out->position - in.position)
                                                 : 0.0;
  std::optional<Fallback> failed;
  const glm::dvec3 straight_from = out ? out->position : in.position;
  // Each channel's lookup: from where, along which direction, in which map.
  std::array<glm::dvec3, 3> look_from, look_dir;
  std::array<const std::shared_ptr<const Environment>*, 3> look_env{};
  for (int ch = 0; ch < (dispersion ? 3 : 1); ++ch) {
    glm::dvec3 dir = view, recorded = view, from = straight_from;
    const std::shared_ptr<const Environment>* env_override = nullptr;
    bool decided = false;  // by a thin shell or the quadrics: no lens of spheres to trace
    if (model != RenderModel::none) {
      SampleLens sl;
      std::optional<Fallback> fb;
      if (g.lens == LensSource::local) {
        if (!out) {
          fb = Fallback::no_exit;
        } else {
          // A hollow object crossed twice through convex (or flat) surfaces: a solid part
          // (a stem, a foot), or a wall met near its silhouette, where two spheres would make a
          // solid ball of it while a thin wall refracts the ray into the cavity, to cross it
          // and the wall beyond. Under exact, the quadrics' path tells them apart: one that
          // reaches the cavity's side of its surface crosses the cavity (PointGrid::Enters;
          // measured on the glass of water: 28.0 dB, from 27.4 with a path passing within the
          // cavity points' spacing of it, which took a path beneath the floor up to its corner
          // for a shell; 24.4 from 21.9 with a path whose middle is nearer the cavity than half
          // its length: the tumbler's solid base).
          const bool shell = setup.hollow() && in.curvature >= 0 && out->curvature >= 0;
          // Paraxial and thin at an astigmatic pair: the astigmatic lens where the quadrics
          // have a common normal, else as without principal curvatures; a thin shell told
          // apart as under exact, by the quadrics' path.
          const bool astigmatic = UsesAstigmaticLens(model, in, *out);
          std::optional<optics::QuadricTraced<double>> q;
          if ((model == RenderModel::exact && in.principal && out->principal &&
               (shell || Astigmatic(in) || Astigmatic(*out))) ||
              (astigmatic && shell)) {
            const optics::Extent<double> box = ExtentOf(setup, setup);
            q = optics::TraceQuadrics(QuadricAt(in), QuadricAt(*out), 1.0, double(iors[ch]), 1.0,
                                      eye, view, kGuidedBounces, &box);
          }
          const bool ok = q && q->status == optics::Status::ok;
          bool thin_shell =
              shell &&
              (!ok || setup.cavity->Enters(q->entry, q->origin, 2 * setup.cavity_spacing));
          std::optional<AstigmaticTraced> a;
          if (astigmatic && !thin_shell) {
            a = TraceAstigmatic(in, *out, model, 1.0, iors[ch], 1.0, eye, view,
                                model == RenderModel::paraxial);
            thin_shell = shell && !a;
          }
          if (thin_shell) {
            if (ch == 0) counters.Count(Fallback::thin_shell);
            from = out->position;
            decided = true;
            if (ok && model == RenderModel::exact) {
              if (const auto t = GuidedThroughWall(setup, in, q->path, double(iors[ch]), eye,
                                                   view)) {
                dir = recorded = t->direction;
                from = t->origin;
                thickness = t->path;
              }
            }
          } else if (q && model == RenderModel::exact) {
            if (ch == 0) counters.Count(Fallback::quadric);
            if (ok) {
              dir = recorded = q->direction;
              from = q->origin;
              thickness = q->path;
              s.lens = glm::vec3(float(thickness), float(in.curvature), float(-out->curvature));
            } else {
              fb = FromStatus(q->status);
            }
            decided = true;
          } else if (a) {
            if (ch == 0) counters.Count(Fallback::quadric);
            if (!a->failed) {
              dir = recorded = a->t.direction;
              from = a->t.origin;
              thickness = a->d;
              s.lens = a->lens;
            } else {
              fb = a->failed;
            }
            decided = true;
          } else {
            // (The lens's degenerate cases counted once per sample, not per wavelength.)
            fb = LocalLens(in, *out, view, iors[ch], sl, ch == 0 ? &counters : nullptr);
          }
        }
      } else {
        const ObjectLens& ol = g.object_lens;
        sl.lens = {ol.rho1, ol.rho2, ol.d, iors[ch], 1.0};
        sl.frame = setup.object_frame;
      }
      if (!fb && !decided) {
        // Procedure 11 for an object's lens: the reflected ray looked up in the pre-mirrored
        // map.
        const bool mirrored = model == RenderModel::mirror && g.lens != LensSource::local &&
                              obj.mirrored_environment && !obj.probe;
        if (mirrored) env_override = &obj.mirrored_environment;
        if (defer && defer->tracer && !obj.probe && !dispersion) {
          // Traced with the rest of the row (RowTracer).
          defer->traced_later = true;
          defer->tracer->Put(
              sl.lens, sl.frame, sl.frame.ToLensPoint(eye), view,
              {ToOptics(model), mirrored,
               model == RenderModel::exact && g.lens != LensSource::local, thickness, g.fresnel},
              cos_i, double(g.ior));
        } else {
          // The outgoing direction alone (TraceWorldDirection, the same bits as TraceWorld's),
          // the exit point too where a probe reads it.
          optics::Traced<double> t;
          auto trace = [&](optics::Model m) {
            if (obj.probe) {
              t = optics::TraceWorld(sl.lens, m, sl.frame, optics::Ray<double>{eye, view});
            } else {
              t.status = optics::TraceWorldDirection(sl.lens, m, sl.frame,
                                                     sl.frame.ToLensPoint(eye), view,
                                                     t.direction, mirrored);
            }
          };
          trace(ToOptics(model));
          if (t.status != optics::Status::ok && model == RenderModel::exact &&
              g.lens != LensSource::local) {
            // An object's one lens: where the ray misses its spheres or reflects totally, the
            // paraxial matrix of the same lens (Eq. 12) still has a ray; counted.
            const optics::Status exact = t.status;
            trace(optics::Model::paraxial);
            if (t.status == optics::Status::ok)
              counters.Count(FromStatus(exact));
            else
              t.status = exact;
          }
          if (t.status == optics::Status::ok) {
            dir = t.direction;
            // (The exit point only where a probe reads it.)
            if (obj.probe) from = model == RenderModel::exact ? ExitOnSecondSphere(sl, t) : t.origin;
            // Recorded: the refracted direction, s' = M_n r even when the lookup used r.
            recorded = env_override ? optics::MirrorAboutAxis(sl.frame.n, dir) : dir;
            thickness = sl.lens.d;
            s.lens = glm::vec3(float(sl.lens.d), float(sl.lens.rho1), float(sl.lens.rho2));
          } else {
            fb = FromStatus(t.status);
            env_override = nullptr;
          }
        }
      }
      if (fb && *fb != Fallback::flat && *fb != Fallback::concentric) failed = fb;
    }
    look_from[ch] = from;
    look_dir[ch] = dir;
    look_env[ch] = env_override;
    if (!dispersion || ch == 1) s.direction = glm::vec3(recorded);
  }
  if (failed) {
    counters.Count(*failed);
    s.fell_back = true;
  }
  // The lookups and how they combine, made here or left to the caller.
  DeferredGlass own;
  DeferredGlass& dg = defer ? *defer : own;  // (filled in place: a copy a sample showed)
  dg.channels = dispersion ? 3 : 1;
  for (int ch = 0; ch < dg.channels; ++ch) {
    dg.transmitted[ch] = glm::vec3(look_dir[ch]);
    dg.transmitted_in[ch] = look_env[ch] ? look_env[ch]->get() : scene.environment.get();
  }
  dg.reflected = glm::vec3(refl);
  // Fresnel's factor, here or with the row's lenses for a lens it traces (RowTracer::F).
  const double F = g.fresnel && !dg.traced_later
                       ? optics::FresnelDielectric(cos_i, double(g.ior))
                       : 0.0;
  dg.F = F;
  // Beer-Lambert over the thickness (scene::Absorption, as the reference's).
  dg.absorbs = setup.absorption.absorbs;
  if (dg.absorbs && !dg.traced_later) dg.transmittance = setup.absorption.Transmittance(thickness);
  if (defer && !obj.probe) return s;
  // (The near field traces the double directions.) The reflected lookup only when it carries
  // weight (Fresnel off: one lookup, as a mirror).
  glm::vec3 L[4] = {};
  for (int ch = 0; ch < dg.channels; ++ch)
    L[ch] = look_env[ch] ? (*look_env[ch])->Lookup(glm::vec3(look_dir[ch]))
                         : NearFieldRadiance(scene, obj, look_from[ch], look_dir[ch], counters);
  if (F > 0) L[dg.channels] = NearFieldRadiance(scene, obj, in.position, refl, counters);
  s.color = dg.Resolve(L);
  if (defer) defer->channels = 0;  // (looked up here)
  return s;
}

// What the traced lens decides of its sample, as ShadeGlass would have: the transmitted
// direction (the straight ray where none traced, counted), the recorded direction, the lens AOV
// and Beer-Lambert's path.
void FinishTrace(const RowTracer& tracer, std::size_t i, DeferredGlass& dg, Shaded& s,
                 const Environment* scene_map, const ObjectSetup& setup,
                 TileCounters& counters) {
  const RowTracer::Slot& l = tracer.at(i);
  dg.F = tracer.F(i);
  double thickness = l.fallback_thickness;
  if (l.status == optics::Status::ok) {
    if (l.exact_status != optics::Status::ok) counters.Count(FromStatus(l.exact_status));
    const glm::dvec3 direction = tracer.direction(i);
    const optics::Lens<double> lens = tracer.lens(i);
    dg.transmitted[0] = glm::vec3(direction);
    // Recorded: the refracted direction, s' = M_n r even when the lookup used r.
    s.direction = glm::vec3(
        l.mirrored ? optics::MirrorAboutAxis(tracer.frame(i).n, direction) : direction);
    thickness = lens.d;
    s.lens = glm::vec3(float(lens.d), float(lens.rho1), float(lens.rho2));
  } else {
    // (ShadeGlass left the straight ray in transmitted and direction.)
    counters.Count(FromStatus(l.status));
    s.fell_back = true;
    dg.transmitted_in[0] = scene_map;
  }
  if (dg.absorbs) dg.transmittance = setup.absorption.Transmittance(thickness);
}

// A peeled glass surface along the view ray: its point, its object, and whether the ray leaves
// the object there (a back face).
struct Layer {
  SurfacePoint sp;
  std::uint32_t object = 0;
  bool back = false;
};

// The glass objects a ray is inside, innermost last (the reference's medium stack): a front
// face enters its object, a back face leaves it.
struct Media {
  std::array<std::uint32_t, kMaxLayers> object{};
  int size = 0;
  void Cross(std::uint32_t o, bool back) {
    int at = size - 1;
    while (at >= 0 && object[at] != o) --at;
    if (back && at >= 0) {
      for (int j = at; j + 1 < size; ++j) object[j] = object[j + 1];
      --size;
    } else if (!back && at < 0 && size < kMaxLayers) {
      object[size++] = o;
    }
  }
  // The index around the ray: the innermost object's (channel ch of `iors`), 1 outside.
  double Index(const std::vector<ObjectSetup>& setup, int ch) const {
    if (size == 0) return 1.0;
    const Glass& g = *setup[object[size - 1]].glass;
    return g.abbe > 0 ? optics::RgbIndices(g.ior, g.abbe)[ch] : double(g.ior);
  }
  const scene::Absorption* Absorbing(const std::vector<ObjectSetup>& setup) const {
    if (size == 0) return nullptr;
    const scene::Absorption& a = setup[object[size - 1]].absorption;
    return a.absorbs ? &a : nullptr;
  }
};

// One lens of a series, from the ray (o, dir) between the media nu_before | nu | nu_after: at
// the quadrics (TraceSeriesQuadrics) or through the spheres' lens with the object's model.
// `failed` when the lens does not exist or does not trace; else the outgoing ray, the length
// inside (the lens's d for the spheres), whether it left back through the entry, and the lens
// AOV's (d, rho1, rho2). Degenerate cases counted in `counters` unless null.
struct SeriesElement {
  std::optional<Fallback> failed;
  glm::dvec3 origin{0}, direction{0};
  double path = 0;
  bool back = false;
  glm::vec3 lens{0};
};

SeriesElement TraceSeriesElement(const SurfacePoint& a, const SurfacePoint& b, RenderModel model,
                                 double nu_before, double nu, double nu_after,
                                 const glm::dvec3& o, const glm::dvec3& dir,
                                 TileCounters* counters, bool hollow,
                                 const optics::Extent<double>& extent) {
  SeriesElement e;
  if (const auto q = TraceSeriesQuadrics(a, b, model, nu_before, nu, nu_after, o, dir, &extent)) {
    if (counters) counters->Count(Fallback::quadric);
    if (q->status != optics::Status::ok) {
      e.failed = FromStatus(q->status);
      return e;
    }
    e.origin = q->origin;
    e.direction = q->direction;
    e.path = q->path;
    e.back = q->back;
    e.lens = glm::vec3(float(glm::length(q->origin - q->entry)), float(a.curvature),
                       float(-b.curvature));
    return e;
  }
  // (Paraxial: radial at a hollow object's walls; along the ray through a solid, whose far
  // vertex plane can lie beyond the next surface: on the glass of water 11.3 degrees against
  // 12.8 radial.)
  if (const auto t = UsesAstigmaticLens(model, a, b)
                         ? TraceAstigmatic(a, b, model, nu_before, nu, nu_after, o, dir,
                                           model == RenderModel::paraxial && hollow)
                         : std::nullopt) {
    if (counters) counters->Count(Fallback::quadric);
    e.failed = t->failed;
    e.origin = t->t.origin;
    e.direction = t->t.direction;
    e.path = t->d;
    e.lens = t->lens;
    return e;
  }
  SampleLens sl;
  e.failed = LocalLens(a, b, dir, nu, sl, counters,
                       model == RenderModel::exact || model == RenderModel::paraxial);
  if (e.failed) return e;
  const optics::Traced<double> t =
      optics::TraceElementWorld(sl.lens.rho1, sl.lens.rho2, sl.lens.d, nu_before, nu, nu_after,
                                ToOptics(model), sl.frame, optics::Ray<double>{o, dir});
  if (t.status != optics::Status::ok) {
    e.failed = FromStatus(t.status);
    return e;
  }
  e.origin = model == RenderModel::exact ? ExitOnSecondSphere(sl, t) : t.origin;
  e.direction = t.direction;
  e.path = sl.lens.d;
  e.lens = glm::vec3(float(sl.lens.d), float(sl.lens.rho1), float(sl.lens.rho2));
  return e;
}

// Shades a glass sample whose view ray crosses a series of glass surfaces (hollow, nested or
// stacked glass; Fig. 9, "approximation as a series of lenses"): the surfaces taken two by two
// as lenses (the lattice of lenses' osculating spheres at the peeled points, the axis through
// their centres, d between the vertices along it), each between the media on its two sides,
// traced with its object's model (TraceElementWorld), the outgoing ray of one the incident ray
// of the next; an odd last surface refracts on its own (Snell at the peeled point). Fresnel at
// the entry, as for one lens; Beer-Lambert over each lens's d and the chords of the gaps; the
// last exit point is where the near-field lookup starts. A lens after the first whose
// object the bent ray misses altogether is passed by. A lens that does not exist or does not
// trace falls the whole sample back to the straight ray, counted (measured better than
// falling back lens by lens: on the glass of water, the straight ray per failed lens gave a
// mean angle of 15.3 degrees, the wedge of its tangent planes 16.7, the whole sample 13.7).
Shaded ShadeSeries(const Scene& scene, const std::vector<ObjectSetup>& setup,
                   std::span<const Layer> layers, const glm::dvec3& view, const glm::dvec3& eye,
                   TileCounters& counters) {
  const Layer& entry = layers[0];
  const Object& obj = scene.objects[entry.object];
  const Glass& g = *setup[entry.object].glass;
  Shaded s;
  s.glass = true;
  s.layers = int(layers.size());
  s.depth = float(entry.sp.depth);
  s.normal = glm::vec3(entry.sp.normal);
  counters.samples++;
  const double F = g.fresnel ? optics::FresnelDielectric(-glm::dot(view, entry.sp.normal),
                                                         double(g.ior))
                             : 0.0;
  bool dispersion = false;
  for (const Layer& l : layers) dispersion = dispersion || setup[l.object].glass->abbe > 0;
  glm::vec3 transmitted(0);
  std::optional<Fallback> failed;
  for (int ch = 0; ch < (dispersion ? 3 : 1); ++ch) {
    const int index_ch = dispersion ? ch : 1;
    glm::dvec3 o = eye, dir = view;
    glm::vec3 T(1.0f);
    Media media;
    std::optional<Fallback> fb;
    std::uint32_t last = entry.object;  // the object the ray left last: its probe looks it up
    // The walls crossed so far into a cavity (a hollow object's front face, then its back
    // face), with the indices outside, inside and in the cavity.
    struct Wall {
      std::size_t at;
      double outside, glass, cavity;
    };
    std::array<Wall, kMaxLayers / 2> walls;
    int wall_count = 0;
    for (std::size_t i = 0; i < layers.size() && !fb;) {
      const Layer& a = layers[i];
      const double n_before = media.Index(setup, index_ch);
      media.Cross(a.object, a.back);
      const double n_in = media.Index(setup, index_ch);
      const scene::Absorption* inside = media.Absorbing(setup);
      if (i + 1 == layers.size()) {
        // A surface on its own: Snell at the peeled point with its normal facing the ray.
        const glm::dvec3 nf = glm::dot(a.sp.normal, dir) < 0 ? a.sp.normal : -a.sp.normal;
        const optics::Interaction<double> r = optics::Refract(dir * n_before, nf, n_before, n_in);
        if (r.status != optics::Status::ok) {
          fb = FromStatus(r.status);
          break;
        }
        o = a.sp.position;
        dir = glm::normalize(r.s);
        last = a.object;
        ++i;
        continue;
      }
      const Layer& b = layers[i + 1];
      media.Cross(b.object, b.back);
      const double n_after = media.Index(setup, index_ch);
      const SeriesElement e = TraceSeriesElement(a.sp, b.sp, setup[a.object].model, n_before,
                                                 n_in, n_after, o, dir,
                                                 ch == 0 ? &counters : nullptr,
                                                 setup[a.object].hollow(),
                                                 ExtentOf(setup[a.object], setup[b.object]));
      if (e.failed) {
        if (*e.failed == Fallback::miss && i > 0 && a.object == b.object && !a.back && b.back) {
          // The bent ray passes by a whole object the straight view ray met (its entry and
          // exit crossed on the media stack: as before it).
          i += 2;
          continue;
        }
        fb = e.failed;
        break;
      }
      if (i == 0) s.lens = e.lens;
      if (inside) T *= inside->Transmittance(e.path);
      o = e.origin;
      dir = e.direction;
      last = b.object;
      // Guided back out through the entry surface: what the view ray met beyond is not on this
      // ray's way. What is: the far side of the walls around it, those crossed into their
      // cavity before it whose bounding box holds where it left (a tumbler around its water),
      // innermost first, each through its quadrics' far sides (the inner one into the glass,
      // the outer one out of it). A wall the ray does not meet so is passed by.
      if (e.back) {
        for (int w = wall_count - 1; w >= 0; --w) {
          const Wall& wall = walls[w];
          const Layer& outer = layers[wall.at];
          const Layer& inner = layers[wall.at + 1];
          const ObjectSetup& os = setup[outer.object];
          if (os.model != RenderModel::exact || !outer.sp.principal || !inner.sp.principal ||
              glm::any(glm::lessThan(o, os.lo)) || glm::any(glm::greaterThan(o, os.hi)))
            continue;
          const optics::Extent<double> box = ExtentOf(os, os);
          const optics::QuadricTraced<double> q =
              optics::TraceQuadrics(QuadricAt(inner.sp), QuadricAt(outer.sp), wall.cavity,
                                    wall.glass, wall.outside, o, dir, 0, &box);
          if (q.status != optics::Status::ok || q.back) continue;
          if (const scene::Absorption& ab = os.absorption; ab.absorbs)
            T *= ab.Transmittance(q.path);
          o = q.origin;
          dir = q.direction;
          last = outer.object;
        }
        break;
      }
      if (a.object == b.object && !a.back && b.back && setup[a.object].hollow() &&
          wall_count < int(walls.size()))
        walls[wall_count++] = {i, n_before, n_in, n_after};
      i += 2;
      // The gap to the next lens, in the medium between (a chord of the view ray).
      if (i < layers.size())
        if (const scene::Absorption* gap = media.Absorbing(setup))
          T *= gap->Transmittance(glm::length(layers[i].sp.position - b.sp.position));
    }
    if (fb) {
      if (*fb != Fallback::flat && *fb != Fallback::concentric) failed = fb;
      o = eye;
      dir = view;
      T = glm::vec3(1.0f);
    }
    const glm::vec3 L = T * NearFieldRadiance(scene, scene.objects[fb ? entry.object : last], o,
                                              dir, counters);
    if (dispersion) transmitted[ch] = L[ch];
    else transmitted = L;
    if (!dispersion || ch == 1) s.direction = glm::vec3(dir);
  }
  if (failed) {
    counters.Count(*failed);
    s.fell_back = true;
  }
  const glm::dvec3 refl = optics::Reflect(view, entry.sp.normal);
  s.color = F > 0 ? float(F) * NearFieldRadiance(scene, obj, entry.sp.position, refl, counters) +
                        float(1 - F) * transmitted
                  : transmitted;
  return s;
}

// Triangles binned to tiles: per tile, the indices into Geometry::tris, in scene order.
using Bins = std::vector<std::vector<std::uint32_t>>;

// Bins in parallel (tile-local order = global order): chunks of triangles count their entries
// per tile, prefix sums over the chunks give each chunk its slots in every bin, then the chunks
// fill them. (Counts are capped at 2^26 entries: with very many tiles the chunks grow, down to
// one.)
Bins BinTriangles(const Geometry& geo, const TileGrid& grid) {
  const int tile_count = grid.count(), ts = grid.size;
  const Region& region = grid.region;
  Bins bins(tile_count);
  const std::size_t nt = geo.tris.size();
  std::size_t chunk = 16384;
  while (chunk < nt && ((nt + chunk - 1) / chunk) * std::size_t(tile_count) > (1u << 26))
    chunk *= 2;
  const std::size_t chunks = std::max<std::size_t>(1, (nt + chunk - 1) / chunk);
  std::vector<std::uint32_t> slot(chunks * std::size_t(tile_count), 0);
  // Visits the tiles triangle i overlaps.
  auto for_tiles = [&](std::size_t i, auto&& visit) {
    const PixelBox& e = geo.boxes[i];
    const int x0 = std::max(e.min_x, region.x0), x1 = std::min(e.max_x, region.x1 - 1);
    const int y0 = std::max(e.min_y, region.y0), y1 = std::min(e.max_y, region.y1 - 1);
    if (x0 > x1 || y0 > y1) return;
    for (int ty = (y0 - region.y0) / ts; ty <= (y1 - region.y0) / ts; ++ty)
      for (int tx = (x0 - region.x0) / ts; tx <= (x1 - region.x0) / ts; ++tx)
        visit(ty * grid.columns + tx);
  };
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* count = slot.data() + c * tile_count;
    for (std::size_t i = c * chunk; i < std::min(nt, (c + 1) * chunk); ++i)
      for_tiles(i, [&](int tile) { ++count[tile]; });
  });
  tbb::parallel_for(0, tile_count, [&](int tile) {
    std::uint32_t total = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::uint32_t n = slot[c * tile_count + tile];
      slot[c * tile_count + tile] = total;  // the chunk's first slot in this bin
      total += n;
    }
    bins[tile].resize(total);
  });
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    std::uint32_t* next = slot.data() + c * tile_count;
    for (std::size_t i = c * chunk; i < std::min(nt, (c + 1) * chunk); ++i)
      for_tiles(i, [&](int tile) { bins[tile][next[tile]++] = std::uint32_t(i); });
  });
  return bins;
}


// Which objects are glass, under which model, with which lens. Errors: a per-object lens
// whose axis is zero or not finite, the raytrace model (the reference's).
Expected<std::vector<ObjectSetup>> SetupObjects(const Scene& scene,
                                                const RenderSettings& settings) {
  std::vector<ObjectSetup> setup(scene.objects.size());
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& obj = scene.objects[o];
    ObjectSetup& os = setup[o];
    os.model = settings.model;
    // (With the uv AOV every mesh with texture coordinates interpolates them.)
    os.textured = TextureOf(obj.material) != nullptr || (settings.aov_uv && obj.mesh.has_uvs());
    os.mirror = std::get_if<scene::Mirror>(&obj.material);
    const Glass* g = os.glass = std::get_if<Glass>(&obj.material);
    if (!g) continue;
    os.model = g->model.value_or(settings.model);
    os.absorption = scene::Absorption::Of(*g);
    if (const mesh::Bounds b = mesh::ComputeBounds(obj.mesh); !b.empty()) {
      os.lo = b.lo;
      os.hi = b.hi;
    }
    // (With a probe, `none` starts its lookup from the exit point.)
    os.needs_exit = g->lens == LensSource::local ||
                    (os.model == RenderModel::none && (os.absorption.absorbs || obj.probe));
    const bool principal = g->lens == LensSource::local &&
                           obj.principal.size() == obj.mesh.positions.size();
    os.quadrics = os.model == RenderModel::exact && principal;
    os.object = &obj;
    os.principal = os.quadrics || ((os.model == RenderModel::paraxial ||
                                    os.model == RenderModel::thin) &&
                                   principal && AnyAstigmatic(obj));
    if (g->lens == LensSource::local) {
      if (obj.cavity_searched) {
        os.cavity = obj.cavity;
      } else if (mesh::SurfaceSamples c = mesh::CavitySurface(obj.mesh, obj.curvature);
                 !c.empty()) {
        os.cavity = std::make_shared<mesh::PointGrid>(std::move(c));
      }
      os.cavity_spacing = mesh::CavitySpacing(glm::length(os.hi - os.lo));
    }
    if (g->lens != LensSource::local) {
      const ObjectLens& ol = g->object_lens;
      auto frame = optics::LensFrame<double>::Make(ol.axis, ol.vertex);
      if (!frame)
        return Error{"object \"" + obj.name + "\": its lens axis is zero or not finite"};
      os.object_frame = *frame;
    }
    if (os.model == RenderModel::raytrace)
      return Error{"object \"" + obj.name +
                   "\": the raytrace model is rendered by the reference renderer, not the "
                   "rasterizer"};
  }
  // The vertex grids, for the objects at quadrics whose bent rays meet surfaces away from the
  // view ray's: hollow, astigmatic, or with other glass (a series), not a lone convex solid.
  int glass_objects = 0;
  for (const ObjectSetup& os : setup) glass_objects += os.glass != nullptr;
  for (ObjectSetup& os : setup) {
    if (!os.quadrics) continue;
    const Object& obj = *os.object;
    if (!os.hollow() && glass_objects < 2 && !AnyAstigmatic(obj)) continue;
    os.vertices = std::make_shared<mesh::PointGrid>(obj.mesh.positions);
    double shortest = 0, longest = 0;
    for (const auto& f : obj.mesh.faces) {
      double lo = std::numeric_limits<double>::infinity(), hi = 0;
      for (int k = 0; k < 3; ++k) {
        const double e =
            glm::length(obj.mesh.positions[f[(k + 1) % 3]] - obj.mesh.positions[f[k]]);
        lo = std::min(lo, e);
        hi = std::max(hi, e);
      }
      shortest += lo;
      longest += hi;
    }
    const double nf = std::max<double>(1, double(obj.mesh.faces.size()));
    os.edge = shortest / nf;
    os.reach = 1.5 * longest / nf;
  }
  return setup;
}

// Which objects are rasterized without their back faces: solids (scene::Object::solid) that
// read no exit layer (opaque, or glass with its own lens), seen from outside. Every sample a
// solid's back face covers, a nearer front face covers too: under the fill rule a closed
// surface's front and back faces cover each sample equally often, and the first met from
// outside is a front face. Outside: farther from the bounding box than twice the near plane's
// farthest corner, so that no clipping opens the solid.
std::vector<std::uint8_t> CullBackFaces(const Scene& scene,
                                        const std::vector<ObjectSetup>& objects,
                                        const CameraFrame& cam) {
  std::vector<std::uint8_t> cull(scene.objects.size(), 0);
  const double near_reach =
      cam.near * std::sqrt(1 + cam.tan_half_x * cam.tan_half_x + cam.tan_half_y * cam.tan_half_y);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& obj = scene.objects[o];
    if (!obj.solid || objects[o].needs_exit) continue;
    const mesh::Bounds b = mesh::ComputeBounds(obj.mesh);
    if (b.empty()) continue;
    const glm::dvec3 gap = glm::max(glm::max(b.lo - cam.position, cam.position - b.hi), 0.0);
    cull[o] = glm::length(gap) > 2 * near_reach;
  }
  return cull;
}

// How many of a sample's peeled layers form one series: up to where the ray is back in the
// open and the next surface belongs to another object whose bounding box does not meet the
// last one's, unless both are exact at quadrics (ObjectSetup::quadrics). Glass standing apart
// (two balls in a row) is otherwise not a series: the bent ray leaving the first need not meet
// the second where the straight view ray does, the lens of the second's spheres is traced
// near its vertices, and what lies beyond the first is the near field's (its probe); measured
// on two balls in a row, the series is worse there for paraxial (27.9 degrees against 22.4)
// and exact at spheres (19.5 against 13.0). Nested glass (water in a glass) stays one series.
int ContiguousLayers(const Geometry& geo, const std::vector<ObjectSetup>& setup,
                     const std::int32_t* layer, int count) {
  if (count <= 2) return count;  // (an entry, then at most one surface: nothing to cut)
  Media media;
  for (int j = 0; j + 1 < count; ++j) {
    const ScreenTri& t = *geo.tris[layer[j]];
    media.Cross(t.object, t.back_facing);
    const std::uint32_t next = geo.tris[layer[j + 1]]->object;
    if (media.size > 0 || next == t.object) continue;
    const ObjectSetup &a = setup[t.object], &b = setup[next];
    const bool apart = glm::any(glm::lessThan(a.hi, b.lo)) || glm::any(glm::lessThan(b.hi, a.lo));
    if (apart && !(a.quadrics && b.quadrics)) return j + 1;
  }
  return count;
}

// Lookups in maps at infinity queued by a pixel row's samples, then made in one batch per map
// (Environment::LookupMany: the same values as one by one). A row has few maps: the scene's,
// and the pre-mirrored maps of Procedure 11.
class RowLookups {
 public:
  // Queues a lookup of `dir` in `map`; the handle reads its radiance after Run.
  std::uint64_t Add(const Environment* map, const glm::vec3& dir) {
    std::size_t b = 0;
    while (b < used_ && batches_[b].map != map) ++b;
    if (b == used_) {
      if (used_ == batches_.size()) batches_.emplace_back();
      batches_[used_].map = map;
      batches_[used_].values.clear();
      ++used_;
    }
    std::vector<glm::vec3>& v = batches_[b].values;
    v.push_back(dir);
    return std::uint64_t(b) << 32 | std::uint64_t(v.size() - 1);
  }
  void Run() {
    for (std::size_t b = 0; b < used_; ++b) {
      std::vector<glm::vec3>& v = batches_[b].values;
      batches_[b].map->LookupMany(v.data(), int(v.size()), v.data());
    }
  }
  const glm::vec3& Radiance(std::uint64_t handle) const {
    return batches_[handle >> 32].values[handle & 0xFFFFFFFFu];
  }
  void Clear() { used_ = 0; }

 private:
  struct Batch {
    const Environment* map = nullptr;
    std::vector<glm::vec3> values;  // the directions, then the radiance along them
  };
  std::vector<Batch> batches_;
  std::size_t used_ = 0;
};

// One render's tiles: every sample keeps its nearest surface (and, behind glass, the exit),
// then is shaded and summed into its pixel.
struct TileRasterizer {
  const Scene& scene;
  const RenderSettings& settings;
  const CameraFrame& cam;
  const std::vector<ObjectSetup>& objects;
  const Geometry& geo;
  const Bins& bins;
  bool any_exit = false;
  int layers = 2;  // peeled glass surfaces kept per sample (with any_exit)
  Frame& frame;

  void operator()(int tile, const Region& b, TileCounters* counters) const;
};

void TileRasterizer::operator()(int tile, const Region& b, TileCounters* tile_counters) const {
  TileCounters unused;  // (null: nothing in this render counts)
  TileCounters* counters = tile_counters ? tile_counters : &unused;
  const int spp = settings.spp;
  const int px0 = b.x0, py0 = b.y0, px1 = b.x1, py1 = b.y1;
  const int tw = b.width(), th = b.height();
  const std::size_t n = std::size_t(tw) * th * spp;
  // Per-sample fixed-point positions, nearest 1/w and triangle.
  std::vector<std::int64_t> sxf(n), syf(n);
  std::vector<double> best(n, 0.0);
  std::vector<std::int32_t> hit(n, -1);
  SamplePositions(px0, py0, px1, py1, spp, sxf.data(), syf.data());
  // Visits every covered sample of triangle t in this tile with its 1/w.
  auto raster = [&](const ScreenTri& t, auto&& visit) {
    const int x0 = std::max(t.edges.min_x, px0), x1 = std::min(t.edges.max_x, px1 - 1);
    const int y0 = std::max(t.edges.min_y, py0), y1 = std::min(t.edges.max_y, py1 - 1);
    const double inv_area = 1.0 / double(t.edges.area2);
    // A row of the box at a time: its samples are consecutive, tested up to 64 at once
    // (CoverageMask), the covered ones visited in order.
    const std::size_t span = std::size_t(x1 - x0 + 1) * spp;
    for (int y = y0; y <= y1 && x0 <= x1; ++y) {
      const std::size_t row_k = (std::size_t(y - py0) * tw + (x0 - px0)) * spp;
      for (std::size_t c = 0; c < span; c += 64) {
        const int len = int(std::min<std::size_t>(64, span - c));
        std::uint64_t mask = CoverageMask(t.edges, &sxf[row_k + c], &syf[row_k + c], len);
        while (mask) {
          const std::size_t k = row_k + c + std::size_t(std::countr_zero(mask));
          mask &= mask - 1;
          const std::array<std::int64_t, 3> e = EdgeValues(t.edges, sxf[k], syf[k]);
          visit(k, (double(e[0]) * t.inv_w[0] + double(e[1]) * t.inv_w[1] +
                    double(e[2]) * t.inv_w[2]) *
                       inv_area);
        }
      }
    }
  };
  // Layer 1: the nearest surface (strictly nearer wins: ties keep the earlier triangle). With
  // glass that peels, also which of the tile's triangles lie behind another somewhere: the
  // others are the nearest wherever they cover, so peeling them would add nothing.
  const std::vector<std::uint32_t>& tris = bins[tile];
  std::vector<std::uint8_t> behind(any_exit ? tris.size() : 0);
  std::vector<std::uint32_t> hit_at(any_exit ? n : 0);  // hit's index in `tris`
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const std::uint32_t ti = tris[i];
    raster(*geo.tris[ti], [&](std::size_t k, double iw) {
      if (iw > best[k]) {
        if (any_exit) {
          if (hit[k] >= 0) behind[hit_at[k]] = 1;
          hit_at[k] = std::uint32_t(i);
        }
        best[k] = iw;
        hit[k] = std::int32_t(ti);
      } else if (any_exit) {
        behind[i] = 1;
      }
    });
  }
  // Further layers, only with glass that reads them: where the nearest surface is the front
  // face of such a glass, the glass surfaces behind it along the view ray (depth peeling: the
  // `layers` nearest, the entry first, in depth order; ties keep the earlier triangle). The
  // entry's exit is the first back face of the same object among them.
  const int K = layers;
  // (Entries past peel_count are never read: left uninitialised, not cleared per tile.)
  std::unique_ptr<double[]> peel_iw;
  std::unique_ptr<std::int32_t[]> peel_tri;
  std::vector<std::uint8_t> peel_count, peel_cut;
  if (any_exit) {
    peel_iw = std::make_unique_for_overwrite<double[]>(n * K);
    peel_tri = std::make_unique_for_overwrite<std::int32_t[]>(n * K);
    peel_count.assign(n, 0);
    peel_cut.assign(n, 0);
    for (std::size_t i = 0; i < tris.size(); ++i) {
      const std::uint32_t ti = tris[i];
      const ScreenTri& t = *geo.tris[ti];
      if (!behind[i] || !objects[t.object].needs_exit) continue;
      raster(t, [&](std::size_t k, double iw) {
        int c = peel_count[k];
        if (hit[k] < 0 || !(iw < best[k])) return;
        double* ws = &peel_iw[k * K];
        std::int32_t* ts = &peel_tri[k * K];
        if (c == 0) {
          // The entry, at the first surface behind it (a sample without one shades as a
          // lone entry, as with a count of 1): the nearest, a front face of such glass.
          const ScreenTri& h = *geo.tris[hit[k]];
          if (h.back_facing || !objects[h.object].needs_exit) return;
          ws[0] = best[k];
          ts[0] = hit[k];
          c = 1;
        }
        // Insert after every entry at least as near (ties: the earlier triangle first).
        int at = c;
        while (at > 1 && ws[at - 1] < iw) --at;
        if (at == K) {
          peel_cut[k] = 1;
          return;
        }
        if (c == K) peel_cut[k] = 1;
        for (int j = std::min(c, K - 1); j > at; --j) {
          ws[j] = ws[j - 1];
          ts[j] = ts[j - 1];
        }
        ws[at] = iw;
        ts[at] = std::int32_t(ti);
        peel_count[k] = std::uint8_t(std::min(c + 1, K));
      });
    }
  }
  // The unit view rays of every sample.
  std::unique_ptr<double[]> vx = std::make_unique_for_overwrite<double[]>(n),
                            vy = std::make_unique_for_overwrite<double[]>(n),
                            vz = std::make_unique_for_overwrite<double[]>(n);
  ViewRays(cam, sxf.data(), syf.data(), n, vx.get(), vy.get(), vz.get());
  const Environment* env = scene.environment.get();
  if (tris.empty()) {
    // Nothing in the tile: every sample sees the environment (a batch of lookups a row).
    const std::size_t row = std::size_t(tw) * spp;
    std::vector<glm::vec3> L(env ? row : 0);
    for (int y = 0; y < th; ++y) {
      if (env) {
        for (std::size_t j = 0; j < row; ++j) {
          const std::size_t k = std::size_t(y) * row + j;
          L[j] = glm::vec3(glm::dvec3(vx[k], vy[k], vz[k]));
        }
        env->LookupMany(L.data(), int(row), L.data());
      }
      for (int x = 0; x < tw; ++x) {
        PixelAccumulator pixel;
        for (int s = 0; env && s < spp; ++s) pixel.AddRadiance(L[std::size_t(x) * spp + s]);
        pixel.Store(settings, frame, px0 + x, py0 + y);
      }
    }
    return;
  }
  // Shade and resolve, a pixel row at a time: the row's samples are shaded in order, the
  // lookups in maps at infinity that their colours wait for (the background, a mirror's
  // reflection, glass without a probe) made in one batch per map (RowLookups), then the row's
  // pixels summed in sample order.
  const double spacing = SampleSpacing(spp);
  const std::size_t row = std::size_t(tw) * spp;
  struct RowSample {
    Shaded sh;
    glm::dvec2 uv{0};
    bool background = false, has_uv = false;
    // Its colour waits for: one lookup it multiplies (`tinted`), or a glass's (`glass`).
    bool tinted = false;
    std::array<std::uint64_t, 4> lookup{};
    DeferredGlass glass;
  };
  // The row's lenses left to trace (RowTracer) and their samples.
  RowTracer tracer(row);
  std::vector<std::uint32_t> later_of(row);
  std::vector<RowSample> samples(row);
  for (RowSample& rs : samples) rs.glass.tracer = &tracer;
  RowLookups lookups;
  PlaneCache plane_cache;
  for (int y = 0; y < th; ++y) {
    lookups.Clear();
    tracer.Clear();
    for (std::size_t j = 0; j < row; ++j) {
      const std::size_t k = std::size_t(y) * row + j;
      RowSample& rs = samples[j];
      const glm::dvec3 view(vx[k], vy[k], vz[k]);
      rs.background = hit[k] < 0;
      rs.has_uv = rs.tinted = false;
      rs.glass.channels = 0;
      if (rs.background) {
        if (env) {
          rs.sh.color = glm::vec3(1);
          rs.tinted = true;
          rs.lookup[0] = lookups.Add(env, glm::vec3(view));
        }
        continue;
      }
      const ScreenTri& t = *geo.tris[hit[k]];
      const Object& obj = scene.objects[t.object];
      const ObjectSetup& os = objects[t.object];
      const SurfacePoint sp = plane_cache.Surface(scene, geo, std::uint32_t(hit[k]), sxf[k],
                                                  syf[k], os.textured ? spacing : 0.0,
                                                  os.principal);
      if (settings.aov_uv && os.textured) {
        rs.has_uv = true;
        rs.uv = sp.tex.uv;
      }
      Shaded& sh = rs.sh;
      if (!os.glass) {
        if (os.mirror && env && !obj.probe) {
          // Property 1 (Eq. 3): tint times the environment along the reflection, looked up
          // with the row's (ShadeOpaque's value).
          const glm::dvec3 nrm = t.back_facing ? -sp.normal : sp.normal;
          sh = Shaded{};
          sh.depth = float(sp.depth);
          sh.normal = glm::vec3(nrm);
          sh.color = os.mirror->tint;
          rs.tinted = true;
          rs.lookup[0] = lookups.Add(env, glm::vec3(optics::Reflect(view, nrm)));
        } else {
          sh = ShadeOpaque(scene, obj, sp, view, t.back_facing, *counters);
        }
      } else if (t.back_facing) {
        // The camera is inside the glass: look straight through, counted.
        counters->Count(Fallback::inside);
        counters->samples++;
        sh = Shaded{};
        sh.depth = float(sp.depth);
        sh.normal = glm::vec3(-sp.normal);
        sh.color = scene::EnvironmentRadiance(scene, view);
        sh.glass = sh.fell_back = true;
      } else {
        int c = os.needs_exit ? peel_count[k] : 0;
        const std::int32_t* layer = c ? &peel_tri[k * K] : nullptr;
        c = ContiguousLayers(geo, objects, layer, c);
        // One lens (the entry and the first back face of its object after it, nothing
        // between), or a series.
        bool single = c <= 1;
        if (c == 2) {
          const ScreenTri& et = *geo.tris[layer[1]];
          single = et.back_facing && et.object == t.object;
        }
        if (single) {
          const ScreenTri* et = c == 2 ? geo.tris[layer[1]] : nullptr;
          const SurfacePoint exit =
              et ? plane_cache.Surface(scene, geo, std::uint32_t(layer[1]), sxf[k], syf[k], 0.0,
                                       os.principal)
                 : SurfacePoint{};
          sh = ShadeGlass(scene, obj, os, sp, et ? &exit : nullptr, view, cam.position,
                          *counters, env ? &rs.glass : nullptr);
          if (env && rs.glass.traced_later) later_of[tracer.size() - 1] = std::uint32_t(j);
          for (int i = 0; i < (env && !rs.glass.traced_later ? rs.glass.count() : 0) &&
                          rs.glass.channels > 0;
               ++i)
            rs.lookup[i] = lookups.Add(rs.glass.Map(i, env), rs.glass.Direction(i));
        } else {
          std::array<Layer, kMaxLayers> peeled;
          peeled[0] = {sp, t.object, false};
          for (int i = 1; i < c; ++i) {
            const ScreenTri& lt = *geo.tris[layer[i]];
            peeled[i] = {plane_cache.Surface(scene, geo, std::uint32_t(layer[i]), sxf[k],
                                             syf[k], 0.0, objects[lt.object].principal),
                         lt.object, lt.back_facing};
          }
          counters->series_samples++;
          if (peel_cut[k]) counters->series_cut++;
          sh = ShadeSeries(scene, objects, {peeled.data(), std::size_t(c)}, view, cam.position,
                           *counters);
        }
      }
      sh.object = int(t.object);
    }
    // The lenses left to the row, traced in one loop (RowTracer), then what each decides and
    // its lookups.
    tracer.Trace();
    for (std::size_t i = 0; i < tracer.size(); ++i) {
      RowSample& rs = samples[later_of[i]];
      FinishTrace(tracer, i, rs.glass, rs.sh, env, objects[rs.sh.object], *counters);
      for (int c = 0; c < rs.glass.count(); ++c)
        rs.lookup[c] = lookups.Add(rs.glass.Map(c, env), rs.glass.Direction(c));
    }
    lookups.Run();
    for (RowSample& rs : samples) {
      if (rs.tinted) {
        rs.sh.color *= lookups.Radiance(rs.lookup[0]);
      } else if (rs.glass.channels > 0) {
        glm::vec3 L[4];
        for (int i = 0; i < rs.glass.count(); ++i) L[i] = lookups.Radiance(rs.lookup[i]);
        rs.sh.color = rs.glass.Resolve(L);
      }
    }
    for (int x = 0; x < tw; ++x) {
      PixelAccumulator pixel;
      glm::vec3 direction(0);
      for (int s = 0; s < spp; ++s) {
        const RowSample& rs = samples[std::size_t(x) * spp + s];
        if (rs.background) {
          if (env) pixel.AddRadiance(rs.sh.color);
          continue;
        }
        if (rs.has_uv) pixel.AddUv(rs.uv);
        pixel.AddSurface(rs.sh);
        if (rs.sh.glass) {
          pixel.AddGlass(rs.sh.lens, rs.sh.fell_back, rs.sh.layers);
          direction += rs.sh.direction;
        }
      }
      pixel.Store(settings, frame, px0 + x, py0 + y);
      if (settings.record_directions && pixel.any_glass())
        frame.directions[PixelIndex(frame.region, px0 + x, py0 + y)] = UnitOrZero(direction);
    }
  }
}

}  // namespace

bool PeelsGlass(const Scene& scene) {
  for (const Object& o : scene.objects)
    if (const auto* g = std::get_if<Glass>(&o.material); g && g->lens == LensSource::local)
      return true;
  return false;
}

std::uint64_t EstimateFrameBytes(const RenderSettings& settings, const scene::Camera& camera,
                                 bool peels) {
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  const std::uint64_t w = std::uint64_t(std::max(0, region.width()));
  const std::uint64_t h = std::uint64_t(std::max(0, region.height()));
  const std::uint64_t pixels = w * h;
  std::uint64_t bytes = pixels * FrameChannels(settings).size() * sizeof(float);
  if (settings.record_directions) bytes += pixels * sizeof(glm::vec3);
  // Per sample of a tile: fixed-point x and y, the nearest 1/w and triangle, the same for each
  // peeled glass layer and its counts (TileRasterizer's buffers).
  const std::uint64_t layers =
      peels ? std::uint64_t(settings.layers > 0 ? settings.layers : kMaxLayers) : 1;
  const std::uint64_t kSampleBytes =
      2 * sizeof(std::int64_t) + (1 + layers) * (sizeof(double) + 4) + (peels ? 2 : 0);
  const std::uint64_t ts = std::uint64_t(std::clamp(settings.tile, 1, 4096));
  const std::uint64_t tiles = ((w + ts - 1) / ts) * ((h + ts - 1) / ts);
  const std::uint64_t threads =
      settings.threads > 0 ? std::uint64_t(settings.threads)
                           : std::uint64_t(std::max(1u, std::thread::hardware_concurrency()));
  const std::uint64_t tile_pixels = std::min(ts * ts, pixels);
  bytes += std::min(threads, tiles) * tile_pixels * std::uint64_t(std::max(1, settings.spp)) *
           kSampleBytes;
  return bytes;
}

Status CheckMemoryBudget(const RenderSettings& settings, const scene::Camera& camera,
                         std::uint64_t budget, bool peels) {
  const std::uint64_t need = EstimateFrameBytes(settings, camera, peels);
  if (budget == 0 || need <= budget) return OkStatus();
  const Region region = settings.region.value_or(Region{0, 0, camera.width, camera.height});
  return Error{"the frame needs about " + ByteSizeText(need) + " (" +
               std::to_string(region.width()) + "x" + std::to_string(region.height()) +
               " pixels x " + std::to_string(FrameChannels(settings).size()) +
               " channels x 4 bytes, and tile buffers), over the memory budget of " +
               ByteSizeText(budget)};
}

Expected<Frame> Render(const Scene& scene, const RenderSettings& settings,
                       RenderStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  Expected<View> view = CheckSettings(scene, settings);
  if (!view) return view.error();
  Expected<std::vector<ObjectSetup>> objects = SetupObjects(scene, settings);
  if (!objects) return objects.error();
  bool counted = false, any_exit = false;  // counted: some object counts glass or probe work
  for (std::size_t o = 0; o < objects->size(); ++o) {
    counted = counted || (*objects)[o].glass || scene.objects[o].probe;
    any_exit = any_exit || (*objects)[o].needs_exit;
  }

  Frame frame = MakeFrame(*view, settings);
  if (settings.record_directions)
    frame.directions.assign(std::size_t(view->region.width()) * view->region.height(),
                            glm::vec3(0));
  const TileGrid grid(view->region, settings.tile);
  std::vector<TileCounters> tile_counters(counted ? grid.count() : 0);
  Geometry geo;
  Bins bins;
  const TileRasterizer rasterizer{scene,    settings, view->camera,
                                  *objects, geo,      bins,
                                  any_exit, settings.layers > 0 ? settings.layers : kMaxLayers,
                                  frame};
  const int threads = RunTiles(
      settings, grid,
      [&] {
        geo = BuildScreenTriangles(scene, settings, view->camera, view->region,
                                   CullBackFaces(scene, *objects, view->camera));
        bins = BinTriangles(geo, grid);
      },
      [&](int tile, const Region& b) {
        rasterizer(tile, b, counted ? &tile_counters[tile] : nullptr);
      });

  if (stats) {
    RenderStats st;
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.cpu_seconds = ProcessCpuSeconds() - cpu0;
    st.triangles = geo.scene_triangles;
    st.rasterized = (long long)geo.tris.size();
    st.threads = threads;
    st.tiles = grid.count();
    for (const TileCounters& c : tile_counters) {
      st.glass_samples += c.samples;
      for (int f = 0; f < kFallbackCount; ++f) st.fallbacks[f] += c.fallbacks[f];
      st.probe_lookups += c.probe_lookups;
      st.probe_hits += c.probe_hits;
      st.probe_unconverged += c.probe_unconverged;
      st.series_samples += c.series_samples;
      st.series_cut += c.series_cut;
    }
    *stats = st;
  }
  return frame;
}

}  // namespace lensmap::render
