#include "render/quadric_lenses.h"

#include <limits>

#include <glm/geometric.hpp>

#include "optics/astigmatic.h"
#include "render/lattice_lens.h"

namespace lensmap::render {

using scene::Object;
using scene::RenderModel;

// Whether any vertex of the object is astigmatic (decided once per render).
bool AnyAstigmatic(const Object& obj) {
  for (const scene::PrincipalCurvature& c : obj.principal)
    if (std::abs(c.k1 - c.k2) > 0.25f * std::max(std::abs(c.k1), std::abs(c.k2))) return true;
  return false;
}

std::optional<optics::QuadricTraced<double>> TraceSeriesQuadrics(
    const SurfacePoint& in, const SurfacePoint& out, RenderModel model, double nu_before, double nu,
    double nu_after, const glm::dvec3& o, const glm::dvec3& dir,
    const optics::Extent<double>* extent) {
  if (model != RenderModel::exact || !in.principal || !out.principal) return std::nullopt;
  return optics::TraceQuadrics(QuadricAt(in), QuadricAt(out), nu_before, nu, nu_after, o, dir,
                               kGuidedBounces, extent);
}

constexpr int kAxisSteps = 3;
constexpr double kAxisNormals = 0.99;

std::optional<AstigmaticTraced> TraceAstigmatic(const SurfacePoint& in, const SurfacePoint& out,
                                                RenderModel model, double nu_before, double nu,
                                                double nu_after, const glm::dvec3& o,
                                                const glm::dvec3& dir, bool radial) {
  AstigmaticTraced r;
  const optics::OsculatingQuadric<double> q1 = QuadricAt(in), q2 = QuadricAt(out);
  // The line's crossings of the quadrics: into the first, out of the second (as TraceQuadrics).
  const double chord = glm::length(out.position - in.position);
  optics::QuadricHit<double> h1, h2;
  auto meet = [&](const glm::dvec3& through, const glm::dvec3& a) {
    const double reach = 2 * (chord + glm::length(through - in.position)) + 1e-9;
    h1 = optics::Intersect(q1, through - reach * a, a, false);
    if (h1.status != optics::Status::ok) return false;
    h2 = optics::Intersect(q2, h1.point, a, true);
    return h2.status == optics::Status::ok;
  };
  glm::dvec3 axis = glm::normalize(dir), through = o;
  if (radial) {
    // The normal line where the ray's line meets the first quadric (the peeled point's if
    // not). (From behind: a paraxial ray's point lies on a vertex plane, maybe past it.)
    const double back = 2 * (chord + glm::length(o - in.position));
    const optics::QuadricHit<double> h = optics::Intersect(q1, o - back * axis, axis, false);
    const bool hit = h.status == optics::Status::ok;
    through = hit ? h.point : in.position;
    axis = hit ? -h.normal : (glm::dot(in.normal, axis) < 0 ? -in.normal : in.normal);
  }
  if (!meet(through, axis)) {
    r.failed = Fallback::miss;
    return r;
  }
  for (int k = 0; k < kAxisSteps; ++k) {
    // The normal lines at the crossings; the next line: their mean direction, through the
    // middle of their closest points (of the crossings where they are parallel).
    const glm::dvec3 m1 = glm::dot(h1.normal, axis) < 0 ? -h1.normal : h1.normal;
    const glm::dvec3 m2 = glm::dot(h2.normal, axis) < 0 ? -h2.normal : h2.normal;
    const glm::dvec3 w = h1.point - h2.point;
    const double b = glm::dot(m1, m2), den = 1 - b * b;
    glm::dvec3 mid = 0.5 * (h1.point + h2.point);
    if (den > 1e-12) {
      const double e = glm::dot(m1, w), f = glm::dot(m2, w);
      const double s = (b * f - e) / den, t = (f - b * e) / den;
      mid = 0.5 * (h1.point + s * m1 + h2.point + t * m2);
    }
    const glm::dvec3 next = glm::normalize(m1 + m2);
    const optics::QuadricHit<double> keep1 = h1, keep2 = h2;
    if (!meet(mid, next)) {
      h1 = keep1;
      h2 = keep2;
      break;
    }
    axis = next;
  }
  if (glm::dot(h1.normal, h2.normal) > -kAxisNormals) return std::nullopt;
  const glm::dvec3 v1 = h1.point, v2 = h2.point;
  const auto frame = optics::LensFrame<double>::Make(axis, v1);
  if (!frame) {
    r.failed = Fallback::outside_domain;
    return r;
  }
  const double d = glm::dot(v2 - v1, axis);
  if (!(d >= 0)) {
    r.failed = Fallback::negative_thickness;
    return r;
  }
  // K = R diag(k1, k2) R^T, signed as rho: convex toward the incoming light is positive (the
  // entry's outward normal faces the light, the exit's looks away from it).
  auto tensor = [&](const optics::OsculatingQuadric<double>& q, double sign) {
    double c = glm::dot(q.d1, frame->u), s = glm::dot(q.d1, frame->v);
    const double len = std::hypot(c, s);
    c = len > 1e-12 ? c / len : 1.0;
    s = len > 1e-12 ? s / len : 0.0;
    return sign * optics::CurvatureTensor(q.k1, q.k2, c, s);
  };
  const optics::AstigmaticLens<double> lens{tensor(q1, 1.0), tensor(q2, -1.0), d, nu,
                                            nu_before,       nu_after};
  r.t = optics::TraceAstigmaticWorld(lens, OpticsModel(model), *frame, optics::Ray<double>{o, dir});
  if (r.t.status != optics::Status::ok) {
    r.failed = FromStatus(r.t.status);
    return r;
  }
  r.d = d;
  r.lens = glm::vec3(float(d), float(0.5 * (lens.K1.xx + lens.K1.yy)),
                     float(0.5 * (lens.K2.xx + lens.K2.yy)));
  return r;
}

std::optional<optics::OsculatingQuadric<double>> InnerWall(const SurfacePoint& sp, double w) {
  if (!std::isfinite(w) || !sp.principal || !(sp.k1 * w < 0.9) || !(sp.k2 * w < 0.9))
    return std::nullopt;
  return optics::OsculatingQuadric<double>::Make(sp.position - w * sp.normal, -sp.normal,
                                                 -sp.k1 / (1 - sp.k1 * w), -sp.k2 / (1 - sp.k2 * w),
                                                 sp.d1);
}

// (Out of line: rare, and kept off the single lens's path.)
[[gnu::noinline]] std::optional<optics::QuadricTraced<double>> GuidedThroughWall(
    const ObjectSetup& setup, const SurfacePoint& in, double path, double nu, const glm::dvec3& eye,
    const glm::dvec3& view) {
  double w = std::numeric_limits<double>::infinity();
  const double step = setup.cavity_spacing, reach = 3 * step;
  for (double t = reach; t < path && step > 0; t += reach) {
    const auto c = setup.cavity->Nearest(in.position, in.position - t * in.normal, reach);
    if (!c) continue;
    w = glm::length(*c - in.position);
    break;
  }
  const auto inner = InnerWall(in, w);
  if (!inner) return std::nullopt;
  const optics::QuadricTraced<double> t =
      optics::TraceQuadrics(QuadricAt(in), *inner, 1.0, nu, 1.0, eye, view, kGuidedBounces);
  if (t.status != optics::Status::ok || !t.back) return std::nullopt;
  return t;
}

}  // namespace lensmap::render
