#include "nearfield/probe_cache.h"

#include <link.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <system_error>
#include <vector>

#include "fit/cache.h"
#include "io/output.h"

namespace lensmap::nearfield {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'L', 'M', 'P', 'R', 'O', 'B', '\r', '\n'};
constexpr int kChannels = 4;

// The channels of an entry for `plan`: a probe's map (4), or its packed layers
// (scene::PackProbeTexels: 8 a layer, up to plan.layers).
bool EntryChannels(int channels, const ProbePlan& plan) {
  return channels == kChannels ||
         (channels % 8 == 0 && channels >= 8 && channels <= 8 * plan.layers);
}

// The header after the magic: version, hash, face size, channels, the probe point, the
// program's identity (length, bytes).
struct Header {
  std::uint32_t version = 0;
  std::uint64_t hash = 0;
  std::int32_t face_size = 0, channels = 0;
  double center[3] = {0, 0, 0};
  std::string identity;
};

void Put(std::string& out, const void* data, std::size_t n) {
  out.append(static_cast<const char*>(data), n);
}
template <class T>
void Put(std::string& out, const T& v) {
  Put(out, &v, sizeof v);
}

class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  bool Bytes(void* out, std::size_t n) {
    if (in_.size() < n) return false;
    std::memcpy(out, in_.data(), n);
    in_.remove_prefix(n);
    return true;
  }
  template <class T>
  bool Get(T& v) {
    return Bytes(&v, sizeof v);
  }
  std::size_t left() const { return in_.size(); }

 private:
  std::string_view in_;
};

std::string Hex(const unsigned char* b, std::size_t n) {
  std::string s;
  char buf[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", b[i]);
    s += buf;
  }
  return s;
}

// The NT_GNU_BUILD_ID note of the main program (the first object dl_iterate_phdr reports).
int FindBuildId(dl_phdr_info* info, std::size_t, void* out) {
  auto* id = static_cast<std::string*>(out);
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_NOTE) continue;
    // (The loader gives the object's base address as an integer.)
    const auto* p = reinterpret_cast<const unsigned char*>(  // NOLINT(performance-no-int-to-ptr)
        info->dlpi_addr + ph.p_vaddr);
    const unsigned char* end = p + ph.p_memsz;
    while (p + sizeof(ElfW(Nhdr)) <= end) {
      ElfW(Nhdr) nh;
      std::memcpy(&nh, p, sizeof nh);
      const unsigned char* name = p + sizeof nh;
      const unsigned char* desc = name + ((nh.n_namesz + 3) & ~3u);
      if (desc + nh.n_descsz > end) break;
      if (nh.n_type == NT_GNU_BUILD_ID && nh.n_namesz == 4 && std::memcmp(name, "GNU", 4) == 0) {
        *id = Hex(desc, nh.n_descsz);
        return 1;
      }
      p = desc + ((nh.n_descsz + 3) & ~3u);
    }
  }
  return 1;  // only the main program
}

}  // namespace

const std::string& ProgramIdentity() {
  static const std::string id = [] {
    std::string s;
    dl_iterate_phdr(FindBuildId, &s);
    return s;
  }();
  return id;
}

fs::path ProbeCachePath(const fs::path& dir, std::uint64_t hash) {
  char name[64];
  std::snprintf(name, sizeof name, "probe-%016llx-v%u.bin", static_cast<unsigned long long>(hash),
                kProbeCacheVersion);
  return dir / name;
}

Expected<std::optional<envmap::CubeMap>> LoadCachedProbe(const fs::path& dir, std::uint64_t hash,
                                                         const ProbePlan& plan) {
  const fs::path path = ProbeCachePath(dir, hash);
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::optional<envmap::CubeMap>();
  const std::string what = "probe cache entry \"" + path.string() + "\"";
  std::ifstream in(path, std::ios::binary);
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!in || ec) return Error{what + ": cannot be read"};
  std::string bytes(size, '\0');
  if (!in.read(bytes.data(), std::streamsize(size)) || in.gcount() != std::streamsize(size))
    return Error{what + ": cannot be read to the end"};
  // Checksum: the last 8 bytes hash everything before them.
  std::uint64_t stored = 0;
  if (bytes.size() < sizeof kMagic + 8) return Error{what + ": truncated"};
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  const std::string_view body(bytes.data(), bytes.size() - 8);
  if (fit::HashBytes(body, 1) != stored) return Error{what + ": damaged (its checksum fails)"};
  if (std::memcmp(body.data(), kMagic, sizeof kMagic) != 0)
    return Error{what + ": not a probe cache entry"};
  Reader r(body.substr(sizeof kMagic));
  Header h;
  std::uint32_t id_size = 0;
  bool ok = r.Get(h.version) && r.Get(h.hash) && r.Get(h.face_size) && r.Get(h.channels) &&
            r.Get(h.center) && r.Get(id_size) && id_size <= 256;
  if (ok) {
    h.identity.resize(id_size);
    ok = r.Bytes(h.identity.data(), id_size);
  }
  if (!ok) return Error{what + ": truncated header"};
  if (h.version != kProbeCacheVersion || h.hash != hash)
    return Error{what + ": of another version or key"};
  if (h.face_size != plan.face_size || !EntryChannels(h.channels, plan) ||
      h.center[0] != plan.center.x || h.center[1] != plan.center.y || h.center[2] != plan.center.z)
    return Error{what + ": of another face size or probe point"};
  // (Another build's entry is not damaged: a miss, baked anew and written over.)
  if (h.identity != ProgramIdentity()) return std::optional<envmap::CubeMap>();
  envmap::CubeMap map = envmap::MakeCubeMap(plan.face_size, h.channels);
  if (r.left() != 6 * map.face_floats() * sizeof(float)) return Error{what + ": truncated texels"};
  for (auto& face : map.faces) r.Bytes(face.data(), face.size() * sizeof(float));
  fs::last_write_time(path, fs::file_time_type::clock::now(), ec);  // used: last to be evicted
  return std::optional<envmap::CubeMap>(std::move(map));
}

