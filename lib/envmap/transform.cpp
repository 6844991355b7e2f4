// lensmap — environment maps: matrices, exact cube symmetries, filtered resampling.
#include "envmap/transform.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace lensmap::envmap {

// ---- Matrices -----------------------------------------------------------------------------------

namespace {

bool IsFinite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string VecString(const glm::dvec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v.x, v.y, v.z);
  return buf;
}

}  // namespace

Expected<glm::dmat3> MirrorMatrix(const glm::dvec3& n) {
  const double len = glm::length(n);
  if (!IsFinite(n) || !(len > 0.0)) {
    return Error{"mirror: the plane normal " + VecString(n) + " must be non-zero and finite"};
  }
  const glm::dvec3 u = n / len;
  // I - 2 n n^T; glm is column-major: m[col][row].
  glm::dmat3 m(1.0);
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) m[c][r] -= 2.0 * u[r] * u[c];
  }
  return m;
}

Expected<glm::dmat3> RotationMatrix(const glm::dvec3& axis, double degrees) {
  const double len = glm::length(axis);
  if (!IsFinite(axis) || !(len > 0.0) || !std::isfinite(degrees)) {
    return Error{"rotation: the axis " + VecString(axis) +
                 " must be non-zero and finite, the angle finite"};
  }
  const glm::dvec3 k = axis / len;
  // Exact sine and cosine for quarter turns.
  double c, s;
  const double quarters = degrees / 90.0;
  if (quarters == std::floor(quarters) && std::abs(quarters) < 1e15) {
    const long long q = ((static_cast<long long>(quarters) % 4) + 4) % 4;
    static constexpr double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
    c = kCos[q];
    s = kSin[q];
  } else {
    const double rad = degrees * (std::numbers::pi / 180.0);
    c = std::cos(rad);
    s = std::sin(rad);
  }
  // Rodrigues: R = c I + s [k]x + (1 - c) k k^T.
  glm::dmat3 m;
  const double t = 1.0 - c;
  m[0][0] = c + t * k.x * k.x;
  m[1][0] = t * k.x * k.y - s * k.z;
  m[2][0] = t * k.x * k.z + s * k.y;
  m[0][1] = t * k.y * k.x + s * k.z;
  m[1][1] = c + t * k.y * k.y;
  m[2][1] = t * k.y * k.z - s * k.x;
  m[0][2] = t * k.z * k.x - s * k.y;
  m[1][2] = t * k.z * k.y + s * k.x;
  m[2][2] = c + t * k.z * k.z;
  return m;
}

// ---- Signed permutations ------------------------------------------------------------------------

glm::dmat3 SignedPermutation::Matrix() const {
  glm::dmat3 m(0.0);
  for (int i = 0; i < 3; ++i) m[perm[i]][i] = sign[i];  // row i, column perm[i]
  return m;
}

glm::dvec3 SignedPermutation::Apply(const glm::dvec3& r) const {
  return {sign[0] * r[perm[0]], sign[1] * r[perm[1]], sign[2] * r[perm[2]]};
}

SignedPermutation SignedPermutation::Inverse() const {
  SignedPermutation inv;
  for (int i = 0; i < 3; ++i) {
    inv.perm[perm[i]] = i;
    inv.sign[perm[i]] = sign[i];
  }
  return inv;
}

SignedPermutation Compose(const SignedPermutation& a, const SignedPermutation& b) {
  // (a b r)[i] = a.sign[i] (b r)[a.perm[i]] = a.sign[i] b.sign[a.perm[i]] r[b.perm[a.perm[i]]].
  SignedPermutation c;
  for (int i = 0; i < 3; ++i) {
    c.perm[i] = b.perm[a.perm[i]];
    c.sign[i] = a.sign[i] * b.sign[a.perm[i]];
  }
  return c;
}

