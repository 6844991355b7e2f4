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
// are formed, -ffp-contract=off).
void TraceDirections(Model model, bool equivalent_mirror, std::size_t n, const DirectionColumns& c);

// For i < n: out[i] = FresnelDielectric(cos_i[i], eta[i]), to the bit, several lanes wide.
void FresnelColumns(std::size_t n, const double* cos_i, const double* eta, double* out);

}  // namespace lensmap::optics
