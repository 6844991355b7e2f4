// lensmap nearfield — a cache of baked probes beside the curvature cache (fit/cache.h), so a
// render of a scene whose probes were baked before reads them instead of rendering 6 faces each.
//
// An entry is one probe, keyed by ProbeHash (everything the probe's texels depend on) and the
// cache format version; the file name carries both, the file repeats them with the probe's face
// size and point and the identity of the program that baked it (its ELF build ID: a rebuilt
// renderer shades probes anew), holds the texels raw (R, G, B, Z floats, faces in lib/envmap's
// order, Z +inf where the environment was seen; or a probe's layers and surfaces packed by
// scene::PackProbeTexels, 8 floats a layer) and ends with a checksum. A missing entry, or one
// another build baked, is a miss; a truncated, corrupt or mismatched one is a miss with a reason
// (the caller warns and bakes again). Entries are written atomically (temporary file + rename).
// The entries are bounded in size (ProbeCacheBound): after a store the least recently used ones
// (by modification time; a hit touches its entry) are removed until the rest fit.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/expected.h"
#include "envmap/envmap.h"
#include "nearfield/bake.h"

namespace lensmap::nearfield {

// Bumped whenever the file layout or ProbeHash's inputs change: old entries then miss.
inline constexpr std::uint32_t kProbeCacheVersion = 2;

// The file of the entry keyed by `hash` in the cache folder `dir`:
// "probe-HASH-vVERSION.bin".
std::filesystem::path ProbeCachePath(const std::filesystem::path& dir, std::uint64_t hash);

// The probe map of entry `hash` for `plan` (its file's modification time then set to now: it was
// used): nullopt when there is none or another build of the program baked it; an Error (what is
// wrong with the file, naming it) when it is there but unreadable, truncated, corrupt, of another
// key, face size or probe point.
Expected<std::optional<envmap::CubeMap>> LoadCachedProbe(const std::filesystem::path& dir,
                                                         std::uint64_t hash, const ProbePlan& plan);

// Writes `map` (4 channels, or 8 a layer up to plan.layers; plan.face_size) as entry `hash`,
// creating `dir` when needed, then prunes `dir` to ProbeCacheBound(). Errors: a bound that is not a
// size (nothing is written), a folder that cannot be made, a write error (naming the file).
Status StoreCachedProbe(const std::filesystem::path& dir, std::uint64_t hash, const ProbePlan& plan,
                        const envmap::CubeMap& map);

// The default bound of the probe cache's entries: 1 GiB (about 170 probes of face size 256).
inline constexpr std::uint64_t kDefaultProbeCacheBytes = std::uint64_t(1) << 30;

// The bound, in bytes, of the probe cache's entries: the environment variable
// LENSMAP_PROBE_CACHE_MAX when set and not empty (a count of bytes, or of KiB, MiB or GiB with
// a K, M or G suffix; 0 for no bound), else kDefaultProbeCacheBytes. Error when it is not one.
Expected<std::uint64_t> ProbeCacheBound();

// Removes the least recently used probe cache entries of `dir` (its "probe-*.bin" files; the
// curvature cache's files beside them are not counted or touched), oldest modification time
// first, until those left take at most `bound` bytes; `keep` (an entry just written) is never
// removed. `bound` 0: nothing is removed. Returns how many were removed.
int PruneProbeCache(const std::filesystem::path& dir, std::uint64_t bound,
                    const std::filesystem::path& keep = {});

// The running program's identity as a probe cache entry records it: its ELF build ID in hex,
// empty when it has none.
const std::string& ProgramIdentity();

}  // namespace lensmap::nearfield
