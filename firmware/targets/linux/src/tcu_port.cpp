#include "flyshift/tcu_linux/tcu_port.hpp"

#include <algorithm>
#include <ctime>
#include <limits>

#include "flyshift/can/flyshift_hil.hpp"

namespace flyshift::tcu_linux {

namespace hil = can::hil;

bool is_hil_frame(const hal::CanFrame& frame) {
  if (frame.is_error()) return false;
  return std::ranges::any_of(hil::kMessages, [&frame](const can::MessageInfo& message) {
    return message.frame_id == frame.id && message.is_extended == frame.is_extended();
  });
}

namespace {
std::int64_t clock_ns(clockid_t clock) {
  timespec t{};
  static_cast<void>(::clock_gettime(clock, &t));
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}
}  // namespace

ClockReading read_kernel_clocks() {
  // CLOCK_REALTIME read between two readings of CLOCK_MONOTONIC, its offset taken against
  // their mid-point; a pre-emption between the readings (a loaded host, User-Mode Linux)
  // would put its length into the offset, so the narrowest of a few brackets is kept.
  ClockReading best{};
  std::int64_t best_bracket_ns = std::numeric_limits<std::int64_t>::max();
  for (int attempt = 0; attempt < 4; ++attempt) {
    const std::int64_t before_ns = clock_ns(CLOCK_MONOTONIC);
    const std::int64_t realtime_ns = clock_ns(CLOCK_REALTIME);
    const std::int64_t after_ns = clock_ns(CLOCK_MONOTONIC);
    const std::int64_t bracket_ns = after_ns - before_ns;
    if (bracket_ns < best_bracket_ns) {
      best_bracket_ns = bracket_ns;
      best.monotonic_ns = after_ns;
      best.realtime_minus_monotonic_ns = realtime_ns - (before_ns + bracket_ns / 2);
    }
    if (bracket_ns < 20'000) break;  // tight enough: 20 us against the 1-ms tolerance
  }
  return best;
}

std::span<const hal::CanFrame> TcuPort::step(std::int64_t now_ns,
                                             std::span<hal::CanFrame> received) {
  const std::size_t count = tcu_.step(now_ns, received, to_send_);
  const std::span<const hal::CanFrame> sent(to_send_.data(), count);
  for (const hal::CanFrame& frame : sent)
    send(frame);
  stats_.frames_received += received.size();
  if (observer_ != nullptr) observer_->after_step(now_ns, tcu_.diagnostics(), sent);
  return sent;
}

void TcuPort::send(const hal::CanFrame& frame) {
  if (bus_.send(frame) == hal::SendStatus::kSent) {
    ++stats_.frames_sent;
  } else {
    ++stats_.send_failures;
  }
}

void RealtimeStepper::step(std::int64_t now_ns) {
  std::size_t count = 0;
  hal::CanFrame frame{};
  BusStats& stats = port_.stats();
  while (count < received_.size()) {
    const hal::ReceiveStatus status = port_.bus().receive(frame);
    if (status == hal::ReceiveStatus::kEmpty) break;
    if (status == hal::ReceiveStatus::kIoError) {
      ++stats.receive_errors;
      break;
    }
    if (is_hil_frame(frame)) {
      ++stats.hil_frames;
      continue;
    }
    if (frame.is_error()) ++stats.error_frames;
    received_[count++] = frame;
  }
  if (count == received_.size()) ++stats.rx_buffer_full;
  const ClockReading clocks = clocks_();
  const std::int64_t drained_ns = std::max(now_ns, clocks.monotonic_ns) + kArrivalToleranceNs;
  for (std::size_t k = 0; k < count; ++k) {
    std::int64_t& stamp_ns = received_[k].timestamp_ns;
    if (stamp_ns == 0) continue;  // not stamped: unknown
    stamp_ns -= clocks.realtime_minus_monotonic_ns;
    if (stamp_ns > now_ns && stamp_ns <= drained_ns) stamp_ns = now_ns;
  }
  static_cast<void>(port_.step(now_ns, std::span<hal::CanFrame>(received_.data(), count)));
}

std::size_t LockstepSession::service() {
  std::size_t steps = 0;
  hal::CanFrame frame{};
  BusStats& stats = port_.stats();
  for (;;) {
    const hal::ReceiveStatus status = port_.bus().receive(frame);
    if (status == hal::ReceiveStatus::kEmpty) break;
    if (status == hal::ReceiveStatus::kIoError) {
      ++stats.receive_errors;
      break;
    }
    if (is_hil_frame(frame)) {
      ++stats.hil_frames;
      if (frame.id == hil::HIL_Tick::kFrameId && tick(frame)) ++steps;
      continue;
    }
    if (frame.is_error()) ++stats.error_frames;
    hold(frame);
  }
  return steps;
}

void LockstepSession::hold(const hal::CanFrame& frame) {
  if (pending_count_ < pending_.size()) {
    pending_[pending_count_++] = frame;
    return;
  }
  ++port_.stats().rx_buffer_full;
  if (!frame.is_error()) return;
  // A flood must not hide the controller's report (bus-off, restart): the error frame takes
  // the place of the newest data frame held, whose loss the supervision sees as a gap.
  for (std::size_t i = pending_count_; i-- > 0;) {
    if (!pending_[i].is_error()) {
      std::copy(pending_.begin() + static_cast<std::ptrdiff_t>(i + 1),
                pending_.begin() + static_cast<std::ptrdiff_t>(pending_count_),
                pending_.begin() + static_cast<std::ptrdiff_t>(i));
      pending_[pending_count_ - 1] = frame;
      return;
    }
  }
}

bool LockstepSession::tick(const hal::CanFrame& frame) {
  hil::HIL_Tick::Physical<double> tick{};
  if (frame.is_fd() || frame.is_rtr() ||
      !hil::HIL_Tick::unpack(frame.payload(), tick).frame_done()) {
    // Its counter is unknown, so no acknowledgement could name it: counted, no step.
    ++counters_.malformed_ticks;
    return false;
  }
  if (counters_.ticks > 0) {
    if (tick.HilStepCounter != counters_.last_tick + 1U) ++counters_.tick_gaps;
    if (tick.HilStepPeriod_us != counters_.period_us) ++counters_.period_changes;
  } else {
    counters_.first_tick = tick.HilStepCounter;
  }
  counters_.last_tick = tick.HilStepCounter;
  counters_.period_us = tick.HilStepPeriod_us;
  ++counters_.ticks;

  last_step_ns_ = static_cast<std::int64_t>(tick.HilStepCounter) *
                  static_cast<std::int64_t>(tick.HilStepPeriod_us) * 1000;
  for (std::size_t k = 0; k < pending_count_; ++k)
    pending_[k].timestamp_ns = 0;  // the bus's clock: no relation to the simulated time
  static_cast<void>(
      port_.step(last_step_ns_, std::span<hal::CanFrame>(pending_.data(), pending_count_)));
  pending_count_ = 0;

  hil::HIL_TickAck::Physical<double> ack{};
  ack.HilStepCounterEcho = tick.HilStepCounter;
  hal::CanFrame out{};
  out.id = hil::HIL_TickAck::kFrameId;
  out.length = static_cast<std::uint8_t>(hil::HIL_TickAck::kLengthBytes);
  out.timestamp_ns = last_step_ns_;
  static_cast<void>(hil::HIL_TickAck::pack(ack, out.payload()));
  port_.send(out);
  return true;
}

}  // namespace flyshift::tcu_linux
