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

// A baked probe: the cube map `map` has 4 channels per texel, R, G, B and the radial distance Z
// (+inf where nothing was hit), lib/envmap's face conventions (OpenGL faces, texel centres).
// Make it with MakeDistanceProbe: a probe whose `acceleration` is missing (or does not match
// the map's size) is looked up without it, with the same results bit for bit, about 2x
// slower.
struct DistanceProbe {
  glm::dvec3 center{0};
  envmap::CubeMap map;             // channels == 4: R, G, B, Z
  ProbeAcceleration acceleration;  // of `map`: rebuild it when the map changes
};

// The probe at `center` with `map` and its acceleration data: what a bake, or a loader of probe
// files, calls once per probe. Any map (not a valid 4-channel cube: no acceleration data, and
// TraceProbe returns `environment` as for any such map). Linear in the map's texels (about 5 ms
// at face size 256, one thread).
DistanceProbe MakeDistanceProbe(const glm::dvec3& center, envmap::CubeMap map);

// What one lookup did.
enum class ProbeHit : std::uint8_t {
  surface,      // the ray meets the stored surface: `radiance` is the probe's there
  environment,  // the ray meets no stored surface: the caller looks up the environment along s
  unconverged,  // a crossing was bracketed but the secant search did not converge within its
                // bound (a depth discontinuity, or a disocclusion): `radiance` is the probe's at
                // the last estimate. Also when p lies behind the stored surface as seen from the
                // probe point (no crossing to look for): the radiance in the direction of p.
};

struct ProbeLookup {
  ProbeHit hit = ProbeHit::environment;
  glm::vec3 radiance{0};  // with surface and unconverged; finite
  glm::dvec3 point{0};    // the estimated hit point (world), with surface and unconverged
};

// Looks up the ray p + t s, t > 0 (s need not be unit; p and s finite, s non-zero; anything
// else returns `environment`). Bounded iterations; never a NaN. A ray from the probe point
// itself (p = center) is a plain lookup of the cube in direction s (envmap::SampleBilinear's
// RGB). With `surface`, `point` lies on the ray, its distance from the probe point within a
// relative 1e-5 of the stored distance (1/Z bilinear) in its direction. Bounded work: at most 16
// search steps and 8 secant steps (probe.cpp says how the steps were chosen).
ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s);

// The coarse level's bound in direction d (float; any, the cells are clamped): an upper bound
// of every 1/D (nearest texel or bilinear) TraceProbe reads in a unit direction within 3e-5 of
// d; +inf without acceleration data. TraceProbe computes it four directions at a time; this
// is the same, for tests.
float ProbeCoarseBound(const DistanceProbe& probe, const glm::vec3& d);

}  // namespace lensmap::scene
