#include "render/object_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "mesh/measure.h"
#include "render/quadric_lenses.h"

namespace lensmap::render {

using scene::CameraFrame;
using scene::Glass;
using scene::LensSource;
using scene::Object;
using scene::ObjectLens;
using scene::RenderModel;
using scene::Scene;

// cos 1 degree: where the vertex's quadric agrees with the one met (SurfaceAt; the angle chosen
// in docs/design-measurements.md).
constexpr double kSurfaceAgrees = 0.99984769515639;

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
  const auto q =
      optics::OsculatingQuadric<double>::Make(obj.mesh.positions[best], obj.mesh.normals[best],
                                              double(c.k1), double(c.k2), glm::dvec3(c.d1));
  // Where the vertex's quadric's normal at `at` (its gradient there) agrees with met's, met
  // stands for the surface there too (a sphere's every vertex has the same): kept.
  const glm::dvec3 l = q.Local(at - q.p);
  const glm::dvec3 g = q.World(glm::dvec3(q.k1 * l.x, q.k2 * l.y, q.k3 * l.z + 1));
  if (glm::dot(g, normal) > kSurfaceAgrees * glm::length(g)) return std::nullopt;
  return q;
}

optics::Extent<double> ExtentOf(const ObjectSetup& a, const ObjectSetup& b) {
  optics::Extent<double> e{glm::min(a.lo, b.lo), glm::max(a.hi, b.hi), nullptr};
  if (a.vertices || b.vertices)
    e.surface = [pa = &a, pb = &b](const optics::OsculatingQuadric<double>& met,
                                   const glm::dvec3& at, const glm::dvec3& normal) {
      return SurfaceAt(*pa, pa == pb ? nullptr : pb, met, at, normal);
    };
  return e;
}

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
    if (const mesh::Bounds b = obj.geometry ? obj.geometry->bounds : mesh::ComputeBounds(obj.mesh);
        !b.empty()) {
      os.lo = b.lo;
      os.hi = b.hi;
    }
    // (With a probe, `none` starts its lookup from the exit point.)
    os.needs_exit = g->lens == LensSource::local ||
                    (os.model == RenderModel::none && (os.absorption.absorbs || obj.probe));
    const bool principal =
        g->lens == LensSource::local && obj.principal.size() == obj.mesh.positions.size();
    os.quadrics = os.model == RenderModel::exact && principal;
    os.object = &obj;
    os.principal =
        os.quadrics || ((os.model == RenderModel::paraxial || os.model == RenderModel::thin) &&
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
      if (!frame) return Error{"object \"" + obj.name + "\": its lens axis is zero or not finite"};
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
    // (Prepared once for every frame, builder::Prepare; else found here.)
    std::shared_ptr<const scene::ObjectGeometry> geo = obj.geometry;
    if (!geo || !geo->vertices)
      geo =
          std::make_shared<const scene::ObjectGeometry>(scene::MakeObjectGeometry(obj.mesh, true));
    os.vertices = geo->vertices;
    os.edge = geo->edge;
    os.reach = geo->reach;
  }
  return setup;
}

namespace {

// Whether the camera sees the box [lo, hi] from outside: farther from it than twice the near
// plane's farthest corner, so that no clipping opens a solid inside it.
bool SeenFromOutside(const glm::dvec3& lo, const glm::dvec3& hi, const CameraFrame& cam) {
  const double near_reach =
      cam.near * std::sqrt(1 + cam.tan_half_x * cam.tan_half_x + cam.tan_half_y * cam.tan_half_y);
  const glm::dvec3 gap = glm::max(glm::max(lo - cam.position, cam.position - hi), 0.0);
  return glm::length(gap) > 2 * near_reach;
}

}  // namespace

std::vector<std::uint8_t> CullBackFaces(const Scene& scene, const std::vector<ObjectSetup>& objects,
                                        const CameraFrame& cam) {
  std::vector<std::uint8_t> cull(scene.objects.size(), 0);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& obj = scene.objects[o];
    if (!obj.solid || objects[o].needs_exit) continue;
    const mesh::Bounds b = obj.geometry ? obj.geometry->bounds : mesh::ComputeBounds(obj.mesh);
    if (b.empty()) continue;
    cull[o] = SeenFromOutside(b.lo, b.hi, cam);
  }
  return cull;
}

std::vector<std::uint8_t> ExitLater(const Scene& scene, const std::vector<ObjectSetup>& objects,
                                    const CameraFrame& cam) {
  std::vector<std::uint8_t> later(objects.size(), 0);
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const ObjectSetup& os = objects[o];
    if (!os.needs_exit || !scene.objects[o].solid || !(os.lo.x <= os.hi.x)) continue;
    later[o] = SeenFromOutside(os.lo, os.hi, cam);
  }
  return later;
}

}  // namespace lensmap::render
