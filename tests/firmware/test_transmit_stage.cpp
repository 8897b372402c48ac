// TransmitStage (tcu/transmit_stage.hpp) as a unit: which TX messages leave in a step (each on
// its DBC cycle from its phase offset, never in a burst), and what they carry, decoded as a
// receiver on the bus decodes them (the generated codecs' unpack and E2E check): the output
// guard's commands, the TCU's status, the observer's estimates and the fault report, for each
// scalar the firmware is built with (double, float, Q40_24). And the clutch command it
// remembers as sent (the signal conditioning's actuator model follows it).
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "flyshift/can/codec_support.hpp"
#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/engine_handshake.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/observer.hpp"
#include "flyshift/firmware/rx_supervision.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/tcu/output_guard.hpp"
#include "flyshift/firmware/tcu/shift_machine_stage.hpp"
#include "flyshift/firmware/tcu/transmit_stage.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::ScalarName;

constexpr std::int64_t kMs = 1'000'000;
// Some instant, not on a millisecond, for the stage's start.
constexpr std::int64_t kT0Ns = 2'000 * kMs + 654'321;
// After start(kT0Ns) every message is due by this step (the largest offset is 8 ms).
constexpr std::int64_t kAllDueNs = kT0Ns + 10 * kMs;
// A scalar's rounding of a value and of the DBC factor, far below any raw step.
constexpr double kTolerance = 1e-3;
// A decoded value is the sent one to half the signal's raw step (the codec rounds to nearest).
constexpr double within(double raw_step) {
  return raw_step / 2.0 + kTolerance;
}

// The contract's TX messages in TxMessage order: identifier, length, cycle time.
struct TxContract {
  std::uint32_t id;
  std::size_t length_bytes;
  std::int64_t cycle_ms;
};
template <typename Message>
constexpr TxContract contract_of() {
  return {Message::kFrameId, Message::kLengthBytes,
          static_cast<std::int64_t>(Message::kCycleTime_ms)};
}
constexpr std::array<TxContract, kTxMessageCount> kContract = {
    contract_of<can::TCU_ClutchCommand>(), contract_of<can::TCU_GearCommand>(),
    contract_of<can::TCU_EngineRequest>(), contract_of<can::TCU_Status>(),
    contract_of<can::TCU_Estimates1>(),    contract_of<can::TCU_Estimates2>(),
    contract_of<can::TCU_Faults>(),
};

// The frames of `id` among `frames`.
std::size_t count_of(std::span<const hal::CanFrame> frames, std::uint32_t id) {
  std::size_t n = 0;
  for (const hal::CanFrame& f : frames)
    n += f.id == id ? 1U : 0U;
  return n;
}

// A frame the stage must overwrite in every member but the bytes beyond the payload.
hal::CanFrame garbage_frame() {
  hal::CanFrame f{};
  f.timestamp_ns = -1;
  f.id = 0x1ABCDEFU;
  f.flags = 0xFFU;
  f.length = 64;
  f.data.fill(0xEEU);
  return f;
}

template <typename Scalar>
class TransmitStageTest : public ::testing::Test {
 protected:
  void SetUp() override { stage_.start(kT0Ns); }

  // The output guard in `mode` after a sequencer step asking for `clutch_capacity_nm`.
  void guard(OperatingMode mode, double clutch_capacity_nm) {
    sequencer_.clutch_capacity_nm = from_double<Scalar>(clutch_capacity_nm);
    ShiftStep<Scalar> shift{};
    shift.sequencer_ran = true;
    guard_.run(mode, shift, sequencer_);
  }

  // One step at `now_ns` into `to_send`; returns the frames written.
  std::span<const hal::CanFrame> step_into(std::int64_t now_ns, std::span<hal::CanFrame> to_send) {
    const TransmitReport<Scalar> report{signals_, sequencer_, estimates_, verdict_};
    const std::size_t written = stage_.run(now_ns, guard_, report, calibration_, to_send);
    EXPECT_LE(written, to_send.size());
    return std::span<const hal::CanFrame>(to_send.data(), written);
  }
  std::span<const hal::CanFrame> step(std::int64_t now_ns) { return step_into(now_ns, buffer_); }

