#include "optics/batch.h"

#include <algorithm>
#include <cmath>

namespace lensmap::optics {
namespace {

// Procedure 4 at one surface (TraceSurface, lens.h) on scalars, its statuses as flags: `miss`
// (the line misses the sphere, or no near root), `tir`.
struct Hit {
  double px, py, z, sx, sy, zeta;
  bool miss, tir;
};
[[gnu::always_inline]] inline Hit SurfaceHitAt(double rho, double ax, double ay, double sx,
                                               double sy, double zeta, double nu1, double nu2) {
  Hit h;
  const double as = ax * sx + ay * sy, aa = ax * ax + ay * ay;
  const double b = zeta - rho * as;
  const double nr = nu1 * rho;
  const double q2 = b * b - nr * nr * aa;
  const double q = std::sqrt(q2);
  const double denom = q + b;
  h.miss = !(q2 >= 0) | !(denom > 0);
  const double t = rho * aa / denom;
  h.px = ax + t * sx;
  h.py = ay + t * sy;
  h.z = t * zeta;
  const double k = (nu2 - nu1) * (nu2 + nu1);  // DiffOfSquares(nu2, nu1)
  const double qp2 = k + q2;
  h.tir = !(qp2 >= 0);
  const double root = std::sqrt(qp2);
  const double sum = root + q;
  const double stable = sum > 0 ? k / sum : 0.0;
  const double gamma = 4.0 * (k < 0 ? -k : k) < q2 ? stable : root - q;
  const double rg = rho * gamma;
  h.sx = sx - rg * h.px;
  h.sy = sy - rg * h.py;
  h.zeta = zeta + gamma * (1.0 - rho * h.z);
  return h;
}

// The lens columns (rho1 to oz, in DirectionColumns' order) a chunk of Kernel reads from ray i0
// on: `c`'s (kStep 1); with kStep 0 entry 0 of them, a lens every ray shares, read stride-0; with
// kSpread that lens spread once over local columns of kChunk entries instead (GCC 12 does not
// vectorise the exact loop on stride-0 reads: glass_sphere_lens_nofresnel/exact measures it).
template <bool kSpread, std::size_t kStep, std::size_t kChunk>
class LensColumns {
 public:
  LensColumns(const DirectionColumns& c, std::size_t n)
      : in_{c.rho1, c.rho2, c.d,  c.nu, c.nu_out, c.ux, c.uy, c.uz, c.vx,
            c.vy,   c.vz,   c.nx, c.ny, c.nz,     c.ox, c.oy, c.oz} {
    if constexpr (kSpread) {
      for (int k = 0; k < kCount; ++k) std::fill_n(spread_[k], std::min(n, kChunk), in_[k][0]);
    }
  }
  const double* At(int k, std::size_t i0) const {
    if constexpr (kSpread) return spread_[k];
    return in_[k] + kStep * i0;
  }

