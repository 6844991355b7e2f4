// lensmap scene — making a distance probe (probe.h): its acceleration data (the distances
// alone and the coarse level of bounds) and its layers' interleaved distances.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "envmap/mapping.h"
#include "envmap/sample.h"
#include "scene/probe.h"
#include "scene/probe_search.h"

namespace lensmap::scene {

namespace probe_search {
namespace {

// The smallest float >= x (x >= 0, at most 1 / kMinDistance).
float FloatAtLeast(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) >= x ? f
                                     : std::nextafter(f, std::numeric_limits<float>::infinity());
}

// The largest 1/Z over the texels [col0, col1) x [row0, row1) of `face` (beyond its edges the
// folded texels; none beyond a corner), raised to a float bound; 0 where none was seen.
float MaxInverse(const envmap::CubeMap& map, int face, int col0, int col1, int row0, int row1) {
  const int n = map.size;
  float nearest = std::numeric_limits<float>::infinity();  // the smallest Z seen
  bool seen = false;
  for (int row = row0; row < row1; ++row) {
    const bool inside = row >= 0 && row < n;
    for (int col = col0; col < col1; ++col) {
      const float* t = inside && col >= 0 && col < n ? map.texel(face, col, row)
                                                     : envmap::FetchFolded(map, face, col, row);
      if (t && Seen(t[3])) {
        nearest = std::min(nearest, t[3]);
        seen = true;
      }
    }
  }
  return seen ? FloatAtLeast(InverseDistance(nearest) * (1.0 + kBoundMargin)) : 0.0f;
}

// The unit directions through the rectangle [a0, a1] x [b0, b1] (a = 2s - 1, b = 2t - 1) of
// `face`: per axis an interval holding their coordinate. They are (n + a u + b v) / |.|, with
// |.|^2 = 1 + a^2 + b^2: each coordinate is linear in (a, b) over the rectangle, divided by a
// length between its least and its greatest.
void DirectionBox(int face, double a0, double a1, double b0, double b1, double lo[3],
                  double hi[3]) {
  const envmap::FaceFrame& fr = envmap::FaceFrames()[face];
  const double ac = std::clamp(0.0, a0, a1), bc = std::clamp(0.0, b0, b1);
  const double am = std::max(std::abs(a0), std::abs(a1)), bm = std::max(std::abs(b0), std::abs(b1));
  const double shortest = std::sqrt(1.0 + ac * ac + bc * bc);
  const double longest = std::sqrt(1.0 + am * am + bm * bm);
  for (int j = 0; j < 3; ++j) {
    double l = std::numeric_limits<double>::infinity(), h = -l;
    for (const double a : {a0, a1}) {
      for (const double b : {b0, b1}) {
        const double q = fr.normal[j] + a * fr.u_axis[j] + b * fr.v_axis[j];
        l = std::min(l, q), h = std::max(h, q);
      }
    }
    lo[j] = l / (l >= 0.0 ? longest : shortest);
    hi[j] = h / (h >= 0.0 ? shortest : longest);
  }
}

ProbeAcceleration MakeAcceleration(const envmap::CubeMap& map) {
  ProbeAcceleration a;
  const int n = map.size;
  if (n < 1 || map.channels != 4) return a;
  for (const auto& face : map.faces) {
    if (face.size() != map.face_floats()) return a;
  }
  a.size = n;
  const std::size_t texels = static_cast<std::size_t>(n) * n;
  a.z.resize(6 * texels);
  for (int f = 0; f < 6; ++f) {
    for (std::size_t k = 0; k < texels; ++k) {
      a.z[f * texels + k] = UsableDistance(map.faces[f][4 * k + 3]);
    }
  }
  // Each block's bound (kBlockRing texels around it included) goes to every cell that its
  // directions, widened by kGridSlack, meet (the cells of Texels::Bound).
  const int g = a.grid = Texels::GridSize(n);
  a.max_inverse.assign(static_cast<std::size_t>(g) * g * g, 0.0f);
  const double scale = Texels::CellScale(g);
  auto cell = [&](double v) {
    return std::clamp(static_cast<int>(std::floor((v + 1.0) * scale)), 0, g - 1);
  };
  const int blocks = (n + kProbeBlock - 1) / kProbeBlock;
  for (int f = 0; f < 6; ++f) {
    for (int bj = 0; bj < blocks; ++bj) {
      for (int bi = 0; bi < blocks; ++bi) {
        const int col0 = bi * kProbeBlock, col1 = std::min(col0 + kProbeBlock, n);
        const int row0 = bj * kProbeBlock, row1 = std::min(row0 + kProbeBlock, n);
        const float bound = MaxInverse(map, f, col0 - kBlockRing, col1 + kBlockRing,
                                       row0 - kBlockRing, row1 + kBlockRing);
        if (bound == 0.0f) continue;
        double lo[3], hi[3];
        DirectionBox(f, 2.0 * col0 / n - 1.0, 2.0 * col1 / n - 1.0, 2.0 * row0 / n - 1.0,
                     2.0 * row1 / n - 1.0, lo, hi);
        for (int i = cell(lo[0] - kGridSlack); i <= cell(hi[0] + kGridSlack); ++i) {
          for (int j = cell(lo[1] - kGridSlack); j <= cell(hi[1] + kGridSlack); ++j) {
            for (int k = cell(lo[2] - kGridSlack); k <= cell(hi[2] + kGridSlack); ++k) {
              float& c = a.max_inverse[(static_cast<std::size_t>(i) * g + j) * g + k];
              c = std::max(c, bound);
            }
          }
        }
      }
    }
  }
  return a;
}

// Whether layer `deeper` fits `map`: a 4-channel cube of its size.
bool SameShape(const envmap::CubeMap& map, const envmap::CubeMap& layer) {
  if (layer.size != map.size || layer.channels != 4) return false;
  for (const auto& face : layer.faces) {
    if (face.size() != layer.face_floats()) return false;
  }
  return true;
}

bool SeesAnything(const envmap::CubeMap& layer) {
  for (const auto& face : layer.faces) {
    for (std::size_t k = 3; k < face.size(); k += 4) {
      if (Seen(face[k])) return true;
    }
  }
  return false;
}

}  // namespace
}  // namespace probe_search

