// lensmap — the curvature cache: binary entries keyed by file content and fit settings.
#include "fit/cache.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "io/output.h"

namespace lensmap::fit {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'L', 'M', 'C', 'U', 'R', 'V', '\r', '\n'};

std::uint64_t Mix(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

// Little-endian serialisation.
class Writer {
 public:
  template <class T>
  void Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out_.append(b, sizeof(T));
  }
  void PutString(const std::string& s) {
    Put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  template <class T>
  bool Get(T& v) {
    if (in_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(&v, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetString(std::string& s) {
    std::uint32_t n = 0;
    if (!Get(n) || in_.size() - pos_ < n) return false;
    s.assign(in_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  std::size_t left() const { return in_.size() - pos_; }

 private:
  std::string_view in_;
  std::size_t pos_ = 0;
};

// The report's counters, in file order.
constexpr std::size_t CurvatureReport::*kCounters[] = {
    &CurvatureReport::vertices,
    &CurvatureReport::faces,
    &CurvatureReport::faces_used,
    &CurvatureReport::degenerate_faces,
    &CurvatureReport::welded_vertices,
    &CurvatureReport::reoriented_faces,
    &CurvatureReport::nonmanifold_vertices,
    &CurvatureReport::boundary_vertices,
    &CurvatureReport::crease_vertices,
    &CurvatureReport::truncated_vertices,
    &CurvatureReport::isolated_vertices,
    &CurvatureReport::widened_vertices,
    &CurvatureReport::too_few_points,
    &CurvatureReport::fit_failed,
    &CurvatureReport::normal_fallbacks,
    &CurvatureReport::normal_mismatches,
    &CurvatureReport::flagged_vertices,
    &CurvatureReport::from_normals,
    &CurvatureReport::from_positions,
    &CurvatureReport::bad_normals,
    &CurvatureReport::normals_nonfinite,
    &CurvatureReport::normals_split,
    &CurvatureReport::normals_not_unit,
    &CurvatureReport::normals_inward,
    &CurvatureReport::normals_mismatched,
};

bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

std::uint64_t HashBytes(std::string_view bytes, std::uint64_t seed) {
  std::uint64_t h = seed ^ (0x9E3779B97F4A7C15ULL * (bytes.size() + 1));
  const char* p = bytes.data();
  std::size_t n = bytes.size();
  // Four independent lanes of 8 bytes each, folded at the end.
  std::uint64_t lane[4] = {h, h ^ 0x243F6A8885A308D3ULL, h ^ 0x13198A2E03707344ULL,
                           h ^ 0xA4093822299F31D0ULL};
  while (n >= 32) {
    for (int k = 0; k < 4; ++k) {
      std::uint64_t w;
      std::memcpy(&w, p + 8 * std::size_t(k), 8);
      lane[k] = (lane[k] ^ (w * 0x87C37B91114253D5ULL)) * 0x4CF5AD432745937FULL;
      lane[k] = (lane[k] << 31) | (lane[k] >> 33);
    }
    p += 32;
    n -= 32;
  }
  h = Mix(lane[0]) ^ Mix(lane[1] + 1) ^ Mix(lane[2] + 2) ^ Mix(lane[3] + 3);
  while (n > 0) {
    std::uint64_t w = 0;
    const std::size_t k = n < 8 ? n : 8;
    std::memcpy(&w, p, k);
    h = Mix(h ^ w ^ (k << 56));
    p += k;
    n -= k;
  }
  return Mix(h);
}

Expected<CacheKey> MakeCacheKey(const fs::path& mesh_file, const CurvatureSettings& settings) {
  std::ifstream in(mesh_file, std::ios::binary);
  if (!in) return Error{"cannot read \"" + mesh_file.string() + "\""};
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Error{"cannot read \"" + mesh_file.string() + "\""};
  const std::string bytes = ss.str();
  CacheKey key;
  key.content_hash = HashBytes(bytes);
  key.size = bytes.size();
  key.rings = settings.rings;
  key.degree = settings.degree;
  key.estimator = static_cast<int>(settings.estimator);
  return key;
}

CacheKey MakeCacheKey(const mesh::TriangleMesh& mesh, const CurvatureSettings& settings) {
  const auto bytes = [](const auto& v) {
    return std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v.front()));
  };
  CacheKey key;
  key.content_hash = HashBytes(bytes(mesh.faces), HashBytes(bytes(mesh.positions), 0x6d657368));
  if (mesh.has_file_normals())
    key.content_hash = HashBytes(bytes(mesh.file_normal_faces),
                                 HashBytes(bytes(mesh.file_normals), key.content_hash));
  key.size = mesh.positions.size();
  key.rings = settings.rings;
  key.degree = settings.degree;
  key.estimator = static_cast<int>(settings.estimator);
  return key;
}

fs::path DefaultCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return fs::path(xdg) / "lensmap";
  const char* home = std::getenv("HOME");
  if (home && *home) return fs::path(home) / ".cache" / "lensmap";
  return {};
}

fs::path CacheEntryPath(const fs::path& dir, const CacheKey& key) {
  char name[128];
  std::snprintf(name, sizeof name, "curvature-%016llx-%llu-%s-r%d-d%d-v%u.bin",
                static_cast<unsigned long long>(key.content_hash),
                static_cast<unsigned long long>(key.size),
                EstimatorName(static_cast<CurvatureEstimator>(key.estimator)), key.rings,
                key.degree, kCacheFormatVersion);
  return dir / name;
}

std::optional<CurvatureField> LoadCachedCurvature(const fs::path& dir, const CacheKey& key,
                                                  std::size_t vertex_count) {
  std::ifstream in(CacheEntryPath(dir, key), std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  // Checksum: the last 8 bytes hash everything before them.
  if (bytes.size() < sizeof kMagic + 8) return std::nullopt;
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  const std::string_view body(bytes.data(), bytes.size() - 8);
  if (HashBytes(body, 1) != stored) return std::nullopt;
  if (std::memcmp(body.data(), kMagic, sizeof kMagic) != 0) return std::nullopt;
  Reader r(body.substr(sizeof kMagic));
  std::uint32_t version = 0;
  CacheKey k;
  std::uint64_t n = 0;
  if (!r.Get(version) || !r.Get(k.content_hash) || !r.Get(k.size) || !r.Get(k.rings) ||
      !r.Get(k.degree) || !r.Get(k.estimator) || !r.Get(n))
    return std::nullopt;
  if (version != kCacheFormatVersion || k.content_hash != key.content_hash || k.size != key.size ||
      k.rings != key.rings || k.degree != key.degree || k.estimator != key.estimator ||
      n != vertex_count)
    return std::nullopt;
  CurvatureField f;
  f.rings = k.rings;
  f.degree = k.degree;
  f.estimator = static_cast<CurvatureEstimator>(k.estimator);
  for (auto member : kCounters) {
    std::uint64_t c = 0;
    if (!r.Get(c)) return std::nullopt;
    f.report.*member = c;
  }
  std::uint8_t cgal = 0;
  std::uint32_t warnings = 0;
  if (!r.Get(cgal) || !r.Get(warnings) || warnings > 1000) return std::nullopt;
  f.report.used_cgal_repair = cgal != 0;
  f.report.warnings.resize(warnings);
  for (std::string& w : f.report.warnings)
    if (!r.GetString(w)) return std::nullopt;
  constexpr std::size_t kRow = 12 * 8 + 4;  // 3 vectors, k1, k2, H, flags
  if (r.left() != n * kRow) return std::nullopt;
  f.vertices.resize(n);
  for (VertexCurvature& v : f.vertices) {
    bool ok = true;
    for (glm::dvec3* vec : {&v.normal, &v.d1, &v.d2})
      for (int c = 0; c < 3; ++c) ok &= r.Get((*vec)[c]);
    ok &= r.Get(v.k1) && r.Get(v.k2) && r.Get(v.H) && r.Get(v.flags);
    if (!ok || !Finite(v.normal) || !Finite(v.d1) || !Finite(v.d2) || !std::isfinite(v.k1) ||
        !std::isfinite(v.k2) || !std::isfinite(v.H))
      return std::nullopt;
  }
  if (f.report.vertices != n) return std::nullopt;
  return f;
}

Status StoreCachedCurvature(const fs::path& dir, const CacheKey& key, const CurvatureField& field) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{"cannot create the cache folder \"" + dir.string() + "\": " + ec.message()};
  Writer w;
  w.bytes().append(kMagic, sizeof kMagic);
  w.Put(kCacheFormatVersion);
  w.Put(key.content_hash);
  w.Put(key.size);
  w.Put(key.rings);
  w.Put(key.degree);
  w.Put(key.estimator);
  w.Put<std::uint64_t>(field.vertices.size());
  const CurvatureReport& report = field.report;
  for (auto member : kCounters) w.Put<std::uint64_t>(report.*member);
  w.Put<std::uint8_t>(report.used_cgal_repair ? 1 : 0);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(report.warnings.size()));
  for (const std::string& s : report.warnings) w.PutString(s);
  w.bytes().reserve(w.bytes().size() + field.vertices.size() * (12 * 8 + 4) + 8);
  for (const VertexCurvature& v : field.vertices) {
    for (const glm::dvec3* vec : {&v.normal, &v.d1, &v.d2})
      for (int c = 0; c < 3; ++c) w.Put((*vec)[c]);
    w.Put(v.k1);
    w.Put(v.k2);
    w.Put(v.H);
    w.Put(v.flags);
  }
  w.Put(HashBytes(w.bytes(), 1));
  return io::WriteFileAtomic(CacheEntryPath(dir, key), w.bytes());
}

}  // namespace lensmap::fit
