// lensmap core — the process's CPU time, for timings that stay meaningful on a loaded machine.
#pragma once

#include <ctime>

namespace lensmap {

// CPU seconds the process has used so far, all its threads (CLOCK_PROCESS_CPUTIME_ID).
inline double ProcessCpuSeconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0;
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace lensmap
