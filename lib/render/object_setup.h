// lensmap render — how the rasterizer treats each object, decided once per render: glass or
// opaque, its model and lens, the layers it reads, its cavity and vertex grid, back-face culling.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "core/expected.h"
#include "mesh/cavity.h"
#include "optics/frame.h"
#include "optics/quadric.h"
#include "render/frame.h"
#include "scene/scene.h"

namespace lensmap::render {

// How the rasterizer treats an object, decided once per render.
struct ObjectSetup {
  const scene::Glass* glass = nullptr;  // null: opaque
  const scene::Mirror* mirror = nullptr;
  scene::RenderModel model = scene::RenderModel::paraxial;
  // The second layer (the exit surface) only for what reads it: the lattice of lenses, and
  // the straight-through models' absorption over the chord. A per-object lens carries its own
  // thickness, so such objects cost one layer, as a mirror does.
  bool needs_exit = false;
  bool textured = false;                   // interpolates texture coordinates
  optics::LensFrame<double> object_frame;  // a per-object lens's frame
  scene::Absorption absorption;
  glm::dvec3 lo{0}, hi{0};  // glass: the bounding box (series of lenses)
  // Glass with local curvature around a cavity (mesh::CavitySurface: a wine glass's bowl, a
  // tumbler), and the cavity's surface (scene::Object::cavity).
  std::shared_ptr<const mesh::PointGrid> cavity;  // null: not hollow
  bool hollow() const { return cavity != nullptr; }
  double cavity_spacing = 0;  // between the cavity's points (mesh::CavitySpacing)
  // With principal curvatures, the samples interpolate them: exact (the quadrics: `quadrics`),
  // and paraxial and thin on an object with an astigmatic vertex (the astigmatic lens).
  bool principal = false;
  bool quadrics = false;
  const scene::Object* object = nullptr;  // glass: the object
  // With `quadrics`, unless a lone convex solid: the object's vertices in a grid, for the
  // surface where a bent ray crosses an osculating quadric far from its point (SurfaceAt).
  std::shared_ptr<const mesh::PointGrid> vertices;
  double edge = 0;   // the mean of the triangles' shortest edges
  double reach = 0;  // 1.5 times the mean of their longest edges
};

// Which objects are glass, under which model, with which lens. Errors: a per-object lens
// whose axis is zero or not finite, the raytrace model (the reference's).
Expected<std::vector<ObjectSetup>> SetupObjects(const scene::Scene& scene,
                                                const RenderSettings& settings);

// Which objects are rasterized without their back faces: solids (scene::Object::solid) that
// read no exit layer (opaque, or glass with its own lens), seen from outside. Every sample a
// solid's back face covers, a nearer front face covers too: under the fill rule a closed
// surface's front and back faces cover each sample equally often, and the first met from
// outside is a front face. Outside: farther from the bounding box than twice the near plane's
// farthest corner, so that no clipping opens the solid.
std::vector<std::uint8_t> CullBackFaces(const scene::Scene& scene,
                                        const std::vector<ObjectSetup>& objects,
                                        const scene::CameraFrame& cam);

// Which objects' back faces are left out of the depth pass and rasterized in the peel only (the
// exit layer, PeelGlass's `later`): solids that read their exit layer (glass with the lattice of
// lenses, ObjectSetup::needs_exit), seen from outside as CullBackFaces says. Wherever such a back
// face covers a sample a nearer front face of the solid covers it too, so it is the nearest only
// in rare ties at the silhouette, which the peel detects. Once per render: it depends on the
// camera and the bounds alone.
std::vector<std::uint8_t> ExitLater(const scene::Scene& scene,
                                    const std::vector<ObjectSetup>& objects,
                                    const scene::CameraFrame& cam);

// The osculating quadric of the surface of `os`'s object (or `other`'s) at a crossing `at`, with
// outward normal `normal`, of the quadric `met`, where `at` lies more than two short edges
// (ObjectSetup::edge) from met's point: that of the vertex nearest `at` whose normal is within
// about 45 degrees of the crossing's (of a crease's split vertices, the face's side met),
// within a ball of twice, 4, 8... times that edge, up to ObjectSetup::reach. nullopt near
// met's point, with no such vertex, or where met's normal agrees with that quadric's within a
// degree.
std::optional<optics::OsculatingQuadric<double>> SurfaceAt(
    const ObjectSetup& os, const ObjectSetup* other, const optics::OsculatingQuadric<double>& met,
    const glm::dvec3& at, const glm::dvec3& normal);

// The extent of a lens between surfaces of `a`'s and `b`'s objects: their bounding boxes'
// union, and their surfaces (SurfaceAt).
optics::Extent<double> ExtentOf(const ObjectSetup& a, const ObjectSetup& b);

}  // namespace lensmap::render
