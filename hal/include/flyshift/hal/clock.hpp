// Clock: monotonic time in nanoseconds. The firmware asks a Clock, never the OS, so that
// the same step runs against real time (HostClock, Linux) and against the lockstep time of
// SIL and HIL (SimulatedClock). Firmware-clean.
#pragma once

#include <cstdint>
#include <limits>

namespace flyshift::hal {

inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

class Clock {
 public:
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  virtual ~Clock() = default;

  // Nanoseconds since an arbitrary fixed origin; never decreases.
  [[nodiscard]] virtual std::int64_t now_ns() const = 0;

 protected:
  Clock() = default;
};

// Time that moves only when the lockstep driver says so.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(std::int64_t start_ns = 0) : now_ns_(start_ns) {}

  [[nodiscard]] std::int64_t now_ns() const override { return now_ns_; }

  // Moves time forward by `delta_ns`. Refuses (returns false, time unchanged) a negative
  // step, which would break monotonicity, and one that would overflow.
  [[nodiscard]] bool advance_ns(std::int64_t delta_ns) {
    if (delta_ns < 0 || now_ns_ > std::numeric_limits<std::int64_t>::max() - delta_ns) {
      return false;
    }
    now_ns_ += delta_ns;
    return true;
  }

  // Moves time to `time_ns`; refuses to go back.
  [[nodiscard]] bool advance_to_ns(std::int64_t time_ns) {
    if (time_ns < now_ns_) {
      return false;
    }
    now_ns_ = time_ns;
    return true;
  }

 private:
  std::int64_t now_ns_;
};

}  // namespace flyshift::hal
