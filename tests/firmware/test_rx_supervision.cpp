// Receive supervision (E2E profile-1 style), as properties over every protected message:
// every single-bit error and every burst of up to 8 bits is caught by the CRC; repeated,
// skipped and re-synchronised alive counters from every value; frames from the future and
// replayed old frames ignored; timeouts after three cycles. And the safety monitor's
// reaction table.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/firmware/rx_supervision.hpp"
#include "flyshift/firmware/safety_monitor.hpp"

namespace flyshift::firmware {
namespace {

using Message = can::ECU_EngineData;
constexpr std::int64_t kMs = 1'000'000;

hal::CanFrame frame_with_counter(std::uint8_t counter, double rpm = 2000.0) {
  hal::CanFrame frame{};
  frame.id = Message::kFrameId;
  frame.length = static_cast<std::uint8_t>(Message::kLengthBytes);
  Message::Physical<double> m{};
  m.EngineRunning = true;
  m.EngineSpeedValid = true;
  m.EngineSpeed_rpm = rpm;
  EXPECT_TRUE(Message::pack(m, frame.payload()).ok());
  EXPECT_TRUE(Message::e2e_protect(frame.payload(), counter).ok());
  return frame;
}

RxSupervisor supervisor() {
  RxSupervisor s;
  s.configure(Message::kCycleTime_ms, true);
  return s;
}

// ---- Recent E2E errors and a reconfiguration ---------------------------------------------

// A bad CRC or a wrong sequence is "recent" for one timeout (three cycles) after it was seen,
// whatever the lifetime counters say.
TEST(RxSupervisionRecent, AnE2eErrorIsRecentForOneTimeout) {
  RxSupervisor s = supervisor();
  const std::int64_t t0 = 1'000 * kMs;
  EXPECT_FALSE(s.recent_e2e_error(t0));
  hal::CanFrame bad = frame_with_counter(1);
  bad.data[0] ^= 0xFFU;  // the CRC
  EXPECT_EQ(s.check<Message>(bad, t0), RxVerdict::bad_crc);
  EXPECT_TRUE(s.recent_e2e_error(t0));
  EXPECT_TRUE(s.recent_e2e_error(t0 + 3 * Message::kCycleTime_ms * kMs));
  EXPECT_FALSE(s.recent_e2e_error(t0 + 3 * Message::kCycleTime_ms * kMs + 1));
  // A wrong sequence counts too.
  EXPECT_EQ(s.check<Message>(frame_with_counter(2), t0 + 100 * kMs), RxVerdict::accepted);
  EXPECT_EQ(s.check<Message>(frame_with_counter(9), t0 + 105 * kMs), RxVerdict::wrong_sequence);
  EXPECT_TRUE(s.recent_e2e_error(t0 + 110 * kMs));
}

// configure() makes a fresh supervisor: counters, the alive-counter reference and the E2E
// history go (a restarted sender's first frame is judged as a new one would judge it).
TEST(RxSupervisionRecent, ConfigureForgetsEverything) {
  RxSupervisor s = supervisor();
  EXPECT_EQ(s.check<Message>(frame_with_counter(5), 10 * kMs), RxVerdict::accepted);
  hal::CanFrame bad = frame_with_counter(6);
  bad.data[0] ^= 0xFFU;
  EXPECT_EQ(s.check<Message>(bad, 15 * kMs), RxVerdict::bad_crc);
  s.configure(Message::kCycleTime_ms, true);
  EXPECT_EQ(s.counters().accepted, 0U);
  EXPECT_EQ(s.counters().bad_crc, 0U);
  EXPECT_FALSE(s.recent_e2e_error(15 * kMs));
  EXPECT_FALSE(s.received_once());
  // Counter 5 again: repeated for the old reference, accepted by a fresh one.
  EXPECT_EQ(s.check<Message>(frame_with_counter(5), 20 * kMs), RxVerdict::accepted);
}

// ---- E2E properties, for every protected message of both contracts ----------------------

// A valid frame of `M` (start values packed) with the alive counter `counter`.
template <typename M>
hal::CanFrame protected_frame(std::uint8_t counter, std::int64_t timestamp_ns = 0) {
  hal::CanFrame frame{};
  frame.id = M::kFrameId;
  frame.length = static_cast<std::uint8_t>(M::kLengthBytes);
  frame.timestamp_ns = timestamp_ns;
  EXPECT_TRUE(M::pack(typename M::template Physical<double>{}, frame.payload()).frame_done());
  EXPECT_TRUE(M::e2e_protect(frame.payload(), counter).ok());
  return frame;
}

template <typename M>
RxSupervisor supervisor_for() {
  RxSupervisor s;
  s.configure(M::kCycleTime_ms, true);
  return s;
}

// Calls `test.template operator()<M>()` for every E2E-protected message of `List`.
template <typename Test, typename... M>
int for_each_protected(can::MessageList<M...> /*list*/, const Test& test) {
  int visited = 0;
  const auto visit = [&]<typename One>() {
    if constexpr (requires { One::kE2eDataId; }) {
      test.template operator()<One>();
      ++visited;
    }
  };
  (visit.template operator()<M>(), ...);
  return visited;
}

template <typename Test>
int for_each_protected_message(const Test& test) {
  return for_each_protected(can::MessageTypes{}, test) +
         for_each_protected(can::hil::MessageTypes{}, test);
}

// Flips the bits `first`..`first + length - 1` selected by `pattern` (bit k: the burst's bit
// k; the first and the last are always set, so the burst has exactly this length) of a bit
// sequence whose bit b lies in byte order[b / 8], most significant bit first.
template <std::size_t N>
void flip_burst(hal::CanFrame& frame, const std::array<std::size_t, N>& order, std::size_t first,
                std::size_t length, unsigned pattern) {
  for (std::size_t k = 0; k < length; ++k) {
    const bool flip = k == 0 || k + 1 == length || ((pattern >> (k - 1)) & 1U) != 0;
    if (!flip) continue;
    const std::size_t b = first + k;
    // Callers keep first + length <= 8 N; said again for GCC 12's -O3 -Warray-bounds.
    if (b / 8 >= N) return;
    frame.data[order[b / 8]] =
        static_cast<std::uint8_t>(frame.data[order[b / 8]] ^ (0x80U >> (b % 8)));
  }
}

// Every burst error of 1 to `max_length` bits (every pattern inside it) over the bit
// sequence `order`; returns the bursts the supervision did not reject as bad CRC, and checks
// each against `may_escape`.
template <typename M, std::size_t N, typename MayEscape>
int undetected_bursts(const std::array<std::size_t, N>& order, std::size_t max_length,
                      const MayEscape& may_escape) {
  const hal::CanFrame good = protected_frame<M>(3);
  int undetected = 0;
  for (std::size_t length = 1; length <= max_length; ++length) {
    const unsigned patterns = length <= 2 ? 1U : 1U << (length - 2);
    for (std::size_t first = 0; first + length <= 8 * N; ++first) {
      for (unsigned pattern = 0; pattern < patterns; ++pattern) {
        hal::CanFrame bad = good;
        flip_burst(bad, order, first, length, pattern);
        RxSupervisor s = supervisor_for<M>();
        if (s.check<M>(bad, 10 * kMs) != RxVerdict::bad_crc) {
          ++undetected;
          EXPECT_TRUE(may_escape(first, length))
              << M::kName << ": burst of " << length << " bits from bit " << first << " pattern "
              << pattern << " accepted";
        }
      }
    }
  }
  return undetected;
}

// In the order the CRC reads the message (payload bytes 1..n-1, then the CRC in byte 0) the
// protected bits form one CRC-8 codeword: every burst of up to 8 bits (the CRC's degree) is
// detected, so every single-bit error too.
TEST(RxSupervisionE2e, EveryBurstUpToEightBitsInCrcOrderIsRejected) {
  const int messages = for_each_protected_message([]<typename M>() {
    std::array<std::size_t, M::kLengthBytes> order{};
    for (std::size_t k = 0; k + 1 < order.size(); ++k)
      order[k] = k + 1;
    order.back() = M::kE2eCrcByte;
    EXPECT_EQ(undetected_bursts<M>(order, 8, [](std::size_t, std::size_t) { return false; }), 0);
  });
  EXPECT_EQ(messages, 13);  // flyshift.dbc's protected messages (the HIL file has none)
}

// In wire order (byte 0 first, each byte MSB first) every burst of up to 8 bits is detected
// unless it straddles the CRC byte and byte 1: for the CRC those are two pieces at the two
// ends of the codeword, and a few 7- and 8-bit patterns there escape (at most 5 a message;
// the CAN frame's own CRC-15 covers them on the wire). No other burst may escape.
TEST(RxSupervisionE2e, EveryWireOrderBurstIsRejectedButAFewAcrossTheCrcByte) {
  for_each_protected_message([]<typename M>() {
    static_assert(M::kE2eCrcByte == 0U);
    std::array<std::size_t, M::kLengthBytes> order{};
    for (std::size_t k = 0; k < order.size(); ++k)
      order[k] = k;
    const auto across_crc_byte = [](std::size_t first, std::size_t length) {
      return length >= 7 && first < 8 && first + length > 8;
    };
    EXPECT_LE(undetected_bursts<M>(order, 8, across_crc_byte), 5) << M::kName;
  });
}

// The alive counter's documented tolerance, from every counter value: a repeat is rejected,
// a step of 1..kMaxCounterDelta accepted, a larger one rejected and taken as the reference.
TEST(RxSupervisionE2e, RepeatedAndSkippedCountersFromEveryValue) {
  for_each_protected_message([]<typename M>() {
    for (unsigned first = 0; first < 16; ++first) {
      for (unsigned delta = 0; delta < 16; ++delta) {
        RxSupervisor s = supervisor_for<M>();
        const auto next = static_cast<std::uint8_t>((first + delta) & 0x0FU);
        ASSERT_EQ(s.check<M>(protected_frame<M>(static_cast<std::uint8_t>(first)), kMs),
                  RxVerdict::accepted);
        const RxVerdict verdict = s.check<M>(protected_frame<M>(next), 2 * kMs);
        const RxVerdict expected = delta == 0                  ? RxVerdict::repeated_counter
                                   : delta <= kMaxCounterDelta ? RxVerdict::accepted
                                                               : RxVerdict::wrong_sequence;
        EXPECT_EQ(verdict, expected) << M::kName << " " << first << " -> " << unsigned{next};
        // After a wrong sequence the next frame in sequence is accepted again.
        if (expected == RxVerdict::wrong_sequence) {
          EXPECT_EQ(s.check<M>(protected_frame<M>(can::next_alive_counter(next)), 3 * kMs),
                    RxVerdict::accepted);
        }
      }
    }
  });
}

// Timestamps: a frame stamped after the step is not believed; a copy of an older frame
// (stamped before the last accepted one, or older than the timeout) is ignored even when its
// counter would be in sequence, and does not refresh the timeout; the last frame sent again
// with a fresh stamp is a repeated counter.
TEST(RxSupervisionE2e, FutureAndReplayedFramesAreIgnored) {
  for_each_protected_message([]<typename M>() {
    const std::int64_t cycle = static_cast<std::int64_t>(M::kCycleTime_ms) * kMs;
    RxSupervisor s = supervisor_for<M>();
    s.reset(0);
    EXPECT_EQ(s.check<M>(protected_frame<M>(1, 11 * kMs), 10 * kMs), RxVerdict::from_the_future);
    const hal::CanFrame old = protected_frame<M>(2, 10 * kMs);
    ASSERT_EQ(s.check<M>(protected_frame<M>(1, 9 * kMs), 10 * kMs), RxVerdict::accepted);
    ASSERT_EQ(s.check<M>(protected_frame<M>(2, 10 * kMs), 10 * kMs), RxVerdict::accepted);
    ASSERT_EQ(s.check<M>(protected_frame<M>(3, 10 * kMs + cycle), 10 * kMs + cycle),
              RxVerdict::accepted);
    // The frame with counter 2 recorded and played back later, and an old frame whose
    // counter happens to be the next one.
    EXPECT_EQ(s.check<M>(old, 11 * kMs + cycle), RxVerdict::replayed) << M::kName;
    EXPECT_EQ(s.check<M>(protected_frame<M>(4, 9 * kMs), 11 * kMs + cycle), RxVerdict::replayed);
    hal::CanFrame again = protected_frame<M>(3, 12 * kMs + cycle);
    EXPECT_EQ(s.check<M>(again, 12 * kMs + cycle), RxVerdict::repeated_counter);
    // Delayed beyond the timeout: stale on arrival, even in sequence.
    const std::int64_t late_now = 10 * kMs + cycle + kTimeoutCycles * cycle + kMs;
    EXPECT_EQ(s.check<M>(protected_frame<M>(4, 10 * kMs + cycle + 1), late_now),
              RxVerdict::replayed);
    s.end_step(late_now);
    EXPECT_TRUE(s.timed_out()) << M::kName;
    EXPECT_EQ(s.counters().replayed, 3U);
    EXPECT_EQ(s.counters().accepted, 3U);
    // A frame in sequence and in time is taken again.
    EXPECT_EQ(s.check<M>(protected_frame<M>(4, late_now), late_now), RxVerdict::accepted);
  });
}

TEST(RxSupervision, LengthKindAndFutureAreRejected) {
  RxSupervisor s = supervisor();
  hal::CanFrame short_frame = frame_with_counter(1);
  short_frame.length = 6;
  EXPECT_EQ(s.check<Message>(short_frame, 0), RxVerdict::wrong_length);
  hal::CanFrame remote = frame_with_counter(1);
  remote.set(hal::CanFlag::kRtr);
  EXPECT_EQ(s.check<Message>(remote, 0), RxVerdict::malformed);
  hal::CanFrame future = frame_with_counter(1);
  future.timestamp_ns = 20 * kMs;
  EXPECT_EQ(s.check<Message>(future, 10 * kMs), RxVerdict::from_the_future);
  EXPECT_FALSE(s.received_once());
}

TEST(RxSupervision, TimesOutAfterThreeCyclesAndRecovers) {
  RxSupervisor s = supervisor();
  s.reset(0);
  ASSERT_EQ(s.check<Message>(frame_with_counter(1), 0), RxVerdict::accepted);
  const std::int64_t cycle = static_cast<std::int64_t>(Message::kCycleTime_ms) * kMs;
  s.end_step(3 * cycle);
  EXPECT_TRUE(s.ok());  // exactly three cycles: still in time
  s.end_step(3 * cycle + kMs);
  EXPECT_TRUE(s.timed_out());
  EXPECT_EQ(s.counters().timeouts, 1U);
  s.begin_step();
  ASSERT_EQ(s.check<Message>(frame_with_counter(2), 4 * cycle), RxVerdict::accepted);
  s.end_step(4 * cycle);
  EXPECT_TRUE(s.ok());
  EXPECT_TRUE(s.fresh());
}

MonitorInputs all_good() {
  MonitorInputs in{};
  in.all_received_once = true;
  in.engine_data_ok = in.engine_status_ok = in.clutch_status_ok = in.gear_status_ok = true;
  in.output_speed_ok = in.primary_speed_ok = in.flywheel_speed_ok = in.driver_controls_ok = true;
  return in;
}

TEST(SafetyMonitor, ReactionTable) {
  EXPECT_EQ(evaluate_safety(all_good()).mode, OperatingMode::normal);
  struct Row {
    bool MonitorInputs::*signal;
    bool value;
    OperatingMode mode;
  };
  const Row rows[] = {
      {&MonitorInputs::calibration_valid, false, OperatingMode::safe_state},
      {&MonitorInputs::sequencer_safe_state, true, OperatingMode::safe_state},
      {&MonitorInputs::all_received_once, false, OperatingMode::init},
      {&MonitorInputs::engine_data_ok, false, OperatingMode::limp_home},
      {&MonitorInputs::clutch_status_ok, false, OperatingMode::limp_home},
      {&MonitorInputs::gear_status_ok, false, OperatingMode::limp_home},
      {&MonitorInputs::output_speed_ok, false, OperatingMode::limp_home},
      {&MonitorInputs::clutch_fault, true, OperatingMode::limp_home},
      {&MonitorInputs::gear_fault, true, OperatingMode::limp_home},
      {&MonitorInputs::engine_status_ok, false, OperatingMode::degraded},
      {&MonitorInputs::engine_degraded, true, OperatingMode::degraded},
      {&MonitorInputs::driver_controls_ok, false, OperatingMode::degraded},
      {&MonitorInputs::primary_speed_ok, false, OperatingMode::degraded},
      {&MonitorInputs::flywheel_speed_ok, false, OperatingMode::degraded},
      {&MonitorInputs::speeds_plausible, false, OperatingMode::degraded},
  };
  for (const Row& row : rows) {
    MonitorInputs in = all_good();
    in.*row.signal = row.value;
    const MonitorOutputs out = evaluate_safety(in);
    EXPECT_EQ(out.mode, row.mode) << operating_mode_name(row.mode);
    // Every own finding is reported; an ECU that reports its own degradation is not ours.
    if (row.mode != OperatingMode::init && row.signal != &MonitorInputs::engine_degraded) {
      EXPECT_GE(out.faults.count, 1U) << operating_mode_name(row.mode);
      EXPECT_NE(out.faults.active_code, 0U);
    }
  }
  // The most severe cause wins.
  MonitorInputs both = all_good();
  both.engine_status_ok = false;
  both.clutch_status_ok = false;
  EXPECT_EQ(evaluate_safety(both).mode, OperatingMode::limp_home);
  EXPECT_EQ(evaluate_safety(both).faults.active_code, 513U);  // ClutchMessageLost before ECU status
}

}  // namespace
}  // namespace flyshift::firmware
