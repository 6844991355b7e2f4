// lensmap scene — the near field: a distance probe (a Z-buffered environment map, the paper's
// Procedure 7 step iv) and the lookup of a ray from a point along a direction in it.
//
// A probe is a cube map baked from a point o near an object (lib/nearfield bakes it with the
// rasterizer): per texel the radiance of the surface visible from o in that direction and its
// radial distance |x - o| (+inf where the environment at infinity was seen). A ray p + t s is
// looked up by the method of distance impostors (Szirmay-Kalos, Aszodi, Lazanyi, Premecz,
// "Approximate Ray-Tracing on the GPU with Distance Impostors", CGF 24(3), 2005; Umenhoffer,
// Patow, Szirmay-Kalos, "Robust Multiple Specular Reflections and Refractions", GPU Gems 3,
// ch. 17, 2007): a bounded linear search along the ray, then secant refinement against the
// stored distance.
//
// Layers (near_field.layers > 1): per texel several depth layers, the first surface along the
// texel's ray from o and those behind it (depth peeling from o, GPU Gems 3 ch. 17, Section 17.2),
// each with its radiance, distance and surface (normal, object, kind: diffuse, mirror, glass).
// The lookup then returns the ray's first crossing from free space into a solid, a ray point
// being inside one where it is behind an odd number of layers (probe_layers.cpp): a surface
// hidden from o is found, and a ray that passes behind a solid (beyond its far side) goes on,
// where one layer took it for a hit. ProbeLookup says which layer, object, kind and normal the
// ray met, for a walk of the bent ray on through glass and mirrors. Cost: docs/near-field.md.
#pragma once

#include <glm/vec3.hpp>

#include <cstdint>
#include <optional>
#include <vector>

#include "envmap/envmap.h"

namespace lensmap::scene {

// How an object (or the render, for every object) asks for a probe.
enum class NearFieldMode : std::uint8_t {
  automatic,  // "auto": a probe for a glass or mirror object when the scene has other objects
  off,        // no probe: the environment at infinity
};

// An object's near-field request: the mode, and the probe's face size and point when given.
struct NearFieldSpec {
  NearFieldMode mode = NearFieldMode::automatic;
  int face_size = 0;                // 0: the render's default (kDefaultProbeFaceSize)
  std::optional<glm::dvec3> probe;  // default: the centre of the object's bounding box
  int layers = 0;                   // 0: the render's default (kDefaultProbeLayers)
};

inline constexpr int kDefaultProbeFaceSize = 256;
inline constexpr int kMaxProbeFaceSize = 8192;

// Texels per side of the blocks a probe's coarse level is built from.
inline constexpr int kProbeBlock = 8;

// What TraceProbe reads instead of the map where it can, built from the map by
// MakeDistanceProbe:
// - z: the distances alone, one float a texel (the lookups' reads, 4x denser than the map's
//   R, G, B, Z): max(Z, 1e-30) where a surface was seen, else 0;
// - the coarse level: a grid of grid^3 cells over the cube [-1, 1]^3 of directions (cell
//   (i, j, k) holds the directions d with floor((d + 1) (1 - 1e-4) grid / 2) = (i, j, k)), each
//   an upper bound of every 1/D, nearest texel or bilinear, that a unit direction within 3e-5
//   of the cell can return: the largest 1/Z over the blocks of kProbeBlock^2 texels whose
//   directions meet the cell, each block with the texels one beyond it (the bilinear taps;
//   across face edges the folded texels), raised by a relative 1e-6; 0 where only the
//   environment was seen. A direction costs no face selection, only a float scale per axis.
// Memory: a quarter of the map's, and 16 KB to 1 MB (128 KB at face size 256).
struct ProbeAcceleration {
  int size = 0;                    // the face size it was built for; 0: none
  int grid = 0;                    // the coarse level's cells per axis: 16 to 64, a power of 2
  std::vector<float> z;            // 6 faces of size^2 texels, each row-major
  std::vector<float> max_inverse;  // grid^3 cells, (i grid + j) grid + k
};

// What kind of surface a probe texel's layer holds (the object's material): the walk of a bent
// ray goes on where it meets glass or a mirror, and stops on anything else.
enum class SurfaceKind : std::uint8_t {
  none,     // nothing seen (the environment), or not recorded
  diffuse,  // any opaque material that is not a mirror (diffuse, emissive)
  mirror,
  glass,
};

// The surface of one layer of one texel: its unit normal, facing the probe point (the
// rasterizer's shading normal as seen from there; the walk turns it to face its ray), and the
// object's index and kind. 16 bytes.
struct ProbeSurface {
  glm::vec3 normal{0};
  std::uint32_t id = 0;  // (object + 1) << 2 | kind; 0: nothing seen
  static std::uint32_t Pack(std::uint32_t object, SurfaceKind kind) {
    return (object + 1) << 2 | static_cast<std::uint32_t>(kind);
  }
  int object() const { return static_cast<int>(id >> 2) - 1; }  // -1: none
  SurfaceKind kind() const { return static_cast<SurfaceKind>(id & 3u); }
};

// The most layers a probe keeps per texel (near_field.layers' range is 1..kMaxProbeLayers).
inline constexpr int kMaxProbeLayers = 8;
// The default: one layer, the surface visible from the probe point (docs/near-field.md,
// "Layers", says how it was chosen).
inline constexpr int kDefaultProbeLayers = 1;

// Layers beyond the first (depth peeling from the probe point: layer k holds, per texel, the
// surface that is the (k + 1)-th along the texel's ray from the probe point, Umenhoffer, Patow,
// Szirmay-Kalos, GPU Gems 3 ch. 17, Section 17.2), and per layer the surfaces.
// - deeper[k - 1]: layer k's R, G, B, Z (4 channels, the map's size; Z +inf where the texel's
//   ray meets fewer than k + 1 surfaces), each texel's Z at least the layer before's;
// - surfaces: empty (not recorded) or one array a layer, layer 0's first, 6 faces of size^2
//   texels each, row-major;
// - z (built by MakeDistanceProbe with deeper layers): per texel the usable distance of every
//   layer (max(Z, 1e-30) where seen, else 0), layers() floats a texel, face by face.
// A closed surface seen from a probe point outside it takes two layers (its faces toward the
// probe point and away from it); a ray between two layers' surfaces is in free space.
struct ProbeLayers {
  std::vector<envmap::CubeMap> deeper;
  std::vector<std::vector<ProbeSurface>> surfaces;
  std::vector<float> z;
};

// A baked probe: the cube map `map` has 4 channels per texel, R, G, B and the radial distance Z
// (+inf where nothing was hit), lib/envmap's face conventions (OpenGL faces, texel centres):
// layer 0, the surface visible from the probe point; `layers` the ones behind it. Make it with
// MakeDistanceProbe: a probe whose `acceleration` is missing (or does not match the map's size)
// is looked up without it, with the same results bit for bit, about 2x slower.
struct DistanceProbe {
  glm::dvec3 center{0};
  envmap::CubeMap map;             // channels == 4: R, G, B, Z
  ProbeAcceleration acceleration;  // of `map`: rebuild it when the map changes
  ProbeLayers layers;              // the layers behind `map`'s, and the surfaces

