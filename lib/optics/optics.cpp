#include <algorithm>
#include <cmath>

#include "optics/dispersion.h"
#include "optics/lens.h"

namespace lensmap::optics {

std::optional<Model> ModelFromString(std::string_view name) {
  for (Model m : kAllModels) {
    if (ToString(m) == name) return m;
  }
  return std::nullopt;
}

double CauchyFit::Index(double lambda_nm) const {
  return std::max(a + b / (lambda_nm * lambda_nm), 1.0);
}

CauchyFit CauchyFromAbbe(double n_d, double abbe) {
  if (!(abbe > 0) || std::isinf(abbe)) return {n_d, 0.0};
  const double b =
      (n_d - 1.0) / (abbe * (1.0 / (kLambdaF * kLambdaF) - 1.0 / (kLambdaC * kLambdaC)));
  return {n_d - b / (kLambdad * kLambdad), b};
}

std::array<double, 3> RgbIndices(double n_d, double abbe) {
  const CauchyFit fit = CauchyFromAbbe(n_d, abbe);
  return {fit.Index(kRgbWavelengths[0]), fit.Index(kRgbWavelengths[1]),
          fit.Index(kRgbWavelengths[2])};
}

std::vector<SpectralSample> SpectralIndices(double n_d, double abbe, int count, double lambda_min,
                                            double lambda_max) {
  std::vector<SpectralSample> out;
  if (count <= 0) return out;
  const CauchyFit fit = CauchyFromAbbe(n_d, abbe);
  out.reserve(static_cast<std::size_t>(count));
  const double step = (lambda_max - lambda_min) / count;
  for (int i = 0; i < count; ++i) {
    const double lambda = lambda_min + (i + 0.5) * step;
    out.push_back({lambda, fit.Index(lambda)});
  }
  return out;
}

}  // namespace lensmap::optics
