// StepClock (tcu/step_clock.hpp): the step's time. A step whose spacing from the last one is
// off by more than half a period is counted and reported for StepClock::kTimingReportNs; a
// spacing of exactly half a period early or late is not; the first step is not judged; and the
// time the TCU works with never runs backwards.
#include <gtest/gtest.h>

#include <cstdint>

#include "flyshift/firmware/tcu/step_clock.hpp"

namespace flyshift::firmware {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriodNs = 1 * kMs;
constexpr std::int64_t kT0Ns = 5'000 * kMs + 17;  // some instant, not on a millisecond

class StepClockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    clock_.start(kT0Ns);
    ASSERT_EQ(clock_.tick(kT0Ns, kPeriodNs), kT0Ns);
  }
  StepClock clock_{};
};

TEST(StepClock, StartsNotStartedAndCountsNothing) {
  StepClock clock;
  EXPECT_FALSE(clock.started());
  EXPECT_EQ(clock.steps(), 0U);
  EXPECT_EQ(clock.timing_faults(), 0U);
  EXPECT_FALSE(clock.timing_fault());
  clock.start(kT0Ns);
  EXPECT_TRUE(clock.started());
  EXPECT_EQ(clock.now_ns(), kT0Ns);
}

TEST(StepClock, TheFirstStepIsNotJudged) {
  StepClock clock;
  clock.start(kT0Ns);
  // Whatever came before (a boot, a long configuration), the first step is on time.
  EXPECT_EQ(clock.tick(kT0Ns + 10'000 * kMs, kPeriodNs), kT0Ns + 10'000 * kMs);
  EXPECT_EQ(clock.steps(), 1U);
  EXPECT_EQ(clock.timing_faults(), 0U);
  EXPECT_FALSE(clock.timing_fault());
}

TEST_F(StepClockTest, StepsOnThePeriodAreOnTime) {
  for (int k = 1; k <= 100; ++k) {
    const std::int64_t now = kT0Ns + k * kPeriodNs;
    EXPECT_EQ(clock_.tick(now, kPeriodNs), now);
  }
  EXPECT_EQ(clock_.steps(), 101U);
  EXPECT_EQ(clock_.timing_faults(), 0U);
  EXPECT_FALSE(clock_.timing_fault());
}

TEST_F(StepClockTest, HalfAPeriodEarlyOrLateIsTolerated) {
  std::int64_t now = kT0Ns + kPeriodNs / 2;  // exactly half a period: early, but not beyond
  clock_.tick(now, kPeriodNs);
  now += kPeriodNs + kPeriodNs / 2;  // exactly half a period late
  clock_.tick(now, kPeriodNs);
  EXPECT_EQ(clock_.timing_faults(), 0U);
  EXPECT_FALSE(clock_.timing_fault());
}

TEST_F(StepClockTest, OneNanosecondBeyondHalfAPeriodEarlyIsAFault) {
  clock_.tick(kT0Ns + kPeriodNs / 2 - 1, kPeriodNs);
  EXPECT_EQ(clock_.timing_faults(), 1U);
  EXPECT_TRUE(clock_.timing_fault());
}

TEST_F(StepClockTest, OneNanosecondBeyondHalfAPeriodLateIsAFault) {
  clock_.tick(kT0Ns + kPeriodNs + kPeriodNs / 2 + 1, kPeriodNs);
  EXPECT_EQ(clock_.timing_faults(), 1U);
  EXPECT_TRUE(clock_.timing_fault());
}

TEST_F(StepClockTest, AFaultIsReportedForItsReportTimeThenNoMore) {
  const std::int64_t late = kT0Ns + 3 * kPeriodNs;  // two steps missed
  clock_.tick(late, kPeriodNs);
  ASSERT_EQ(clock_.timing_faults(), 1U);
  // On time from then on: reported until kTimingReportNs after the late step, not after.
  std::int64_t now = late;
  while (now + kPeriodNs < late + StepClock::kTimingReportNs) {
    now += kPeriodNs;
    clock_.tick(now, kPeriodNs);
    ASSERT_TRUE(clock_.timing_fault()) << (now - late) / kMs << " ms after the late step";
  }
  now = late + StepClock::kTimingReportNs;
  clock_.tick(now, kPeriodNs);
  EXPECT_FALSE(clock_.timing_fault());
  EXPECT_EQ(clock_.timing_faults(), 1U);  // counted once, when it happened
}

TEST_F(StepClockTest, ALaterFaultExtendsTheReport) {
  const std::int64_t first = kT0Ns + 3 * kPeriodNs;
  clock_.tick(first, kPeriodNs);
  const std::int64_t second = first + 500 * kMs;  // another gap, 0.5 s later
  clock_.tick(second, kPeriodNs);
  EXPECT_EQ(clock_.timing_faults(), 2U);
  // On time from then on: still reported past the first fault's window, until the second's.
  std::int64_t now = second;
  while (now < first + StepClock::kTimingReportNs + 10 * kMs) {
    now += kPeriodNs;
    clock_.tick(now, kPeriodNs);
  }
  EXPECT_TRUE(clock_.timing_fault());
  EXPECT_EQ(clock_.timing_faults(), 2U);
}

TEST_F(StepClockTest, TimeNeverRunsBackwards) {
  clock_.tick(kT0Ns + kPeriodNs, kPeriodNs);
  // A clock that steps back: the step runs at the last step's time (and is counted as off).
  EXPECT_EQ(clock_.tick(kT0Ns - 7 * kMs, kPeriodNs), kT0Ns + kPeriodNs);
  EXPECT_EQ(clock_.now_ns(), kT0Ns + kPeriodNs);
  EXPECT_EQ(clock_.timing_faults(), 1U);
  // Forward again from there.
  EXPECT_EQ(clock_.tick(kT0Ns + 2 * kPeriodNs, kPeriodNs), kT0Ns + 2 * kPeriodNs);
}

TEST(StepClock, TheToleranceFollowsThePeriod) {
  // A 2-ms control period: 2.9 ms is on time, 3.1 ms is not.
  constexpr std::int64_t kSlowPeriodNs = 2 * kMs;
  StepClock clock;
  clock.start(0);
  clock.tick(0, kSlowPeriodNs);
  clock.tick(2'900'000, kSlowPeriodNs);
  EXPECT_EQ(clock.timing_faults(), 0U);
  clock.tick(2'900'000 + 3'100'000, kSlowPeriodNs);
  EXPECT_EQ(clock.timing_faults(), 1U);
}

}  // namespace
}  // namespace flyshift::firmware
