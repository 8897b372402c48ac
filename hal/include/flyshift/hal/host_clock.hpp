// HostClock: the Linux monotonic clock (CLOCK_MONOTONIC), for the TCU process on SocketCAN
// and the HIL plant simulator. The header is OS-free; the implementation is Linux-only.
#pragma once

#include <cstdint>

#include "flyshift/hal/clock.hpp"

namespace flyshift::hal {

class HostClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const override;
};

}  // namespace flyshift::hal
