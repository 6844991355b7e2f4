// lensmap core — where a run's time goes: wall seconds summed per named phase, process-wide.
//
// The loading and preparation steps (lib/builder, lib/nearfield) time themselves under fixed
// names; a command reads the sums and clears them (`lensmap render --json`'s "timings",
// docs/cli.md). Like pbrt-v4's statistics, a measurement only: nothing reads it to decide.
// Safe from any thread.
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace lensmap {

// Adds `seconds` to phase `phase`.
void AddPhaseSeconds(const char* phase, double seconds);

// The phases recorded since the last call, in the order each was first recorded, with their
// summed seconds; clears them.
std::vector<std::pair<std::string, double>> TakePhaseSeconds();

// Adds the wall time from its construction to its destruction (or Stop) to `phase`.
class PhaseTimer {
 public:
  explicit PhaseTimer(const char* phase)
      : phase_(phase), start_(std::chrono::steady_clock::now()) {}
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;
  ~PhaseTimer() { Stop(); }
  void Stop() {
    if (!phase_) return;
    AddPhaseSeconds(
        phase_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    phase_ = nullptr;
  }

 private:
  const char* phase_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace lensmap
