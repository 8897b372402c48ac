#include "flyshift/hal/host_clock.hpp"

#include <gtest/gtest.h>

namespace flyshift::hal {
namespace {

TEST(HostClock, NeverGoesBack) {
  const HostClock clock;
  std::int64_t previous = clock.now_ns();
  EXPECT_GT(previous, 0);
  for (int i = 0; i < 10'000; ++i) {
    const std::int64_t now = clock.now_ns();
    ASSERT_GE(now, previous);
    previous = now;
  }
}

}  // namespace
}  // namespace flyshift::hal
