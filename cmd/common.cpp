#include "common.h"

#include <unistd.h>

#include <iostream>

namespace lensmap::cli {

int fail(std::string_view command, std::string_view message) {
  std::cerr << "lensmap ERROR: " << command << " : " << message << std::endl;
  return kExitFailure;
}

void warn(std::string_view command, std::string_view message) {
  std::cerr << "lensmap WARNING: " << command << " : " << message << std::endl;
}

bool stderr_is_terminal() { return isatty(STDERR_FILENO) == 1; }

}  // namespace lensmap::cli
