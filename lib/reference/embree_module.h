// lensmap reference — the interface of liblensmap_embree.so: Embree 3's triangle scene (BVH
// build and nearest-hit queries) for the ray-traced reference. raytrace.cpp keeps the tracing
// logic and loads the module on first use (module/loader.h); the module is built from
// embree_module.cpp alone and links Embree, not lensmap_lib.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/expected.h"

namespace lensmap::reference {

// Bumped whenever these classes change: a module of another version is not used.
inline constexpr int kEmbreeModuleVersion = 1;

// One geometry of the scene: float vertices and triangles indexing them.
struct TriangleMesh {
  std::uint32_t id = 0;  // the geometry's id, reported by hits
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// A ray's nearest hit, as Embree reports it.
struct MeshHit {
  std::uint32_t id = 0;    // TriangleMesh::id
  std::uint32_t prim = 0;  // the triangle's index in its mesh
  float t = 0, u = 0, v = 0;
};

// A built scene. Intersect is safe to call concurrently.
class TriangleScene {
 public:
  virtual ~TriangleScene() = default;
  // The nearest hit along org + t dir, t in [tnear, inf); false when none. Every value must be
  // finite and within Embree's range (+-1.844e18).
  virtual bool Intersect(const std::array<float, 3>& org, const std::array<float, 3>& dir,
                         float tnear, MeshHit& hit) const = 0;
};

class EmbreeBuilder {
 public:
  virtual ~EmbreeBuilder() = default;
  // Builds a robust, medium-quality BVH of `meshes` on one thread (the same BVH, hence the
  // same hit among equally near triangles, for any thread count). Errors start "reference:".
  virtual Expected<std::unique_ptr<TriangleScene>> Build(
      const std::vector<TriangleMesh>& meshes) const = 0;
};

}  // namespace lensmap::reference

// The module's entry point: its builder when `version` is kEmbreeModuleVersion, else nullptr.
extern "C" const lensmap::reference::EmbreeBuilder* lensmap_embree_module(int version);
