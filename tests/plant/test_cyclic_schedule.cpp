#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <vector>

#include "flyshift/plant/cyclic_schedule.hpp"

namespace flyshift::plant {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::vector<std::int64_t> due_times(CyclicSchedule& schedule, std::int64_t start_ns,
                                    std::int64_t step_ns, std::int64_t end_ns) {
  std::vector<std::int64_t> times;
  for (std::int64_t t = start_ns; t <= end_ns; t += step_ns) {
    if (schedule.due(t)) times.push_back(t);
  }
  return times;
}

TEST(CyclicSchedule, FirstAfterThePhaseThenEveryCycle) {
  CyclicSchedule schedule(5 * kMs, 2 * kMs);
  EXPECT_EQ(due_times(schedule, 0, kMs, 20 * kMs),
            (std::vector<std::int64_t>{2 * kMs, 7 * kMs, 12 * kMs, 17 * kMs}));
}

TEST(CyclicSchedule, GridAnchoredAtTheFirstCall) {
  CyclicSchedule schedule(10 * kMs, 0);
  EXPECT_EQ(due_times(schedule, 1000 * kMs, kMs, 1030 * kMs),
            (std::vector<std::int64_t>{1000 * kMs, 1010 * kMs, 1020 * kMs, 1030 * kMs}));
}

TEST(CyclicSchedule, LateCallerSendsOnceAndStaysOnTheGrid) {
  CyclicSchedule schedule(2 * kMs, 0);
  EXPECT_TRUE(schedule.due(0));
  EXPECT_TRUE(schedule.due(7 * kMs));  // 2, 4, 6 passed: one frame
  EXPECT_FALSE(schedule.due(7 * kMs));
  EXPECT_TRUE(schedule.due(8 * kMs));  // next grid point, not 9
}

TEST(CyclicSchedule, JitteredCallsKeepTheCycle) {
  CyclicSchedule schedule(5 * kMs, 0);
  // 0.3 ms steps: each 5 ms grid point is caught by the first call at or after it.
  const auto times = due_times(schedule, 0, 300'000, 30 * kMs);
  ASSERT_EQ(times.size(), 7U);
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_GE(times[k], static_cast<std::int64_t>(k) * 5 * kMs);
    EXPECT_LT(times[k], static_cast<std::int64_t>(k) * 5 * kMs + 300'000);
  }
}

TEST(CyclicSchedule, ResetAnchorsAgain) {
  CyclicSchedule schedule(5 * kMs, kMs);
  EXPECT_FALSE(schedule.due(0));
  EXPECT_TRUE(schedule.due(kMs));
  schedule.reset();
  EXPECT_FALSE(schedule.due(3 * kMs));
  EXPECT_TRUE(schedule.due(4 * kMs));
}

TEST(CyclicSchedule, RefusesBadTiming) {
  EXPECT_THROW(CyclicSchedule(0, 0), std::invalid_argument);
  EXPECT_THROW(CyclicSchedule(kMs, -1), std::invalid_argument);
}

}  // namespace
}  // namespace flyshift::plant