std::array<SignedPermutation, 48> AllCubeSymmetries() {
  static constexpr int kPerms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                       {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::array<SignedPermutation, 48> all;
  int n = 0;
  for (const auto& p : kPerms) {
    for (int bits = 0; bits < 8; ++bits) {
      SignedPermutation s;
      for (int i = 0; i < 3; ++i) {
        s.perm[i] = p[i];
        s.sign[i] = (bits >> i) & 1 ? -1 : 1;
      }
      all[n++] = s;
    }
  }
  return all;
}

std::optional<SignedPermutation> AsCubeSymmetry(const glm::dmat3& m, double tol) {
  SignedPermutation p;
  bool used[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {  // row i
    int col = -1;
    for (int j = 0; j < 3; ++j) {
      const double e = m[j][i];
      if (std::abs(std::abs(e) - 1.0) <= tol) {
        if (col >= 0) return std::nullopt;
        col = j;
      } else if (!(std::abs(e) <= tol)) {
        return std::nullopt;  // neither 0 nor +-1 (or NaN)
      }
    }
    if (col < 0 || used[col]) return std::nullopt;
    used[col] = true;
    p.perm[i] = col;
    p.sign[i] = m[col][i] > 0 ? 1 : -1;
  }
  return p;
}

namespace {

using IVec = std::array<int, 3>;

IVec ApplyI(const SignedPermutation& p, const IVec& v) {
  return {p.sign[0] * v[p.perm[0]], p.sign[1] * v[p.perm[1]], p.sign[2] * v[p.perm[2]]};
}

int DotI(const IVec& a, const IVec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

int FaceOfAxisI(const IVec& v) {
  for (int k = 0; k < 3; ++k) {
    if (v[k] != 0) return 2 * k + (v[k] < 0 ? 1 : 0);
  }
  return 0;
}

}  // namespace

std::array<FaceTexelMap, 6> SymmetryTexelMaps(const SignedPermutation& p) {
  // Output texel of face f at doubled coordinates (A, B): r = N n_f + A u_f + B v_f. Then
  // p r = N p(n_f) + A p(u_f) + B p(v_f) lies on face g with normal p(n_f), at
  // A' = p(r) . u_g, B' = p(r) . v_g: each is +-A or +-B, and A -> -A is col -> N-1-col.
  const auto& frames = FaceFrames();
  std::array<FaceTexelMap, 6> maps;
  for (int f = 0; f < 6; ++f) {
    const IVec pn = ApplyI(p, frames[f].normal);
    const IVec pu = ApplyI(p, frames[f].u_axis);
    const IVec pv = ApplyI(p, frames[f].v_axis);
    const int g = FaceOfAxisI(pn);
    const FaceFrame& fg = frames[g];
    FaceTexelMap& mp = maps[f];
    mp.src_face = g;
    const int uu = DotI(pu, fg.u_axis);  // A' = uu A + vu B
    const int vu = DotI(pv, fg.u_axis);
    const int uv = DotI(pu, fg.v_axis);  // B' = uv A + vv B
    const int vv = DotI(pv, fg.v_axis);
    if (uu != 0) {
      mp.swap = false;
      mp.flip_col = uu < 0;
      mp.flip_row = vv < 0;
    } else {
      mp.swap = true;  // A' = vu B: source column from the output row
      mp.flip_col = vu < 0;
      mp.flip_row = uv < 0;
    }
  }
  return maps;
}

namespace {

template <int C>
inline void CopyTexel(float* dst, const float* src, int channels) {
  if constexpr (C > 0) {
    for (int c = 0; c < C; ++c) dst[c] = src[c];
  } else {
    std::memcpy(dst, src, sizeof(float) * static_cast<std::size_t>(channels));
  }
}

// Copies a run of `count` texels, dst stepping forward by C floats and src by `step` floats.
// For 3 channels each texel moves as one 16-byte load and store; the store's extra float lands
// on the next texel of the run, which is written right after, so the last texel of the run (and a
// source texel at the very end of its face, whose 16-byte load would overrun) moves exactly.
template <int C>
inline void CopyRun(float* d, const float* s, std::ptrdiff_t step, int count, int channels,
                    const float* src_end) {
  if constexpr (C == 3) {
    for (int k = 0; k + 1 < count; ++k, d += 3, s += step) {
      if (s + 4 <= src_end) {
        std::memcpy(d, s, 16);
      } else {
        CopyTexel<3>(d, s, 3);
      }
    }
    if (count > 0) CopyTexel<3>(d, s, 3);
  } else {
    const int ch = C > 0 ? C : channels;
    for (int k = 0; k < count; ++k, d += ch, s += step) CopyTexel<C>(d, s, channels);
  }
}

// Work split of the exact copies: tasks of kRowsPerTask output rows; transposed faces copy
// kTile x kRowsPerTask texel tiles, whose source rows (kRowsPerTask texels long, so the hardware
// prefetcher follows them) stay in L2.
constexpr int kTile = 16;
constexpr int kRowsPerTask = 64;

// Copies output rows [j_begin, j_end) of one face. Source texels are walked with signed pointer
// steps (no per-texel index arithmetic); transposed faces go in kTile-wide tiles so the strided
// source rows stay in L1.
template <int C>
void CopyFaceRows(const CubeMap& src, const FaceTexelMap& mp, float* dst_face, int j_begin,
                  int j_end) {
  const int n = src.size, ch = src.channels;
  const std::ptrdiff_t row_floats = static_cast<std::ptrdiff_t>(n) * ch;
  const float* sface = src.faces[mp.src_face].data();
  const float* src_end = sface + n * row_floats;
  const std::ptrdiff_t step_row = mp.flip_row ? -row_floats : row_floats;
  if (!mp.swap) {
    for (int j = j_begin; j < j_end; ++j) {
      const int sr = mp.flip_row ? n - 1 - j : j;
      const float* s = sface + sr * row_floats;
      float* d = dst_face + j * row_floats;
      if (!mp.flip_col) {
        std::memcpy(d, s, sizeof(float) * static_cast<std::size_t>(row_floats));
      } else {
        CopyRun<C>(d, s + (n - 1) * static_cast<std::ptrdiff_t>(ch), -ch, n, ch, src_end);
      }
    }
    return;
  }
  // Transposed: output (i, j) <- input column fc(j), row fr(i).
  const float* first_row = sface + (mp.flip_row ? (n - 1) * row_floats : 0);
  for (int i0 = 0; i0 < n; i0 += kTile) {
    const int i1 = std::min(n, i0 + kTile);
    for (int j = j_begin; j < j_end; ++j) {
      const int sc = mp.flip_col ? n - 1 - j : j;
      const float* s = first_row + i0 * step_row + static_cast<std::ptrdiff_t>(sc) * ch;
      float* d = dst_face + j * row_floats + static_cast<std::ptrdiff_t>(i0) * ch;
      CopyRun<C>(d, s, step_row, i1 - i0, ch, src_end);
    }
  }
}

void CopyFaceRowsC(const CubeMap& src, const FaceTexelMap& mp, float* dst_face, int j0, int j1) {
  switch (src.channels) {
    case 1:
      return CopyFaceRows<1>(src, mp, dst_face, j0, j1);
    case 2:
      return CopyFaceRows<2>(src, mp, dst_face, j0, j1);
    case 3:
      return CopyFaceRows<3>(src, mp, dst_face, j0, j1);
    case 4:
      return CopyFaceRows<4>(src, mp, dst_face, j0, j1);
    default:
      return CopyFaceRows<0>(src, mp, dst_face, j0, j1);
  }
}

}  // namespace

void ApplySymmetry(const CubeMap& src, const SignedPermutation& p, CubeMap* dst) {
  if (dst == &src) {  // in place: through a copy
    CubeMap tmp;
    ApplySymmetry(src, p, &tmp);
    *dst = std::move(tmp);
    return;
  }
  const int n = src.size;
  if (dst->size != n || dst->channels != src.channels) {
    dst->size = n;
    dst->channels = src.channels;
  }
  for (auto& f : dst->faces) {
    if (f.size() != src.face_floats()) f.resize(src.face_floats());
  }
  const std::array<FaceTexelMap, 6> maps = SymmetryTexelMaps(p);
  // Tasks: (face, block of kRowsPerTask output rows).
  const int blocks = (n + kRowsPerTask - 1) / kRowsPerTask;
  tbb::parallel_for(tbb::blocked_range<int>(0, 6 * blocks), [&](const tbb::blocked_range<int>& r) {
    for (int task = r.begin(); task != r.end(); ++task) {
      const int f = task / blocks, b = task % blocks;
      CopyFaceRowsC(src, maps[f], dst->faces[f].data(), b * kRowsPerTask,
                    std::min(n, (b + 1) * kRowsPerTask));
    }
  });
}

CubeMap ApplySymmetry(const CubeMap& src, const SignedPermutation& p) {
  CubeMap dst;
  ApplySymmetry(src, p, &dst);
  return dst;
}

// ---- Resampling ---------------------------------------------------------------------------------

namespace {

Status CheckMatrix(const glm::dmat3& m) {
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      if (!std::isfinite(m[c][r])) return Error{"transform: the matrix has non-finite entries"};
    }
  }
  if (!(std::abs(glm::determinant(m)) > 1e-12)) {
    return Error{"transform: the matrix is singular (determinant " +
                 std::to_string(glm::determinant(m)) + ")"};
  }
  return OkStatus();
}

Status CheckOptions(const ResampleOptions& o) {
  if (o.supersample < 0 || o.supersample > 64) {
    return Error{"resample: supersample " + std::to_string(o.supersample) +
                 " is outside [0, 64] (0 = automatic)"};
  }
  return OkStatus();
}

// Texels per radian at the densest-sampled parametrisation centre, for the automatic
// supersampling factor: a cube face's centre texel spans 2/N radians, a lat-long row pi/H.
double CubeDensity(int n) {
  return 0.5 * n;
}
double LatLongDensity(int w, int h) {
  return std::max(w / (2.0 * std::numbers::pi), h / std::numbers::pi);
}

int SupersampleFactor(const ResampleOptions& o, double src_density, double dst_density) {
  if (o.supersample > 0) return o.supersample;
  const int k = static_cast<int>(std::ceil(2.0 * src_density / dst_density - 1e-9));
  return std::clamp(k, 2, 16);
}

// Output parametrisations: rows() x cols() texels; Block() gives M r for the k x k sub-samples
// of texel (row, col) (sub-row pv, sub-column pu at pv k + pu) and their solid-angle weights.
// M is folded into the frames (M r = M n + a M u + b M v on a cube face), and the trigonometry
// of lat-long rows and columns is tabulated once. Directions and weights are float: a relative
// error ~1e-7, 1e-7 N texels of the source (the lookups' float coordinates see as much).
struct CubeTarget {
  CubeMap* map;
  int k;
  std::array<glm::vec3, 6> mn, mu, mv;  // M normal, M u_axis, M v_axis per face
  std::vector<float> coord;             // a (or b) of sub-sample p of texel i: coord[i k + p]
  CubeTarget(CubeMap* m, int k_, const glm::dmat3& mat) : map(m), k(k_) {
    const auto& frames = FaceFrames();
    auto vec = [](const std::array<int, 3>& a) { return glm::dvec3(a[0], a[1], a[2]); };
    for (int f = 0; f < 6; ++f) {
      mn[f] = glm::vec3(mat * vec(frames[f].normal));
      mu[f] = glm::vec3(mat * vec(frames[f].u_axis));
      mv[f] = glm::vec3(mat * vec(frames[f].v_axis));
    }
    const int n = m->size;
    coord.resize(static_cast<std::size_t>(n) * k);
    for (int i = 0; i < n; ++i) {
      for (int p = 0; p < k; ++p) {
        coord[i * k + p] = static_cast<float>(2.0 * (i + (p + 0.5) / k) / n - 1.0);
      }
    }
  }
  int rows() const { return 6 * map->size; }
  int cols() const { return map->size; }
  float* Row(int row) {
    const int n = map->size;
    return map->faces[row / n].data() + static_cast<std::size_t>(row % n) * n * map->channels;
  }
  void Block(int row, int col, glm::vec3* q, float* w) const {
    const int n = map->size, f = row / n;
    const float* as = &coord[static_cast<std::size_t>(col) * k];
    const float* bs = &coord[static_cast<std::size_t>(row - f * n) * k];
    for (int pv = 0; pv < k; ++pv) {
      const glm::vec3 base = mn[f] + bs[pv] * mv[f];
      const float b2 = 1.0f + bs[pv] * bs[pv];
      for (int pu = 0; pu < k; ++pu, ++q, ++w) {
        *q = base + as[pu] * mu[f];
        const float r2 = b2 + as[pu] * as[pu];
        *w = 1.0f / (r2 * std::sqrt(r2));  // d(omega) = dA / (1 + a^2 + b^2)^(3/2)
      }
    }
  }
};

struct LatLongTarget {
  LatLongMap* map;
  int k;
  glm::vec3 mf, mr, mup;                // M forward, M right, M up
  std::vector<float> cos_lon, sin_lon;  // per (col, sub-column)
  std::vector<float> cos_lat, sin_lat;  // per (row, sub-row)
  LatLongTarget(LatLongMap* m, LatLongConvention conv, int k_, const glm::dmat3& mat)
      : map(m), k(k_) {
    const LatLongAxes axes = AxesOf(conv);
    mf = glm::vec3(mat * axes.forward);
    mr = glm::vec3(mat * axes.right);
    mup = glm::vec3(mat * axes.up);
    const int w = m->width, h = m->height;
    cos_lon.resize(static_cast<std::size_t>(w) * k);
    sin_lon.resize(cos_lon.size());
    for (int c = 0; c < w; ++c) {
      for (int p = 0; p < k; ++p) {
        const double lon = -2.0 * std::numbers::pi * ((c + (p + 0.5) / k) / w - 0.5);
        cos_lon[c * k + p] = static_cast<float>(std::cos(lon));
        sin_lon[c * k + p] = static_cast<float>(std::sin(lon));
      }
    }
    cos_lat.resize(static_cast<std::size_t>(h) * k);
    sin_lat.resize(cos_lat.size());
    for (int r = 0; r < h; ++r) {
      for (int p = 0; p < k; ++p) {
        const double lat = std::numbers::pi * (0.5 - (r + (p + 0.5) / k) / h);
        cos_lat[r * k + p] = static_cast<float>(std::cos(lat));
        sin_lat[r * k + p] = static_cast<float>(std::sin(lat));
      }
    }
  }
  int rows() const { return map->height; }
  int cols() const { return map->width; }
  float* Row(int row) { return map->texel(0, row); }
  void Block(int row, int col, glm::vec3* q, float* w) const {
    const std::size_t iu = static_cast<std::size_t>(col) * k;
    for (int pv = 0; pv < k; ++pv) {
      const std::size_t iv = static_cast<std::size_t>(row) * k + pv;
      const float cl = cos_lat[iv];
      const glm::vec3 up = sin_lat[iv] * mup;
      for (int pu = 0; pu < k; ++pu, ++q, ++w) {
        *q = cl * (cos_lon[iu + pu] * mf + sin_lon[iu + pu] * mr) + up;
        *w = cl;  // d(omega) = cos(lat) d(lat) d(lon)
      }
    }
  }
};

// The resampling loop over output rows, in parallel; `sample(q, count, values)` reconstructs
// the source at the count directions q = M r. Every texel sums its k x k sub-samples in a fixed
// order: each sub-row in float (k <= 64 terms: relative error <= 64 x 2^-24 = 4e-6), the
// sub-rows in double. Returns how many values clamp_negative set to 0.
template <class Target, class SampleFn>
long long ResampleInto(Target& tg, int channels, int k, bool clamp_negative,
                       const SampleFn& sample) {
  const int rows = tg.rows(), cols = tg.cols(), kk = k * k;
  std::atomic<long long> clamped{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& range) {
    long long range_clamped = 0;
    std::vector<glm::vec3> q(kk);
    std::vector<float> w(kk), values(static_cast<std::size_t>(kk) * channels), sub(channels);
    std::vector<double> acc(channels);
    for (int row = range.begin(); row != range.end(); ++row) {
      float* out = tg.Row(row);
      for (int col = 0; col < cols; ++col) {
        tg.Block(row, col, q.data(), w.data());
        sample(q.data(), kk, values.data());
        std::fill(acc.begin(), acc.end(), 0.0);
        double wsum = 0.0;
        const float* v = values.data();
        for (int pv = 0; pv < k; ++pv) {
          std::fill(sub.begin(), sub.end(), 0.0f);
          float sub_w = 0.0f;
          for (int pu = 0; pu < k; ++pu, v += channels) {
            const float wi = w[pv * k + pu];
            for (int c = 0; c < channels; ++c) sub[c] += wi * v[c];
            sub_w += wi;
          }
          for (int c = 0; c < channels; ++c) acc[c] += sub[c];
          wsum += sub_w;
        }
        const double inv = 1.0 / wsum;
        float* o = out + static_cast<std::size_t>(col) * channels;
        for (int c = 0; c < channels; ++c) {
          float val = static_cast<float>(acc[c] * inv);
          if (clamp_negative && val < 0.0f) {
            val = 0.0f;
            ++range_clamped;
          }
          o[c] = val;
        }
      }
    }
    clamped += range_clamped;
  });
  return clamped;
}

// Stores a resampling's clamp count where the options ask for it.
void ReportClamped(const ResampleOptions& options, long long clamped) {
  if (options.negative_clamped) *options.negative_clamped = clamped;
}

}  // namespace

