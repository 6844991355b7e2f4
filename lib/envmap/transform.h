// lensmap — environment maps: transforms (rotations, mirrors, the cube's 48 symmetries) and
// resampling between cube maps and lat-long maps.
//
// Semantics of every matrix M here: the output map at direction r shows the input at direction
// M r,  env'(r) = env(M r).  So for a rotation R that should carry the content seen at d to R d,
// pass M = R^T (the inverse); a mirror is its own inverse. M need not be orthogonal but must be
// invertible; directions are used unnormalised.
//
// Resampling filter: each output texel is the solid-angle weighted mean of k x k sub-samples on a
// regular grid over the texel's footprint (a box over the texel's solid angle: sub-sample weight
// (1 + a^2 + b^2)^(-3/2) on a cube face, cos(latitude) on a lat-long map); each sub-sample
// reconstructs the input at M r with the chosen kernel (sample.h), seamlessly across cube edges
// and around the lat-long seam and poles. Values are never clamped from above (HDR survives).
// Kernels with negative lobes (Catmull-Rom, Lanczos 3) can ring below 0 next to bright edges:
// by default such negative results are set to 0 (ResampleOptions::clamp_negative) and counted
// (ResampleOptions::negative_clamped). Bilinear and B-spline outputs are convex combinations of
// input texels and are never altered.
//
// All resampling runs in parallel (TBB, over output rows); every output texel is computed alone
// from the same inputs in the same order, so the result is bit-identical for any thread count.
#pragma once

#include <array>
#include <optional>

#include <glm/glm.hpp>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "envmap/mapping.h"
#include "envmap/sample.h"

namespace lensmap::envmap {

// ---- Matrices -----------------------------------------------------------------------------------

// The mirror in the plane through the origin with normal n: I - 2 n n^T for n normalised.
// Error when n is zero or not finite.
Expected<glm::dmat3> MirrorMatrix(const glm::dvec3& n);

// The right-handed rotation by `degrees` about `axis` (normalised here): counter-clockwise when
// the axis points at the viewer. Multiples of 90 degrees use exact sines and cosines, so a
// quarter turn about a coordinate axis is exactly a signed permutation. Error when the axis is
// zero or not finite.
Expected<glm::dmat3> RotationMatrix(const glm::dvec3& axis, double degrees);

// ---- The cube's 48 symmetries ------------------------------------------------------------------

// A signed axis permutation: (M r)[i] = sign[i] * r[perm[i]]. perm is a permutation of {0, 1, 2},
// sign entries are +1 or -1. The default is the identity.
struct SignedPermutation {
  std::array<int, 3> perm{0, 1, 2};
  std::array<int, 3> sign{1, 1, 1};

  glm::dmat3 Matrix() const;
  glm::dvec3 Apply(const glm::dvec3& r) const;
  // The inverse (also the transpose of Matrix()).
  SignedPermutation Inverse() const;
  bool operator==(const SignedPermutation&) const = default;
};

// The product a * b as matrices: (a * b) r = a (b r).
SignedPermutation Compose(const SignedPermutation& a, const SignedPermutation& b);

// All 48 signed permutations (the full octahedral group, rotations and reflections), the identity
// first.
std::array<SignedPermutation, 48> AllCubeSymmetries();

// The signed permutation equal to m within `tol` in every entry, or nullopt when m is not one.
std::optional<SignedPermutation> AsCubeSymmetry(const glm::dmat3& m, double tol = 1e-9);

// How a symmetry moves texels: output face f, texel (col, row) of an N x N map, is input face
// src_face, texel (x', y') with x = swap ? row : col, y = swap ? col : row,
// x' = flip_col ? N-1-x : x, y' = flip_row ? N-1-y : y. Derived from the face frames (mapping.h):
// texel centres map exactly onto texel centres.
struct FaceTexelMap {
  int src_face = 0;
  bool swap = false;      // transpose
  bool flip_col = false;  // mirror left-right (in the input face)
  bool flip_row = false;  // mirror top-bottom (in the input face)
};
std::array<FaceTexelMap, 6> SymmetryTexelMaps(const SignedPermutation& p);

// The cube map whose direction r shows `src` at p.Apply(r): a face permutation plus a
// rotate/flip/transpose per face, bit-exact copies of texels, no filtering. Writes into *dst
// (its faces reallocated only if their size differs; dst == &src works through a temporary).
// Runs in parallel. Precondition: Validate(src) holds.
void ApplySymmetry(const CubeMap& src, const SignedPermutation& p, CubeMap* dst);
CubeMap ApplySymmetry(const CubeMap& src, const SignedPermutation& p);

// ---- Resampling ---------------------------------------------------------------------------------

struct ResampleOptions {
  Filter filter = Filter::bilinear;
  // Sub-samples per axis per output texel; 0 picks max(2, ceil(2 x input/output texel density)),
  // at most 16: two sub-samples per input texel spacing (e.g. lat-long 1024 x 512 -> cube 256:
  // 3; back: 2). 1 samples texel centres only (a point-sampled reconstruction). At most 64.
  int supersample = 0;
  // Set negative results of negative-lobed kernels to 0 (see above). Off for signed data.
  bool clamp_negative = true;
  // If given, gets the number of values (texel channels) the clamp set to 0; 0 when nothing
  // was resampled or the kernel has no negative lobes.
  long long* negative_clamped = nullptr;
};

// Cube -> cube: out(r) = src(M r), out_size x out_size faces, same channels.
// Errors: invalid src (Validate), out_size < 1, supersample outside [0, 64], singular or
// non-finite M.
Expected<CubeMap> ResampleCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                               const ResampleOptions& options = {});

// Lat-long -> cube: out(r) = src(M r), src read in `convention`.
Expected<CubeMap> LatLongToCube(const LatLongMap& src, int out_size,
                                const glm::dmat3& m = glm::dmat3(1.0),
                                const ResampleOptions& options = {},
                                LatLongConvention convention = LatLongConvention::exr);

// Cube -> lat-long: a width x height map in `convention`, out(r) = src(M r).
Expected<LatLongMap> CubeToLatLong(const CubeMap& src, int width, int height,
                                   const glm::dmat3& m = glm::dmat3(1.0),
                                   const ResampleOptions& options = {},
                                   LatLongConvention convention = LatLongConvention::exr);

// Lat-long -> lat-long: out(r) = src(M r); also converts between conventions (M = identity).
Expected<LatLongMap> ResampleLatLong(const LatLongMap& src, const glm::dmat3& m, int width,
                                     int height, const ResampleOptions& options = {},
                                     LatLongConvention src_convention = LatLongConvention::exr,
                                     LatLongConvention dst_convention = LatLongConvention::exr);

// out(r) = src(M r) for a cube map. When M is a cube symmetry (within 1e-9) and out_size equals
// src.size (or is 0, meaning src.size) this is ApplySymmetry: exact, no filtering. Otherwise it
// resamples with `options`. *exact (if given) tells which path ran.
Expected<CubeMap> TransformCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                                const ResampleOptions& options, bool* exact = nullptr);
Expected<CubeMap> TransformCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                                Filter filter = Filter::bilinear, bool* exact = nullptr);

}  // namespace lensmap::envmap
