// lensmap scene — the environment at infinity: a lat-long or cube map, turned and scaled, with
// its irradiance for diffuse shading.
#pragma once

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <memory>
#include <variant>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "envmap/mapping.h"

namespace lensmap::scene {

// Second-order spherical-harmonic irradiance (Ramamoorthi & Hanrahan 2001): 9 RGB coefficients.
struct IrradianceSH {
  std::array<glm::vec3, 9> c{};
  // E(n) for a unit normal n; radiance of a Lambertian surface of albedo a is a E(n) / pi.
  glm::vec3 Irradiance(const glm::vec3& n) const;
};

// The environment at infinity: a lat-long or cube map, a rotation and an intensity.
struct Environment {
  std::variant<envmap::LatLongMap, envmap::CubeMap> map;
  envmap::LatLongConvention convention = envmap::LatLongConvention::exr;
  glm::dmat3 rotation{1.0};  // the environment is rotated by this: lookup at rotation^T d
  float intensity = 1;
  IrradianceSH irradiance;  // of the rotated, scaled map, for diffuse shading

  // RGB radiance arriving from world direction `dir` (need not be unit). Channels beyond the
  // map's are repeated from the first (a grey map) and alpha is ignored.
  glm::vec3 Lookup(const glm::vec3& dir) const;
  // Lookup of `count` directions at once, the same values bit for bit: out[i] for dirs[i]. The
  // texel coordinates of a batch are computed in one vectorised loop (envmap::SampleMany).
  // `out` may be `dirs`.
  void LookupMany(const glm::vec3* dirs, int count, glm::vec3* out) const;
};

// Builds an Environment; computes its irradiance by integrating the map over 16384 directions
// of a spherical Fibonacci set (deterministic). Error when the map is empty.
Expected<std::shared_ptr<Environment>> MakeEnvironment(
    std::variant<envmap::LatLongMap, envmap::CubeMap> map, const glm::dmat3& rotation,
    float intensity, envmap::LatLongConvention convention = envmap::LatLongConvention::exr);

// Procedure 11's preprocessing: the environment whose lookup at r gives env(M_n r),
// M_n = I - 2 n n^T for the unit axis n (world space). A cube map under a cube symmetry (n along
// a world axis or at 45 degrees between two, taking the environment's rotation into account)
// is permuted exactly; anything else is resampled (bilinear, supersampled). `*exact` tells.
Expected<std::shared_ptr<Environment>> MakeMirroredEnvironment(const Environment& env,
                                                               const glm::dvec3& axis,
                                                               bool* exact = nullptr);

}  // namespace lensmap::scene
