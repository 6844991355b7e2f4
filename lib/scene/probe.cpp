// lensmap scene — interim probe lookup (a plain march); replaced by the distance-impostor search.
#include "scene/probe.h"
#include <glm/geometric.hpp>
#include "envmap/sample.h"
namespace lensmap::scene {
ProbeLookup TraceProbe(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  ProbeLookup r;
  if (probe.map.channels != 4) return r;
  glm::dvec3 q0 = p - probe.center, d = glm::normalize(s);
  double t = 0, dt = 0.02;
  for (int i = 0; i < 400; ++i, t += dt, dt *= 1.02) {
    glm::dvec3 q = q0 + t * d;
    float v[4];
    envmap::SampleBilinear(probe.map, q, v);
    if (std::isfinite(v[3]) && glm::length(q) >= v[3]) {
      r.hit = ProbeHit::surface; r.radiance = {v[0], v[1], v[2]}; r.point = probe.center + q; return r;
    }
  }
  return r;
}
}
