// lensmap render — the lattice of lenses (Section 2): a sample's lens from the osculating spheres
// at its entry and exit points.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "optics/frame.h"
#include "optics/lens.h"
#include "render/frame.h"
#include "render/surface.h"
#include "render/tile_counters.h"

namespace lensmap::render {

// The lens of one glass sample.
struct SampleLens {
  optics::Lens<double> lens;
  optics::LensFrame<double> frame;
};

// The lattice of lenses (Section 2): the osculating spheres at the entry and the exit, the
// axis through both centres, the vertices where it meets them, d between the vertices. Flat
// surfaces (centre at infinity) make the axis follow their normal; concentric spheres leave it
// free (then: through the centre, along the ray). Returns the fallback when no lens exists;
// counts the degenerate cases in `counters` unless null. (Inlined: a call per glass sample.)
[[gnu::always_inline]] inline std::optional<Fallback> LocalLens(
    const SurfacePoint& in, const SurfacePoint& out, const glm::dvec3& view, double ior,
    SampleLens& result, TileCounters* counters, bool concentric_radial = false) {
  const double chord = glm::length(out.position - in.position);
  const double scale = std::max(chord, 1e-12);
  const bool flat1 = std::abs(in.curvature) * scale < 1e-6;
  const bool flat2 = std::abs(out.curvature) * scale < 1e-6;
  const glm::dvec3 c1 = flat1 ? glm::dvec3(0) : in.position - in.normal / in.curvature;
  const glm::dvec3 c2 = flat2 ? glm::dvec3(0) : out.position - out.normal / out.curvature;
  const double r1 = flat1 ? 0 : 1 / std::abs(in.curvature);
  const double r2 = flat2 ? 0 : 1 / std::abs(out.curvature);
  auto oriented = [&](glm::dvec3 a) { return glm::dot(a, view) < 0 ? -a : a; };
  glm::dvec3 a, through;
  if (flat1 && flat2) {
    if (counters) counters->Count(LensPath::flat);
    a = oriented(in.normal);
    through = in.position;
  } else if (flat1 || flat2) {
    if (counters) counters->Count(LensPath::flat);
    a = oriented(flat1 ? in.normal : out.normal);
    through = flat1 ? c2 : c1;
  } else {
    const glm::dvec3 between = c2 - c1;
    const double len = glm::length(between);
    // Centres closer than 1% of the smaller radius: the axis through them is ill-defined
    // (a tessellated sphere puts its two fitted centres about 1e-3 R apart).
    if (len < 1e-2 * std::min(r1, r2)) {
      if (counters) counters->Count(LensPath::concentric);
      // (In a series, for the thick models: the radius through the entry point, so that a wall
      // of a hollow sphere, met anywhere, has its vertices in order; exact tracing does not
      // depend on the choice. The thin lens neglects the thickness: on that axis the ray would
      // meet it at A = 0 and not bend, so it keeps the axis along the ray.)
      a = concentric_radial ? oriented(in.normal) : view;
      through = concentric_radial ? c1 : 0.5 * (c1 + c2);
    } else {
      a = oriented(between / len);
      through = c1;
    }
  }
  // The vertex of a surface: the axis point on its sphere nearest the surface point, or the
  // axis's crossing with its tangent plane when flat.
  auto vertex = [&](const SurfacePoint& sp, bool flat, const glm::dvec3& c, double r) {
    if (flat) {
      const double den = glm::dot(a, sp.normal);
      const double t = std::abs(den) > 1e-12 ? glm::dot(sp.position - through, sp.normal) / den
                                             : glm::dot(sp.position - through, a);
      return through + t * a;
    }
    const double side = glm::dot(sp.position - c, a) >= 0 ? 1.0 : -1.0;
    return c + side * r * a;
  };
  const glm::dvec3 v1 = vertex(in, flat1, c1, r1), v2 = vertex(out, flat2, c2, r2);
  const double d = glm::dot(v2 - v1, a);
  if (!(d >= 0)) return Fallback::negative_thickness;
  // Signed curvature: rho > 0 when the centre lies on the +axis side of the vertex.
  const double rho1 = flat1 ? 0 : (glm::dot(c1 - v1, a) > 0 ? 1 : -1) / r1;
  const double rho2 = flat2 ? 0 : (glm::dot(c2 - v2, a) > 0 ? 1 : -1) / r2;
  const auto frame = optics::LensFrame<double>::Make(a, v1);
  if (!frame) return Fallback::outside_domain;
  result.lens = {rho1, rho2, d, ior, 1.0};
  result.frame = *frame;
  return std::nullopt;
}

// The fallback of a lens model's status.
inline Fallback FromStatus(optics::Status s) {
  switch (s) {
    case optics::Status::total_internal_reflection:
      return Fallback::tir;
    case optics::Status::miss:
      return Fallback::miss;
    default:
      return Fallback::outside_domain;
  }
}

// A lens of spheres traced with its model and, for an object's lens under exact, retried with
// the paraxial matrix of the same lens (Eq. 12) where exact has no ray (a miss, total internal
// reflection): the outcome, and the model's own status (not ok where the retry found a ray).
struct LensStatus {
  optics::Status status = optics::Status::ok, model_status = optics::Status::ok;
};

// The retry of a lens whose model gave `model_status`, when `retry`: `trace(m)` traces the lens
// with model m and returns its status. The one policy of ShadeGlass and RowTracer.
template <class Trace>
LensStatus TraceWithRetry(optics::Status model_status, bool retry, Trace&& trace) {
  LensStatus s{model_status, model_status};
  if (model_status != optics::Status::ok && retry &&
      trace(optics::Model::paraxial) == optics::Status::ok)
    s.status = optics::Status::ok;
  return s;
}

// The exact model's exit point A' on the second sphere (Procedure 4), from the outgoing ray
// that TraceWorld places on the exit vertex plane: the line's crossing of the sphere nearest that
// plane. A flat second surface, or a line that misses the sphere by rounding, keeps the plane's
// point.
glm::dvec3 ExitOnSecondSphere(const SampleLens& sl, const optics::Traced<double>& t);

}  // namespace lensmap::render
