// lensmap scene — the lookup of a ray in a layered distance probe (probe.h, ProbeLayers): the
// first crossing along the ray of any layer's stored surface from free space into a solid.
//
// Seen from the probe point o, the layers of a texel split its ray into intervals: in front of
// layer 0, between layers 0 and 1, ... beyond the last. A ray point at distance |q| from o in
// direction d is behind c(d, q) layers, the number of layers j whose g_j = i - |q0| / D_j(d)
// (probe.cpp's g, per layer, 1/D_j bilinear) is <= 0: the layers' distances grow with j, so
// those are layers 0..c - 1. Odd c is inside a solid (between a surface facing o and the one
// behind it facing away), even c free space (Umenhoffer, Patow, Szirmay-Kalos, GPU Gems 3
// ch. 17, Section 17.2: the layered distance map; the parity reading is this project's).
// The ray starts in free space (else p is inside a solid: unconverged, as behind the one
// layer); the linear search's samples (probe.cpp's, the coarse level of layer 0 clearing the
// samples in front of every layer) find the first with c odd. Where two samples in free space
// are behind different numbers of layers, the ray passed through or behind a solid between
// them: up to kBisections levels of midpoints look for a sample inside it (a solid narrower
// than a step, as swept from o). The crossing bracketed is of layer c_b - 1 from its front (c
// grew) or of layer c_b from behind (c fell: the ray enters a solid through its face turned
// away from o); Illinois refines it on that layer's g (or -g). A ray that passes behind a
// solid, beyond its far side, stays in free space: the disocclusions of one layer come back as
// misses.
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>

#include "scene/probe.h"
#include "scene/probe_search.h"

namespace lensmap::scene::probe_search {

namespace {

// Midpoint levels between two free samples behind different numbers of layers (3: 0.285%
// hit/miss mistakes on ProbeLayersTest.DisocclusionsOfOneLayerAndOfThree; 6 finds more false
// crossings on the bilinear ramps at silhouettes, 0.275%, and costs more).
constexpr int kBisections = 3;

// A direction's bilinear taps as texel indices (face * N^2 + row * N + col; -1 beyond a cube
// corner), with probe.cpp's weights bit for bit (Texels::Bilinear's).
struct Taps {
  std::ptrdiff_t index[4];
  float weight[4];
};

class LayerTexels {
 public:
  LayerTexels(const DistanceProbe& probe, const Texels& texels)
      : probe_(probe),
        texels_(texels),
        n2_(static_cast<std::size_t>(probe.map.size) * probe.map.size),
        layers_(probe.layer_count()) {}

  int layers() const { return layers_; }

  Taps Locate(const glm::dvec3& d) const {
    const Footprint f = texels_.Bilinear(d);
    Taps t;
    for (int k = 0; k < 4; ++k) {
      t.weight[k] = f.weight[k];
      t.index[k] = Index(f.texel[k]);
    }
    return t;
  }

  // Layer j's bilinear 1/D at the taps (Footprint::Inverse's, on layer j's distances).
  double Inverse(const Taps& t, int j) const {
    double zs[4], w[4];
    for (int k = 0; k < 4; ++k) {
      const float z = t.index[k] >= 0 ? probe_.layers.z[t.index[k] * layers_ + j] : 0.0f;
      const bool seen = z > 0.0f;
      zs[k] = seen ? z : 1.0;
      w[k] = seen ? t.weight[k] : 0.0;
    }
    const double z01 = zs[0] * zs[1], z23 = zs[2] * zs[3];
    return ((w[0] * zs[1] + w[1] * zs[0]) * z23 + (w[2] * zs[3] + w[3] * zs[2]) * z01) /
           (z01 * z23);
  }

  // The number of layers the ray point of scaled inverse distance i is behind, in [0, layers].
  int Behind(const Taps& t, double r0, double i) const {
    int c = 0;
    while (c < layers_ && GOf(r0, Inverse(t, c), i) <= 0.0) ++c;
    return c;
  }

  // Layer j's radiance over its taps that saw a surface (their weights renormalised; non-finite
  // values count as 0), and the surface of the heaviest of them.
  void Shade(const Taps& t, int j, ProbeLookup* r) const {
    glm::vec3 rgb(0.0f);
    float total = 0.0f, heaviest = -1.0f;
    std::ptrdiff_t best = -1;
    for (int k = 0; k < 4; ++k) {
      if (t.index[k] < 0) continue;
      const bool seen = probe_.layers.z[t.index[k] * layers_ + j] > 0.0f;
      // Layer 0 as the one-layer lookup blends it (every tap: the environment's radiance where
      // it was seen); deeper layers over their taps that saw a surface.
      if (!seen && j > 0) continue;
      const float* px = Texel(t.index[k], j);
      rgb += t.weight[k] * glm::vec3(Finite(px[0]), Finite(px[1]), Finite(px[2]));
      total += t.weight[k];
      if (seen && t.weight[k] > heaviest) heaviest = t.weight[k], best = t.index[k];
    }
    if (total > 0.0f) rgb /= total;
    r->radiance = glm::vec3(Finite(rgb.x), Finite(rgb.y), Finite(rgb.z));
    r->layer = j;
    if (best >= 0) Annotate(probe_, j, static_cast<std::size_t>(best), r);
  }

