// lensmap cubemap — convert, mirror and rotate environment maps between stored layouts.
//
//   lensmap cubemap INPUT -o OUTPUT [--in-layout L] [--out-layout L] [--mirror X,Y,Z]
//       [--rotate X,Y,Z:DEGREES] [--lens-axis X,Y,Z] [--face-size N] [--filter NAME]
//       [--latlong-convention NAME] [--json]
//
// Layouts (envmap/layout.h): faces (a path with {face}), hcross, vcross, hstrip, vstrip,
// exr-cube, rman-3x2, latlong. The input layout is detected when not given; the output layout
// defaults to faces for a path with {face}, else to the input's layout.
//
// Transforms, composed in command-line order (each may repeat): the result is
// env'(r) = env(M r) with M = M_1 M_2 ... M_k, where op 1 is applied to the input first:
//   --mirror n        M_i = I - 2 n n^T (n normalised): the mirror in the plane normal to n.
//   --lens-axis a     the paper's Procedure 11 preprocessing for a lens with optical axis a:
//                     the same as --mirror a, so refraction lookups become reflection lookups.
//   --rotate a:deg    rotates the environment's content by deg degrees about a (right-handed):
//                     what was seen in direction d is seen in R d, so M_i = R^T.
// Cube to cube with the same face size and a signed-permutation M (one of the cube's 48
// symmetries) takes the exact path: texel copies, no filtering ("exact": true in --json).
// Everything else resamples with --filter (bilinear, catmull-rom, bspline, lanczos3).
//
// Sizes: a cube output has face size --face-size, else the input's face size, or a lat-long
// input's width / 4. A lat-long output is 4N x 2N for --face-size N, else 4N x 2N for a cube
// input of face size N, or the input's size for a lat-long input.
//
// --latlong-convention (exr, cmft, oiio-zup, blender; envmap/mapping.h) names the convention of
// every lat-long map read or written; OpenEXR's by default.
//
// Output is written to a temporary file in the output's folder and renamed when complete; on
// any error nothing is written. The output may not be the input.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace lensmap::cli {

// One transform of the command line, in order.
struct CubemapOp {
  enum class Kind { mirror, rotate, lens_axis };
  Kind kind = Kind::mirror;
  glm::dvec3 axis{0.0};
  double degrees = 0.0;  // rotate only
  std::string text;      // as given, for messages: "--rotate 0,1,0:90"
};

struct CubemapOptions {
  std::string input;
  std::string output;
  std::string in_layout;   // "" = detect
  std::string out_layout;  // "" = from the output path / the input
  std::vector<CubemapOp> ops;
  int face_size = 0;  // 0 = default (see above)
  std::string filter = "bilinear";
  std::string latlong_convention = "exr";
  bool json = false;
};

// Runs the command; returns the exit code. Errors go to stderr as
// `lensmap ERROR: cubemap : <message>`; the --json summary or a one-line report to stdout.
int run_cubemap(const CubemapOptions& options);

}  // namespace lensmap::cli
