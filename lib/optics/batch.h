// lensmap optics — many rays at once: TraceWorldDirection over columns of inputs (structure of
// arrays), for every model, each written without a branch per ray (exact's cases and statuses
// as selects), in a loop the compiler vectorises. The renderer traces a row of glass
// samples' lenses with it; one sample's model alone is a chain of square roots and divisions
// the core waits on, where eight lanes side by side overlap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "optics/frame.h"

namespace lensmap::optics {

// n rays in double precision, each through its own lens and frame: columns of n entries each.
struct DirectionColumns {
  // The lens (Lens<double>'s fields).
  const double *rho1 = nullptr, *rho2 = nullptr, *d = nullptr, *nu = nullptr, *nu_out = nullptr;
  // Its frame's unit vectors u, v, n (LensFrame<double>'s).
  const double *ux = nullptr, *uy = nullptr, *uz = nullptr, *vx = nullptr, *vy = nullptr,
               *vz = nullptr, *nx = nullptr, *ny = nullptr, *nz = nullptr;
  // The ray: its origin in the lens frame, its world direction.
  const double *ox = nullptr, *oy = nullptr, *oz = nullptr;
  const double *wx = nullptr, *wy = nullptr, *wz = nullptr;
  // Out: the outgoing world direction (meaningful only where the status is ok: elsewhere any
  // value, NaN included), the status as std::int64_t(Status) (a column as wide as the others:
  // the vectoriser wants one lane width).
  double *out_x = nullptr, *out_y = nullptr, *out_z = nullptr;
  std::int64_t* status = nullptr;
};

// For i < n: TraceWorldDirection(lens_i, model, frame_i, origin_i, direction_i, out_i,
// equivalent_mirror), to the bit (the same operations in the same order; no fused multiply-adds
// are formed, -ffp-contract=off). With `shared`, every ray's lens, frame and origin are entry 0
// of their columns.
void TraceDirections(Model model, bool equivalent_mirror, std::size_t n, const DirectionColumns& c,
                     bool shared = false);

// n lenses of the lattice of lenses (Section 2), each from the osculating spheres at its entry
// and exit points: columns of n entries each.
struct SphereLensColumns {
  // The entry's point, unit outward normal and curvature; the exit's; the view direction.
  const double *p1x = nullptr, *p1y = nullptr, *p1z = nullptr, *n1x = nullptr, *n1y = nullptr,
               *n1z = nullptr, *k1 = nullptr;
  const double *p2x = nullptr, *p2y = nullptr, *p2z = nullptr, *n2x = nullptr, *n2y = nullptr,
               *n2z = nullptr, *k2 = nullptr;
  const double *wx = nullptr, *wy = nullptr, *wz = nullptr;
  // In: the eye in world space; out: the eye in the lens frame (LensFrame::ToLensPoint).
  double *ox = nullptr, *oy = nullptr, *oz = nullptr;
  // Out: the lens's rho1, rho2 and d, its frame's u, v, n (meaningful where `code` has no
  // failure), and what the construction met (the kSphereLens bits below).
  double *rho1 = nullptr, *rho2 = nullptr, *d = nullptr;
  double *ux = nullptr, *uy = nullptr, *uz = nullptr, *vx = nullptr, *vy = nullptr, *vz = nullptr,
         *nx = nullptr, *ny = nullptr, *nz = nullptr;
  std::int64_t* code = nullptr;
};

// What a lens of SphereLenses met: the lens paths (a flat surface, concentric spheres) and the
// failures (no lens: a negative thickness, an axis outside the frame's domain): SphereLensColumns'
// code's bits.
inline constexpr std::int64_t kSphereLensFlat = 1, kSphereLensConcentric = 2,
                              kSphereLensNegativeThickness = 4, kSphereLensOutsideDomain = 8;

// For i < n: render/lattice_lens.h's LocalLens (concentric_radial false) of entry i and exit i
// seen along view i, and the eye in its frame, to the bit (the same operations in the same
// order, the cases as selects).
void SphereLenses(std::size_t n, const SphereLensColumns& c);

// For i < n: out[i] = FresnelDielectric(cos_i[i], eta[i]), to the bit, several lanes wide.
void FresnelColumns(std::size_t n, const double* cos_i, const double* eta, double* out);

}  // namespace lensmap::optics
