// Receive supervision (E2E profile-1 style): every single-bit error of a protected frame
// is caught by the CRC; repeated, skipped and re-synchronised alive counters; frames from
// the future; timeouts after three cycles. And the safety monitor's reaction table.
#include <gtest/gtest.h>

#include <cstdint>

#include "flyshift/can/flyshift.hpp"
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

TEST(RxSupervision, EverySingleBitErrorIsRejected) {
  const hal::CanFrame good = frame_with_counter(3);
  for (std::size_t bit = 0; bit < 8U * Message::kLengthBytes; ++bit) {
    RxSupervisor s = supervisor();
    hal::CanFrame bad = good;
    bad.data[bit / 8] = static_cast<std::uint8_t>(bad.data[bit / 8] ^ (1U << (bit % 8)));
    EXPECT_EQ(s.check<Message>(bad, 10 * kMs), RxVerdict::bad_crc) << "bit " << bit;
  }
}

TEST(RxSupervision, AliveCounterRules) {
  RxSupervisor s = supervisor();
  EXPECT_EQ(s.check<Message>(frame_with_counter(14), 0), RxVerdict::accepted);
  EXPECT_EQ(s.check<Message>(frame_with_counter(14), kMs), RxVerdict::repeated_counter);
  EXPECT_EQ(s.check<Message>(frame_with_counter(15), 2 * kMs), RxVerdict::accepted);
  EXPECT_EQ(s.check<Message>(frame_with_counter(1), 3 * kMs),
            RxVerdict::accepted);  // wraps, one lost
  EXPECT_EQ(s.check<Message>(frame_with_counter(5), 4 * kMs), RxVerdict::wrong_sequence);
  EXPECT_EQ(s.check<Message>(frame_with_counter(6), 5 * kMs),
            RxVerdict::accepted);  // re-synchronised
  EXPECT_EQ(s.counters().accepted, 4U);
  EXPECT_EQ(s.counters().repeated_counter, 1U);
  EXPECT_EQ(s.counters().wrong_sequence, 1U);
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