DistanceProbe MakeDistanceProbe(const glm::dvec3& center, envmap::CubeMap map,
                                std::vector<envmap::CubeMap> deeper,
                                std::vector<std::vector<ProbeSurface>> surfaces) {
  using probe_search::MakeAcceleration, probe_search::SameShape, probe_search::SeesAnything,
      probe_search::UsableDistance;
  DistanceProbe probe;
  probe.center = center;
  probe.acceleration = MakeAcceleration(map);
  const bool valid = probe.acceleration.size > 0;
  // Layers that do not fit the map, and trailing layers that saw nothing, are dropped.
  std::size_t kept = 0;
  while (valid && kept < deeper.size() && SameShape(map, deeper[kept])) ++kept;
  while (kept > 0 && !SeesAnything(deeper[kept - 1])) --kept;
  deeper.resize(kept);
  const std::size_t layers = 1 + kept;
  const std::size_t texels = valid ? 6 * static_cast<std::size_t>(map.size) * map.size : 0;
  bool whole = valid && surfaces.size() >= layers;
  for (std::size_t j = 0; whole && j < layers; ++j) whole = surfaces[j].size() == texels;
  if (whole) {
    surfaces.resize(layers);
    probe.layers.surfaces = std::move(surfaces);
  }
  if (kept > 0) {
    // The interleaved distances: texel by texel, every layer's.
    std::vector<float>& z = probe.layers.z;
    z.resize(texels * layers);
    const std::size_t n2 = texels / 6;
    for (std::size_t j = 0; j < layers; ++j) {
      const envmap::CubeMap& m = j == 0 ? map : deeper[j - 1];
      for (int f = 0; f < 6; ++f) {
        for (std::size_t k = 0; k < n2; ++k) {
          z[(f * n2 + k) * layers + j] = UsableDistance(m.faces[f][4 * k + 3]);
        }
      }
    }
    probe.layers.deeper = std::move(deeper);
  }
  probe.map = std::move(map);
  return probe;
}

