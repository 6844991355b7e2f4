// lensmap scene — the camera: a pinhole, its frame and projection.
#pragma once

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "core/expected.h"

namespace lensmap::scene {

// The largest image side any camera may have (pixels).
inline constexpr int kMaxImageSide = 32768;

// A pinhole camera: right-handed, looking from `position` at `look_at`, `up` roughly up.
struct Camera {
  glm::dvec3 position{0, 0, 4};
  glm::dvec3 look_at{0, 0, 0};
  glm::dvec3 up{0, 1, 0};
  double vfov_deg = 40;
  int width = 640;
  int height = 480;
  double near = 1e-3;  // near clipping distance (scene units)
};

// The camera's orthonormal frame and projection, derived once.
struct CameraFrame {
  glm::dvec3 position, forward, right, up;
  double tan_half_y = 0, tan_half_x = 0;
  int width = 0, height = 0;
  double near = 1e-3;

  // Clip coordinates of a world point: (x, y, 0, w), w = depth along `forward`.
  glm::dvec4 ToClip(const glm::dvec3& p) const;
  // The (unnormalised) direction of the camera ray through pixel coordinates (sx, sy), x right,
  // y down, pixel (i, j) covering [i, i+1) x [j, j+1).
  glm::dvec3 RayDirection(double sx, double sy) const;
};

// Errors: a zero or non-finite view direction, `up` parallel to it, a field of view outside
// (0, 180), a non-positive size (or one above kMaxImageSide) or near distance.
Expected<CameraFrame> MakeCameraFrame(const Camera& camera);

}  // namespace lensmap::scene
