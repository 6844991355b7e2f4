#include "core/phase_times.h"

#include <mutex>

namespace lensmap {
namespace {

std::mutex g_mutex;
std::vector<std::pair<std::string, double>> g_phases;  // in the order first recorded

}  // namespace

void AddPhaseSeconds(const char* phase, double seconds) {
  const std::lock_guard<std::mutex> lock(g_mutex);
  for (auto& [name, sum] : g_phases)
    if (name == phase) {
      sum += seconds;
      return;
    }
  g_phases.emplace_back(phase, seconds);
}

std::vector<std::pair<std::string, double>> TakePhaseSeconds() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  return std::exchange(g_phases, {});
}

}  // namespace lensmap