Expected<std::uint64_t> ProbeCacheBound() {
  const char* env = std::getenv("LENSMAP_PROBE_CACHE_MAX");
  if (!env || !*env) return kDefaultProbeCacheBytes;
  const std::string text = env;
  const auto bad = [&] {
    return Error{"LENSMAP_PROBE_CACHE_MAX='" + text +
                 "' is not a size (bytes, or a count with K, M or G: 512M, 2G; 0 for no bound)"};
  };
  if (!std::isdigit(static_cast<unsigned char>(text[0]))) return bad();
  errno = 0;
  char* end = nullptr;
  const unsigned long long count = std::strtoull(text.c_str(), &end, 10);
  if (errno == ERANGE) return bad();
  const std::string_view unit(end);
  int shift = 0;
  if (unit == "K" || unit == "k") {
    shift = 10;
  } else if (unit == "M" || unit == "m") {
    shift = 20;
  } else if (unit == "G" || unit == "g") {
    shift = 30;
  } else if (!unit.empty()) {
    return bad();
  }
  if (count > (~std::uint64_t(0) >> shift)) return bad();
  return std::uint64_t(count) << shift;
}

int PruneProbeCache(const fs::path& dir, std::uint64_t bound, const fs::path& keep) {
  if (bound == 0) return 0;
  struct Entry {
    fs::path path;
    fs::file_time_type used;
    std::uintmax_t size;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("probe-", 0) != 0 || it->path().extension() != ".bin") continue;
    std::error_code e;
    if (!it->is_regular_file(e)) continue;
    Entry entry{it->path(), it->last_write_time(e), it->file_size(e)};
    if (e) continue;  // removed meanwhile (another render pruning)
    total += entry.size;
    entries.push_back(std::move(entry));
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.used != b.used ? a.used < b.used : a.path < b.path;
  });
  int removed = 0;
  for (const Entry& entry : entries) {
    if (total <= bound) break;
    if (!keep.empty() && entry.path == keep) continue;
    std::error_code e;
    if (fs::remove(entry.path, e)) ++removed;
    if (!e) total -= entry.size;  // gone, by this render or another
  }
  return removed;
}

Status StoreCachedProbe(const fs::path& dir, std::uint64_t hash, const ProbePlan& plan,
                        const envmap::CubeMap& map) {
  if (map.size != plan.face_size || !EntryChannels(map.channels, plan))
    return Error{"not a 4-channel cube (or a probe's packed layers) of face size " +
                 std::to_string(plan.face_size)};
  const Expected<std::uint64_t> bound = ProbeCacheBound();
  if (!bound) return bound.error();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{"cannot create the cache folder \"" + dir.string() + "\": " + ec.message()};
  std::string out;
  out.reserve(sizeof kMagic + 64 + ProgramIdentity().size() + 6 * map.face_floats() * 4 + 8);
  Put(out, kMagic, sizeof kMagic);
  Put(out, kProbeCacheVersion);
  Put(out, hash);
  Put(out, std::int32_t(plan.face_size));
  Put(out, std::int32_t(map.channels));
  const double center[3] = {plan.center.x, plan.center.y, plan.center.z};
  Put(out, center);
  Put(out, std::uint32_t(ProgramIdentity().size()));
  Put(out, ProgramIdentity().data(), ProgramIdentity().size());
  for (const auto& face : map.faces) Put(out, face.data(), face.size() * sizeof(float));
  Put(out, fit::HashBytes(out, 1));
  const fs::path path = ProbeCachePath(dir, hash);
  if (Status written = io::WriteFileAtomic(path, out); !written) return written;
  PruneProbeCache(dir, *bound, path);
  return OkStatus();
}

}  // namespace lensmap::nearfield
