// Receive-side supervision of one message of the contract (AUTOSAR E2E profile 1 style, as
// can_dbc/flyshift.dbc names it): length, CRC-8 over data ID and payload, the 4-bit alive
// counter, the timestamp, and the timeout after three cycles (DESIGN.md §3).
//
// Alive counter: a counter equal to the last accepted one is a repeated frame (rejected); a
// step of 1 to kMaxCounterDelta is accepted (up to kMaxCounterDelta - 1 frames lost in
// between); a larger step is a wrong sequence: rejected, and the counter taken as the new
// reference, so the next frame in sequence is accepted again
// (re-synchronisation).
//
// Timestamps (CanFrame::timestamp_ns, 0 when unknown): a frame stamped after the step's time
// is not believed (from the future); a frame stamped before the last accepted one, or more
// than the timeout (three cycles) before the step, is a replayed or delayed copy and is
// ignored (replayed) before its counter is looked at, so it cannot re-synchronise it.
#pragma once

#include <cstdint>
#include <limits>
#include <span>

#include "flyshift/can/codec_support.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::firmware {

inline constexpr unsigned kMaxCounterDelta = 2;  // one lost frame tolerated
inline constexpr std::int64_t kTimeoutCycles = 3;

enum class RxVerdict : std::uint8_t {
  accepted,
  wrong_length,
  bad_crc,
  repeated_counter,
  wrong_sequence,
  from_the_future,  // timestamp ahead of the step's time: not believed
  replayed,         // timestamp before the last accepted frame's, or older than the timeout
  malformed,        // RTR, error, FD or extended frame with a contract id
  out_of_range,     // intact (E2E good) but a signal outside its DBC range: content refused
};

struct RxCounters {
  std::uint32_t accepted = 0;
  std::uint32_t wrong_length = 0;
  std::uint32_t bad_crc = 0;
  std::uint32_t repeated_counter = 0;
  std::uint32_t wrong_sequence = 0;
  std::uint32_t from_the_future = 0;
  std::uint32_t replayed = 0;
  std::uint32_t malformed = 0;
  std::uint32_t out_of_range = 0;
  std::uint32_t timeouts = 0;  // transitions into timed-out
};

class RxSupervisor {
 public:
  // A fresh supervisor: counters, alive-counter reference and timestamps too (a supervisor
  // reconfigured after a restart must judge the first frame as a new one would).
  constexpr void configure(std::uint32_t cycle_time_ms, bool e2e_protected) {
    *this = RxSupervisor{};
    timeout_ns_ = kTimeoutCycles * static_cast<std::int64_t>(cycle_time_ms) * 1'000'000;
    protected_ = e2e_protected;
    reset(0);
  }
  constexpr void reset(std::int64_t now_ns) {
    received_once_ = false;
    timed_out_ = false;
    fresh_ = false;
    last_ns_ = now_ns;
    last_frame_ns_ = 0;
    deadline_ns_ = deadline_after(now_ns);
  }

  // Checks one frame of Message: length, CRC, alive counter, timestamp. `in_range`: every
  // signal decoded within its DBC range; an intact frame that is not is refused as
  // out_of_range (its alive counter still counts: the sender is alive, its data is not
  // usable). Returns the verdict and counts it.
  template <typename Message>
  [[nodiscard]] RxVerdict check(const hal::CanFrame& frame, std::int64_t now_ns,
                                bool in_range = true) {
    RxVerdict verdict = judge<Message>(frame, now_ns);
    if (verdict == RxVerdict::accepted && !in_range) verdict = RxVerdict::out_of_range;
    count(verdict);
    if (verdict == RxVerdict::bad_crc || verdict == RxVerdict::wrong_sequence) {
      e2e_error_seen_ = true;
      last_e2e_error_ns_ = now_ns;
    }
    if (verdict == RxVerdict::accepted) {
      received_once_ = true;
      fresh_ = true;
      last_ns_ = now_ns;
      deadline_ns_ = deadline_after(now_ns);
      if (frame.timestamp_ns != 0) last_frame_ns_ = frame.timestamp_ns;
      if (timed_out_) timed_out_ = false;
    }
    return verdict;
  }

  // Called once a step after the frames: updates the timeout; clears `fresh` first.
  constexpr void begin_step() { fresh_ = false; }
  constexpr void end_step(std::int64_t now_ns) {
    // Timed out: more than the timeout since the last accepted frame (since the start
    // before the first), i.e. past the deadline set then; one comparison a step.
    const bool timed_out = now_ns > deadline_ns_;
    if (timed_out && !timed_out_) ++counters_.timeouts;
    timed_out_ = timed_out;
  }