  // Message as a receiver decodes it from a step in which every message is due (the stage
  // started afresh): present once, and decoded without any value out of its range.
  template <typename Message>
  typename Message::template Physical<double> sent() {
    stage_.start(kT0Ns);
    const std::span<const hal::CanFrame> frames = step(kAllDueNs);
    typename Message::template Physical<double> m{};
    EXPECT_EQ(count_of(frames, Message::kFrameId), 1U) << Message::kName;
    for (const hal::CanFrame& f : frames) {
      if (f.id == Message::kFrameId) {
        EXPECT_TRUE(Message::unpack(f.payload(), m).ok()) << Message::kName;
      }
    }
    return m;
  }

  Calibration<Scalar> calibration_{};
  OutputGuard<Scalar> guard_{};
  VehicleSignals<Scalar> signals_{};
  SequencerOutputs<Scalar> sequencer_{};
  ObserverEstimates<Scalar> estimates_{};
  MonitorOutputs verdict_{};
  TransmitStage<Scalar> stage_{};
  std::array<hal::CanFrame, kMaxTxFramesPerStep> buffer_{};
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(TransmitStageTest, Scalars, ScalarName);

// The schedule and the frames' framing do not depend on the scalar: asked of the double stage.
class TransmitStageScheduleTest : public TransmitStageTest<double> {};

// ---- The schedule --------------------------------------------------------------------------

// Stepped every millisecond: message k first at kTxOffsetMs[k] after the start, then every one of
// its DBC cycles, at most one frame of it a step.
TEST_F(TransmitStageScheduleTest, EachMessageIsFirstDueAtItsOffsetThenEveryCycle) {
  constexpr std::int64_t kStepsMs = 400;
  std::array<std::vector<std::int64_t>, kTxMessageCount> sent_ms{};
  for (std::int64_t ms = 0; ms <= kStepsMs; ++ms) {
    const std::span<const hal::CanFrame> frames = step(kT0Ns + ms * kMs);
    for (std::size_t k = 0; k < kTxMessageCount; ++k) {
      const std::size_t n = count_of(frames, kContract[k].id);
      EXPECT_LE(n, 1U);
      if (n != 0) sent_ms[k].push_back(ms);
    }
  }
  for (std::size_t k = 0; k < kTxMessageCount; ++k) {
    const std::int64_t offset_ms = kTxOffsetMs[k];
    // The offsets spread the messages within their first cycle.
    EXPECT_LT(offset_ms, kContract[k].cycle_ms);
    std::vector<std::int64_t> expected;
    for (std::int64_t ms = offset_ms; ms <= kStepsMs; ms += kContract[k].cycle_ms)
      expected.push_back(ms);
    EXPECT_EQ(sent_ms[k], expected)
        << "message " << k << " (id 0x" << std::hex << kContract[k].id << ")";
  }
}

// A step late by a cycle or more sends each message once and its cycle restarts from that
// step (no burst to catch up); a step late by less keeps the phase.
TEST_F(TransmitStageScheduleTest, AStepLateByACycleSendsOnceAndRestartsTheCycle) {
  const std::uint32_t clutch = can::TCU_ClutchCommand::kFrameId;  // every 2 ms, offset 0
  EXPECT_EQ(count_of(step(kT0Ns), clutch), 1U);
  // Due at 2 ms; 7 ms is late by more than two cycles: once, and next at 9 ms.
  EXPECT_EQ(count_of(step(kT0Ns + 7 * kMs), clutch), 1U);
  EXPECT_EQ(count_of(step(kT0Ns + 8 * kMs), clutch), 0U);
  EXPECT_EQ(count_of(step(kT0Ns + 9 * kMs), clutch), 1U);
  // Due at 11 ms, sent at 12 (late by less than its cycle): the next stays at 13.
  EXPECT_EQ(count_of(step(kT0Ns + 12 * kMs), clutch), 1U);
  EXPECT_EQ(count_of(step(kT0Ns + 13 * kMs), clutch), 1U);
  EXPECT_EQ(count_of(step(kT0Ns + 14 * kMs), clutch), 0U);
  EXPECT_EQ(count_of(step(kT0Ns + 15 * kMs), clutch), 1U);

  // A second's gap: every message once, then each first again one cycle later.
  const std::int64_t late = kT0Ns + 1'000 * kMs + kMs / 2;
  const std::span<const hal::CanFrame> frames = step(late);
  ASSERT_EQ(frames.size(), kTxMessageCount);
  std::array<std::int64_t, kTxMessageCount> next_ms{};
  next_ms.fill(-1);
  for (std::int64_t ms = 1; ms <= 100; ++ms) {
    const std::span<const hal::CanFrame> later = step(late + ms * kMs);
    for (std::size_t k = 0; k < kTxMessageCount; ++k) {
      if (next_ms[k] < 0 && count_of(later, kContract[k].id) != 0) next_ms[k] = ms;
    }
  }
  for (std::size_t k = 0; k < kTxMessageCount; ++k) {
    EXPECT_EQ(count_of(frames, kContract[k].id), 1U) << "message " << k;
    EXPECT_EQ(next_ms[k], kContract[k].cycle_ms) << "message " << k;
  }
}

// ---- The frames ----------------------------------------------------------------------------

// Identifier, length and the step's time; no flag (classic, standard, data): every member of
// the caller's frame is written, whatever it held.
TEST_F(TransmitStageScheduleTest, FramesCarryTheirIdLengthAndTheStepsTime) {
  buffer_.fill(garbage_frame());
  const std::span<const hal::CanFrame> frames = step(kAllDueNs);
  ASSERT_EQ(frames.size(), kTxMessageCount);
  for (std::size_t k = 0; k < kTxMessageCount; ++k) {
    const hal::CanFrame& f = frames[k];  // in TxMessage order
    EXPECT_EQ(f.id, kContract[k].id) << "message " << k;
    EXPECT_EQ(f.length, kContract[k].length_bytes) << "message " << k;
    EXPECT_EQ(f.timestamp_ns, kAllDueNs);
    EXPECT_EQ(f.flags, 0U);
    EXPECT_EQ(f.check(), hal::CanFrameError::kOk);
  }
  EXPECT_EQ(stage_.overflows(), 0U);
  EXPECT_EQ(stage_.refused(), 0U);
}

// Every frame of a protected message passes the codec's E2E check, as a receiver's supervision
// takes it; its alive counter starts at 0 and advances by one a frame of that message (the
// clutch command wraps 0..15 a dozen times).
template <typename Message>
void expect_protected_sequence(const std::vector<hal::CanFrame>& sent, std::size_t at_least) {
  RxSupervisor receiver;
  receiver.configure(Message::kCycleTime_ms, true);
  std::uint8_t counter = 0;
  std::size_t frames = 0;
  for (const hal::CanFrame& f : sent) {
    if (f.id != Message::kFrameId) continue;
    EXPECT_TRUE(Message::e2e_crc_ok(f.payload())) << Message::kName << " frame " << frames;
    typename Message::template Physical<double> m{};
    EXPECT_TRUE(Message::unpack(f.payload(), m).ok());
    EXPECT_EQ(m.AliveCounter, counter) << Message::kName << " frame " << frames;
    EXPECT_EQ(receiver.check<Message>(f, f.timestamp_ns), RxVerdict::accepted)
        << Message::kName << " frame " << frames;
    counter = can::next_alive_counter(counter);
    ++frames;
  }
  EXPECT_GE(frames, at_least) << Message::kName;
}

TEST_F(TransmitStageScheduleTest, ProtectedMessagesPassTheE2eCheckWithTheirOwnAliveCounter) {
  guard(OperatingMode::normal, 225.0);
  std::vector<hal::CanFrame> sent;
  for (std::int64_t ms = 0; ms <= 400; ++ms) {
    for (const hal::CanFrame& f : step(kT0Ns + ms * kMs))
      sent.push_back(f);
  }
  expect_protected_sequence<can::TCU_ClutchCommand>(sent, 200);
  expect_protected_sequence<can::TCU_GearCommand>(sent, 80);
  expect_protected_sequence<can::TCU_EngineRequest>(sent, 40);
  expect_protected_sequence<can::TCU_Status>(sent, 20);
  expect_protected_sequence<can::TCU_Faults>(sent, 4);
}

// ---- The clutch command --------------------------------------------------------------------

// Init holds the clutch (whatever the sequencer wants), SafeState opens it with no capacity,
// an active mode positions it at the sequencer's capacity and the calibrated curve's position
// for it (default curve: 225 N m at 30 %, 0 N m at 100 %), or opens it for no capacity.
TYPED_TEST(TransmitStageTest, TheClutchCommandIsTheGuards) {
  using Mode = can::TCU_ClutchCommand::ClutchControlModeValue;
  const double position_step = 0.1;
  const double capacity_step = 0.2;

  this->guard(OperatingMode::init, 225.0);
  auto m = this->template sent<can::TCU_ClutchCommand>();
  EXPECT_EQ(m.ClutchControlMode, Mode::Hold);
  EXPECT_NEAR(m.ClutchCapacityTarget_Nm, 0.0, within(capacity_step));
  EXPECT_NEAR(m.ClutchPositionTarget_pct, 100.0, within(position_step));

  this->guard(OperatingMode::normal, 225.0);
  m = this->template sent<can::TCU_ClutchCommand>();
  EXPECT_EQ(m.ClutchControlMode, Mode::Position);
  EXPECT_NEAR(m.ClutchCapacityTarget_Nm, 225.0, within(capacity_step));
  EXPECT_NEAR(m.ClutchPositionTarget_pct, 30.0, within(position_step));

  this->guard(OperatingMode::degraded, 75.0);  // between 30 N m (55 %) and 150 N m (40 %)
  m = this->template sent<can::TCU_ClutchCommand>();
  EXPECT_EQ(m.ClutchControlMode, Mode::Position);
  EXPECT_NEAR(m.ClutchCapacityTarget_Nm, 75.0, within(capacity_step));
  EXPECT_NEAR(m.ClutchPositionTarget_pct, 55.0 - 15.0 * 45.0 / 120.0, within(position_step));

  this->guard(OperatingMode::safe_state, 225.0);
  m = this->template sent<can::TCU_ClutchCommand>();
  EXPECT_EQ(m.ClutchControlMode, Mode::Open);
  EXPECT_NEAR(m.ClutchCapacityTarget_Nm, 0.0, within(capacity_step));
  EXPECT_NEAR(m.ClutchPositionTarget_pct, 100.0, within(position_step));

  for (const double capacity_nm : {0.0, -5.0}) {
    this->guard(OperatingMode::normal, capacity_nm);
    m = this->template sent<can::TCU_ClutchCommand>();
    EXPECT_EQ(m.ClutchControlMode, Mode::Open) << capacity_nm << " N m";
    EXPECT_NEAR(m.ClutchCapacityTarget_Nm, 0.0, within(capacity_step)) << capacity_nm << " N m";
  }

  // The position is the calibration's curve: moved, the command follows.
  this->calibration_.clutch_curve_position_pct[4] = from_double<TypeParam>(10.0);  // 300 N m
  this->guard(OperatingMode::normal, 225.0);
  m = this->template sent<can::TCU_ClutchCommand>();
  EXPECT_NEAR(m.ClutchPositionTarget_pct, 25.0, within(position_step));
}

// What the conditioning's actuator model follows: Hold is no command; Open and Position are,
// with the capacity of Position only.
TYPED_TEST(TransmitStageTest, TheSentClutchCommandIsTheLastOneSent) {
  using S = TypeParam;
  const SentClutchCommand<S>& sent = this->stage_.sent_clutch_command();
  EXPECT_FALSE(sent.commanded) << "nothing sent yet";

  this->guard(OperatingMode::init, 225.0);
  static_cast<void>(this->step(kT0Ns));  // the clutch command goes at the start
  EXPECT_FALSE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), 0.0);

  this->guard(OperatingMode::normal, 225.0);
  static_cast<void>(this->step(kT0Ns + 2 * kMs));
  EXPECT_TRUE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), to_double(from_double<S>(225.0)));

  // Between its frames (every 2 ms) the sent command stands, whatever the guard says now.
  this->guard(OperatingMode::normal, 300.0);
  static_cast<void>(this->step(kT0Ns + 3 * kMs));
  EXPECT_EQ(to_double(sent.capacity_nm), to_double(from_double<S>(225.0)));
  static_cast<void>(this->step(kT0Ns + 4 * kMs));
  EXPECT_EQ(to_double(sent.capacity_nm), to_double(from_double<S>(300.0)));

  this->guard(OperatingMode::safe_state, 225.0);
  static_cast<void>(this->step(kT0Ns + 6 * kMs));
  EXPECT_TRUE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), 0.0);

  this->guard(OperatingMode::limp_home, 0.0);  // active, no capacity: Open
  static_cast<void>(this->step(kT0Ns + 8 * kMs));
  EXPECT_TRUE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), 0.0);

  // A capacity below zero (the sequencer overshooting): Open, and the model follows no capacity.
  this->guard(OperatingMode::normal, -5.0);
  static_cast<void>(this->step(kT0Ns + 10 * kMs));
  EXPECT_TRUE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), 0.0);

  this->guard(OperatingMode::init, 225.0);
  static_cast<void>(this->step(kT0Ns + 12 * kMs));
  EXPECT_FALSE(sent.commanded);
  EXPECT_EQ(to_double(sent.capacity_nm), 0.0);
}

