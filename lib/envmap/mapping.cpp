// lensmap — environment maps: direction <-> texel mappings.
#include "envmap/mapping.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <string>

namespace lensmap::envmap {

// ---- Cube faces ---------------------------------------------------------------------------------

const std::array<FaceFrame, 6>& FaceFrames() {
  // From the inverse table: +X (1, -b, -a); -X (-1, -b, a); +Y (a, 1, b); -Y (a, -1, -b);
  // +Z (a, -b, 1); -Z (-a, -b, -1).
  static const std::array<FaceFrame, 6> kFrames = {{
      {{1, 0, 0}, {0, 0, -1}, {0, -1, 0}},
      {{-1, 0, 0}, {0, 0, 1}, {0, -1, 0}},
      {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}},
      {{0, -1, 0}, {1, 0, 0}, {0, 0, -1}},
      {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}},
      {{0, 0, -1}, {-1, 0, 0}, {0, -1, 0}},
  }};
  return kFrames;
}

namespace {

double Dot(const std::array<int, 3>& a, const glm::dvec3& r) {
  return a[0] * r.x + a[1] * r.y + a[2] * r.z;
}

glm::dvec3 ToVec(const std::array<int, 3>& a) {
  return glm::dvec3(a[0], a[1], a[2]);
}

}  // namespace

CubeCoord DirectionToCubeTexel(const glm::dvec3& dir) {
  const double ax = std::abs(dir.x), ay = std::abs(dir.y), az = std::abs(dir.z);
  int face;
  double ma;
  if (ax >= ay && ax >= az) {
    face = dir.x >= 0 ? 0 : 1;
    ma = ax;
  } else if (ay >= az) {
    face = dir.y >= 0 ? 2 : 3;
    ma = ay;
  } else {
    face = dir.z >= 0 ? 4 : 5;
    ma = az;
  }
  if (!(ma > 0.0)) return CubeCoord{0, 0.5, 0.5};
  const FaceFrame& fr = FaceFrames()[face];
  const double inv = 1.0 / ma;
  return CubeCoord{face, 0.5 * (Dot(fr.u_axis, dir) * inv + 1.0),
                   0.5 * (Dot(fr.v_axis, dir) * inv + 1.0)};
}

void DirectionToCubeTexel(const glm::dvec3& dir, int size, int* face, int* col, int* row) {
  const CubeCoord c = DirectionToCubeTexel(dir);
  *face = c.face;
  *col = std::clamp(static_cast<int>(std::floor(c.s * size)), 0, size - 1);
  *row = std::clamp(static_cast<int>(std::floor(c.t * size)), 0, size - 1);
}

glm::dvec3 CubeTexelToDirection(int face, double s, double t) {
  const FaceFrame& fr = FaceFrames()[face];
  return ToVec(fr.normal) + (2.0 * s - 1.0) * ToVec(fr.u_axis) + (2.0 * t - 1.0) * ToVec(fr.v_axis);
}

glm::dvec3 CubeTexelToDirection(int face, int col, int row, int size) {
  // a = 2(i + 0.5)/N - 1 computed as (2i + 1 - N)/N: exact numerator, one rounding.
  const double a = static_cast<double>(2 * col + 1 - size) / size;
  const double b = static_cast<double>(2 * row + 1 - size) / size;
  const FaceFrame& fr = FaceFrames()[face];
  return ToVec(fr.normal) + a * ToVec(fr.u_axis) + b * ToVec(fr.v_axis);
}

double CubeSolidAngle(double s0, double t0, double s1, double t1) {
  // Solid angle of [0, a] x [0, b] on the plane at distance 1: atan2(ab, sqrt(a^2 + b^2 + 1)).
  auto corner = [](double s, double t) {
    const double a = 2.0 * s - 1.0, b = 2.0 * t - 1.0;
    return std::atan2(a * b, std::sqrt(a * a + b * b + 1.0));
  };
  return corner(s1, t1) - corner(s0, t1) - corner(s1, t0) + corner(s0, t0);
}

// ---- Lat-long -----------------------------------------------------------------------------------

Expected<LatLongConvention> ParseLatLongConvention(std::string_view name) {
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  std::replace(n.begin(), n.end(), '_', '-');
  if (n == "exr" || n == "openexr" || n == "oiio-yup") return LatLongConvention::exr;
  if (n == "cmft" || n == "py360convert" || n == "filament") return LatLongConvention::cmft;
  if (n == "oiio-zup" || n == "renderman") return LatLongConvention::oiio_zup;
  if (n == "blender") return LatLongConvention::blender;
  return Error{"unknown lat-long convention '" + std::string(name) +
               "' (expected exr, openexr, oiio-yup, cmft, py360convert, filament, oiio-zup, "
               "renderman or blender)"};
}

std::string_view ToString(LatLongConvention convention) {
  switch (convention) {
    case LatLongConvention::exr:
      return "exr";
    case LatLongConvention::cmft:
      return "cmft";
    case LatLongConvention::oiio_zup:
      return "oiio-zup";
    case LatLongConvention::blender:
      return "blender";
  }
  return "exr";
}

LatLongAxes AxesOf(LatLongConvention convention) {
  switch (convention) {
    case LatLongConvention::exr:
      return {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
    case LatLongConvention::cmft:
      return {{0, 0, 1}, {-1, 0, 0}, {0, 1, 0}};
    case LatLongConvention::oiio_zup:
      return {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}};
    case LatLongConvention::blender:
      return {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  }
  return {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
}

glm::dvec2 DirectionToLatLong(const glm::dvec3& dir, LatLongConvention convention) {
  const LatLongAxes ax = AxesOf(convention);
  const double f = glm::dot(dir, ax.forward), r = glm::dot(dir, ax.right);
  const double up = glm::dot(dir, ax.up);
  const double lon = std::atan2(r, f);  // (-pi, pi]
  const double lat = std::atan2(up, std::hypot(f, r));
  double u = 0.5 - lon * (0.5 * std::numbers::inv_pi);
  if (u >= 1.0) u -= 1.0;  // lon = -pi rounds to u = 1
  return {u, 0.5 - lat * std::numbers::inv_pi};
}

glm::dvec3 LatLongToDirection(double u, double v, LatLongConvention convention) {
  const LatLongAxes ax = AxesOf(convention);
  const double lon = -2.0 * std::numbers::pi * (u - 0.5);
  const double lat = std::numbers::pi * (0.5 - v);
  const double cl = std::cos(lat);
  return cl * (std::cos(lon) * ax.forward + std::sin(lon) * ax.right) + std::sin(lat) * ax.up;
}

}  // namespace lensmap::envmap
