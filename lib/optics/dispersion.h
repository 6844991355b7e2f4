// lensmap optics — dispersion: the index per wavelength from (n_d, Abbe number V_d).
//
// The Cauchy fit n(lambda) = A + B / lambda^2 used by glTF KHR_materials_dispersion:
// B = (n_d - 1) / (V_d (lambda_F^-2 - lambda_C^-2)), A = n_d - B / lambda_d^2, with the
// Fraunhofer lines F = 486.13 nm, d = 587.56 nm, C = 656.27 nm, and n >= 1 enforced
// (n(lambda) = max(n_d + (n_d - 1)/V_d (523655/lambda^2 - 1.5168), 1) in the glTF text).
#pragma once

#include <array>
#include <vector>

namespace lensmap::optics {

inline constexpr double kLambdaF = 486.13;  // nm, hydrogen F line (blue)
inline constexpr double kLambdad = 587.56;  // nm, helium d line (yellow-green)
inline constexpr double kLambdaC = 656.27;  // nm, hydrogen C line (red)

struct CauchyFit {
  double a = 1.5;  // A
  double b = 0;    // B, in nm^2
  // The index at a wavelength in nanometres, never below 1.
  double Index(double lambda_nm) const;
};

// The fit through n_d with Abbe number V_d > 0. V_d = +inf (or 0 meaning "none", as glTF's
// dispersion = 0) gives a constant index.
CauchyFit CauchyFromAbbe(double n_d, double abbe);

// Indices for the red, green and blue channels at the C, d and F lines, so that
// n_F - n_C = (n_d - 1)/V_d exactly and green is n_d.
std::array<double, 3> RgbIndices(double n_d, double abbe);
inline constexpr std::array<double, 3> kRgbWavelengths = {kLambdaC, kLambdad, kLambdaF};

// N spectral samples at the centres of N equal bins over [lambda_min, lambda_max] nm.
struct SpectralSample {
  double lambda_nm;
  double index;
};
std::vector<SpectralSample> SpectralIndices(double n_d, double abbe, int count,
                                            double lambda_min = 380.0, double lambda_max = 780.0);

}  // namespace lensmap::optics