std::uint64_t ProbeBytes(int n, int layers) {
  const std::uint64_t texels = 6 * std::uint64_t(std::max(n, 0)) * std::uint64_t(std::max(n, 0));
  const std::uint64_t l = std::uint64_t(std::max(layers, 1));
  const std::uint64_t g = std::uint64_t(probe_search::Texels::GridSize(std::max(n, 1)));
  // R, G, B, Z and a surface (16 bytes each) a layer; the acceleration's Z and grid; the
  // interleaved distances of a layered probe.
  return texels * l * (16 + sizeof(ProbeSurface)) + texels * 4 + g * g * g * 4 +
         (l > 1 ? texels * l * 4 : 0);
}

envmap::CubeMap PackProbeTexels(const DistanceProbe& probe) {
  const int layers = probe.layer_count();
  const auto& surfaces = probe.layers.surfaces;
  if (layers == 1 && surfaces.empty()) return probe.map;
  const int n = probe.map.size;
  const std::size_t n2 = static_cast<std::size_t>(n) * n;
  envmap::CubeMap packed = envmap::MakeCubeMap(n, 8 * layers);
  for (int j = 0; j < layers; ++j) {
    const envmap::CubeMap& m = j == 0 ? probe.map : probe.layers.deeper[j - 1];
    for (int f = 0; f < 6; ++f) {
      for (std::size_t k = 0; k < n2; ++k) {
        float* out = packed.faces[f].data() + k * packed.channels + 8 * std::size_t(j);
        std::copy_n(m.faces[f].data() + 4 * k, 4, out);
        if (static_cast<std::size_t>(j) < surfaces.size()) {
          const ProbeSurface& s = surfaces[j][f * n2 + k];
          out[4] = s.normal.x, out[5] = s.normal.y, out[6] = s.normal.z;
          out[7] = static_cast<float>(s.id);
        } else {
          out[4] = out[5] = out[6] = out[7] = 0.0f;
        }
      }
    }
  }
  return packed;
}

DistanceProbe UnpackProbeTexels(const glm::dvec3& center, const envmap::CubeMap& packed) {
  if (packed.channels < 8 || packed.channels % 8 != 0 || packed.channels > 8 * kMaxProbeLayers) {
    return MakeDistanceProbe(center, packed);
  }
  const int layers = packed.channels / 8, n = packed.size;
  const std::size_t n2 = static_cast<std::size_t>(n) * n;
  std::vector<envmap::CubeMap> maps(layers, envmap::MakeCubeMap(n, 4));
  std::vector<std::vector<ProbeSurface>> surfaces(layers, std::vector<ProbeSurface>(6 * n2));
  for (int j = 0; j < layers; ++j) {
    for (int f = 0; f < 6; ++f) {
      if (packed.faces[f].size() != n2 * packed.channels) return MakeDistanceProbe(center, packed);
      for (std::size_t k = 0; k < n2; ++k) {
        const float* in = packed.faces[f].data() + k * packed.channels + 8 * std::size_t(j);
        std::copy_n(in, 4, maps[j].faces[f].data() + 4 * k);
        ProbeSurface& s = surfaces[j][f * n2 + k];
        s.normal = glm::vec3(in[4], in[5], in[6]);
        s.id = in[7] >= 0.0f && in[7] < 16777216.0f ? static_cast<std::uint32_t>(in[7]) : 0u;
      }
    }
  }
  envmap::CubeMap first = std::move(maps.front());
  maps.erase(maps.begin());
  return MakeDistanceProbe(center, std::move(first), std::move(maps), std::move(surfaces));
}

}  // namespace lensmap::scene