Expected<CubeMap> ResampleCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                               const ResampleOptions& options) {
  if (Status s = Validate(src, "resample: input cube map"); !s) return s.error();
  if (Status s = CheckMatrix(m); !s) return s.error();
  if (Status s = CheckOptions(options); !s) return s.error();
  if (out_size < 1) return Error{"resample: output size " + std::to_string(out_size) + " < 1"};
  CubeMap out = MakeCubeMap(out_size, src.channels);
  const int k = SupersampleFactor(options, CubeDensity(src.size), CubeDensity(out_size));
  CubeTarget tg(&out, k, m);
  const bool clamp = options.clamp_negative && HasNegativeLobes(options.filter);
  const long long clamped =
      ResampleInto(tg, src.channels, k, clamp, [&](const glm::vec3* q, int count, float* o) {
        SampleMany(src, q, count, options.filter, o);
      });
  ReportClamped(options, clamped);
  return out;
}

Expected<CubeMap> LatLongToCube(const LatLongMap& src, int out_size, const glm::dmat3& m,
                                const ResampleOptions& options, LatLongConvention convention) {
  if (Status s = Validate(src, "resample: input lat-long map"); !s) return s.error();
  if (Status s = CheckMatrix(m); !s) return s.error();
  if (Status s = CheckOptions(options); !s) return s.error();
  if (out_size < 1) return Error{"resample: output size " + std::to_string(out_size) + " < 1"};
  CubeMap out = MakeCubeMap(out_size, src.channels);
  const int k =
      SupersampleFactor(options, LatLongDensity(src.width, src.height), CubeDensity(out_size));
  CubeTarget tg(&out, k, m);
  const bool clamp = options.clamp_negative && HasNegativeLobes(options.filter);
  const long long clamped =
      ResampleInto(tg, src.channels, k, clamp, [&](const glm::vec3* q, int count, float* o) {
        SampleMany(src, q, count, options.filter, o, convention);
      });
  ReportClamped(options, clamped);
  return out;
}

