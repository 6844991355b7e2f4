// lensmap scene — camera paths: cameras keyed at frames, interpolated between them.
#pragma once

#include <vector>

#include "scene/camera.h"

namespace lensmap::scene {

enum class PathInterpolation { linear, catmull_rom };

// One key: the camera's view at frame `frame` (its size and near distance are the path's
// base camera's).
struct CameraKey {
  double frame = 0;
  glm::dvec3 position{0, 0, 4};
  glm::dvec3 look_at{0, 0, 0};
  glm::dvec3 up{0, 1, 0};
  double vfov_deg = 40;
};

// Keys in strictly increasing frame order; no keys: a static camera.
struct CameraPath {
  std::vector<CameraKey> keys;
  PathInterpolation interpolation = PathInterpolation::linear;
  bool empty() const { return keys.empty(); }
};

// The camera at `frame`: `base` (its width, height and near) with position, look_at, up and
// vfov_deg from the path. At a key, the key's values exactly; before the first key and after
// the last, the end keys held. Between keys k and k+1 at frames t_k < t_k+1, with
// u = (frame - t_k) / (t_k+1 - t_k):
// - linear: v_k + u (v_k+1 - v_k);
// - catmull-rom: the cubic Hermite curve through v_k and v_k+1 with the tangents (per frame)
//   m_k = (v_k+1 - v_k-1) / (t_k+1 - t_k-1), the end keys repeated one key spacing beyond the
//   ends (m_0 = (v_1 - v_0) / (2 (t_1 - t_0))): the classic Catmull-Rom spline for evenly
//   spaced keys, its non-uniform form otherwise.
// Without keys, `base`. The result may be no valid camera (an interpolated look_at on the
// position): MakeCameraFrame says so.
Camera CameraAt(const CameraPath& path, const Camera& base, double frame);

}  // namespace lensmap::scene
