// lensmap reference — the exact Fresnel reflectance of a smooth dielectric interface.
//
// The rasterizer's glass and the reference tracer use one formula, optics::fresnel_dielectric;
// this name is kept for lib/reference/raytrace.cpp.
#pragma once

#include "optics/interface.h"

namespace lensmap::reference {

// Unpolarised reflectance of a smooth interface between two dielectrics (no absorption): the
// mean of the s- and p-polarised Fresnel reflectances,
//   r_s = (cos_i - eta cos_t) / (cos_i + eta cos_t),
//   r_p = (eta cos_i - cos_t) / (eta cos_i + cos_t),
//   F = (r_s^2 + r_p^2) / 2,  with sin_t^2 = (1 - cos_i^2) / eta^2 (Snell),
// where cos_i is the cosine of the angle of incidence (its absolute value is used; clamped to
// [0, 1]) and eta = n2 / n1 is the index of the medium the light enters over the index of the
// medium it comes from (glass entered from air: eta = ior; leaving glass: eta = 1 / ior).
// Returns 1 on total internal reflection (sin_t^2 >= 1) and at grazing incidence (cos_i = 0),
// ((1 - eta)/(1 + eta))^2 at normal incidence (0.04 for eta = 1.5). eta <= 0 or NaN gives 1;
// any input gives a value in [0, 1], never NaN. Reciprocal: F(cos_i, eta) = F(cos_t, 1/eta).
template <class T>
T FresnelDielectric(T cos_i, T eta) {
  return optics::fresnel_dielectric(cos_i, eta);  // one formula for the rasterizer and here
}

}  // namespace lensmap::reference
