// lensmap tests — running the real executable and temporary folders.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include "test_paths.h"

namespace lensmap::test {

// A fresh temporary folder under $LENSMAP_TEST_TMP (or /tmp), removed when destroyed.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("LENSMAP_TEST_TMP");
    std::filesystem::path root = base ? base : std::filesystem::temp_directory_path();
    std::filesystem::create_directories(root);
    std::string tmpl = (root / "lensmap-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline std::string ReadFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// A FIFO at `p` with its read end open (non-blocking), so that a writer does not wait: what
// it writes (up to the pipe's buffer, 64 KiB) is read back afterwards with Drain().
struct Fifo {
  std::filesystem::path path;
  int fd = -1;
  explicit Fifo(const std::filesystem::path& p) : path(p) {
    EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0);
    fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK);
    EXPECT_GE(fd, 0);
  }
  ~Fifo() {
    if (fd >= 0) ::close(fd);
  }
  Fifo(const Fifo&) = delete;
  Fifo& operator=(const Fifo&) = delete;
  std::string Drain() const {
    std::string out;
    char buf[4096];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
    return out;
  }
};

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `lensmap ARGS` through the shell with `input` on stdin; captures stdout and stderr.
inline RunResult RunLensmap(const std::string& args, const std::string& input = "") {
  TempDir dir;
  WriteFile(dir / "stdin", input);
  const std::string cmd = std::string("'") + LENSMAP_EXE + "' " + args + " < '" +
                          (dir / "stdin").string() + "' > '" + (dir / "stdout").string() +
                          "' 2> '" + (dir / "stderr").string() + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(dir / "stdout");
  r.err = ReadFile(dir / "stderr");
  return r;
}

// A path in single quotes, for the shell command lines RunLensmap builds. (Appended: GCC 12
// warns falsely on "'" + std::string, PR 105329.)
inline std::string Q(const std::filesystem::path& p) {
  std::string out = "'";
  out += p.string();
  out += '\'';
  return out;
}

// A scene text and a substring its `lensmap render` error message must contain.
struct SceneErrorCase {
  std::string text;
  std::string expect;
};

// Renders each case's scene (written into `dir`) and checks what a malformed scene must give:
// exit code 1, a message starting with the scene's path and a place (file:line:column),
// holding `expect`, and no output file.
inline void ExpectRenderErrors(const TempDir& dir, const std::vector<SceneErrorCase>& cases,
                               const std::string& prefix = "s") {
  int k = 0;
  for (const SceneErrorCase& c : cases) {
    const std::filesystem::path scene = dir / (prefix + std::to_string(k++) + ".json");
    WriteFile(scene, c.text);
    const std::filesystem::path out = dir / "out.exr";
    const RunResult r = RunLensmap("render " + Q(scene) + " -o " + Q(out));
    EXPECT_EQ(r.exit_code, 1) << c.text;
    EXPECT_NE(r.err.find(scene.string() + ":"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos)
        << "want: " << c.expect << "\ngot: " << r.err << "\nfor: " << c.text;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.text;
  }
}

}  // namespace lensmap::test
