// lensmap — environment maps: the mappings between directions and texels, forward and inverse.
//
// Cube faces (OpenGL, GL 4.5 table 8.19; see envmap.h): for a direction r the face is the major
// axis, s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2 with
//   +X: sc = -rz, tc = -ry   -X: sc = +rz, tc = -ry   +Y: sc = +rx, tc = +rz
//   -Y: sc = +rx, tc = -rz   +Z: sc = +rx, tc = -ry   -Z: sc = -rx, tc = -ry.
// t = 0 is row 0 (the top row in memory). Column i, row j of an N x N face covers
// s in [i/N, (i+1)/N], t in [j/N, (j+1)/N]; its centre is at ((i + 0.5)/N, (j + 0.5)/N).
//
// Lat-long maps: u = 0 is the left edge, v = 0 the top edge (row 0); pixel (c, r) of a W x H
// map has its centre at ((c + 0.5)/W, (r + 0.5)/H). Every convention below has
// lat = pi (0.5 - v) and lon = -2 pi (u - 0.5), and differs only in the axes:
//   dir = cos(lat) (cos(lon) forward + sin(lon) right) + sin(lat) up.
#pragma once

#include <array>
#include <string_view>

#include <glm/glm.hpp>

#include "core/expected.h"
#include "envmap/envmap.h"

namespace lensmap::envmap {

// ---- Cube faces ------------------------------------------------------------------------------

// The frame of a face: the direction to texel coordinates (a, b) in [-1, 1]^2, a = 2s - 1,
// b = 2t - 1, is normal + a * u_axis + b * v_axis (the inverse table of cubemaps.md). All entries
// are 0 or +-1; u_axis . r = sc and v_axis . r = tc.
struct FaceFrame {
  std::array<int, 3> normal;
  std::array<int, 3> u_axis;
  std::array<int, 3> v_axis;
};
// Frames of the six faces in face order +X, -X, +Y, -Y, +Z, -Z.
const std::array<FaceFrame, 6>& FaceFrames();

// A continuous position on a face: s, t in [0, 1] (t = 0 at row 0).
struct CubeCoord {
  int face = 0;
  double s = 0.0;
  double t = 0.0;
};

// The face and (s, t) that direction `dir` hits. `dir` need not be normalised; it must be non-zero
// and finite (a zero direction returns face 0, s = t = 0.5). Ties between major axes (directions
// on an edge or corner) go to X before Y before Z; s and t are then identical on either face up
// to the face orientation.
CubeCoord DirectionToCubeTexel(const glm::dvec3& dir);

// The integer texel of an N x N face whose cell contains `dir` (s*N, t*N rounded down and
// clamped to [0, N-1]). Writes face, column and row.
void DirectionToCubeTexel(const glm::dvec3& dir, int size, int* face, int* col, int* row);

// The direction through (s, t) on `face`: a point on the cube surface [-1, 1]^3 (its major
// component is +-1), NOT normalised. s, t outside [0, 1] give points on the face's plane.
glm::dvec3 CubeTexelToDirection(int face, double s, double t);

// The direction through the centre of texel (col, row) on `face` of an N x N cube map: the same
// as CubeTexelToDirection(face, (col + 0.5)/N, (row + 0.5)/N), NOT normalised.
glm::dvec3 CubeTexelToDirection(int face, int col, int row, int size);

// Solid angle (steradians) subtended by the rectangle [s0, s1] x [t0, t1] of a face; the six faces
// sum to 4 pi. (Closed form via atan2 of the corner points.)
double CubeSolidAngle(double s0, double t0, double s1, double t1);

// ---- Lat-long ----------------------------------------------------------------------------------

// The lat-long conventions of cubemaps.md, with their (forward, right, up) axes as above:
//   exr      OpenEXR, OIIO with updirection=y: forward +Z, right +X, up +Y. Centre +Z, +X at
//            1/4 width, -X at the left/right edge. The default.
//   cmft     cmft, py360convert, Filament cmgen: forward +Z, right -X, up +Y (+X at 3/4 width).
//   oiio_zup OIIO's default, RenderMan (z-up, left-handed): forward +X, right -Y, up +Z (+Y at
//            3/4 width).
//   blender  Blender (its image origin is at the bottom; in our top-first rows): forward +X,
//            right +Y, up +Z (+Y at 1/4 width).
enum class LatLongConvention { exr, cmft, oiio_zup, blender };

// Parses a convention name (case-insensitive): "exr" / "openexr" / "oiio-yup", "cmft" /
// "py360convert" / "filament", "oiio-zup" / "renderman", "blender". Unknown names give an Error
// listing the accepted ones.
Expected<LatLongConvention> ParseLatLongConvention(std::string_view name);
// The canonical name: "exr", "cmft", "oiio-zup" or "blender".
std::string_view ToString(LatLongConvention convention);

// The convention's axes as unit vectors.
struct LatLongAxes {
  glm::dvec3 forward, right, up;
};
LatLongAxes AxesOf(LatLongConvention convention);

// (u, v) of direction `dir` (need not be normalised; non-zero). u in [0, 1), v in [0, 1].
glm::dvec2 DirectionToLatLong(const glm::dvec3& dir,
                              LatLongConvention convention = LatLongConvention::exr);
// Unit direction of (u, v); any u (periodic), v in [0, 1].
glm::dvec3 LatLongToDirection(double u, double v,
                              LatLongConvention convention = LatLongConvention::exr);

}  // namespace lensmap::envmap
