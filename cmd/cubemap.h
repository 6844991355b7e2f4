// lensmap cubemap — convert, mirror and rotate environment maps between stored layouts.
//
//   lensmap cubemap INPUT -o OUTPUT [--in-layout L] [--out-layout L] [--mirror X,Y,Z]
//       [--rotate X,Y,Z:DEGREES] [--lens-axis X,Y,Z] [--face-size N] [--filter NAME]
//       [--latlong-convention NAME] [--memory-limit SIZE] [--json]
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
// Limits: the memory the read and the output need is estimated from the sizes (the input's
// header, the output's size) before they are allocated and refused beyond --memory-limit
// (default LENSMAP_MEMORY_LIMIT, else 8 GiB).
//
// Never a NaN or Inf in an output: NaN and Inf input values are replaced (NaN by 0, +-Inf by
// +-FLT_MAX) before resampling, and the writer fits every value to the output's pixel type
// (half: +-65504); both are counted in a warning and in --json (non_finite_cleaned,
// out_of_range_clamped).
//
// Output is one io::OutputTransaction (io/output.h): files go to temporaries renamed when all
// are complete, devices are written in place; on any error nothing is written. No output may
// be an input file (compared by identity, not by name).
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
  std::string memory_limit;  // "" = LENSMAP_MEMORY_LIMIT, else 8 GiB
  bool json = false;
};

// Runs the command; returns the exit code. Errors go to stderr as
// `lensmap ERROR: cubemap : <message>`; the --json summary or a one-line report to stdout.
int RunCubemap(const CubemapOptions& options);

}  // namespace lensmap::cli
