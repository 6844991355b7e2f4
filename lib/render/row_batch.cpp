#include "render/row_batch.h"
#include "render/lattice_lens.h"

namespace lensmap::render {

optics::DirectionColumns RowTracer::ColumnsFrom(std::size_t a, bool shared) const {
  optics::DirectionColumns c;
  const double* v = shared ? shared_[std::size_t(slots_[a].shared)].v.data() : nullptr;
  auto in = [&](Column k) { return shared ? v + k : Col(k) + a; };
  c.rho1 = in(kRho1);
  c.rho2 = in(kRho2);
  c.d = in(kD);
  c.nu = in(kNu);
  c.nu_out = in(kNuOut);
  c.ux = in(kUx);
  c.uy = in(kUy);
  c.uz = in(kUz);
  c.vx = in(kVx);
  c.vy = in(kVy);
  c.vz = in(kVz);
  c.nx = in(kNx);
  c.ny = in(kNy);
  c.nz = in(kNz);
  c.ox = in(kOx);
  c.oy = in(kOy);
  c.oz = in(kOz);
  c.wx = Col(kWx) + a;
  c.wy = Col(kWy) + a;
  c.wz = Col(kWz) + a;
  c.out_x = Col(kOutX) + a;
  c.out_y = Col(kOutY) + a;
  c.out_z = Col(kOutZ) + a;
  c.status = status_.get() + a;
  return c;
}

void RowTracer::MakeLattice(std::size_t a, std::size_t b) {
  optics::SphereLensColumns c;
  c.p1x = Col(kP1x) + a;
  c.p1y = Col(kP1y) + a;
  c.p1z = Col(kP1z) + a;
  c.n1x = Col(kN1x) + a;
  c.n1y = Col(kN1y) + a;
  c.n1z = Col(kN1z) + a;
  c.k1 = Col(kK1) + a;
  c.p2x = Col(kP2x) + a;
  c.p2y = Col(kP2y) + a;
  c.p2z = Col(kP2z) + a;
  c.n2x = Col(kN2x) + a;
  c.n2y = Col(kN2y) + a;
  c.n2z = Col(kN2z) + a;
  c.k2 = Col(kK2) + a;
  c.wx = Col(kWx) + a;
  c.wy = Col(kWy) + a;
  c.wz = Col(kWz) + a;
  c.ox = Col(kOx) + a;
  c.oy = Col(kOy) + a;
  c.oz = Col(kOz) + a;
  c.rho1 = Col(kRho1) + a;
  c.rho2 = Col(kRho2) + a;
  c.d = Col(kD) + a;
  c.ux = Col(kUx) + a;
  c.uy = Col(kUy) + a;
  c.uz = Col(kUz) + a;
  c.vx = Col(kVx) + a;
  c.vy = Col(kVy) + a;
  c.vz = Col(kVz) + a;
  c.nx = Col(kNx) + a;
  c.ny = Col(kNy) + a;
  c.nz = Col(kNz) + a;
  c.code = code_.get() + a;
  optics::SphereLenses(b - a, c);
}

void RowTracer::Trace() {
  // The lattice's lenses made, a run of them at a time.
  for (std::size_t a = 0; a < n_;) {
    if (!slots_[a].lattice) {
      ++a;
      continue;
    }
    std::size_t b = a + 1;
    while (b < n_ && slots_[b].lattice) ++b;
    MakeLattice(a, b);
    a = b;
  }
  for (std::size_t a = 0; a < n_;) {
    // (A run: one model, one mirrored or not, one shared lens or none.)
    const optics::Model model = slots_[a].model;
    const bool mirrored = slots_[a].mirrored;
    const std::int32_t shared = slots_[a].shared;
    std::size_t b = a + 1;
    while (b < n_ && slots_[b].model == model && slots_[b].mirrored == mirrored &&
           slots_[b].shared == shared)
      ++b;
    optics::TraceDirections(model, mirrored, b - a, ColumnsFrom(a, shared >= 0), shared >= 0);
    for (std::size_t i = a; i < b; ++i) {
      Slot& l = slots_[i];
      l.status = l.model_status = optics::Status(status_[i]);
      if (l.status == optics::Status::ok || !l.exact_retry) continue;
      // The columns' model failed: the paraxial retry, as one lens.
      glm::dvec3 d;
      const LensStatus s = TraceWithRetry(l.model_status, true, [&](optics::Model m) {
        return optics::TraceWorldDirection(lens(i), m, frame(i), local_eye(i), Vec3(kWx, i), d);
      });
      l.status = s.status;
      if (l.status == optics::Status::ok) {
        Col(kOutX)[i] = d.x;
        Col(kOutY)[i] = d.y;
        Col(kOutZ)[i] = d.z;
      }
    }
    a = b;
  }
  // Fresnel's factors (eta 0 where none is wanted: FresnelDielectric's 1, dropped by F).
  if (any_fresnel_) optics::FresnelColumns(n_, Col(kCosI), Col(kEta), Col(kF));
}

}  // namespace lensmap::render