// ---- The gear command and the engine request ----------------------------------------------

// The guard's gear command: the sequencer's request against an open clutch (commanded and
// reported), else Hold on the engaged gear; the synchro force unlimited.
TYPED_TEST(TransmitStageTest, TheGearCommandIsTheGuards) {
  using S = TypeParam;
  using Request = can::TCU_GearCommand::GearActuatorRequestValue;
  this->sequencer_.gear_request = GearRequest::engage;
  this->sequencer_.gear_target = 3;
  this->signals_.engaged_gear = 0;
  this->signals_.clutch_capacity_nm = S{};
  this->guard(OperatingMode::normal, 0.0);
  auto m = this->template sent<can::TCU_GearCommand>();
  EXPECT_EQ(m.GearActuatorRequest, Request::Engage);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 3);
  EXPECT_EQ(m.SynchroForceLimit_pct, 100U);

  this->sequencer_.gear_request = GearRequest::disengage;
  this->sequencer_.gear_target = 0;
  this->signals_.engaged_gear = 2;
  this->guard(OperatingMode::normal, 0.0);
  m = this->template sent<can::TCU_GearCommand>();
  EXPECT_EQ(m.GearActuatorRequest, Request::Disengage);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 0);

  // The clutch reported closed: Hold on the engaged gear.
  this->signals_.clutch_capacity_nm = from_double<S>(50.0);
  m = this->template sent<can::TCU_GearCommand>();
  EXPECT_EQ(m.GearActuatorRequest, Request::Hold);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 2);

  // Init: Hold.
  this->signals_.clutch_capacity_nm = S{};
  this->guard(OperatingMode::init, 0.0);
  m = this->template sent<can::TCU_GearCommand>();
  EXPECT_EQ(m.GearActuatorRequest, Request::Hold);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 2);
}

