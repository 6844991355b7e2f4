// lensmap — output transactions (see output.h).
#include "io/output.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <optional>
#include <system_error>
#include <utility>

#include "core/text.h"

namespace lensmap::io {
namespace {

namespace fs = std::filesystem;

std::string CannotWrite(const fs::path& destination) {
  return "cannot write " + Quote(destination.string()) + ": ";
}

std::string ErrnoText() {
  return std::strerror(errno);
}

// What a destination is, with symlinks followed.
struct Target {
  enum class Kind { absent, regular, device } kind = Kind::absent;
  fs::path path;  // where a file is renamed to: the symlink's target for an existing file
  mode_t mode = 0;
  dev_t dev = 0;
  ino_t ino = 0;
};

Expected<Target> Classify(const fs::path& destination) {
  const std::string what = CannotWrite(destination);
  Target t;
  t.path = destination;
  struct stat st {};
  if (::stat(destination.c_str(), &st) != 0) {
    if (errno != ENOENT) return Error{what + ErrnoText()};
    // Absent (or a dangling symlink, which the rename replaces): its folder must exist.
    const fs::path dir = destination.has_parent_path() ? destination.parent_path() : ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      return Error{what + "folder " + Quote(dir.string()) + " does not exist"};
    return t;
  }
  t.mode = st.st_mode;
  t.dev = st.st_dev;
  t.ino = st.st_ino;
  if (S_ISDIR(st.st_mode)) return Error{what + "it is a folder"};
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISFIFO(st.st_mode)) {
    t.kind = Target::Kind::device;
    return t;
  }
  if (!S_ISREG(st.st_mode)) return Error{what + "it is neither a file nor a device"};
  t.kind = Target::Kind::regular;
  std::error_code ec;
  fs::path canonical = fs::canonical(destination, ec);
  if (!ec) t.path = std::move(canonical);
  return t;
}

// Identifies a destination among others: device and inode when it exists, else its path.
std::string Identity(const Target& t) {
  if (t.kind != Target::Kind::absent) return std::to_string(t.dev) + ":" + std::to_string(t.ino);
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(t.path, ec), ec);
  return "path:" + (ec ? t.path : p).lexically_normal().string();
}

// A fresh temporary name in `dir` for `destination`, keeping its extension.
fs::path TempPath(const fs::path& dir, const fs::path& destination) {
  static std::atomic<unsigned> counter{0};
  std::string name = ".";  // appended: GCC 12 warns falsely on "." + std::string, PR 105329
  name += destination.stem().string();
  name += ".lensmap-tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  name += destination.extension().string();
  return dir / name;
}

