// lensmap — a cache of fitted curvature per mesh file, so repeated renders do not refit.
//
// An entry is keyed by the mesh file's content (a 64-bit hash of its bytes and its size) and
// the fit settings (estimator, rings, degree) and the cache format version; the file name carries
// the key, the file itself repeats it and ends with a checksum. A missing, truncated, corrupt or
// mismatched entry is a miss (the caller refits and stores it again); entries are written
// atomically (temporary file + rename), so concurrent writers cannot leave a torn file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>

#include "core/expected.h"
#include "fit/curvature.h"

namespace lensmap::fit {

// Bumped whenever the fit or the file layout changes: old entries then miss.
inline constexpr std::uint32_t kCacheFormatVersion = 2;

struct CacheKey {
  std::uint64_t content_hash = 0;  // HashBytes of the mesh file
  std::uint64_t size = 0;          // bytes of the mesh file
  int rings = 0, degree = 0;
  int estimator = 0;  // CurvatureEstimator
};

// A fast non-cryptographic 64-bit hash (8 bytes per step).
std::uint64_t HashBytes(std::string_view bytes, std::uint64_t seed = 0);

// Reads `mesh_file` and hashes it. Error when it cannot be read (naming it).
Expected<CacheKey> MakeCacheKey(const std::filesystem::path& mesh_file,
                                const CurvatureSettings& settings);

// The key of a mesh in memory (what the renderer fits: the world-space mesh, wherever it came
// from): its positions, faces and file normals (file_normals, file_normal_faces), bit for bit
// (the shading normals and texture coordinates do not enter the fit). `size` holds the vertex
// count; the hash is seeded apart from file keys'.
CacheKey MakeCacheKey(const mesh::TriangleMesh& mesh, const CurvatureSettings& settings);

// $XDG_CACHE_HOME/lensmap when XDG_CACHE_HOME is an absolute path, else $HOME/.cache/lensmap,
// else empty (no cache).
std::filesystem::path DefaultCacheDir();

// The entry's file: DIR/curvature-<hash>-<size>-<estimator>-r<rings>-d<degree>-v<version>.bin.
std::filesystem::path CacheEntryPath(const std::filesystem::path& dir, const CacheKey& key);

// The cached field for `key` when DIR holds a valid entry with `vertex_count` vertices;
// nullopt otherwise (missing, unreadable, corrupt, another key).
std::optional<CurvatureField> LoadCachedCurvature(const std::filesystem::path& dir,
                                                  const CacheKey& key, std::size_t vertex_count);

// Stores `field` under `key` in DIR (created when missing), atomically, replacing any
// entry. Errors: the folder cannot be created or written.
Status StoreCachedCurvature(const std::filesystem::path& dir, const CacheKey& key,
                            const CurvatureField& field);

}  // namespace lensmap::fit
