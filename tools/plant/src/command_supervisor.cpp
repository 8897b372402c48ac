#include "flyshift/plant/command_supervisor.hpp"

#include <stdexcept>

#include "flyshift/can/codec_support.hpp"

namespace flyshift::plant {

std::uint64_t CommandCounters::count(CommandVerdict verdict) const {
  switch (verdict) {
    case CommandVerdict::accepted:
      return accepted;
    case CommandVerdict::wrong_length:
      return wrong_length;
    case CommandVerdict::bad_crc:
      return bad_crc;
    case CommandVerdict::repeated_counter:
      return repeated_counter;
    case CommandVerdict::skipped_counter:
      return skipped_counter;
    case CommandVerdict::invalid_value:
      return invalid_value;
  }
  return 0;
}

CommandSupervisor::CommandSupervisor(std::int64_t cycle_ns, int timeout_cycles)
    : timeout_ns_(cycle_ns * timeout_cycles) {
  if (cycle_ns <= 0 || timeout_cycles < 1) {
    throw std::invalid_argument("command supervisor: cycle and timeout cycles must be positive");
  }
}

void CommandSupervisor::reset() {
  reference_counter_.reset();
  last_accepted_ns_.reset();
  counters_ = {};
}

bool CommandSupervisor::check_sequence(std::uint8_t alive_counter, std::int64_t now_ns) {
  const auto counter = static_cast<std::uint8_t>(alive_counter & 0x0FU);
  if (!reference_counter_.has_value()) {
    reference_counter_ = counter;
    return true;
  }
  const std::uint8_t delta = can::alive_counter_delta(*reference_counter_, counter);
  if (delta == 0U) {
    ++counters_.repeated_counter;
    return false;
  }
  reference_counter_ = counter;
  if (delta != 1U && !timed_out(now_ns)) {
    ++counters_.skipped_counter;
    return false;
  }
  return true;
}

void CommandSupervisor::reject(CommandVerdict reason) {
  switch (reason) {
    case CommandVerdict::accepted:
      throw std::logic_error("command supervisor: reject() needs a reason");
    case CommandVerdict::wrong_length:
      ++counters_.wrong_length;
      return;
    case CommandVerdict::bad_crc:
      ++counters_.bad_crc;
      return;
    case CommandVerdict::repeated_counter:
      ++counters_.repeated_counter;
      return;
    case CommandVerdict::skipped_counter:
      ++counters_.skipped_counter;
      return;
    case CommandVerdict::invalid_value:
      ++counters_.invalid_value;
      return;
  }
}

void CommandSupervisor::accept(std::int64_t now_ns) {
  ++counters_.accepted;
  last_accepted_ns_ = now_ns;
}

bool CommandSupervisor::timed_out(std::int64_t now_ns) const {
  return last_accepted_ns_.has_value() && now_ns - *last_accepted_ns_ > timeout_ns_;
}

}  // namespace flyshift::plant
