// lensmap — environment maps: seamless cube lookups, wrapping lat-long lookups, kernels.
#include "envmap/sample.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>
#include <type_traits>

#include "core/fastmath.h"

namespace lensmap::envmap {

// ---- Kernels ------------------------------------------------------------------------------------

Expected<Filter> ParseFilter(std::string_view name) {
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  std::replace(n.begin(), n.end(), '_', '-');
  if (n == "bilinear") return Filter::bilinear;
  if (n == "bicubic" || n == "catmull-rom" || n == "catmullrom") return Filter::catmull_rom;
  if (n == "bspline" || n == "b-spline") return Filter::bspline;
  if (n == "lanczos3" || n == "lanczos") return Filter::lanczos3;
  return Error{"unknown filter '" + std::string(name) +
               "' (expected bilinear, bicubic, catmull-rom, bspline, b-spline, lanczos3)"};
}

std::string_view ToString(Filter filter) {
  switch (filter) {
    case Filter::bilinear:
      return "bilinear";
    case Filter::catmull_rom:
      return "catmull-rom";
    case Filter::bspline:
      return "bspline";
    case Filter::lanczos3:
      return "lanczos3";
  }
  return "bilinear";
}

int FilterTaps(Filter filter) {
  switch (filter) {
    case Filter::bilinear:
      return 2;
    case Filter::catmull_rom:
    case Filter::bspline:
      return 4;
    case Filter::lanczos3:
      return 6;
  }
  return 2;
}

bool HasNegativeLobes(Filter filter) {
  return filter == Filter::catmull_rom || filter == Filter::lanczos3;
}

double FilterWeight(Filter filter, double x) {
  const double t = std::abs(x);
  switch (filter) {
    case Filter::bilinear:
      return std::max(0.0, 1.0 - t);
    case Filter::catmull_rom:
      // Mitchell-Netravali with B = 0, C = 1/2.
      if (t < 1.0) return 1.5 * t * t * t - 2.5 * t * t + 1.0;
      if (t < 2.0) return -0.5 * t * t * t + 2.5 * t * t - 4.0 * t + 2.0;
      return 0.0;
    case Filter::bspline:
      if (t < 1.0) return (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0;
      if (t < 2.0) return (2.0 - t) * (2.0 - t) * (2.0 - t) / 6.0;
      return 0.0;
    case Filter::lanczos3: {
      if (t < 1e-12) return 1.0;
      if (t >= 3.0) return 0.0;
      const double px = std::numbers::pi * t;
      return 3.0 * std::sin(px) * std::sin(px / 3.0) / (px * px);
    }
  }
  return 0.0;
}

namespace {

constexpr int Taps(Filter f) {
  return f == Filter::bilinear ? 2 : f == Filter::lanczos3 ? 6 : 4;
}

// Normalised Lanczos 3 weights of the taps floor(x) - 2 + k (k = 0..5) at fractions
// f = i / kBins, i = 0..kBins: w[i][k] = L(f + 2 - k) / sum.
struct LanczosTable {
  static constexpr int kBins = 1024;
  float w[kBins + 1][6];
  LanczosTable() {
    for (int i = 0; i <= kBins; ++i) {
      const double f = static_cast<double>(i) / kBins;
      double v[6], sum = 0.0;
      for (int k = 0; k < 6; ++k) sum += v[k] = FilterWeight(Filter::lanczos3, f + 2 - k);
      for (int k = 0; k < 6; ++k) w[i][k] = static_cast<float>(v[k] / sum);
    }
  }
};

const LanczosTable& Lanczos() {
  static const LanczosTable table;
  return table;
}

// Weights of the taps floor(x) - (K/2 - 1) + k, k = 0..K-1, for the fraction f = x - floor(x).
template <Filter F, class T>
inline void Weights(T f, T* w) {
  if constexpr (F == Filter::bilinear) {
    w[0] = T(1) - f;
    w[1] = f;
  } else if constexpr (F == Filter::catmull_rom) {
    w[0] = ((T(-0.5) * f + T(1)) * f - T(0.5)) * f;
    w[1] = (T(1.5) * f - T(2.5)) * f * f + T(1);
    w[2] = ((T(-1.5) * f + T(2)) * f + T(0.5)) * f;
    w[3] = (T(0.5) * f - T(0.5)) * f * f;
  } else if constexpr (F == Filter::bspline) {
    const T g = T(1) - f;
    w[0] = g * g * g / T(6);
    w[1] = (T(3) * f * f * f - T(6) * f * f + T(4)) / T(6);
    w[2] = ((T(-3) * f + T(3)) * f + T(3)) * f / T(6) + T(1) / T(6);
    w[3] = f * f * f / T(6);
  } else {
    // Lanczos 3 from a table of the normalised weights at 1024 fractions, linearly interpolated
    // (interpolation error < 1e-6; the interpolated weights still sum to 1).
    const LanczosTable& tab = Lanczos();
    const T x = f * T(LanczosTable::kBins);
    int b = static_cast<int>(x);
    b = b < 0 ? 0 : (b >= LanczosTable::kBins ? LanczosTable::kBins - 1 : b);
    const T g = x - T(b);
    const float* w0 = tab.w[b];
    const float* w1 = tab.w[b + 1];
    for (int k = 0; k < 6; ++k) w[k] = T(w0[k]) + g * (T(w1[k]) - T(w0[k]));
  }
}

template <class T>
inline int FastFloor(T x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<T>(i));
}

// Clamps a continuous texel coordinate to [lo, hi]; NaN goes to lo.
template <class T>
inline T ClampCoord(T x, T lo, T hi) {
  if (!(x >= lo)) x = lo;
  if (!(x <= hi)) x = hi;
  return x;
}

// out[0..C) += w * p[0..C).
template <int C>
inline void Madd(float* out, const float* p, float w, int channels) {
  if constexpr (C > 0) {
    for (int c = 0; c < C; ++c) out[c] += w * p[c];
  } else {
    for (int c = 0; c < channels; ++c) out[c] += w * p[c];
  }
}

// Face of a direction and its continuous texel coordinates x = s N - 0.5, y = t N - 0.5
// (the same table as mapping.cpp, written out for speed).
template <class T>
inline int Locate(T dx, T dy, T dz, int n, T* x, T* y) {
  const T ax = std::abs(dx), ay = std::abs(dy), az = std::abs(dz);
  int face;
  T sc, tc, ma;
  if (ax >= ay && ax >= az) {
    ma = ax;
    face = dx >= 0 ? 0 : 1;
    sc = dx >= 0 ? -dz : dz;
    tc = -dy;
  } else if (ay >= az) {
    ma = ay;
    face = dy >= 0 ? 2 : 3;
    sc = dx;
    tc = dy >= 0 ? dz : -dz;
  } else {
    ma = az;
    face = dz >= 0 ? 4 : 5;
    sc = dz >= 0 ? dx : -dx;
    tc = -dy;
  }
  const T half_n = T(0.5) * T(n);
  if (!(ma > T(0))) {
    *x = *y = half_n - T(0.5);
    return 0;
  }
  const T inv = T(1) / ma;
  const T hi = T(n) - T(0.5);
  *x = ClampCoord((sc * inv + T(1)) * half_n - T(0.5), T(-0.5), hi);
  *y = ClampCoord((tc * inv + T(1)) * half_n - T(0.5), T(-0.5), hi);
  return face;
}

int FaceOfAxis(const std::array<int, 3>& v) {
  for (int k = 0; k < 3; ++k) {
    if (v[k] != 0) return 2 * k + (v[k] < 0 ? 1 : 0);
  }
  return 0;
}

int IDot(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// FetchFolded in doubled integer coordinates A = 2 col + 1 - N, B = 2 row + 1 - N: the texel's
// direction (times N) is N normal + A u_axis + B v_axis. Folding over the edge at A = +-N keeps
// B and moves the part beyond the edge, |A| - N, onto the adjacent face (normal sign(A) u_axis)
// going inwards: P' = (2N - |A|) normal + sign(A) N u_axis + B v_axis. Exact integers.
const float* FetchFoldedImpl(const CubeMap& m, int face, int col, int row) {
  const int n = m.size;
  if (col >= 0 && col < n && row >= 0 && row < n) return m.texel(face, col, row);
  const auto& frames = FaceFrames();
  int a = 2 * col + 1 - n, b = 2 * row + 1 - n;
  for (;;) {
    const bool a_out = std::abs(a) > n, b_out = std::abs(b) > n;
    if (!a_out && !b_out) break;
    if (a_out && b_out) return nullptr;
    const FaceFrame& fr = frames[face];
    std::array<int, 3> p, nn;
    if (a_out) {
      const int sg = a > 0 ? 1 : -1;
      for (int k = 0; k < 3; ++k) {
        p[k] = (2 * n - std::abs(a)) * fr.normal[k] + sg * n * fr.u_axis[k] + b * fr.v_axis[k];
        nn[k] = sg * fr.u_axis[k];
      }
    } else {
      const int sg = b > 0 ? 1 : -1;
      for (int k = 0; k < 3; ++k) {
        p[k] = (2 * n - std::abs(b)) * fr.normal[k] + a * fr.u_axis[k] + sg * n * fr.v_axis[k];
        nn[k] = sg * fr.v_axis[k];
      }
    }
    face = FaceOfAxis(nn);
    a = IDot(p, frames[face].u_axis);
    b = IDot(p, frames[face].v_axis);
  }
  return m.texel(face, (a + n - 1) / 2, (b + n - 1) / 2);
}

template <Filter F, int C, class T>
void SampleCubeT(const CubeMap& m, T dx, T dy, T dz, float* out) {
  constexpr int K = Taps(F);
  const int n = m.size, channels = m.channels;
  T x, y;
  const int face = Locate(dx, dy, dz, n, &x, &y);
  const int ix = FastFloor(x), iy = FastFloor(y);
  T wx[K], wy[K];
  Weights<F>(x - T(ix), wx);
  Weights<F>(y - T(iy), wy);
  const int i0 = ix - (K / 2 - 1), j0 = iy - (K / 2 - 1);
  for (int c = 0; c < channels; ++c) out[c] = 0.0f;

  // Footprint inside the face, summed in registers (out may alias the map for the compiler).
  if (i0 >= 0 && j0 >= 0 && i0 + K <= n && j0 + K <= n) {
    float local[std::max(C, 1)] = {};
    float* acc = C > 0 ? local : out;
    const float* base = m.faces[face].data();
    for (int bj = 0; bj < K; ++bj) {
      const float* p = base + (static_cast<std::size_t>(j0 + bj) * n + i0) * channels;
      for (int ai = 0; ai < K; ++ai) {
        Madd<C>(acc, p + static_cast<std::size_t>(ai) * channels,
                static_cast<float>(wx[ai] * wy[bj]), channels);
      }
    }
    if constexpr (C > 0) std::copy(local, local + C, out);
    return;
  }

  // Footprint across an edge: fold onto the neighbours; renormalise over corner voids.
  T wsum = 0;
  bool hole = false;
  for (int bj = 0; bj < K; ++bj) {
    for (int ai = 0; ai < K; ++ai) {
      const float* p = FetchFoldedImpl(m, face, i0 + ai, j0 + bj);
      const T w = wx[ai] * wy[bj];
      if (!p) {
        hole = true;
        continue;
      }
      wsum += w;
      Madd<C>(out, p, static_cast<float>(w), channels);
    }
  }
  if (hole && std::abs(wsum) > T(1e-6)) {
    const float inv = static_cast<float>(T(1) / wsum);
    for (int c = 0; c < channels; ++c) out[c] *= inv;
  }
}

// Continuous texel coordinates x = u W - 0.5, y = v H - 0.5 of a direction (branch-free for
// floats, so SampleMany's loop over them vectorises).
template <class T>
inline void LatLongCoords(T dx, T dy, T dz, LatLongConvention conv, int w, int h, T* px, T* py) {
  // Components along the convention's forward, right and up axes.
  T fw, rt, up;
  switch (conv) {
    case LatLongConvention::cmft:
      fw = dz, rt = -dx, up = dy;
      break;
    case LatLongConvention::oiio_zup:
      fw = dx, rt = -dy, up = dz;
      break;
    case LatLongConvention::blender:
      fw = dx, rt = dy, up = dz;
      break;
    case LatLongConvention::exr:
    default:
      fw = dz, rt = dx, up = dy;
      break;
  }
  const T inv_pi = std::numbers::inv_pi_v<T>;
  T lon, lat;
  if constexpr (std::is_same_v<T, float>) {
    // Float directions: the polynomial atan2 (within 3.5e-7 rad, 6e-5 of a texel of a
    // 1024-wide map: FastAtan2) inline, instead of two library calls in every lookup the
    // renderer makes (render_bench's per_sample/env measures them).
    lon = FastAtan2(rt, fw);
    lat = FastAtan2(up, std::sqrt(fw * fw + rt * rt));
  } else {
    lon = std::atan2(rt, fw);
    lat = std::atan2(up, std::sqrt(fw * fw + rt * rt));
  }
  const T u = T(0.5) - lon * (T(0.5) * inv_pi);
  const T v = T(0.5) - lat * inv_pi;
  *px = ClampCoord(u * T(w) - T(0.5), T(-0.5), T(w) - T(0.5));
  *py = ClampCoord(v * T(h) - T(0.5), T(-0.5), T(h) - T(0.5));
}

// The filtered value at continuous texel coordinates (x, y) (from LatLongCoords).
template <Filter F, int C, class T>
void FilterLatLongAt(const LatLongMap& m, T x, T y, float* out) {
  constexpr int K = Taps(F);
  const int w = m.width, h = m.height, channels = m.channels;
  const int ix = FastFloor(x), iy = FastFloor(y);
  T wx[K], wy[K];
  Weights<F>(x - T(ix), wx);
  Weights<F>(y - T(iy), wy);
  const int i0 = ix - (K / 2 - 1), j0 = iy - (K / 2 - 1);
  for (int c = 0; c < channels; ++c) out[c] = 0.0f;

  if (i0 >= 0 && j0 >= 0 && i0 + K <= w && j0 + K <= h) {
    float local[std::max(C, 1)] = {};  // in registers, as for cube maps
    float* acc = C > 0 ? local : out;
    for (int bj = 0; bj < K; ++bj) {
      const float* p = m.texel(i0, j0 + bj);
      for (int ai = 0; ai < K; ++ai) {
        Madd<C>(acc, p + static_cast<std::size_t>(ai) * channels,
                static_cast<float>(wx[ai] * wy[bj]), channels);
      }
    }
    if constexpr (C > 0) std::copy(local, local + C, out);
    return;
  }

  // Wrap in longitude; beyond a pole, continue down the meridian half a turn away.
  const int half = w / 2;
  const bool odd = (w & 1) != 0;
  for (int bj = 0; bj < K; ++bj) {
    int j = j0 + bj;
    bool over = false;
    if (j < 0) {
      j = -1 - j;
      over = true;
    } else if (j >= h) {
      j = 2 * h - 1 - j;
      over = true;
    }
    j = std::clamp(j, 0, h - 1);  // only for maps shorter than the kernel
    for (int ai = 0; ai < K; ++ai) {
      int i = (i0 + ai) % w;
      if (i < 0) i += w;
      const float wt = static_cast<float>(wx[ai] * wy[bj]);
      if (!over) {
        Madd<C>(out, m.texel(i, j), wt, channels);
      } else if (!odd) {
        Madd<C>(out, m.texel((i + half) % w, j), wt, channels);
      } else {
        Madd<C>(out, m.texel((i + half) % w, j), 0.5f * wt, channels);
        Madd<C>(out, m.texel((i + half + 1) % w, j), 0.5f * wt, channels);
      }
    }
  }
}

template <Filter F, int C, class T>
void SampleLatLongT(const LatLongMap& m, T dx, T dy, T dz, LatLongConvention conv, float* out) {
  T x, y;
  LatLongCoords(dx, dy, dz, conv, m.width, m.height, &x, &y);
  FilterLatLongAt<F, C>(m, x, y, out);
}

// Dispatch on the channel count (1-4 unrolled, others generic).
template <Filter F, class T>
void SampleCubeC(const CubeMap& m, T dx, T dy, T dz, float* out) {
  switch (m.channels) {
    case 1:
      return SampleCubeT<F, 1>(m, dx, dy, dz, out);
    case 2:
      return SampleCubeT<F, 2>(m, dx, dy, dz, out);
    case 3:
      return SampleCubeT<F, 3>(m, dx, dy, dz, out);
    case 4:
      return SampleCubeT<F, 4>(m, dx, dy, dz, out);
    default:
      return SampleCubeT<F, 0>(m, dx, dy, dz, out);
  }
}

template <Filter F, class T>
void SampleLatLongC(const LatLongMap& m, T dx, T dy, T dz, LatLongConvention conv, float* out) {
  switch (m.channels) {
    case 1:
      return SampleLatLongT<F, 1>(m, dx, dy, dz, conv, out);
    case 2:
      return SampleLatLongT<F, 2>(m, dx, dy, dz, conv, out);
    case 3:
      return SampleLatLongT<F, 3>(m, dx, dy, dz, conv, out);
    case 4:
      return SampleLatLongT<F, 4>(m, dx, dy, dz, conv, out);
    default:
      return SampleLatLongT<F, 0>(m, dx, dy, dz, conv, out);
  }
}

template <Filter F, int C>
void SampleManyCubeT(const CubeMap& m, const glm::vec3* dirs, int count, float* out) {
  const int ch = C > 0 ? C : m.channels;
  for (int i = 0; i < count; ++i, out += ch) {
    SampleCubeT<F, C, float>(m, dirs[i].x, dirs[i].y, dirs[i].z, out);
  }
}

// LatLongCoords<float> of n directions given as the convention's forward, right and up
// components (structure of arrays): the same values, in a loop the compiler vectorises (no
// branch, no call: FastAtan2's conditions become selects), 16 lanes wide where the CPU has
// AVX-512, 8 with AVX2 (no fused multiply-adds, as everywhere here: -ffp-contract=off; the same
// operations, rounded the same).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void LatLongCoordsSoA(
    const float* fw, const float* rt, const float* up, int n, int w, int h, float* px, float* py) {
  const float inv_pi = std::numbers::inv_pi_v<float>;
  const float fwidth = float(w), fheight = float(h);
  for (int i = 0; i < n; ++i) {
    const float lon = FastAtan2(rt[i], fw[i]);
    const float lat = FastAtan2(up[i], std::sqrt(fw[i] * fw[i] + rt[i] * rt[i]));
    const float u = 0.5f - lon * (0.5f * inv_pi);
    const float v = 0.5f - lat * inv_pi;
    px[i] = ClampCoord(u * fwidth - 0.5f, -0.5f, fwidth - 0.5f);
    py[i] = ClampCoord(v * fheight - 0.5f, -0.5f, fheight - 0.5f);
  }
}

// The convention's (forward, right, up) components of n directions, as LatLongCoords takes them.
void ConventionComponents(const glm::vec3* d, int n, LatLongConvention conv, float* fw, float* rt,
                          float* up) {
  switch (conv) {
    case LatLongConvention::cmft:
      for (int i = 0; i < n; ++i) fw[i] = d[i].z, rt[i] = -d[i].x, up[i] = d[i].y;
      break;
    case LatLongConvention::oiio_zup:
      for (int i = 0; i < n; ++i) fw[i] = d[i].x, rt[i] = -d[i].y, up[i] = d[i].z;
      break;
    case LatLongConvention::blender:
      for (int i = 0; i < n; ++i) fw[i] = d[i].x, rt[i] = d[i].y, up[i] = d[i].z;
      break;
    case LatLongConvention::exr:
    default:
      for (int i = 0; i < n; ++i) fw[i] = d[i].z, rt[i] = d[i].x, up[i] = d[i].y;
      break;
  }
}

template <Filter F, int C>
void SampleManyLatLongT(const LatLongMap& m, const glm::vec3* dirs, int count,
                        LatLongConvention conv, float* out) {
  const int ch = C > 0 ? C : m.channels;
  constexpr int kChunk = 64;  // coordinates first (a vectorised loop), then the taps
  float fw[kChunk], rt[kChunk], up[kChunk], xs[kChunk], ys[kChunk];
  for (int i0 = 0; i0 < count; i0 += kChunk) {
    const int n = std::min(kChunk, count - i0);
    ConventionComponents(dirs + i0, n, conv, fw, rt, up);
    LatLongCoordsSoA(fw, rt, up, n, m.width, m.height, xs, ys);
    if constexpr (F == Filter::bilinear && C > 0) {
      // FilterLatLongAt's floors and weights in one vectorised loop, then the four taps of
      // each lookup inside the map (the same sums in the same order), the others wrapped by
      // FilterLatLongAt itself.
      int ix[kChunk], iy[kChunk];
      float w00[kChunk], w10[kChunk], w01[kChunk], w11[kChunk];
      for (int i = 0; i < n; ++i) {
        ix[i] = FastFloor(xs[i]);
        iy[i] = FastFloor(ys[i]);
        const float fx = xs[i] - float(ix[i]), fy = ys[i] - float(iy[i]);
        const float wx0 = 1.0f - fx, wy0 = 1.0f - fy;
        w00[i] = wx0 * wy0;
        w10[i] = fx * wy0;
        w01[i] = wx0 * fy;
        w11[i] = fx * fy;
      }
      for (int i = 0; i < n; ++i, out += ch) {
        if (ix[i] < 0 || iy[i] < 0 || ix[i] + 2 > m.width || iy[i] + 2 > m.height) {
          FilterLatLongAt<F, C>(m, xs[i], ys[i], out);
          continue;
        }
        const float* p = m.texel(ix[i], iy[i]);
        const float* q = m.texel(ix[i], iy[i] + 1);
        for (int c = 0; c < C; ++c) {
          float acc = 0.0f;
          acc += w00[i] * p[c];
          acc += w10[i] * p[C + c];
          acc += w01[i] * q[c];
          acc += w11[i] * q[C + c];
          out[c] = acc;
        }
      }
    } else {
      for (int i = 0; i < n; ++i, out += ch) FilterLatLongAt<F, C>(m, xs[i], ys[i], out);
    }
  }
}

template <Filter F>
void SampleManyCubeC(const CubeMap& m, const glm::vec3* dirs, int count, float* out) {
  switch (m.channels) {
    case 1:
      return SampleManyCubeT<F, 1>(m, dirs, count, out);
    case 2:
      return SampleManyCubeT<F, 2>(m, dirs, count, out);
    case 3:
      return SampleManyCubeT<F, 3>(m, dirs, count, out);
    case 4:
      return SampleManyCubeT<F, 4>(m, dirs, count, out);
    default:
      return SampleManyCubeT<F, 0>(m, dirs, count, out);
  }
}

template <Filter F>
void SampleManyLatLongC(const LatLongMap& m, const glm::vec3* dirs, int count,
                        LatLongConvention conv, float* out) {
  switch (m.channels) {
    case 1:
      return SampleManyLatLongT<F, 1>(m, dirs, count, conv, out);
    case 2:
      return SampleManyLatLongT<F, 2>(m, dirs, count, conv, out);
    case 3:
      return SampleManyLatLongT<F, 3>(m, dirs, count, conv, out);
    case 4:
      return SampleManyLatLongT<F, 4>(m, dirs, count, conv, out);
    default:
      return SampleManyLatLongT<F, 0>(m, dirs, count, conv, out);
  }
}

}  // namespace

void SampleMany(const CubeMap& map, const glm::vec3* dirs, int count, Filter filter, float* out) {
  switch (filter) {
    case Filter::bilinear:
      return SampleManyCubeC<Filter::bilinear>(map, dirs, count, out);
    case Filter::catmull_rom:
      return SampleManyCubeC<Filter::catmull_rom>(map, dirs, count, out);
    case Filter::bspline:
      return SampleManyCubeC<Filter::bspline>(map, dirs, count, out);
    case Filter::lanczos3:
      return SampleManyCubeC<Filter::lanczos3>(map, dirs, count, out);
  }
}

void SampleMany(const LatLongMap& map, const glm::vec3* dirs, int count, Filter filter, float* out,
                LatLongConvention convention) {
  switch (filter) {
    case Filter::bilinear:
      return SampleManyLatLongC<Filter::bilinear>(map, dirs, count, convention, out);
    case Filter::catmull_rom:
      return SampleManyLatLongC<Filter::catmull_rom>(map, dirs, count, convention, out);
    case Filter::bspline:
      return SampleManyLatLongC<Filter::bspline>(map, dirs, count, convention, out);
    case Filter::lanczos3:
      return SampleManyLatLongC<Filter::lanczos3>(map, dirs, count, convention, out);
  }
}

const float* FetchFolded(const CubeMap& map, int face, int col, int row) {
  return FetchFoldedImpl(map, face, col, row);
}

BilinearFootprint LocateBilinear(const CubeMap& map, const glm::dvec3& dir) {
  const int n = map.size;
  double x, y;
  const int face = Locate(dir.x, dir.y, dir.z, n, &x, &y);
  const int ix = FastFloor(x), iy = FastFloor(y);
  double wx[2], wy[2];
  Weights<Filter::bilinear>(x - ix, wx);
  Weights<Filter::bilinear>(y - iy, wy);
  BilinearFootprint f;
  for (int k = 0; k < 4; ++k) f.weight[k] = static_cast<float>(wx[k & 1] * wy[k >> 1]);
  if (ix >= 0 && iy >= 0 && ix + 1 < n && iy + 1 < n) {
    f.texel[0] = map.texel(face, ix, iy);
    f.texel[1] = f.texel[0] + map.channels;
    f.texel[2] = map.texel(face, ix, iy + 1);
    f.texel[3] = f.texel[2] + map.channels;
    return f;
  }
  // Across an edge: folded; beyond a corner, the other taps renormalised (as SampleCubeT).
  double sum = 0.0;
  bool hole = false;
  for (int k = 0; k < 4; ++k) {
    f.texel[k] = FetchFoldedImpl(map, face, ix + (k & 1), iy + (k >> 1));
    if (f.texel[k]) {
      sum += wx[k & 1] * wy[k >> 1];
    } else {
      hole = true;
      f.weight[k] = 0.0f;
    }
  }
  if (hole && sum > 1e-6) {
    for (int k = 0; k < 4; ++k) {
      if (f.texel[k]) f.weight[k] = static_cast<float>(wx[k & 1] * wy[k >> 1] / sum);
    }
  }
  return f;
}

void SampleBilinear(const CubeMap& map, const glm::vec3& dir, float* out) {
  SampleCubeC<Filter::bilinear, float>(map, dir.x, dir.y, dir.z, out);
}

void SampleBilinear(const CubeMap& map, const glm::dvec3& dir, float* out) {
  SampleCubeC<Filter::bilinear, double>(map, dir.x, dir.y, dir.z, out);
}

void Sample(const CubeMap& map, const glm::dvec3& dir, Filter filter, float* out) {
  switch (filter) {
    case Filter::bilinear:
      return SampleCubeC<Filter::bilinear, double>(map, dir.x, dir.y, dir.z, out);
    case Filter::catmull_rom:
      return SampleCubeC<Filter::catmull_rom, double>(map, dir.x, dir.y, dir.z, out);
    case Filter::bspline:
      return SampleCubeC<Filter::bspline, double>(map, dir.x, dir.y, dir.z, out);
    case Filter::lanczos3:
      return SampleCubeC<Filter::lanczos3, double>(map, dir.x, dir.y, dir.z, out);
  }
}

void SampleBilinear(const LatLongMap& map, const glm::vec3& dir, float* out,
                    LatLongConvention convention) {
  SampleLatLongC<Filter::bilinear, float>(map, dir.x, dir.y, dir.z, convention, out);
}

void SampleBilinear(const LatLongMap& map, const glm::dvec3& dir, float* out,
                    LatLongConvention convention) {
  SampleLatLongC<Filter::bilinear, double>(map, dir.x, dir.y, dir.z, convention, out);
}

void Sample(const LatLongMap& map, const glm::dvec3& dir, Filter filter, float* out,
            LatLongConvention convention) {
  switch (filter) {
    case Filter::bilinear:
      return SampleLatLongC<Filter::bilinear, double>(map, dir.x, dir.y, dir.z, convention, out);
    case Filter::catmull_rom:
      return SampleLatLongC<Filter::catmull_rom, double>(map, dir.x, dir.y, dir.z, convention, out);
    case Filter::bspline:
      return SampleLatLongC<Filter::bspline, double>(map, dir.x, dir.y, dir.z, convention, out);
    case Filter::lanczos3:
      return SampleLatLongC<Filter::lanczos3, double>(map, dir.x, dir.y, dir.z, convention, out);
  }
}

}  // namespace lensmap::envmap
