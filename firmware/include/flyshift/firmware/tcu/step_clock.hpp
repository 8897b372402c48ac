// The step's first stage: the time it runs at. A step late or early by more than half a
// period is counted and reported (StepTiming) for a while; the control laws keep the
// calibrated period, the timeouts use the real time, and time never runs backwards inside
// the TCU (a clock that steps back would otherwise re-open expired deadlines).
#pragma once

#include <cstdint>

#include "flyshift/hal/clock.hpp"

namespace flyshift::firmware {

class StepClock {
 public:
  // Long enough to be seen on TCU_Faults (100 ms cycle), and not a fault of the car.
  static constexpr std::int64_t kTimingReportNs = 1'000 * hal::kNsPerMs;

  // The first step's time: the spacing is judged from the next step on.
  constexpr void start(std::int64_t now_ns) {
    last_now_ns_ = now_ns;
    started_ = true;
  }
  [[nodiscard]] constexpr bool started() const { return started_; }

  // This step at `now_ns`, with the calibrated period: returns the step's time (never
  // before the last step's).
  constexpr std::int64_t tick(std::int64_t now_ns, std::int64_t period_ns) {
    if (steps_ > 0) {
      const std::int64_t spacing = now_ns - last_now_ns_;
      if (spacing < period_ns / 2 || spacing > period_ns + period_ns / 2) {
        ++timing_faults_;
        timing_fault_until_ns_ = now_ns + kTimingReportNs;
      }
    }
    if (now_ns < last_now_ns_) now_ns = last_now_ns_;
    last_now_ns_ = now_ns;
    ++steps_;
    return now_ns;
  }

  [[nodiscard]] constexpr std::int64_t now_ns() const { return last_now_ns_; }
  // A step was off recently (StepTiming is reported).
  [[nodiscard]] constexpr bool timing_fault() const {
    return last_now_ns_ < timing_fault_until_ns_;
  }
  [[nodiscard]] constexpr std::uint32_t timing_faults() const { return timing_faults_; }
  [[nodiscard]] constexpr std::uint64_t steps() const { return steps_; }

 private:
  std::int64_t last_now_ns_ = 0;
  std::int64_t timing_fault_until_ns_ = 0;
  std::uint64_t steps_ = 0;
  std::uint32_t timing_faults_ = 0;
  bool started_ = false;
};

}  // namespace flyshift::firmware
