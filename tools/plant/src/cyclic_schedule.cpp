#include "flyshift/plant/cyclic_schedule.hpp"

#include <stdexcept>

namespace flyshift::plant {

CyclicSchedule::CyclicSchedule(std::int64_t cycle_ns, std::int64_t phase_ns)
    : cycle_ns_(cycle_ns), phase_ns_(phase_ns) {
  if (cycle_ns <= 0 || phase_ns < 0) {
    throw std::invalid_argument("cyclic schedule: cycle must be positive, phase not negative");
  }
}

bool CyclicSchedule::due(std::int64_t now_ns) {
  if (!next_due_ns_.has_value()) next_due_ns_ = now_ns + phase_ns_;
  if (now_ns < *next_due_ns_) return false;
  const std::int64_t missed = (now_ns - *next_due_ns_) / cycle_ns_;
  *next_due_ns_ += (missed + 1) * cycle_ns_;
  return true;
}

}  // namespace flyshift::plant
