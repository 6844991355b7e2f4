// lensmap nearfield — baking distance probes (scene/probe.h) with the project's rasterizer.
//
// A probe of object k is the rest of the scene rendered from its probe point into six 90-degree
// faces (lib/envmap's conventions: OpenGL faces, texel centres, one sample per texel) holding the
// rasterizer's radiance and the radial distance to the visible surface (+inf where the
// environment at infinity was seen). Object k is left out of its own probe, and so is glass
// nested with it (PlanProbes). Other glass and
// mirrors in a probe are shaded as the rasterizer shades them without probes: one level deep
// (in a probe, a mirror or glass sees the environment at infinity, not the near field). A probe
// does not depend on the camera (the paper, Section 7: the preprocessing "is invariant with
// respect to viewing transformations"), so a static scene bakes once for every view.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/expected.h"
#include "scene/camera.h"
#include "scene/model.h"
#include "scene/probe.h"
#include "scene/scene.h"

namespace lensmap::nearfield {

// What the render asks for: the default for objects that do not name their own (the scene's
// render block), and an override of every object's mode (the command line's --near-field).
struct NearFieldRequest {
  scene::NearFieldSpec defaults;
  std::optional<scene::NearFieldMode> force;
  int face_size = 0;  // > 0: overrides every object's and the default face size
  int layers = 0;     // > 0: overrides every object's and the default layers
};

// One probe to bake: the object, its probe point and face size.
struct ProbePlan {
  std::size_t object = 0;
  glm::dvec3 center{0};
  int face_size = scene::kDefaultProbeFaceSize;
  int layers = scene::kDefaultProbeLayers;  // depth layers per texel (scene/probe.h)
};

// The probes `scene` needs under `request`: every glass or mirror object whose mode is
// automatic, when the scene has another object (other than glass nested with it: both glass,
// their bounding boxes meeting, which the renderer traces as one series and a probe leaves
// out with its object); none otherwise (a scene whose glass and mirrors
// stand alone in the environment bakes nothing). The probe point defaults to the centre of the
// object's bounding box. Errors: a face size outside 1..kMaxProbeFaceSize, a probe point that is
// not finite.
Expected<std::vector<ProbePlan>> PlanProbes(const scene::Scene& scene,
                                            const NearFieldRequest& request);

// The camera of face `face` of a probe at `center`: 90 degrees, size x size, its pixel (col,
// row) looking along lib/envmap's texel direction (face, col, row) when `flip_columns` is false,
// else along texel (face, size - 1 - col, row) (OpenGL's faces are seen from inside the cube:
// a right-handed camera sees them mirrored).
struct FaceCamera {
  scene::Camera camera;
  bool flip_columns = false;
};
FaceCamera ProbeFaceCamera(int face, int size, const glm::dvec3& center, double near);

struct BakeSettings {
  scene::RenderModel model = scene::RenderModel::paraxial;  // for glass seen in a probe
  int threads = 0;                                          // 0: all cores
  // Not empty: BakeProbes reads each probe from this probe cache folder when it holds it, and
  // stores each it bakes there (nearfield/probe_cache.h).
  std::filesystem::path cache_dir = {};
};

// Bakes one probe (the scene's own probes, if any, are not used: one level deep), with its
// acceleration data (scene::MakeDistanceProbe). With plan.layers > 1, depth peeling from the
// probe point: each face is rendered once a layer, layer k keeping only the surfaces beyond layer
// k - 1's depth in each texel (render::RenderSettings::peel_depth), and every layer records its
// surfaces (normal, object, kind; scene/probe.h); peeling stops at the first layer that sees
// nothing. Errors: those of render::Render.
Expected<scene::DistanceProbe> BakeProbe(const scene::Scene& scene, const ProbePlan& plan,
                                         const BakeSettings& settings);

struct BakeReport {
  std::vector<ProbePlan> probes;
  double seconds = 0;
  int cached = 0;                     // probes read from the probe cache
  std::vector<std::string> warnings;  // a cache entry damaged (baked again) or not written
};

// Plans and bakes every probe the scene needs (or reads it from settings.cache_dir, keyed by
// ProbeHash: the same texels bit for bit) and attaches each to its object
// (scene::Object::probe). A damaged cache entry is a warning and baked again. Errors:
// PlanProbes's, BakeProbe's, named by object.
Expected<BakeReport> BakeProbes(scene::Scene& scene, const NearFieldRequest& request,
                                const BakeSettings& settings);

// A 64-bit hash of everything probe `plan` depends on: the other objects (meshes, curvature,
// materials, textures' texels, whether solid), the environment (texels, rotation, intensity),
// the ambient term, the probe point and face size, the objects left out (the probe's own and
// glass nested with it), the near plane (from the whole scene's bounds) and the model its glass
// is shaded with (only when ProbeSeesModel), the layers (only above 1, so that a one-layer
// probe's hash is that of the bakes before layers). Not the camera, nor the left-out object's
// material and mesh beyond those. Stable across runs and machines (FNV-1a over little-endian bytes,
// long arrays through fit::HashBytes).
std::uint64_t ProbeHash(const scene::Scene& scene, const ProbePlan& plan, scene::RenderModel model);

// Whether probe `plan`'s texels depend on the render's model: glass without a model of its own
// is in the probe (not left out of it). A probe of mirrors and diffuse surfaces does not.
bool ProbeSeesModel(const scene::Scene& scene, const ProbePlan& plan);

// A 64-bit hash of a cube map's texels (size, channels, every float's bits, faces in order), as
// ProbeHash: a bake's manifest holds it to tell a probe file changed after the bake.
std::uint64_t TexelHash(const envmap::CubeMap& map);

}  // namespace lensmap::nearfield