// The guard's engine request: an intervention only during a shift in an active mode, within the
// ECU's limits (calibration: -40..180 N m); TcuReady in an active mode.
TYPED_TEST(TransmitStageTest, TheEngineRequestIsTheGuards) {
  using S = TypeParam;
  using Mode = can::TCU_EngineRequest::TorqueInterventionModeValue;
  const double torque_step = 0.25;
  this->sequencer_.shift_in_progress = true;
  this->sequencer_.engine.mode = InterventionMode::limit;
  this->sequencer_.engine.torque_nm = from_double<S>(95.5);
  this->sequencer_.engine.fast_path = true;
  this->guard(OperatingMode::normal, 225.0);
  auto m = this->template sent<can::TCU_EngineRequest>();
  EXPECT_EQ(m.TorqueInterventionMode, Mode::Limit);
  EXPECT_NEAR(m.TorqueInterventionRequest_Nm, 95.5, within(torque_step));
  EXPECT_TRUE(m.TorqueInterventionFastPath);
  EXPECT_TRUE(m.TcuReady);
  EXPECT_TRUE(m.ShiftInProgress);

  this->sequencer_.engine.mode = InterventionMode::set;
  this->sequencer_.engine.torque_nm = from_double<S>(300.0);
  this->sequencer_.engine.fast_path = false;
  m = this->template sent<can::TCU_EngineRequest>();
  EXPECT_EQ(m.TorqueInterventionMode, Mode::Set);
  EXPECT_NEAR(m.TorqueInterventionRequest_Nm, 180.0, within(torque_step));
  EXPECT_FALSE(m.TorqueInterventionFastPath);
  this->sequencer_.engine.torque_nm = from_double<S>(-100.0);
  m = this->template sent<can::TCU_EngineRequest>();
  EXPECT_NEAR(m.TorqueInterventionRequest_Nm, -40.0, within(torque_step));

  // Init: no request, not ready; the shift flag as the sequencer has it.
  this->sequencer_.engine.fast_path = true;
  this->guard(OperatingMode::init, 225.0);
  m = this->template sent<can::TCU_EngineRequest>();
  EXPECT_EQ(m.TorqueInterventionMode, Mode::None);
  EXPECT_NEAR(m.TorqueInterventionRequest_Nm, 0.0, within(torque_step));
  EXPECT_FALSE(m.TorqueInterventionFastPath);
  EXPECT_FALSE(m.TcuReady);
  EXPECT_TRUE(m.ShiftInProgress);

  // No shift: no request.
  this->sequencer_.shift_in_progress = false;
  this->guard(OperatingMode::normal, 225.0);
  m = this->template sent<can::TCU_EngineRequest>();
  EXPECT_EQ(m.TorqueInterventionMode, Mode::None);
  EXPECT_TRUE(m.TcuReady);
  EXPECT_FALSE(m.ShiftInProgress);
}

