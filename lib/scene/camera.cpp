#include "scene/camera.h"

#include <cmath>
#include <string>

#include <glm/geometric.hpp>

namespace lensmap::scene {

Expected<CameraFrame> MakeCameraFrame(const Camera& c) {
  const glm::dvec3 view = c.look_at - c.position;
  const double len = glm::length(view);
  if (!(len > 0) || !std::isfinite(len))
    return Error{"camera: look_at must differ from position (finite numbers)"};
  if (!(c.vfov_deg > 0 && c.vfov_deg < 180))
    return Error{"camera.vfov_deg: must lie in (0, 180), got " + std::to_string(c.vfov_deg)};
  if (c.width <= 0 || c.height <= 0 || c.width > kMaxImageSide || c.height > kMaxImageSide)
    return Error{"camera: width and height must lie in 1.." + std::to_string(kMaxImageSide)};
  if (!(c.near > 0) || !std::isfinite(c.near)) return Error{"camera.near: must be > 0"};
  CameraFrame f;
  f.position = c.position;
  f.forward = view / len;
  const glm::dvec3 r = glm::cross(f.forward, c.up);
  const double rl = glm::length(r);
  if (!(rl > 1e-12) || !std::isfinite(rl))
    return Error{"camera.up: must not be zero or parallel to the view direction"};
  f.right = r / rl;
  f.up = glm::cross(f.right, f.forward);
  f.width = c.width;
  f.height = c.height;
  f.tan_half_y = std::tan(0.5 * c.vfov_deg * M_PI / 180);
  f.tan_half_x = f.tan_half_y * double(c.width) / double(c.height);
  f.near = c.near;
  return f;
}

glm::dvec4 CameraFrame::ToClip(const glm::dvec3& p) const {
  const glm::dvec3 d = p - position;
  return {glm::dot(d, right) / tan_half_x, glm::dot(d, up) / tan_half_y, 0.0, glm::dot(d, forward)};
}

glm::dvec3 CameraFrame::RayDirection(double sx, double sy) const {
  const double nx = 2 * sx / width - 1, ny = 1 - 2 * sy / height;
  return forward + (nx * tan_half_x) * right + (ny * tan_half_y) * up;
}

}  // namespace lensmap::scene