 private:
  static constexpr int kCount = 17;
  const double* in_[kCount];
  double spread_[kSpread ? kCount : 1][kSpread ? kChunk : 1];
};

// One model's loop. Every step is TraceWorldDirection's (frame.h), written out on scalars in its
// order, the conditions as selects: no branch, so the compiler runs it several lanes wide.
template <Model M, bool kEquivalentMirror = false, bool kShared = false>
[[gnu::always_inline]] inline void Kernel(std::size_t n, const DirectionColumns& c) {
  // (A chunk at a time into local columns, copied out after: the outputs then cannot alias the
  // inputs, which spares the vectoriser its run-time alias checks, too many here to make.)
  constexpr std::size_t kChunk = 64;
  // (kShared: one lens, frame and origin for every ray; spread over local columns under exact.)
  constexpr bool kSpread = kShared && M == Model::exact;
  constexpr std::size_t kStep = kShared && !kSpread ? 0 : 1;
  const LensColumns<kSpread, kStep, kChunk> lens(c, n);
  double out_x[kChunk], out_y[kChunk], out_z[kChunk];
  std::int64_t status[kChunk];
  for (std::size_t i0 = 0; i0 < n; i0 += kChunk) {
    const std::size_t m = std::min(kChunk, n - i0);
    const double* rho1 = lens.At(0, i0);
    const double* rho2 = lens.At(1, i0);
    const double* d = lens.At(2, i0);
    const double* nu = lens.At(3, i0);
    const double* nu_out = lens.At(4, i0);
    const double* ux = lens.At(5, i0);
    const double* uy = lens.At(6, i0);
    const double* uz = lens.At(7, i0);
    const double* vx = lens.At(8, i0);
    const double* vy = lens.At(9, i0);
    const double* vz = lens.At(10, i0);
    const double* nx = lens.At(11, i0);
    const double* ny = lens.At(12, i0);
    const double* nz = lens.At(13, i0);
    const double* ox = lens.At(14, i0);
    const double* oy = lens.At(15, i0);
    const double* oz = lens.At(16, i0);
    const double* wx = c.wx + i0;
    const double* wy = c.wy + i0;
    const double* wz = c.wz + i0;
    for (std::size_t i = 0; i < m; ++i) {
      // LensFrame::ToLensDirection, then MakeIncident (Procedure 3, Eq. 4).
      const double lx = wx[i] * ux[kStep * i] + wy[i] * uy[kStep * i] + wz[i] * uz[kStep * i];
      const double ly = wx[i] * vx[kStep * i] + wy[i] * vy[kStep * i] + wz[i] * vz[kStep * i];
      const double lz = wx[i] * nx[kStep * i] + wy[i] * ny[kStep * i] + wz[i] * nz[kStep * i];
      const double len = std::sqrt(lx * lx + ly * ly + lz * lz);
      const double ex = lx / len, ey = ly / len, ez = lz / len;
      const bool valid = (len > 0) & (ez != 0);
      const double sign = ez < 0 ? -1.0 : 1.0;
      const double t = oz[kStep * i] / ez;
      const double ax = ox[kStep * i] - t * ex, ay = oy[kStep * i] - t * ey;
      const double no = nu_out[kStep * i];
      const double sx = no * ex, sy = no * ey;
      const double zeta = no * std::abs(ez);
      const double inv = 1.0 / no;
      // The model (lens.h): the outgoing S' and zeta'.
      double tx = sx, ty = sy, tz = zeta;
      std::int64_t fail = 0;
      bool ok = true;
      if constexpr (M == Model::plate) {
        // TracePlate: only its status (S' = S, zeta' = zeta).
        const double radicand = (nu[kStep * i] - no) * (nu[kStep * i] + no) + zeta * zeta;
        ok = radicand > 0;
        fail = std::int64_t(Status::total_internal_reflection);
      } else if constexpr (M == Model::exact) {
        // TraceModel's exact: two planes as the plate (TracePlate), else TraceExact of the lens
        // (Procedure 4 twice), its first failure the status.
        const bool plate = (rho1[kStep * i] == 0) & (rho2[kStep * i] == 0);
        const double radicand = (nu[kStep * i] - no) * (nu[kStep * i] + no) + zeta * zeta;
        const Hit h1 = SurfaceHitAt(rho1[kStep * i], ax, ay, sx, sy, zeta, no, nu[kStep * i]);
        const double move = (d[kStep * i] - h1.z) / h1.zeta;
        const double a2x = h1.px + move * h1.sx, a2y = h1.py + move * h1.sy;
        const Hit h2 =
            SurfaceHitAt(rho2[kStep * i], a2x, a2y, h1.sx, h1.sy, h1.zeta, nu[kStep * i], no);
        const std::int64_t kMiss = std::int64_t(Status::miss),
                           kTir = std::int64_t(Status::total_internal_reflection),
                           kOutside = std::int64_t(Status::outside_domain);
        std::int64_t lens_fail = 0;  // (ok: 0)
        lens_fail = !(h2.zeta > 0) ? kOutside : lens_fail;
        lens_fail = h2.z < h1.z - d[kStep * i] ? kMiss : lens_fail;
        lens_fail = h2.tir ? kTir : lens_fail;
        lens_fail = h2.miss ? kMiss : lens_fail;
        lens_fail = !(h1.zeta > 0) ? kMiss : lens_fail;
        lens_fail = h1.tir ? kTir : lens_fail;
        lens_fail = h1.miss ? kMiss : lens_fail;
        const std::int64_t plate_fail = radicand > 0 ? 0 : kTir;
        fail = plate ? plate_fail : lens_fail;
        ok = fail == 0;
        tx = plate ? sx : h2.sx;
        ty = plate ? sy : h2.sy;
        tz = plate ? zeta : h2.zeta;
      } else if constexpr (M == Model::thin || M == Model::paraxial || M == Model::mirror) {
        if constexpr (M == Model::thin) {
          // Eq. 13.
          const double k = (no - nu[kStep * i]) * (rho1[kStep * i] - rho2[kStep * i]);
          tx = sx + k * ax;
          ty = sy + k * ay;
        } else if constexpr (M == Model::paraxial) {
          // Eq. 11-12: S' = gamma A + delta S.
          const double beta1 = d[kStep * i] / nu[kStep * i];
          const double gamma1 = (no - nu[kStep * i]) * rho1[kStep * i];
          const double gamma2 = (nu[kStep * i] - no) * rho2[kStep * i];
          const double gamma = gamma1 * beta1 * gamma2 + gamma1 + gamma2;
          const double delta = beta1 * gamma2 + 1.0;
          tx = gamma * ax + delta * sx;
          ty = gamma * ay + delta * sy;
        } else {
          // Theorem 10 and Eq. 14: the equivalent mirror's reflection.
          const double rho_m = 0.5 * (no - nu[kStep * i]) * (rho1[kStep * i] - rho2[kStep * i]);
          tx = 2.0 * rho_m * ax + sx;
          ty = 2.0 * rho_m * ay + sy;
        }
        // Eq. 8 (AxialFromTransverse).
        const double r = no * no - (tx * tx + ty * ty);
        ok = r >= 0;
        fail = std::int64_t(Status::outside_domain);
        tz = std::sqrt(r);
        if constexpr (M == Model::mirror) tz = -tz;
      }
      double px, py, pz;
      if constexpr (M == Model::mirror) {
        // r in world space; s' = M_n r unit (Procedure 11), unless r itself is wanted.
        const double qx = tx * inv, qy = ty * inv, qz = sign * tz * inv;
        const double rx = qx * ux[kStep * i] + qy * vx[kStep * i] + qz * nx[kStep * i];
        const double ry = qx * uy[kStep * i] + qy * vy[kStep * i] + qz * ny[kStep * i];
        const double rz = qx * uz[kStep * i] + qy * vz[kStep * i] + qz * nz[kStep * i];
        const double dn = 2.0 * (nx[kStep * i] * rx + ny[kStep * i] * ry + nz[kStep * i] * rz);
        const double mx = rx - dn * nx[kStep * i], my = ry - dn * ny[kStep * i],
                     mz = rz - dn * nz[kStep * i];
        const double ml = std::sqrt(mx * mx + my * my + mz * mz);
        px = kEquivalentMirror ? rx : mx / ml;
        py = kEquivalentMirror ? ry : my / ml;
        pz = kEquivalentMirror ? rz : mz / ml;
      } else {
        // Trace's unit s' / |s'|, then LensFrame::ToWorldDirection.
        const double qx = tx * inv, qy = ty * inv, qz = sign * tz * inv;
        const double ql = std::sqrt(qx * qx + qy * qy + qz * qz);
        const double gx = qx / ql, gy = qy / ql, gz = qz / ql;
        px = gx * ux[kStep * i] + gy * vx[kStep * i] + gz * nx[kStep * i];
        py = gx * uy[kStep * i] + gy * vy[kStep * i] + gz * ny[kStep * i];
        pz = gx * uz[kStep * i] + gy * vz[kStep * i] + gz * nz[kStep * i];
      }
      out_x[i] = px;
      out_y[i] = py;
      out_z[i] = pz;
      status[i] = !valid ? std::int64_t(Status::outside_domain)
                  : ok   ? std::int64_t(Status::ok)
                         : fail;
    }
    for (std::size_t i = 0; i < m; ++i) {
      c.out_x[i0 + i] = out_x[i];
      c.out_y[i0 + i] = out_y[i];
      c.out_z[i0 + i] = out_z[i];
      c.status[i0 + i] = status[i];
    }
  }
}

// LocalLens (render/lattice_lens.h) on scalars in its order, its cases as selects: every case's
// values formed (a flat surface's centre at p - n / 0 among them, then dropped).
[[gnu::always_inline]] inline void SphereLensKernel(std::size_t n, const SphereLensColumns& c) {
  // (A chunk at a time into local columns, copied out after, as Kernel.)
  constexpr std::size_t kChunk = 64;
  double o_rho1[kChunk], o_rho2[kChunk], o_d[kChunk], o_ux[kChunk], o_uy[kChunk], o_uz[kChunk],
      o_vx[kChunk], o_vy[kChunk], o_vz[kChunk], o_nx[kChunk], o_ny[kChunk], o_nz[kChunk],
      o_ox[kChunk], o_oy[kChunk], o_oz[kChunk];
  std::int64_t o_code[kChunk];
  for (std::size_t i0 = 0; i0 < n; i0 += kChunk) {
    const std::size_t m = std::min(kChunk, n - i0);
    const double* p1x = c.p1x + i0;
    const double* p1y = c.p1y + i0;
    const double* p1z = c.p1z + i0;
    const double* n1x = c.n1x + i0;
    const double* n1y = c.n1y + i0;
    const double* n1z = c.n1z + i0;
    const double* k1 = c.k1 + i0;
    const double* p2x = c.p2x + i0;
    const double* p2y = c.p2y + i0;
    const double* p2z = c.p2z + i0;
    const double* n2x = c.n2x + i0;
    const double* n2y = c.n2y + i0;
    const double* n2z = c.n2z + i0;
    const double* k2 = c.k2 + i0;
    const double* wx = c.wx + i0;
    const double* wy = c.wy + i0;
    const double* wz = c.wz + i0;
    const double* ex = c.ox + i0;
    const double* ey = c.oy + i0;
    const double* ez = c.oz + i0;
    for (std::size_t i = 0; i < m; ++i) {
      const double chx = p2x[i] - p1x[i], chy = p2y[i] - p1y[i], chz = p2z[i] - p1z[i];
      const double chord = std::sqrt(chx * chx + chy * chy + chz * chz);
      const double scale = chord < 1e-12 ? 1e-12 : chord;  // std::max(chord, 1e-12)
      const bool flat1 = std::abs(k1[i]) * scale < 1e-6;
      const bool flat2 = std::abs(k2[i]) * scale < 1e-6;
      const double c1x = flat1 ? 0.0 : p1x[i] - n1x[i] / k1[i];
      const double c1y = flat1 ? 0.0 : p1y[i] - n1y[i] / k1[i];
      const double c1z = flat1 ? 0.0 : p1z[i] - n1z[i] / k1[i];
      const double c2x = flat2 ? 0.0 : p2x[i] - n2x[i] / k2[i];
      const double c2y = flat2 ? 0.0 : p2y[i] - n2y[i] / k2[i];
      const double c2z = flat2 ? 0.0 : p2z[i] - n2z[i] / k2[i];
      const double r1 = flat1 ? 0.0 : 1 / std::abs(k1[i]);
      const double r2 = flat2 ? 0.0 : 1 / std::abs(k2[i]);
      // The axis a and a point `through` on it: both flat, one flat, concentric, or the line
      // through the centres; a flat surface's normal and the centres' line oriented along view.
      const double bx = c2x - c1x, by = c2y - c1y, bz = c2z - c1z;
      const double len = std::sqrt(bx * bx + by * by + bz * bz);
      const double rmin = r2 < r1 ? r2 : r1;  // std::min(r1, r2)
      const bool concentric = len < 1e-2 * rmin;
      const bool any_flat = flat1 | flat2;
      const double fx = flat1 ? n1x[i] : n2x[i], fy = flat1 ? n1y[i] : n2y[i],
                   fz = flat1 ? n1z[i] : n2z[i];  // (n1 when both are flat)
      const double lx = bx / len, ly = by / len, lz = bz / len;
      const double gx = any_flat ? fx : lx, gy = any_flat ? fy : ly, gz = any_flat ? fz : lz;
      const bool flip = gx * wx[i] + gy * wy[i] + gz * wz[i] < 0;
      double ax = flip ? -gx : gx, ay = flip ? -gy : gy, az = flip ? -gz : gz;
      const bool radial = !any_flat & concentric;
      ax = radial ? wx[i] : ax;
      ay = radial ? wy[i] : ay;
      az = radial ? wz[i] : az;
      const double fcx = flat1 ? c2x : c1x, fcy = flat1 ? c2y : c1y, fcz = flat1 ? c2z : c1z;
      double tx = (flat1 & flat2) ? p1x[i] : any_flat ? fcx : c1x;
      double ty = (flat1 & flat2) ? p1y[i] : any_flat ? fcy : c1y;
      double tz = (flat1 & flat2) ? p1z[i] : any_flat ? fcz : c1z;
      tx = radial ? 0.5 * (c1x + c2x) : tx;
      ty = radial ? 0.5 * (c1y + c2y) : ty;
      tz = radial ? 0.5 * (c1z + c2z) : tz;
      // The vertices: a flat surface's tangent plane met by the axis, or the axis point on its
      // sphere nearest the surface point.
      auto vertex = [&](double px, double py, double pz, double nx, double ny, double nz, bool flat,
                        double cx, double cy, double cz, double r, double& vx, double& vy,
                        double& vz) {
        const double den = ax * nx + ay * ny + az * nz;
        const double qx = px - tx, qy = py - ty, qz = pz - tz;
        const double t = std::abs(den) > 1e-12 ? (qx * nx + qy * ny + qz * nz) / den
                                               : qx * ax + qy * ay + qz * az;
        const double sx = px - cx, sy = py - cy, sz = pz - cz;
        const double side = sx * ax + sy * ay + sz * az >= 0 ? 1.0 : -1.0;
        const double sr = side * r;
        vx = flat ? tx + t * ax : cx + sr * ax;
        vy = flat ? ty + t * ay : cy + sr * ay;
        vz = flat ? tz + t * az : cz + sr * az;
      };
      double v1x, v1y, v1z, v2x, v2y, v2z;
      vertex(p1x[i], p1y[i], p1z[i], n1x[i], n1y[i], n1z[i], flat1, c1x, c1y, c1z, r1, v1x, v1y,
             v1z);
      vertex(p2x[i], p2y[i], p2z[i], n2x[i], n2y[i], n2z[i], flat2, c2x, c2y, c2z, r2, v2x, v2y,
             v2z);
      const double d = (v2x - v1x) * ax + (v2y - v1y) * ay + (v2z - v1z) * az;
      const double s1 = (c1x - v1x) * ax + (c1y - v1y) * ay + (c1z - v1z) * az > 0 ? 1.0 : -1.0;
      const double s2 = (c2x - v2x) * ax + (c2y - v2y) * ay + (c2z - v2z) * az > 0 ? 1.0 : -1.0;
      o_rho1[i] = flat1 ? 0.0 : s1 / r1;
      o_rho2[i] = flat2 ? 0.0 : s2 / r2;
      o_d[i] = d;
      // LensFrame::Make(a, v1) (the basis of Duff et al. 2017).
      const double alen = std::sqrt(ax * ax + ay * ay + az * az);
      const bool frame_ok = (alen > 0) & (alen <= 1.7976931348623157e308);  // and finite
      const double nx = ax / alen, ny = ay / alen, nz = az / alen;
      const double sign = std::copysign(1.0, nz);
      const double k = -1.0 / (sign + nz);
      const double b = nx * ny * k;
      const double ux = 1.0 + sign * nx * nx * k, uy = sign * b, uz = -sign * nx;
      const double vx = b, vy = sign + ny * ny * k, vz = -ny;
      o_ux[i] = ux;
      o_uy[i] = uy;
      o_uz[i] = uz;
      o_vx[i] = vx;
      o_vy[i] = vy;
      o_vz[i] = vz;
      o_nx[i] = nx;
      o_ny[i] = ny;
      o_nz[i] = nz;
      // ToLensPoint(eye).
      const double qx = ex[i] - v1x, qy = ey[i] - v1y, qz = ez[i] - v1z;
      o_ox[i] = qx * ux + qy * uy + qz * uz;
      o_oy[i] = qx * vx + qy * vy + qz * vz;
      o_oz[i] = qx * nx + qy * ny + qz * nz;
      const std::int64_t path = any_flat ? kSphereLensFlat : concentric ? kSphereLensConcentric : 0;
      const std::int64_t fail = !(d >= 0)   ? kSphereLensNegativeThickness
                                : !frame_ok ? kSphereLensOutsideDomain
                                            : 0;
      o_code[i] = path | fail;
    }
    for (std::size_t i = 0; i < m; ++i) {
      c.rho1[i0 + i] = o_rho1[i];
      c.rho2[i0 + i] = o_rho2[i];
      c.d[i0 + i] = o_d[i];
      c.ux[i0 + i] = o_ux[i];
      c.uy[i0 + i] = o_uy[i];
      c.uz[i0 + i] = o_uz[i];
      c.vx[i0 + i] = o_vx[i];
      c.vy[i0 + i] = o_vy[i];
      c.vz[i0 + i] = o_vz[i];
      c.nx[i0 + i] = o_nx[i];
      c.ny[i0 + i] = o_ny[i];
      c.nz[i0 + i] = o_nz[i];
      c.ox[i0 + i] = o_ox[i];
      c.oy[i0 + i] = o_oy[i];
      c.oz[i0 + i] = o_oz[i];
      c.code[i0 + i] = o_code[i];
    }
  }
}

}  // namespace

// FresnelDielectric's steps (interface.h) in its order, its early returns as selects (the
// square root of a negative where it returns 1 is computed and dropped: no trap, this file
// is compiled with -fno-trapping-math).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void FresnelColumns(
    std::size_t n, const double* cos_i, const double* eta, double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double e = eta[i], a = std::abs(cos_i[i]);
    const bool invalid = !(e > 0.0) | !(a == a);
    const double ci = a < 1.0 ? a : 1.0;
    const double sin2_t = (1.0 - ci) * (1.0 + ci) / (e * e);
    const bool total = !(sin2_t < 1.0);
    const double ct = std::sqrt(1.0 - sin2_t);
    const double rs = (ci - e * ct) / (ci + e * ct);
    const double rp = (e * ci - ct) / (e * ci + ct);
    const double f = 0.5 * (rs * rs + rp * rp);
    const double clamped = f == f ? (f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f)) : 1.0;
    out[i] = (invalid | total) ? 1.0 : clamped;
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void SphereLenses(
    std::size_t n, const SphereLensColumns& c) {
  SphereLensKernel(n, c);
}

template <bool kShared>
[[gnu::always_inline]] inline void Dispatch(Model model, bool equivalent_mirror, std::size_t n,
                                            const DirectionColumns& c) {
  switch (model) {
    case Model::none:
      return Kernel<Model::none, false, kShared>(n, c);
    case Model::plate:
      return Kernel<Model::plate, false, kShared>(n, c);
    case Model::thin:
      return Kernel<Model::thin, false, kShared>(n, c);
    case Model::paraxial:
      return Kernel<Model::paraxial, false, kShared>(n, c);
    case Model::mirror:
      return equivalent_mirror ? Kernel<Model::mirror, true, kShared>(n, c)
                               : Kernel<Model::mirror, false, kShared>(n, c);
    case Model::exact:
      return Kernel<Model::exact, false, kShared>(n, c);
  }
}

// (8 lanes wide where the CPU has AVX-512, 4 with AVX2, 2 otherwise.)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void TraceDirections(
    Model model, bool equivalent_mirror, std::size_t n, const DirectionColumns& c, bool shared) {
  if (shared) return Dispatch<true>(model, equivalent_mirror, n, c);
  Dispatch<false>(model, equivalent_mirror, n, c);
}

}  // namespace lensmap::optics
