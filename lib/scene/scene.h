// lensmap scene — a scene ready to render: a camera, an environment and objects in world space.
//
// The description only: how it is built lives in lib/builder (and the file formats that call
// it, lib/scenefile), how it is rendered in lib/render (the rasterizer) and lib/reference (the
// exact ray tracer). Both renderers read the same Scene.
#pragma once

#include <glm/vec3.hpp>

#include <memory>
#include <string>
#include <vector>

#include "mesh/cavity.h"
#include "mesh/mesh.h"
#include "scene/camera.h"
#include "scene/environment.h"
#include "scene/material.h"
#include "scene/object_geometry.h"
#include "scene/probe.h"

namespace lensmap::scene {

// The principal curvatures at a vertex, k1 >= k2 (1/length, > 0 where convex with outward
// normals; H = (k1 + k2) / 2), and the unit tangent direction of k1 (any, at an umbilic).
struct PrincipalCurvature {
  float k1 = 0, k2 = 0;
  glm::vec3 d1{1, 0, 0};
};

// An object ready to render: its mesh in world space with unit smooth normals.
struct Object {
  std::string name;
  mesh::TriangleMesh mesh;
  Material material;
  // Glass with lens = local: the mean curvature H per vertex (H > 0 convex with outward
  // normals; the osculating sphere has radius 1/|H| and its centre on the normal), from the
  // fitting module. Empty otherwise.
  std::vector<float> curvature;
  // With `curvature`, when known: the principal curvatures per vertex (the osculating quadrics
  // of the exact model, which bend a cylinder one way only). Empty otherwise.
  std::vector<PrincipalCurvature> principal;
  // Glass with lens = local on a procedural primitive under a similarity transform: the
  // principal curvatures per vertex in closed form (lib/builder), which Prepare moves into
  // `curvature` and `principal` instead of fitting. Empty otherwise.
  std::vector<PrincipalCurvature> analytic_principal;
  // Glass with lens = local and `curvature`: the surface of the cavity its mesh wraps (a wine
  // glass's bowl, a tumbler; mesh::CavitySurface), null when it wraps none. Found once by
  // builder::Prepare (`cavity_searched`); the renderer searches itself when it was not.
  std::shared_ptr<const mesh::PointGrid> cavity;
  bool cavity_searched = false;
  // Glass with a per-object lens under the mirror model: the environment mirrored once about
  // the lens axis (Procedure 11), env'(r) = env(M_n r). Built by MakeMirroredEnvironment.
  std::shared_ptr<const Environment> mirrored_environment;
  // Glass with lens = fit: Glass::object_lens holds the lens fitted to the mesh (by
  // builder::Prepare).
  bool lens_fitted = false;
  // The near field: what the object asks for, and its baked probe (lib/nearfield) when it has
  // one; glass and mirrors with a probe look their rays up in it (scene/probe.h).
  NearFieldSpec near_field;
  std::shared_ptr<const DistanceProbe> probe;
  // The mesh bounds a solid: watertight once welded by position, faces outward (a procedural
  // primitive, builder::PrimitiveIsSolid). Seen from outside, its back faces lie behind its
  // front faces everywhere, and one that reads no exit layer (opaque, or glass with its own
  // lens) is rasterized without them (CullBackFaces). False: not known.
  bool solid = false;
  // The mesh's bounds and, where the exact model reads them, its vertex grid and edge lengths:
  // found once by builder::Prepare (null before; the renderer then finds them itself).
  std::shared_ptr<const ObjectGeometry> geometry;
};

// An object with no curvature or mirrored map (what opaque materials need).
inline Object MakeObject(std::string name, mesh::TriangleMesh mesh, Material material) {
  Object o;
  o.name = std::move(name);
  o.mesh = std::move(mesh);
  o.material = std::move(material);
  return o;
}

struct Scene {
  Camera camera;
  std::shared_ptr<const Environment> environment;  // may be null: black background
  glm::vec3 ambient{1.0f};  // irradiance / pi for diffuse surfaces when there is no environment
  std::vector<Object> objects;
};

// The environment's radiance along `dir`, black without an environment.
glm::vec3 EnvironmentRadiance(const Scene& scene, const glm::dvec3& dir);

}  // namespace lensmap::scene