 private:
  // The index of a texel of layer 0's map (Footprint's pointers); -1 for kNoTexel.
  std::ptrdiff_t Index(const float* p) const {
    for (int f = 0; f < 6; ++f) {
      const float* base = probe_.map.faces[f].data();
      if (p >= base && p < base + 4 * n2_)
        return static_cast<std::ptrdiff_t>(f * n2_) + (p - base) / 4;
    }
    return -1;
  }
  const float* Texel(std::ptrdiff_t index, int j) const {
    const envmap::CubeMap& m = j == 0 ? probe_.map : probe_.layers.deeper[j - 1];
    const auto face = static_cast<std::size_t>(index) / n2_;
    return m.faces[face].data() + 4 * (static_cast<std::size_t>(index) % n2_);
  }

  const DistanceProbe& probe_;
  const Texels& texels_;
  const std::size_t n2_;
  const int layers_;
};

// A ray point and the layers it is behind.
struct Counted {
  RayPoint point;
  int behind;
};

// Illinois on layer j's g times `sign` (+1: the bracket's a is in front of layer j, b behind;
// -1: the reverse), as probe.cpp's Refine.
ProbeLookup RefineLayer(const LayerTexels& lt, const glm::dvec3& o, double r0, int map_size, int j,
                        double sign, RayPoint a, RayPoint b) {
  auto g = [&](const Taps& t, double i) { return sign * GOf(r0, lt.Inverse(t, j), i); };
  a.g = g(lt.Locate(a.dir), a.i);
  Taps tb = lt.Locate(b.dir);
  b.g = g(tb, b.i);
  RayPoint x = b;
  Taps tx = tb;
  bool converged = b.g == 0.0;
  int side = 0;
  const double min_bracket = kMinBracketTexels * 0.5 * std::numbers::pi / map_size;
  for (int it = 0; it < kMaxSecantSteps && !converged && a.g > 0.0 && b.g < 0.0; ++it) {
    const double inv_den = 1.0 / (a.g - b.g);
    const double wa = -b.g * inv_den, wb = a.g * inv_den;
    const glm::dvec3 d = wa * a.dir + wb * b.dir;
    tx = lt.Locate(d);
    const double inv_len = 1.0 / glm::length(d);
    x.dir = d * inv_len;
    x.i = (wa * a.i + wb * b.i) * inv_len;
    x.g = g(tx, x.i);
    if (std::abs(x.g) <= kTolerance * x.i) {
      converged = true;
      break;
    }
    if (x.g < 0.0) {
      b = x;
      if (side < 0) a.g *= 0.5;
      side = -1;
    } else {
      a = x;
      if (side > 0) b.g *= 0.5;
      side = 1;
    }
    if (glm::length(a.dir - b.dir) < min_bracket) break;
  }
  ProbeLookup r;
  r.hit = converged ? ProbeHit::surface : ProbeHit::unconverged;
  glm::dvec3 point = x.i > 0.0 ? o + x.dir * (r0 / x.i) : o;
  if (!(x.i > 0.0) || !Finite(point)) {
    const double w = lt.Inverse(tx, j);
    point = w > 0.0 ? StoredPoint(o, x.dir, w) : o;
  }
  r.point = point;
  lt.Shade(tx, j, &r);
  return r;
}

// Layer j's stored surface in direction dir (unit), as a hit of kind `hit`; the environment
// where layer j saw nothing there.
ProbeLookup StoredHit(const LayerTexels& lt, const glm::dvec3& o, const glm::dvec3& dir, int j,
                      ProbeHit hit) {
  const Taps t = lt.Locate(dir);
  const double w = lt.Inverse(t, j);
  if (!(w > 0.0)) return {};
  ProbeLookup r;
  r.hit = hit;
  r.point = StoredPoint(o, dir, w);
  lt.Shade(t, j, &r);
  return r;
}

}  // namespace

void Annotate(const DistanceProbe& probe, int layer, std::size_t index, ProbeLookup* r) {
  const auto& surfaces = probe.layers.surfaces;
  if (static_cast<std::size_t>(layer) >= surfaces.size() || index >= surfaces[layer].size()) return;
  const ProbeSurface& s = surfaces[layer][index];
  r->object = s.object();
  r->kind = s.kind();
  r->normal = s.normal;
}

ProbeLookup TraceLayers(const DistanceProbe& probe, const glm::dvec3& p, const glm::dvec3& s) {
  const envmap::CubeMap& map = probe.map;
  const Texels texels(probe);
  const LayerTexels lt(probe, texels);
  const glm::dvec3& o = probe.center;
  if (!Finite(p) || !Finite(s) || !Finite(o)) return {};
  glm::dvec3 sd, e0;
  double s_len, r0;
  if (!Normalize(s, &sd, &s_len)) return {};
  const glm::dvec3 q0 = p - o;
  if (!Finite(q0)) return {};
  if (!Normalize(q0, &e0, &r0) || r0 < 1e-300) return StoredHit(lt, o, sd, 0, ProbeHit::surface);
  if (!std::isfinite(r0)) return {};

  // p's layers: behind an odd number, p is inside a solid (unconverged, that layer's surface).
  const int start = lt.Behind(lt.Locate(e0), r0, 1.0);
  if (start % 2 == 1) return StoredHit(lt, o, e0, start - 1, ProbeHit::unconverged);
  const double cos_t = std::clamp(glm::dot(sd, e0), -1.0, 1.0);
  const glm::dvec3 perp = sd - cos_t * e0;
  const double sin_t = glm::length(perp);
  if (sin_t <= kRadialSine) {
    // Radially away from o: the next layer beyond p, from its front. Through o: the last layer
    // in front of p, from behind; with none, from o along s, layer 0.
    if (cos_t >= 0.0) return StoredHit(lt, o, e0, start, ProbeHit::surface);
    if (start > 0) return StoredHit(lt, o, e0, start - 1, ProbeHit::surface);
    return StoredHit(lt, o, sd, 0, ProbeHit::surface);
  }
  const double inv_sin_t = 1.0 / sin_t;
  const glm::dvec3 e1 = perp * inv_sin_t;
  const double cot_t = cos_t * inv_sin_t;
  const double theta = FastAtan2(static_cast<float>(sin_t), static_cast<float>(cos_t));
  const double swept = theta * (map.size * (2.0 / std::numbers::pi));
  const int steps =
      swept < kMaxLinearSteps ? std::max(1, static_cast<int>(swept) + 1) : kMaxLinearSteps;
  const double step = theta / steps;
  Samples smp(texels, e0, e1, sd, cot_t, r0, step, steps);
  // The coarse level of layer 0 clears samples in front of it, hence of every layer (a layer's
  // bilinear 1/D is at most layer 0's: its distances are at least layer 0's, seen where it is).
  std::uint32_t open = (2u << steps) - 1;
  if (texels.accelerated()) open = CoarseOpenSamples(texels, step, cot_t, e0, e1, sd, steps, r0);
  auto count = [&](const RayPoint& x) { return lt.Behind(lt.Locate(x.dir), r0, x.i); };
  auto sample = [&](int k) -> Counted {
    const RayPoint x{smp.dir(k), smp.inv(k), 0.0};
    return {x, open >> k & 1u ? count(x) : 0};
  };
  // The midpoint of two ray points (the homogeneous combination with equal weights).
  auto midpoint = [&](const RayPoint& a, const RayPoint& b) {
    const glm::dvec3 d = a.dir + b.dir;
    const double inv_len = 1.0 / glm::length(d);
    const RayPoint m{d * inv_len, (a.i + b.i) * inv_len, 0.0};
    return Counted{m, count(m)};
  };
  // Whether the ray enters a solid between the free sample lo and the sample hi: hi inside
  // one, or a midpoint within `depth` levels inside one where lo and hi are behind different
  // numbers of layers; the bracket's ends (the first found) in a and b.
  Counted a{}, b{};
  auto enters = [&](auto&& self, const Counted& lo, const Counted& hi, int depth) -> bool {
    if (hi.behind % 2 == 1) return a = lo, b = hi, true;
    if (depth == 0 || lo.behind == hi.behind) return false;
    const Counted m = midpoint(lo.point, hi.point);
    return self(self, lo, m, depth - 1) || self(self, m, hi, depth - 1);
  };
  Counted prev{{e0, 1.0, 0.0}, start};
  bool found = false;
  for (int k = 1; k <= steps && !found; ++k) {
    Counted next = k < steps ? sample(k) : Counted{{sd, 0.0, 0.0}, 0};
    if (k == steps) {
      // At infinity: behind every layer that saw a surface along s.
      const Taps t = lt.Locate(sd);
      while (next.behind < lt.layers() && lt.Inverse(t, next.behind) > 0.0) ++next.behind;
    }
    found = enters(enters, prev, next, kBisections);
    prev = next;
  }
  if (!found) return {};
  if (b.behind > a.behind) {
    return RefineLayer(lt, o, r0, map.size, b.behind - 1, 1.0, a.point, b.point);
  }
  return RefineLayer(lt, o, r0, map.size, b.behind, -1.0, a.point, b.point);
}

}  // namespace lensmap::scene::probe_search
