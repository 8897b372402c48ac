// When a cyclic message is due: on a fixed grid origin + phase + k cycle, the origin being the
// time of the first call (or of the first call after reset()). At most one transmission per
// call: a call that finds several grid points passed sends once and moves on to the next
// point after now, so a late caller neither bursts nor drifts.
#pragma once

#include <cstdint>
#include <optional>

namespace flyshift::plant {

class CyclicSchedule {
 public:
  // cycle_ns > 0 and 0 <= phase_ns; else std::invalid_argument.
  CyclicSchedule(std::int64_t cycle_ns, std::int64_t phase_ns);

  void reset() { next_due_ns_.reset(); }
  // True when a transmission is due at now_ns (now_ns must not decrease between calls).
  [[nodiscard]] bool due(std::int64_t now_ns);

  [[nodiscard]] std::int64_t cycle_ns() const { return cycle_ns_; }
  [[nodiscard]] std::int64_t phase_ns() const { return phase_ns_; }

 private:
  std::int64_t cycle_ns_;
  std::int64_t phase_ns_;
  std::optional<std::int64_t> next_due_ns_;
};

}  // namespace flyshift::plant