Expected<LatLongMap> CubeToLatLong(const CubeMap& src, int width, int height, const glm::dmat3& m,
                                   const ResampleOptions& options, LatLongConvention convention) {
  if (Status s = Validate(src, "resample: input cube map"); !s) return s.error();
  if (Status s = CheckMatrix(m); !s) return s.error();
  if (Status s = CheckOptions(options); !s) return s.error();
  if (width < 1 || height < 1) {
    return Error{"resample: output size " + std::to_string(width) + "x" + std::to_string(height) +
                 " is empty"};
  }
  LatLongMap out = MakeLatLongMap(width, height, src.channels);
  const int k = SupersampleFactor(options, CubeDensity(src.size), LatLongDensity(width, height));
  LatLongTarget tg(&out, convention, k, m);
  const bool clamp = options.clamp_negative && HasNegativeLobes(options.filter);
  const long long clamped =
      ResampleInto(tg, src.channels, k, clamp, [&](const glm::vec3* q, int count, float* o) {
        SampleMany(src, q, count, options.filter, o);
      });
  ReportClamped(options, clamped);
  return out;
}

Expected<LatLongMap> ResampleLatLong(const LatLongMap& src, const glm::dmat3& m, int width,
                                     int height, const ResampleOptions& options,
                                     LatLongConvention src_convention,
                                     LatLongConvention dst_convention) {
  if (Status s = Validate(src, "resample: input lat-long map"); !s) return s.error();
  if (Status s = CheckMatrix(m); !s) return s.error();
  if (Status s = CheckOptions(options); !s) return s.error();
  if (width < 1 || height < 1) {
    return Error{"resample: output size " + std::to_string(width) + "x" + std::to_string(height) +
                 " is empty"};
  }
  LatLongMap out = MakeLatLongMap(width, height, src.channels);
  const int k = SupersampleFactor(options, LatLongDensity(src.width, src.height),
                                  LatLongDensity(width, height));
  LatLongTarget tg(&out, dst_convention, k, m);
  const bool clamp = options.clamp_negative && HasNegativeLobes(options.filter);
  const long long clamped =
      ResampleInto(tg, src.channels, k, clamp, [&](const glm::vec3* q, int count, float* o) {
        SampleMany(src, q, count, options.filter, o, src_convention);
      });
  ReportClamped(options, clamped);
  return out;
}

Expected<CubeMap> TransformCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                                const ResampleOptions& options, bool* exact) {
  if (Status s = Validate(src, "transform: input cube map"); !s) return s.error();
  if (out_size == 0) out_size = src.size;
  if (out_size == src.size) {
    if (const auto p = AsCubeSymmetry(m)) {
      if (exact) *exact = true;
      ReportClamped(options, 0);
      return ApplySymmetry(src, *p);
    }
  }
  if (exact) *exact = false;
  return ResampleCube(src, m, out_size, options);
}

Expected<CubeMap> TransformCube(const CubeMap& src, const glm::dmat3& m, int out_size,
                                Filter filter, bool* exact) {
  ResampleOptions options;
  options.filter = filter;
  return TransformCube(src, m, out_size, options, exact);
}

}  // namespace lensmap::envmap