  [[nodiscard]] constexpr bool received_once() const { return received_once_; }
  [[nodiscard]] constexpr bool timed_out() const { return timed_out_; }
  // Usable: received and not timed out.
  [[nodiscard]] constexpr bool ok() const { return received_once_ && !timed_out_; }
  // A new frame was accepted this step.
  [[nodiscard]] constexpr bool fresh() const { return fresh_; }
  [[nodiscard]] constexpr std::int64_t last_accepted_ns() const { return last_ns_; }
  [[nodiscard]] constexpr const RxCounters& counters() const { return counters_; }
  // An E2E rejection (bad CRC, wrong sequence) within the last timeout (three cycles): recent
  // enough to be the reason the message is missing. The lifetime counters are not: one bad
  // frame after start-up said so for ever.
  [[nodiscard]] constexpr bool recent_e2e_error(std::int64_t now_ns) const {
    return e2e_error_seen_ && now_ns - last_e2e_error_ns_ <= timeout_ns_;
  }

 private:
  template <typename Message>
  [[nodiscard]] RxVerdict judge(const hal::CanFrame& frame, std::int64_t now_ns) {
    if (frame.is_rtr() || frame.is_error() || frame.is_fd() || frame.is_extended()) {
      return RxVerdict::malformed;
    }
    if (frame.length != Message::kLengthBytes) return RxVerdict::wrong_length;
    if (frame.timestamp_ns > now_ns) return RxVerdict::from_the_future;
    if (frame.timestamp_ns != 0 &&
        (frame.timestamp_ns < last_frame_ns_ || now_ns - frame.timestamp_ns > timeout_ns_)) {
      return RxVerdict::replayed;
    }
    if (!protected_) return RxVerdict::accepted;
    const std::span<const std::uint8_t> payload = frame.payload();
    if (!Message::e2e_crc_ok(payload)) return RxVerdict::bad_crc;
    // Every protected message of the contract has its counter in the low nibble of byte 1.
    const auto counter = static_cast<std::uint8_t>(payload[1] & 0x0FU);
    if (has_counter_) {
      const unsigned delta = can::alive_counter_delta(last_counter_, counter);
      if (delta == 0U) return RxVerdict::repeated_counter;
      if (delta > kMaxCounterDelta) {
        last_counter_ = counter;
        return RxVerdict::wrong_sequence;
      }
    }
    has_counter_ = true;
    last_counter_ = counter;
    return RxVerdict::accepted;
  }

  // The time beyond which a message last seen at `since_ns` has timed out; saturated, so
  // that a time near the end of the clock never times out, as `now - since > timeout` gives.
  [[nodiscard]] constexpr std::int64_t deadline_after(std::int64_t since_ns) const {
    return since_ns > std::numeric_limits<std::int64_t>::max() - timeout_ns_
               ? std::numeric_limits<std::int64_t>::max()
               : since_ns + timeout_ns_;
  }

  constexpr void count(RxVerdict verdict) {
    switch (verdict) {
      case RxVerdict::accepted:
        ++counters_.accepted;
        break;
      case RxVerdict::wrong_length:
        ++counters_.wrong_length;
        break;
      case RxVerdict::bad_crc:
        ++counters_.bad_crc;
        break;
      case RxVerdict::repeated_counter:
        ++counters_.repeated_counter;
        break;
      case RxVerdict::wrong_sequence:
        ++counters_.wrong_sequence;
        break;
      case RxVerdict::from_the_future:
        ++counters_.from_the_future;
        break;
      case RxVerdict::replayed:
        ++counters_.replayed;
        break;
      case RxVerdict::malformed:
        ++counters_.malformed;
        break;
      case RxVerdict::out_of_range:
        ++counters_.out_of_range;
        break;
    }
  }

  std::int64_t timeout_ns_ = 0;
  std::int64_t last_ns_ = 0;
  std::int64_t last_frame_ns_ = 0;  // timestamp of the last accepted frame (0: none known)
  std::int64_t deadline_ns_ = 0;    // timed out after this (reset and each accepted frame)
  std::int64_t last_e2e_error_ns_ = 0;
  bool e2e_error_seen_ = false;
  bool protected_ = true;
  bool received_once_ = false;
  bool timed_out_ = false;
  bool fresh_ = false;
  bool has_counter_ = false;
  std::uint8_t last_counter_ = 0;
  RxCounters counters_{};
};

}  // namespace flyshift::firmware