// ---- TCU_Status, the estimates, the faults ---------------------------------------------------

TYPED_TEST(TransmitStageTest, TcuStatusReportsModeGearsShiftSpeedAndSlip) {
  using S = TypeParam;
  this->verdict_.mode = OperatingMode::degraded;
  this->calibration_.strategy = ShiftStrategy::comfort;
  this->signals_.engaged_gear = 2;
  this->signals_.w_e_rad_s = from_double<S>(2000.0 * kRadSPerRpm);
  this->signals_.w_p_rad_s = from_double<S>(1900.0 * kRadSPerRpm);
  this->signals_.w_l_rad_s = from_double<S>(100.0);
  this->sequencer_.shift_in_progress = true;
  this->sequencer_.to_gear = 3;
  this->sequencer_.phase = ShiftPhase::ratio_change;
  this->sequencer_.direction = ShiftDirection::up;
  auto m = this->template sent<can::TCU_Status>();
  EXPECT_EQ(m.TcuOperatingMode, can::TCU_Status::TcuOperatingModeValue::Degraded);
  EXPECT_EQ(static_cast<int>(m.GearCurrent), 2);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 3);
  EXPECT_EQ(m.ShiftPhase, can::TCU_Status::ShiftPhaseValue::RatioChange);
  EXPECT_EQ(m.ShiftStrategy, can::TCU_Status::ShiftStrategyValue::Comfort);
  EXPECT_EQ(m.ShiftDirection, can::TCU_Status::ShiftDirectionValue::Upshift);
  // w_l r_w / i_fd in km/h: 100 rad/s x 0.3 m / 3.5 x 3.6.
  EXPECT_NEAR(m.VehicleSpeed_kph, 100.0 * 0.3 / 3.5 * 3.6, within(0.01));
  EXPECT_NEAR(m.ClutchSlip_rpm, 100.0, within(0.25));

  // No shift: the target is the engaged gear. Rolling back: speed 0. Slip signed.
  this->verdict_.mode = OperatingMode::limp_home;
  this->calibration_.strategy = ShiftStrategy::amt_baseline;
  this->sequencer_.shift_in_progress = false;
  this->sequencer_.phase = ShiftPhase::drive;
  this->sequencer_.direction = ShiftDirection::down;
  this->signals_.w_l_rad_s = from_double<S>(-20.0);
  this->signals_.w_p_rad_s = from_double<S>(2250.0 * kRadSPerRpm);
  m = this->template sent<can::TCU_Status>();
  EXPECT_EQ(m.TcuOperatingMode, can::TCU_Status::TcuOperatingModeValue::LimpHome);
  EXPECT_EQ(static_cast<int>(m.GearTarget), 2);
  EXPECT_EQ(m.ShiftPhase, can::TCU_Status::ShiftPhaseValue::Drive);
  EXPECT_EQ(m.ShiftStrategy, can::TCU_Status::ShiftStrategyValue::AmtBaseline);
  EXPECT_EQ(m.ShiftDirection, can::TCU_Status::ShiftDirectionValue::Downshift);
  EXPECT_NEAR(m.VehicleSpeed_kph, 0.0, within(0.01));
  EXPECT_NEAR(m.ClutchSlip_rpm, -250.0, within(0.25));
}

