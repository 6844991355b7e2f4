// lensmap scene — the near field's lookup: a ray against a distance probe by the method of
// distance impostors (probe.h), seen from the probe point o.
//
// The ray q(alpha) = p + t s - o is parametrised by the angle alpha it has swept as seen from o:
// e0 = q0 / |q0|, e1 the unit component of s orthogonal to e0, theta = angle(e0, s),
// dir(alpha) = cos(alpha) e0 + sin(alpha) e1 and, by the law of sines,
// |q(alpha)| = |q0| sin(theta) / sin(theta - alpha), alpha in [0, theta] (theta: the point at
// infinity). Everything is in inverse distances scaled by |q0|, so the point at infinity is 0:
// i(alpha) = |q0| / |q(alpha)| = cos(alpha) - cot(theta) sin(alpha), and
// g(alpha) = i(alpha) - |q0| / D(dir(alpha)), D the stored radial distance (1/D bilinear on the
// cube, 0 where the environment was seen). g > 0: the ray point is in front of the stored
// surface; the first + -> - change of sign is the hit.
//
// A ray point is kept as the homogeneous pair (dir, i): the point o + |q0| dir / i. Any positive
// combination of two such pairs of the same ray is again a point of the ray between them, so the
// secant refinement combines the bracket's ends with the secant weights (no trigonometry, and
// exact next to the point at infinity, where 1 - lambda would cancel).
//
// The acceleration data (probe.h) changes which texels are read, never what is computed from
// them: a sample the coarse level clears is one whose texel test would have passed, and the
// inline lookups reproduce envmap's texels and weights bit for bit, so a lookup returns the same
// with and without it (tests/scene/probe_test.cpp checks it).
//
// A probe with layers behind the first is looked up by probe_layers.cpp (the same search, on
// every layer's distances); this file is the lookup of one layer.
#include "scene/probe.h"

#include "scene/probe_search.h"

