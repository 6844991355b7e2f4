#include "scene/camera_path.h"

#include <algorithm>

namespace lensmap::scene {
namespace {

struct Values {
  glm::dvec3 position, look_at, up;
  double vfov = 0;
};

Values Of(const CameraKey& k) {
  return {k.position, k.look_at, k.up, k.vfov_deg};
}

// a + s b, every field.
Values Axpy(const Values& a, double s, const Values& b) {
  return {a.position + s * b.position, a.look_at + s * b.look_at, a.up + s * b.up,
          a.vfov + s * b.vfov};
}
Values Scaled(double s, const Values& a) {
  return Axpy(Values{}, s, a);
}
Values Difference(const Values& a, const Values& b) {
  return Axpy(a, -1, b);
}

// The Catmull-Rom tangent at key k, per frame.
Values Tangent(const std::vector<CameraKey>& keys, std::size_t k) {
  const std::size_t n = keys.size();
  const std::size_t lo = k == 0 ? 0 : k - 1, hi = k + 1 == n ? k : k + 1;
  // The end key repeated one spacing beyond the end: the span is twice the end spacing.
  double span = keys[hi].frame - keys[lo].frame;
  if (k == 0 || k + 1 == n) span *= 2;
  return Scaled(1 / span, Difference(Of(keys[hi]), Of(keys[lo])));
}

}  // namespace

Camera CameraAt(const CameraPath& path, const Camera& base, double frame) {
  const std::vector<CameraKey>& keys = path.keys;
  if (keys.empty()) return base;
  Values v;
  if (frame <= keys.front().frame) {
    v = Of(keys.front());
  } else if (frame >= keys.back().frame) {
    v = Of(keys.back());
  } else {
    // Key k: the last at or before `frame`.
    const auto it = std::upper_bound(keys.begin(), keys.end(), frame,
                                     [](double f, const CameraKey& key) { return f < key.frame; });
    const std::size_t k = std::size_t(it - keys.begin()) - 1;
    const Values a = Of(keys[k]), b = Of(keys[k + 1]);
    const double dt = keys[k + 1].frame - keys[k].frame;
    const double u = (frame - keys[k].frame) / dt;
    if (frame == keys[k].frame) {
      v = a;
    } else if (path.interpolation == PathInterpolation::linear) {
      v = Axpy(a, u, Difference(b, a));
    } else {
      // The cubic Hermite basis.
      const double u2 = u * u, u3 = u2 * u;
      const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
                   h11 = u3 - u2;
      v = Axpy(Axpy(Axpy(Scaled(h00, a), h10 * dt, Tangent(keys, k)), h01, b), h11 * dt,
               Tangent(keys, k + 1));
    }
  }
  Camera c = base;
  c.position = v.position;
  c.look_at = v.look_at;
  c.up = v.up;
  c.vfov_deg = v.vfov;
  return c;
}

}  // namespace lensmap::scene