void RemoveQuietly(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// Writes all of `data` to `fd`; false (errno set) on any failure.
bool WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// Closes `fd`; false (errno set) when the close reports a failure.
bool CloseChecked(int fd) {
  return ::close(fd) == 0 || errno == EINTR;
}

// Creates `temp` holding `bytes`. The error names `destination`.
Status WriteNewFile(const fs::path& temp, std::string_view bytes, const fs::path& destination) {
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    return Error{CannotWrite(destination) + "cannot create a temporary file in " +
                 Quote(temp.parent_path().string()) + ": " + ErrnoText()};
  bool ok = WriteAll(fd, bytes.data(), bytes.size());
  std::string error = ok ? "" : ErrnoText();
  if (!CloseChecked(fd) && ok) {
    ok = false;
    error = ErrnoText();
  }
  if (!ok) {
    RemoveQuietly(temp);
    return Error{CannotWrite(destination) + error};
  }
  return OkStatus();
}

// Writes `bytes`, or the bytes of the file `source`, into the existing device `destination`.
Status WriteToDevice(const fs::path& destination, std::string_view bytes,
                     const std::optional<fs::path>& source) {
  const std::string what = CannotWrite(destination);
  const int fd = ::open(destination.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return Error{what + ErrnoText()};
  bool ok = true;
  std::string error;
  if (source) {
    const int in = ::open(source->c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) {
      ok = false;
      error = "cannot read the temporary file: " + ErrnoText();
    }
    char buffer[1 << 16];
    while (ok) {
      const ssize_t n = ::read(in, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        ok = false;
        error = "cannot read the temporary file: " + ErrnoText();
      } else if (n == 0) {
        break;
      } else if (!WriteAll(fd, buffer, static_cast<std::size_t>(n))) {
        ok = false;
        error = ErrnoText();
      }
    }
    if (in >= 0) ::close(in);
  } else if (!WriteAll(fd, bytes.data(), bytes.size())) {
    ok = false;
    error = ErrnoText();
  }
  if (!CloseChecked(fd) && ok) {
    ok = false;
    error = ErrnoText();
  }
  if (!ok) return Error{what + error};
  return OkStatus();
}

}  // namespace

void OutputTransaction::AddBytes(fs::path destination, std::string bytes) {
  entries_.push_back({std::move(destination), std::move(bytes), {}});
}

void OutputTransaction::AddFile(fs::path destination, FileWriter writer) {
  entries_.push_back({std::move(destination), {}, std::move(writer)});
}

std::vector<fs::path> OutputTransaction::Destinations() const {
  std::vector<fs::path> out;
  for (const Entry& e : entries_) out.push_back(e.destination);
  return out;
}

Status OutputTransaction::Commit() {
  const std::vector<Entry> entries = std::exchange(entries_, {});
  // Where each output goes; nothing is written when any destination is unusable.
  std::vector<Target> targets;
  std::vector<std::string> ids;
  for (const Entry& e : entries) {
    Expected<Target> t = Classify(e.destination);
    if (!t) return t.error();
    if (t->kind != Target::Kind::device) {
      const std::string id = Identity(*t);
      for (std::size_t k = 0; k < ids.size(); ++k)
        if (ids[k] == id)
          return Error{CannotWrite(e.destination) + "it is also the output " +
                       Quote(entries[k].destination.string())};
      ids.push_back(id);
    } else {
      ids.push_back({});
    }
    targets.push_back(std::move(*t));
  }

  // Every file to its temporary (device outputs made by a writer too, in the temporary folder).
  std::vector<std::optional<fs::path>> temps(entries.size());
  auto remove_temps = [&temps]() {
    for (const auto& t : temps)
      if (t) RemoveQuietly(*t);
  };
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    const Target& t = targets[i];
    const bool device = t.kind == Target::Kind::device;
    if (device && !e.writer) continue;
    fs::path dir;
    if (device) {
      std::error_code ec;
      dir = fs::temp_directory_path(ec);
      if (ec) dir = "/tmp";
    } else {
      dir = t.path.has_parent_path() ? t.path.parent_path() : fs::path(".");
    }
    const fs::path temp = TempPath(dir, t.path);
    temps[i] = temp;
    Status st = e.writer ? e.writer(temp.string()) : WriteNewFile(temp, e.bytes, e.destination);
    if (!st) {
      remove_temps();
      return st;
    }
    if (t.kind == Target::Kind::regular) ::chmod(temp.c_str(), t.mode & 07777);
  }

  // Devices in place, then the renames.
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (targets[i].kind != Target::Kind::device) continue;
    Status st = WriteToDevice(entries[i].destination, entries[i].bytes, temps[i]);
    if (temps[i]) {
      RemoveQuietly(*temps[i]);
      temps[i].reset();
    }
    if (!st) {
      remove_temps();
      return st;
    }
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (!temps[i]) continue;
    std::error_code ec;
    fs::rename(*temps[i], targets[i].path, ec);
    if (ec) {
      remove_temps();
      return Error{CannotWrite(entries[i].destination) +
                   "renaming the temporary file failed: " + ec.message()};
    }
    temps[i].reset();
  }
  return OkStatus();
}

Status CheckOutputs(const std::vector<fs::path>& outputs, const std::vector<fs::path>& inputs) {
  std::vector<std::string> ids;  // "" for devices
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    Expected<Target> t = Classify(outputs[i]);
    if (!t) return t.error();
    ids.push_back(t->kind == Target::Kind::device ? std::string() : Identity(*t));
    for (std::size_t k = 0; k < i && !ids[i].empty(); ++k)
      if (ids[k] == ids[i])
        return Error{CannotWrite(outputs[i]) + "it is also the output " +
                     Quote(outputs[k].string())};
    if (t->kind != Target::Kind::regular) continue;
    for (const fs::path& input : inputs) {
      struct stat st {};
      if (::stat(input.c_str(), &st) == 0 && st.st_dev == t->dev && st.st_ino == t->ino)
        return Error{CannotWrite(outputs[i]) + "refusing to overwrite the input file " +
                     Quote(input.string()) + " (the same file); choose another output path"};
    }
  }
  return OkStatus();
}

Status WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  OutputTransaction tx;
  tx.AddBytes(path, std::string(bytes));
  return tx.Commit();
}

}  // namespace lensmap::io
