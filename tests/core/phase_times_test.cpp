// core/phase_times.h: phases summed by name in the order first recorded, cleared when taken.
#include "core/phase_times.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace lensmap {
namespace {

TEST(PhaseTimes, SumsByNameInFirstRecordedOrderAndClears) {
  TakePhaseSeconds();
  AddPhaseSeconds("b", 1.0);
  AddPhaseSeconds("a", 0.5);
  AddPhaseSeconds("b", 2.0);
  const auto phases = TakePhaseSeconds();
  ASSERT_EQ(phases.size(), 2u);
  EXPECT_EQ(phases[0].first, "b");
  EXPECT_EQ(phases[0].second, 3.0);
  EXPECT_EQ(phases[1].first, "a");
  EXPECT_EQ(phases[1].second, 0.5);
  EXPECT_TRUE(TakePhaseSeconds().empty());
}

TEST(PhaseTimes, TimerAddsItsLifetimeOnceAndThreadsAddUp) {
  TakePhaseSeconds();
  {
    PhaseTimer t("timed");
    t.Stop();
    t.Stop();  // (a second Stop, and the destructor, add nothing)
  }
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([] {
      for (int k = 0; k < 100; ++k) AddPhaseSeconds("shared", 0.25);
    });
  for (std::thread& t : threads) t.join();
  const auto phases = TakePhaseSeconds();
  ASSERT_EQ(phases.size(), 2u);
  EXPECT_EQ(phases[0].first, "timed");
  EXPECT_GE(phases[0].second, 0.0);
  EXPECT_EQ(phases[1].first, "shared");
  EXPECT_EQ(phases[1].second, 100.0);
}

}  // namespace
}  // namespace lensmap
