#include "flyshift/hal/clock.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace flyshift::hal {
namespace {

TEST(SimulatedClock, MovesOnlyWhenAdvanced) {
  SimulatedClock clock(1000);
  EXPECT_EQ(clock.now_ns(), 1000);
  EXPECT_TRUE(clock.advance_ns(1'000'000));
  EXPECT_EQ(clock.now_ns(), 1'001'000);
  EXPECT_TRUE(clock.advance_to_ns(2'000'000));
  EXPECT_EQ(clock.now_ns(), 2'000'000);
}

TEST(SimulatedClock, RefusesToGoBackOrOverflow) {
  SimulatedClock clock(500);
  EXPECT_FALSE(clock.advance_ns(-1));
  EXPECT_FALSE(clock.advance_to_ns(499));
  EXPECT_FALSE(clock.advance_ns(std::numeric_limits<std::int64_t>::max()));
  EXPECT_EQ(clock.now_ns(), 500);
}

TEST(SimulatedClock, WorksThroughTheClockInterface) {
  SimulatedClock simulated;
  const Clock& clock = simulated;
  EXPECT_TRUE(simulated.advance_ns(7));
  EXPECT_EQ(clock.now_ns(), 7);
}

}  // namespace
}  // namespace flyshift::hal
