#include "flyshift/hal/host_clock.hpp"

#include <time.h>

namespace flyshift::hal {

std::int64_t HostClock::now_ns() const {
  timespec now{};
  // CLOCK_MONOTONIC cannot fail with a valid timespec pointer on Linux.
  (void)clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

}  // namespace flyshift::hal
