// lensmap benchmarks — what the build is, said before Google Benchmark's context. Debian's
// libbenchmark is compiled without NDEBUG, so it prints "***WARNING*** Library was built as
// DEBUG" whatever this code was built as; the note (and the JSON context's lensmap_build) says
// the benchmark code's own build.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

namespace {

#ifdef NDEBUG
constexpr const char* kAsserts = "assertions off";
#else
constexpr const char* kAsserts = "assertions on";
#endif

[[maybe_unused]] const bool kNoted = [] {
  const std::string build = std::string(LENSMAP_BUILD_TYPE) + " (" + kAsserts + ")";
  std::fprintf(stderr,
               "lensmap bench: this benchmark and lensmap are built as %s; a \"Library was built "
               "as DEBUG\" warning below is about Debian's libbenchmark, not this code\n",
               build.c_str());
  benchmark::AddCustomContext("lensmap_build", build);
  return true;
}();

}  // namespace
