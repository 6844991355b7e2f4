#include "render/lattice_lens.h"

namespace lensmap::render {

glm::dvec3 ExitOnSecondSphere(const SampleLens& sl, const optics::Traced<double>& t) {
  if (sl.lens.rho2 == 0) return t.origin;
  const double r = 1 / sl.lens.rho2;  // signed: the centre at z = d + r on the axis
  const glm::dvec3 c = sl.frame.ToWorldPoint({0, 0, sl.lens.d + r});
  const glm::dvec3 oc = t.origin - c;
  const double b = glm::dot(oc, t.direction);
  const double disc = b * b - (glm::dot(oc, oc) - r * r);
  if (!(disc >= 0)) return t.origin;
  const double root = std::sqrt(disc);
  const double u0 = -b - root, u1 = -b + root;
  const double u = std::abs(u0) < std::abs(u1) ? u0 : u1;
  return std::isfinite(u) ? t.origin + u * t.direction : t.origin;
}

}  // namespace lensmap::render