namespace lensmap::scene {
namespace probe_search {
namespace {

// The linear search takes one step per texel angle (pi/2)/N swept where theta is small (a ray
// nearly radial from o crosses few texels), else kMaxLinearSteps = 16 steps of theta / 16
// (under 11.25 degrees). A part of the stored surface narrower than a step, as swept along the
// ray from o, can be stepped over (the search then finds a later crossing, or none); a surface
// further from o than |q0| / sin(theta / 16) is found whatever its extent, since all of it lies
// in the last step. Measured on a floor and a box 0.6 from o at N = 256, 200000 rays from
// points within 0.4 of o (as tests/scene/probe_test.cpp): of the hits visible from o, 8 steps miss
// 0.75% (near the box's corners), 12 steps 0.50%, 16 steps 0.37%, 28 steps 0.24%; without the
// acceleration data 8, 12 and 32 steps cost 0.70, 0.85 and 1.6 times the instructions of 16.
// With it a sample costs a float location in the coarse grid (four at a time) and one read of
// it (128 KB at N = 256); only the samples it does not clear read texels. On the glass render
// of bench/nearfield_bench (210000 lookups, 38% hits) a lookup toward the environment reads
// 0.3 texels and 0.1 footprints (without: 15 texels, 2 footprints), a hit 1.9 texels and 3.9
// footprints, 1.85 of them secant steps (without: 10 texels, 4.9 footprints). A lookup reads
// at most 15 single texels, 17 bilinear footprints and 8 more in the refinement.
ProbeLookup TraceOneLayer(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  const envmap::CubeMap& map = probe.map;
  const Texels texels(probe);
  const glm::dvec3& o = probe.center;
  if (!Finite(p) || !Finite(s) || !Finite(o)) return {};
  glm::dvec3 sd, e0;
  double s_len, r0;
  if (!Normalize(s, &sd, &s_len)) return {};
  const glm::dvec3 q0 = p - o;
  if (!Finite(q0)) return {};
  if (!Normalize(q0, &e0, &r0) || r0 < 1e-300) return Plain(texels, o, sd);
  if (!std::isfinite(r0)) return {};

  const double cos_t = std::clamp(glm::dot(sd, e0), -1.0, 1.0);
  const glm::dvec3 perp = sd - cos_t * e0;
  const double sin_t = glm::length(perp);
  // p behind the stored surface as seen from o (g(0) = 1 - |q0| / D(e0) <= 0): no crossing to
  // look for; the radiance of the stored surface in direction e0, unconverged.
  auto behind = [&](const Footprint& f0, double w0) {
    return Surface(ProbeHit::unconverged, f0, StoredPoint(o, e0, w0));
  };
  if (sin_t <= kRadialSine) {
    // Radially away from o: the stored surface in direction e0 = s, if beyond p. Through o:
    // nothing in front of p along e0 (if nothing is behind it), then the plain lookup along s.
    const Footprint f0 = texels.Bilinear(e0);
    const double w0 = f0.Inverse();
    if (r0 * w0 >= 1.0) return behind(f0, w0);
    if (cos_t < 0.0) return Plain(texels, o, sd);
    if (!(w0 > 0.0)) return {};
    return Surface(ProbeHit::surface, f0, StoredPoint(o, e0, w0));
  }
  const double inv_sin_t = 1.0 / sin_t;
  const glm::dvec3 e1 = perp * inv_sin_t;
  const double cot_t = cos_t * inv_sin_t;
  // theta within 4e-7 rad (FastAtan2 in float) is enough: the samples need only lie in
  // [0, theta), i(alpha) and dir(alpha) are exact for whatever alpha they are at.
  const double theta = FastAtan2(static_cast<float>(sin_t), static_cast<float>(cos_t));
  const double swept = theta * (map.size * (2.0 / std::numbers::pi));  // in texel angles
  const int steps =
      swept < kMaxLinearSteps ? std::max(1, static_cast<int>(swept) + 1) : kMaxLinearSteps;

  const double step = theta / steps;
  Samples smp(texels, e0, e1, sd, cot_t, r0, step, steps);
  // The search proper reads one texel per sample (the nearest); where it finds g <= 0 the
  // bilinear g decides, and the bracket's ends are bilinear, so the refinement runs on the
  // bilinear surface (a sample's nearest and bilinear g differ only within a texel of the
  // crossing or of a jump of the stored distance). With the acceleration data the coarse level
  // comes first: where i > |q0| bound, neither the nearest nor the bilinear g can be <= 0, and
  // the sample is cleared without reading its texel (most samples of most rays; every sample
  // of a ray whose surroundings see only the environment).
  // Bit k: sample k's texels must decide (all of them without the acceleration data).
  std::uint32_t open = (2u << steps) - 1;
  if (texels.accelerated()) open = CoarseOpenSamples(texels, step, cot_t, e0, e1, sd, steps, r0);
  // g(0) = 1 - |q0| / D(e0).
  if ((open & 1u) && smp.bilinear(0) <= 0.0) return behind(texels.Bilinear(e0), smp.w_at(0));
  const std::uint32_t tested = open & ((1u << steps) - 2);
  // Without the acceleration data every sample is open: their texels are located first and
  // prefetched, so that the reads overlap.
  const float* nearest[kMaxLinearSteps];
  if (!texels.accelerated()) {
    for (std::uint32_t rest = tested; rest; rest &= rest - 1) {
      const int k = std::countr_zero(rest);
      __builtin_prefetch(nearest[k] = texels.NearestZ(smp.dir(k)));
    }
  }
  int hit = -1;
  for (std::uint32_t rest = tested; rest && hit < 0; rest &= rest - 1) {
    const int k = std::countr_zero(rest);  // the next open sample
    const float z = *(texels.accelerated() ? texels.NearestZ(smp.dir(k)) : nearest[k]);
    if (smp.g_of(InverseDistance(z), smp.inv(k)) <= 0.0 && smp.bilinear(k) <= 0.0) hit = k;
  }
  if (hit < 0) {
    // At alpha = theta, g = -|q0| / D(s): 0 (no crossing) where s sees the environment.
    if (!(open >> steps & 1u)) return {};
    smp.bilinear(steps);
    if (!(smp.w_at(steps) > 0.0)) return {};
    hit = steps;
  }
  // The last sample in front (bilinear); g(0) > 0 ends the walk (g(0) <= 0, which the checks
  // above rule out, would be p behind the stored surface).
  int before = hit - 1;
  while (smp.bilinear(before) <= 0.0) {
    if (before == 0) return behind(texels.Bilinear(e0), smp.w_at(0));
    hit = before--;
  }
  const RayPoint a{smp.dir(before), smp.inv(before), smp.g_at(before)};
  const RayPoint b{smp.dir(hit), smp.inv(hit), smp.g_at(hit)};
  return Refine(texels, o, r0, map.size, a, b);
}

}  // namespace
}  // namespace probe_search

ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  const envmap::CubeMap& map = probe.map;
  if (map.size < 1 || map.channels != 4) return {};
  for (const auto& face : map.faces) {
    if (face.size() != map.face_floats()) return {};
  }
  using probe_search::Annotate, probe_search::Cell, probe_search::CubePosition,
      probe_search::Position;
  if (probe_search::Layered(probe)) return probe_search::TraceLayers(probe, p, s);
  ProbeLookup r = probe_search::TraceOneLayer(probe, p, s);
  // The surface at the texel nearest the hit's direction.
  if (r.hit != ProbeHit::environment && !probe.layers.surfaces.empty()) {
    const glm::dvec3 d = r.point - probe.center;
    if (d != glm::dvec3(0)) {
      const int n = map.size;
      const CubePosition c = Position(d, 0.5 * n);
      Annotate(probe, 0, (static_cast<std::size_t>(c.face) * n + Cell(c.y, n)) * n + Cell(c.x, n),
               &r);
    }
  }
  return r;
}

float ProbeCoarseBound(const DistanceProbe& probe, const glm::vec3& d) {
  const probe_search::Texels texels(probe);
  return texels.accelerated() ? texels.Bound(d) : std::numeric_limits<float>::infinity();
}

}  // namespace lensmap::scene