  int layer_count() const { return 1 + static_cast<int>(layers.deeper.size()); }
};

// The probe at `center` with `map` and its acceleration data: what a bake, or a loader of probe
// files, calls once per probe. Any map (not a valid 4-channel cube: no acceleration data, and
// TraceProbe returns `environment` as for any such map). Linear in the map's texels (about 5 ms
// at face size 256, one thread). With `deeper` layers (each a 4-channel cube of the map's size;
// any other makes the probe one layer) and `surfaces` (empty, or layer_count() arrays of 6 N^2):
// their interleaved distances too. Trailing layers that see nothing anywhere are dropped: a
// probe whose layers beyond the first are empty is a one-layer probe, looked up as one.
DistanceProbe MakeDistanceProbe(const glm::dvec3& center, envmap::CubeMap map,
                                std::vector<envmap::CubeMap> deeper = {},
                                std::vector<std::vector<ProbeSurface>> surfaces = {});

// A probe's texels as one cube (what the probe cache and bake files hold): 8 channels a layer,
// layer after layer, R, G, B, Z and the surface's N.X, N.Y, N.Z and id (ProbeSurface::id as a
// float, exact below 2^24); a one-layer probe without surfaces as its map (4 channels).
envmap::CubeMap PackProbeTexels(const DistanceProbe& probe);
// The probe at `center` of a cube PackProbeTexels made (4 channels: one layer without
// surfaces; 8 a layer: the layers and surfaces), through MakeDistanceProbe; any other channel
// count is taken as the map (and looked up as TraceProbe looks up any map).
DistanceProbe UnpackProbeTexels(const glm::dvec3& center, const envmap::CubeMap& packed);

// The bytes a probe of face size n with `layers` layers holds (the maps, the surfaces, the
// acceleration data and the interleaved distances), for the memory budget before a bake.
std::uint64_t ProbeBytes(int n, int layers);

// What one lookup did.
enum class ProbeHit : std::uint8_t {
  surface,      // the ray meets the stored surface: `radiance` is the probe's there
  environment,  // the ray meets no stored surface: the caller looks up the environment along s
  unconverged,  // a crossing was bracketed but the secant search did not converge within its
                // bound (a depth discontinuity, or a disocclusion): `radiance` is the probe's at
                // the last estimate. Also when p lies behind the stored surface as seen from the
                // probe point (no crossing to look for): the radiance in the direction of p.
};

// With surface and unconverged, what the lookup met: the layer whose stored surface the ray
// crosses (0: the one visible from the probe point), and that surface's object, kind and normal
// at the texel of the largest bilinear weight there (object -1, kind none, normal 0 where the
// probe recorded no surfaces). The normal faces the probe point (ProbeSurface); the ray meets the
// surface from its front where dot(normal, s) < 0.
struct ProbeLookup {
  ProbeHit hit = ProbeHit::environment;
  glm::vec3 radiance{0};  // with surface and unconverged; finite
  glm::dvec3 point{0};    // the estimated hit point (world), with surface and unconverged
  int layer = 0;
  int object = -1;
  SurfaceKind kind = SurfaceKind::none;
  glm::vec3 normal{0};
};

// Looks up the ray p + t s, t > 0 (s need not be unit; p and s finite, s non-zero; anything
// else returns `environment`). With layers, the first crossing along the ray of any layer's
// surface from free space into a solid (probe.cpp, "Layers"): a surface hidden from the probe
// point is found, and a ray that passes behind a surface (beyond its back) is in free space.
// Bounded iterations; never a NaN. A ray from the probe point itself (p = center) is a plain lookup
// of the cube in direction s (envmap::SampleBilinear's RGB). With `surface`, `point` lies on the
// ray, its distance from the probe point within a relative 1e-5 of the stored distance (1/Z
// bilinear) in its direction. Bounded work: at most 16 search steps and 8 secant steps (probe.cpp
// says how the steps were chosen).
ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s);

// The coarse level's bound in direction d (float; any, the cells are clamped): an upper bound
// of every 1/D (nearest texel or bilinear) TraceProbe reads in a unit direction within 3e-5 of
// d; +inf without acceleration data. TraceProbe computes it four directions at a time; this
// is the same, for tests.
float ProbeCoarseBound(const DistanceProbe& probe, const glm::vec3& d);

}  // namespace lensmap::scene