TYPED_TEST(TransmitStageTest, TcuEstimatesReportTheObserver) {
  using S = TypeParam;
  ObserverEstimates<S>& e = this->estimates_;
  e.w_f_rad_s = from_double<S>(3000.0 * kRadSPerRpm);
  e.E_f_j = from_double<S>(54'321.0);
  e.T_l_nm = from_double<S>(120.5);
  e.grade_pct = from_double<S>(-3.25);
  e.T_cl_nm = from_double<S>(210.3);
  e.dT_e_nm = from_double<S>(-12.5);
  e.ratio_i = from_double<S>(2.2);
  e.valid = true;
  e.topology = ObserverTopology::locked;
  const auto m1 = this->template sent<can::TCU_Estimates1>();
  EXPECT_NEAR(m1.FlywheelSpeedEstimate_rpm, 3000.0, within(0.5));
  EXPECT_NEAR(m1.FlywheelEnergy_kJ, 54.321, within(0.01));
  EXPECT_NEAR(m1.RoadLoadTorque_Nm, 120.5, within(0.1));
  EXPECT_NEAR(m1.RoadGrade_pct, -3.25, within(0.01));
  auto m2 = this->template sent<can::TCU_Estimates2>();
  EXPECT_NEAR(m2.ClutchTorqueEstimate_Nm, 210.3, within(0.1));
  EXPECT_NEAR(m2.EngineTorqueBias_Nm, -12.5, within(0.1));
  EXPECT_NEAR(m2.SpeedRatioEstimate, 2.2, within(0.001));
  EXPECT_EQ(m2.ObserverState, can::TCU_Estimates2::ObserverStateValue::Valid);
  EXPECT_EQ(m2.ObserverClutchModel, can::TCU_Estimates2::ObserverClutchModelValue::Locked);

  e.valid = false;
  e.topology = ObserverTopology::slipping;
  m2 = this->template sent<can::TCU_Estimates2>();
  EXPECT_EQ(m2.ObserverState, can::TCU_Estimates2::ObserverStateValue::Converging);
  EXPECT_EQ(m2.ObserverClutchModel, can::TCU_Estimates2::ObserverClutchModelValue::Slipping);
  e.topology = ObserverTopology::open;
  m2 = this->template sent<can::TCU_Estimates2>();
  EXPECT_EQ(m2.ObserverClutchModel, can::TCU_Estimates2::ObserverClutchModelValue::Open);
}

// Each of the fault report's flags goes to its own bit, with the active code and the count.
TEST_F(TransmitStageScheduleTest, TcuFaultsCarryTheFaultReportFlagByFlag) {
  using Faults = can::TCU_Faults::Physical<double>;
  struct Flag {
    bool FaultReport::*report;
    bool Faults::*frame;
    const char* name;
  };
  const std::array<Flag, 11> flags = {{
      {&FaultReport::ecu_comms, &Faults::FaultEcuComms, "ecu_comms"},
      {&FaultReport::clutch_comms, &Faults::FaultClutchComms, "clutch_comms"},
      {&FaultReport::gear_comms, &Faults::FaultGearComms, "gear_comms"},
      {&FaultReport::speed_sensors, &Faults::FaultSpeedSensors, "speed_sensors"},
      {&FaultReport::driver_comms, &Faults::FaultDriverComms, "driver_comms"},
      {&FaultReport::clutch_actuator, &Faults::FaultClutchActuator, "clutch_actuator"},
      {&FaultReport::gear_actuator, &Faults::FaultGearActuator, "gear_actuator"},
      {&FaultReport::shift_timeout, &Faults::FaultShiftTimeout, "shift_timeout"},
      {&FaultReport::calibration, &Faults::FaultCalibration, "calibration"},
      {&FaultReport::observer, &Faults::FaultObserver, "observer"},
      {&FaultReport::step_timing, &Faults::FaultStepTiming, "step_timing"},
  }};
  for (const Flag& flag : flags) {
    verdict_.faults = FaultReport{};
    verdict_.faults.*flag.report = true;
    verdict_.faults.active_code = 1026U;  // OutputSpeedLost
    verdict_.faults.count = 1U;
    const Faults m = sent<can::TCU_Faults>();
    for (const Flag& other : flags)
      EXPECT_EQ(m.*other.frame, &other == &flag) << flag.name << " set, " << other.name;
    EXPECT_EQ(m.ActiveFaultCode, can::TCU_Faults::ActiveFaultCodeValue::OutputSpeedLost);
    EXPECT_EQ(m.ActiveFaultCount, 1U);
  }
  verdict_.faults = FaultReport{};
  for (const Flag& flag : flags)
    verdict_.faults.*flag.report = true;
  verdict_.faults.active_code = 1538U;  // CalibrationInvalid
  verdict_.faults.count = 11U;
  const Faults all = sent<can::TCU_Faults>();
  for (const Flag& flag : flags)
    EXPECT_TRUE(all.*flag.frame) << flag.name;
  EXPECT_EQ(all.ActiveFaultCode, can::TCU_Faults::ActiveFaultCodeValue::CalibrationInvalid);
  EXPECT_EQ(all.ActiveFaultCount, 11U);
}

// ---- A buffer too small --------------------------------------------------------------------

// The frames in TxMessage order while they fit; the rest are not written (the caller's frames
// beyond stay as they were) and counted. A frame not written spends no alive counter, so the
// receiver sees no gap in the sequence.
TEST_F(TransmitStageScheduleTest, ABufferTooSmallTakesTheFirstFramesAndCountsTheRest) {
  buffer_.fill(garbage_frame());
  const std::span<const hal::CanFrame> frames =
      step_into(kAllDueNs, std::span<hal::CanFrame>(buffer_.data(), 3));
  ASSERT_EQ(frames.size(), 3U);
  EXPECT_EQ(frames[0].id, can::TCU_ClutchCommand::kFrameId);
  EXPECT_EQ(frames[1].id, can::TCU_GearCommand::kFrameId);
  EXPECT_EQ(frames[2].id, can::TCU_EngineRequest::kFrameId);
  for (std::size_t k = 3; k < buffer_.size(); ++k)
    EXPECT_EQ(buffer_[k], garbage_frame()) << "frame " << k << " written";
  EXPECT_EQ(stage_.overflows(), 4U);

  // The next frames of a dropped message and of a sent one, with room.
  std::vector<hal::CanFrame> sent;
  for (std::int64_t ms = 11; ms <= 60; ++ms) {
    for (const hal::CanFrame& f : step(kT0Ns + ms * kMs))
      sent.push_back(f);
  }
  EXPECT_EQ(stage_.overflows(), 4U);
  expect_protected_sequence<can::TCU_Status>(sent, 2);  // from counter 0: none was spent
  std::uint8_t clutch_counter = 0xFFU;
  for (const hal::CanFrame& f : sent) {
    if (f.id == can::TCU_ClutchCommand::kFrameId) {
      clutch_counter = static_cast<std::uint8_t>(f.data[1] & 0x0FU);
      break;
    }
  }
  EXPECT_EQ(clutch_counter, 1U) << "the clutch command's first frame went out";

  // No room at all: nothing written, every due frame counted.
  stage_.start(kT0Ns);
  EXPECT_TRUE(step_into(kAllDueNs, std::span<hal::CanFrame>{}).empty());
  EXPECT_EQ(stage_.overflows(), 4U + kTxMessageCount);
  EXPECT_EQ(stage_.refused(), 0U);
}

// The sent command is recorded only once the frame is in the caller's buffer: with no room the
// TCU believed a Position command left that the actuator never got, and the conditioning's
// actuator model followed it. Tcu::step passes the caller's buffer on as it is (an empty one is
// possible).
TEST_F(TransmitStageScheduleTest, AClutchCommandThatDidNotFitIsNotTakenAsSent) {
  guard(OperatingMode::normal, 225.0);
  EXPECT_TRUE(step_into(kT0Ns, std::span<hal::CanFrame>{}).empty());
  EXPECT_FALSE(stage_.sent_clutch_command().commanded);
  EXPECT_EQ(stage_.sent_clutch_command().capacity_nm, 0.0);
}

}  // namespace
}  // namespace flyshift::firmware
