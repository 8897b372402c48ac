// ReceiveStage (tcu/receive_stage.hpp) as a unit: the frames of a step, packed with the
// generated codecs and E2E-protected as the senders do (tests/tcu/common/vehicle_frames.hpp),
// decoded into the vehicle's signals in the firmware's units, for each scalar the firmware is
// built with (double, float, Q40_24); and what the stage hands on (Reception): which message
// is fresh in this step, received and in time (ok), and usable (ok, the bus not off).
// Frames the stage refuses (corrupted, wrong length, outside the DBC's range, foreign) change
// no signal. Values are chosen on the DBC's raw steps, so that a decoded value is the sent one
// to the codec's resolution.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "flyshift/can/codec_support.hpp"
#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/rx_supervision.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/tcu/receive_stage.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::ScalarName;

constexpr std::int64_t kMs = 1'000'000;
// Some instant, not on a millisecond, for the stage's start.
constexpr std::int64_t kT0Ns = 1'000 * kMs + 123'457;
// The codecs' resolution is 0.025 or coarser and the values below are on their raw steps:
// what remains is the scalar's rounding of the DBC factor (float: 1e-7 relative, Q40_24:
// below 1e-5), far below this and far below any difference between the values sent.
constexpr double kTolerance = 1e-3;

// The RxMessage of each received codec.
template <typename Message>
struct RxOf;
template <>
struct RxOf<can::ECU_EngineData> {
  static constexpr RxMessage kWhich = RxMessage::engine_data;
};
template <>
struct RxOf<can::ECU_EngineStatus> {
  static constexpr RxMessage kWhich = RxMessage::engine_status;
};
template <>
struct RxOf<can::CLU_ClutchStatus> {
  static constexpr RxMessage kWhich = RxMessage::clutch_status;
};
template <>
struct RxOf<can::GEA_GearStatus> {
  static constexpr RxMessage kWhich = RxMessage::gear_status;
};
template <>
struct RxOf<can::SPD_PrimarySpeed> {
  static constexpr RxMessage kWhich = RxMessage::primary_speed;
};
template <>
struct RxOf<can::SPD_OutputSpeed> {
  static constexpr RxMessage kWhich = RxMessage::output_speed;
};
template <>
struct RxOf<can::SPD_FlywheelSpeed> {
  static constexpr RxMessage kWhich = RxMessage::flywheel_speed;
};
template <>
struct RxOf<can::DRV_DriverControls> {
  static constexpr RxMessage kWhich = RxMessage::driver_controls;
};

constexpr std::array<RxMessage, kRxMessageCount> kAllMessages = {
    RxMessage::engine_data,    RxMessage::engine_status,   RxMessage::clutch_status,
    RxMessage::gear_status,    RxMessage::primary_speed,   RxMessage::output_speed,
    RxMessage::flywheel_speed, RxMessage::driver_controls,
};

// Each message's cycle time from the contract (the timeout is three of them).
constexpr std::int64_t cycle_ns(RxMessage which) {
  switch (which) {
    case RxMessage::engine_data:
      return can::ECU_EngineData::kCycleTime_ms * kMs;
    case RxMessage::engine_status:
      return can::ECU_EngineStatus::kCycleTime_ms * kMs;
    case RxMessage::clutch_status:
      return can::CLU_ClutchStatus::kCycleTime_ms * kMs;
    case RxMessage::gear_status:
      return can::GEA_GearStatus::kCycleTime_ms * kMs;
    case RxMessage::primary_speed:
      return can::SPD_PrimarySpeed::kCycleTime_ms * kMs;
    case RxMessage::output_speed:
      return can::SPD_OutputSpeed::kCycleTime_ms * kMs;
    case RxMessage::flywheel_speed:
      return can::SPD_FlywheelSpeed::kCycleTime_ms * kMs;
    case RxMessage::driver_controls:
      return can::DRV_DriverControls::kCycleTime_ms * kMs;
    case RxMessage::count:
      break;
  }
  return 0;
}

// ---- Two sets of values per message: every flag of the second is the first's opposite ------

can::ECU_EngineData::Physical<double> engine_data_a() {
  can::ECU_EngineData::Physical<double> m{};
  m.EngineRunning = true;
  m.EngineSpeedValid = false;
  m.EngineTorqueValid = true;
  m.EngineSpeed_rpm = 2000.0;
  m.EngineTorqueActual_Nm = 60.25;
  m.EngineTorqueDriverDemand_Nm = -12.5;
  return m;
}
can::ECU_EngineData::Physical<double> engine_data_b() {
  can::ECU_EngineData::Physical<double> m{};
  m.EngineRunning = false;
  m.EngineSpeedValid = true;
  m.EngineTorqueValid = false;
  m.EngineSpeed_rpm = 6123.75;
  m.EngineTorqueActual_Nm = -30.5;
  m.EngineTorqueDriverDemand_Nm = 150.75;
  return m;
}
can::ECU_EngineStatus::Physical<double> engine_status_a() {
  can::ECU_EngineStatus::Physical<double> m{};
  m.TorqueInterventionActive = true;
  m.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::Degraded;
  m.AcceleratorPedal_pct = 30.0;
  m.EngineTorqueMaxAvailable_Nm = 180.5;
  return m;
}
can::ECU_EngineStatus::Physical<double> engine_status_b() {
  can::ECU_EngineStatus::Physical<double> m{};
  m.TorqueInterventionActive = false;
  m.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::NoFault;
  m.AcceleratorPedal_pct = 87.5;
  m.EngineTorqueMaxAvailable_Nm = 95.25;
  return m;
}
can::CLU_ClutchStatus::Physical<double> clutch_status_a() {
  can::CLU_ClutchStatus::Physical<double> m{};
  m.ClutchActuatorState = can::CLU_ClutchStatus::ClutchActuatorStateValue::Holding;
  m.ClutchFaultActive = true;
  m.ClutchPosition_pct = 37.5;
  m.ClutchCapacityMeasured_Nm = 250.4;
  m.ClutchFaultCode = can::CLU_ClutchStatus::ClutchFaultCodeValue::Stuck;
  return m;
}
can::CLU_ClutchStatus::Physical<double> clutch_status_b() {
  can::CLU_ClutchStatus::Physical<double> m{};
  m.ClutchActuatorState = can::CLU_ClutchStatus::ClutchActuatorStateValue::Moving;
  m.ClutchFaultActive = false;
  m.ClutchPosition_pct = 81.25;
  m.ClutchCapacityMeasured_Nm = 12.6;
  m.ClutchFaultCode = can::CLU_ClutchStatus::ClutchFaultCodeValue::None;
  return m;
}
can::GEA_GearStatus::Physical<double> gear_status(int gear, bool neutral) {
  can::GEA_GearStatus::Physical<double> m{};
  m.GearActuatorState = can::GEA_GearStatus::GearActuatorStateValue::Holding;
  m.GearEngaged = static_cast<can::GEA_GearStatus::GearEngagedValue>(gear);
  m.GearNeutral = neutral;
  m.SelectorForkPosition_mm = 8.0;
  m.GearFaultCode = can::GEA_GearStatus::GearFaultCodeValue::None;
  return m;
}
can::GEA_GearStatus::Physical<double> gear_status_a() {
  can::GEA_GearStatus::Physical<double> m = gear_status(3, false);
  m.GearSynchronising = true;
  m.GearFaultActive = true;
  return m;
}
can::GEA_GearStatus::Physical<double> gear_status_b() {
  can::GEA_GearStatus::Physical<double> m = gear_status(0, true);
  m.GearSynchronising = false;
  m.GearFaultActive = false;
  return m;
}
can::SPD_PrimarySpeed::Physical<double> primary_speed(double rpm, unsigned quality = 0) {
  can::SPD_PrimarySpeed::Physical<double> m{};
  m.PrimarySpeedQuality = static_cast<can::SPD_PrimarySpeed::PrimarySpeedQualityValue>(quality);
  m.PrimaryShaftSpeed_rpm = rpm;
  return m;
}
can::SPD_OutputSpeed::Physical<double> output_speed(double rpm, unsigned quality = 0) {
  can::SPD_OutputSpeed::Physical<double> m{};
  m.OutputSpeedQuality = static_cast<can::SPD_OutputSpeed::OutputSpeedQualityValue>(quality);
  m.OutputShaftSpeed_rpm = rpm;
  return m;
}
can::SPD_FlywheelSpeed::Physical<double> flywheel_speed(double rpm, unsigned quality = 0) {
  can::SPD_FlywheelSpeed::Physical<double> m{};
  m.FlywheelSpeedQuality = static_cast<can::SPD_FlywheelSpeed::FlywheelSpeedQualityValue>(quality);
  m.FlywheelSpeed_rpm = rpm;
  return m;
}
can::DRV_DriverControls::Physical<double> driver_controls(unsigned selector) {
  can::DRV_DriverControls::Physical<double> m{};
  m.SelectorPosition = static_cast<can::DRV_DriverControls::SelectorPositionValue>(selector);
  return m;
}
can::DRV_DriverControls::Physical<double> driver_controls_a() {
  can::DRV_DriverControls::Physical<double> m = driver_controls(4);  // Manual
  m.KickdownSwitch = true;
  m.PaddleUp = false;
  m.PaddleDown = true;
  m.BrakePedalSwitch = false;
  m.BrakePressure_bar = 12.35;
  return m;
}
can::DRV_DriverControls::Physical<double> driver_controls_b() {
  can::DRV_DriverControls::Physical<double> m = driver_controls(1);  // Reverse
  m.KickdownSwitch = false;
  m.PaddleUp = true;
  m.PaddleDown = false;
  m.BrakePedalSwitch = true;
  m.BrakePressure_bar = 150.5;
  return m;
}

// ---- The signals each message's values give -------------------------------------------------

// rpm on CAN, rad/s in the firmware: the stage's conversion to the bit (the decoded rpm is the
// sent one exactly: 0.25 and 0.5 rpm steps are exact in every scalar), and the unit itself.
template <typename Scalar>
void expect_rad_s(Scalar actual, double rpm) {
  EXPECT_EQ(to_double(actual), to_double(rpm_to_rad_s(from_double<Scalar>(rpm)))) << rpm << " rpm";
  EXPECT_NEAR(to_double(actual), rpm * kRadSPerRpm, kTolerance) << rpm << " rpm";
}

// Valid and Degraded are usable speed readings, Invalid and NotAvailable are not.
constexpr bool usable_quality(unsigned quality) {
  return quality == 0U || quality == 1U;
}

template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::ECU_EngineData::Physical<double>& m) {
  EXPECT_EQ(s.engine_running, m.EngineRunning);
  EXPECT_EQ(s.engine_speed_valid, m.EngineSpeedValid);
  EXPECT_EQ(s.engine_torque_valid, m.EngineTorqueValid);
  expect_rad_s(s.w_e_rad_s, m.EngineSpeed_rpm);
  EXPECT_NEAR(to_double(s.T_e_nm), m.EngineTorqueActual_Nm, kTolerance);
  EXPECT_NEAR(to_double(s.T_driver_nm), m.EngineTorqueDriverDemand_Nm, kTolerance);
}
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::ECU_EngineStatus::Physical<double>& m) {
  EXPECT_EQ(s.intervention_active, m.TorqueInterventionActive);
  EXPECT_EQ(s.engine_fault_state, static_cast<std::uint8_t>(m.EngineFaultState));
  EXPECT_NEAR(to_double(s.pedal), m.AcceleratorPedal_pct / 100.0, kTolerance);  // 0..1
  EXPECT_NEAR(to_double(s.T_e_max_nm), m.EngineTorqueMaxAvailable_Nm, kTolerance);
}
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::CLU_ClutchStatus::Physical<double>& m) {
  EXPECT_NEAR(to_double(s.clutch_capacity_nm), m.ClutchCapacityMeasured_Nm, kTolerance);
  EXPECT_NEAR(to_double(s.clutch_position_pct), m.ClutchPosition_pct, kTolerance);
  EXPECT_EQ(s.clutch_fault, m.ClutchFaultActive);
}
// A valid report (a gear the box has, not engaged and neutral at once).
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::GEA_GearStatus::Physical<double>& m) {
  EXPECT_EQ(s.engaged_gear, static_cast<int>(m.GearEngaged));
  EXPECT_TRUE(s.gear_report_valid);
  EXPECT_EQ(s.gear_neutral, m.GearNeutral);
  EXPECT_EQ(s.gear_synchronising, m.GearSynchronising);
  EXPECT_EQ(s.gear_fault, m.GearFaultActive);
}
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::SPD_PrimarySpeed::Physical<double>& m) {
  expect_rad_s(s.w_p_rad_s, m.PrimaryShaftSpeed_rpm);
  EXPECT_EQ(s.primary_speed_valid, usable_quality(static_cast<unsigned>(m.PrimarySpeedQuality)));
}
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::SPD_OutputSpeed::Physical<double>& m) {
  expect_rad_s(s.w_l_rad_s, m.OutputShaftSpeed_rpm);
  EXPECT_EQ(s.output_speed_valid, usable_quality(static_cast<unsigned>(m.OutputSpeedQuality)));
}
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::SPD_FlywheelSpeed::Physical<double>& m) {
  expect_rad_s(s.w_f_measured_rad_s, m.FlywheelSpeed_rpm);
  EXPECT_EQ(s.flywheel_speed_valid, usable_quality(static_cast<unsigned>(m.FlywheelSpeedQuality)));
}
// A selector position the car has (Park..Manual: the same numbers as Selector).
template <typename Scalar>
void expect_decoded(const VehicleSignals<Scalar>& s,
                    const can::DRV_DriverControls::Physical<double>& m) {
  EXPECT_EQ(static_cast<unsigned>(s.selector), static_cast<unsigned>(m.SelectorPosition));
  EXPECT_EQ(s.kickdown, m.KickdownSwitch);
  EXPECT_EQ(s.paddle_up, m.PaddleUp);
  EXPECT_EQ(s.paddle_down, m.PaddleDown);
  EXPECT_EQ(s.brake_switch, m.BrakePedalSwitch);
  EXPECT_NEAR(to_double(s.brake_bar), m.BrakePressure_bar, kTolerance);
}

// Every signal as it was: a refused or foreign frame changed nothing.
template <typename Scalar>
void expect_unchanged(const VehicleSignals<Scalar>& now, const VehicleSignals<Scalar>& before) {
  EXPECT_EQ(to_double(now.w_e_rad_s), to_double(before.w_e_rad_s));
  EXPECT_EQ(to_double(now.T_e_nm), to_double(before.T_e_nm));
  EXPECT_EQ(to_double(now.T_driver_nm), to_double(before.T_driver_nm));
  EXPECT_EQ(now.engine_running, before.engine_running);
  EXPECT_EQ(now.engine_speed_valid, before.engine_speed_valid);
  EXPECT_EQ(now.engine_torque_valid, before.engine_torque_valid);
  EXPECT_EQ(now.intervention_active, before.intervention_active);
  EXPECT_EQ(now.engine_fault_state, before.engine_fault_state);
  EXPECT_EQ(to_double(now.pedal), to_double(before.pedal));
  EXPECT_EQ(to_double(now.T_e_max_nm), to_double(before.T_e_max_nm));
  EXPECT_EQ(to_double(now.w_p_rad_s), to_double(before.w_p_rad_s));
  EXPECT_EQ(to_double(now.w_l_rad_s), to_double(before.w_l_rad_s));
  EXPECT_EQ(to_double(now.w_f_measured_rad_s), to_double(before.w_f_measured_rad_s));
  EXPECT_EQ(now.primary_speed_valid, before.primary_speed_valid);
  EXPECT_EQ(now.output_speed_valid, before.output_speed_valid);
  EXPECT_EQ(now.flywheel_speed_valid, before.flywheel_speed_valid);
  EXPECT_EQ(to_double(now.clutch_capacity_nm), to_double(before.clutch_capacity_nm));
  EXPECT_EQ(to_double(now.clutch_position_pct), to_double(before.clutch_position_pct));
  EXPECT_EQ(now.clutch_fault, before.clutch_fault);
  EXPECT_EQ(now.engaged_gear, before.engaged_gear);
  EXPECT_EQ(now.gear_neutral, before.gear_neutral);
  EXPECT_EQ(now.gear_synchronising, before.gear_synchronising);
  EXPECT_EQ(now.gear_fault, before.gear_fault);
  EXPECT_EQ(now.gear_report_valid, before.gear_report_valid);
  EXPECT_EQ(now.selector, before.selector);
  EXPECT_EQ(now.kickdown, before.kickdown);
  EXPECT_EQ(now.paddle_up, before.paddle_up);
  EXPECT_EQ(now.paddle_down, before.paddle_down);
  EXPECT_EQ(now.brake_switch, before.brake_switch);
  EXPECT_EQ(to_double(now.brake_bar), to_double(before.brake_bar));
}

// An error frame of the controller (linux/can/error.h classes in `id`), as the HAL hands it on.
hal::CanFrame error_frame(std::uint32_t error_class, std::uint8_t controller_detail = 0) {
  hal::CanFrame frame{};
  frame.set(hal::CanFlag::kError);
  frame.id = error_class;
  frame.length = 8;
  frame.data[1] = controller_detail;
  return frame;
}

// ---- The fixture: a started stage and the senders' alive counters ----------------------------

template <typename Scalar>
class ReceiveStageTest : public ::testing::Test {
 protected:
  void SetUp() override { stage_.start(kT0Ns); }

  // A stage that needs `required_bits` received once to leave Init, started at kT0Ns.
  void restart(std::uint32_t required_bits) {
    stage_ = ReceiveStage<Scalar>{required_bits};
    stage_.start(kT0Ns);
  }

  // A frame of Message with `physical`'s values, packed and protected as its sender does it,
  // with the sender's next alive counter.
  template <typename Message>
  hal::CanFrame frame(const typename Message::template Physical<double>& physical) {
    hal::CanFrame f{};
    f.id = Message::kFrameId;
    f.length = static_cast<std::uint8_t>(Message::kLengthBytes);
    EXPECT_TRUE(Message::pack(physical, f.payload()).ok()) << Message::kName;
    protect<Message>(f);
    return f;
  }
  // The same from raw values (values the codec's encode would saturate).
  template <typename Message>
  hal::CanFrame raw_frame(const typename Message::Raw& raw) {
    hal::CanFrame f{};
    f.id = Message::kFrameId;
    f.length = static_cast<std::uint8_t>(Message::kLengthBytes);
    EXPECT_TRUE(Message::pack(raw, f.payload()).ok()) << Message::kName;
    protect<Message>(f);
    return f;
  }
  // A frame of `which` with its first set of values.
  hal::CanFrame frame_of(RxMessage which) {
    switch (which) {
      case RxMessage::engine_data:
        return frame<can::ECU_EngineData>(engine_data_a());
      case RxMessage::engine_status:
        return frame<can::ECU_EngineStatus>(engine_status_a());
      case RxMessage::clutch_status:
        return frame<can::CLU_ClutchStatus>(clutch_status_a());
      case RxMessage::gear_status:
        return frame<can::GEA_GearStatus>(gear_status_a());
      case RxMessage::primary_speed:
        return frame<can::SPD_PrimarySpeed>(primary_speed(1850.75));
      case RxMessage::output_speed:
        return frame<can::SPD_OutputSpeed>(output_speed(-420.5));
      case RxMessage::flywheel_speed:
        return frame<can::SPD_FlywheelSpeed>(flywheel_speed(5432.5));
      case RxMessage::driver_controls:
        return frame<can::DRV_DriverControls>(driver_controls_a());
      case RxMessage::count:
        break;
    }
    ADD_FAILURE() << "no such message";
    return hal::CanFrame{};
  }
  // One frame of each of `which`.
  std::vector<hal::CanFrame> frames_of(std::initializer_list<RxMessage> which) {
    std::vector<hal::CanFrame> frames;
    for (const RxMessage k : which)
      frames.push_back(frame_of(k));
    return frames;
  }
  std::vector<hal::CanFrame> all_frames() {
    std::vector<hal::CanFrame> frames;
    for (const RxMessage k : kAllMessages)
      frames.push_back(frame_of(k));
    return frames;
  }

  // One step at `now_ns` with `frames`, stamped with the step's time (received just before).
  const Reception& step(std::int64_t now_ns, std::vector<hal::CanFrame> frames = {}) {
    for (hal::CanFrame& f : frames)
      f.timestamp_ns = now_ns;
    return stage_.run(now_ns, frames);
  }
  const Reception& step(std::int64_t now_ns, const hal::CanFrame& frame) {
    return step(now_ns, std::vector<hal::CanFrame>{frame});
  }

  // A frame of Message decoded in a step of its own, `ms` after kT0Ns.
  template <typename Message>
  void receive(std::int64_t ms, const typename Message::template Physical<double>& physical) {
    const Reception& r = step(kT0Ns + ms * kMs, frame<Message>(physical));
    EXPECT_EQ(r.fresh_bits, bit_of(RxOf<Message>::kWhich)) << Message::kName << " refused";
  }

  [[nodiscard]] const VehicleSignals<Scalar>& signals() const { return stage_.signals(); }

  ReceiveStage<Scalar> stage_{};

 private:
  template <typename Message>
  void protect(hal::CanFrame& f) {
    std::uint8_t& counter = counters_[static_cast<std::size_t>(RxOf<Message>::kWhich)];
    EXPECT_TRUE(Message::e2e_protect(f.payload(), counter).ok()) << Message::kName;
    counter = can::next_alive_counter(counter);
  }

  std::array<std::uint8_t, kRxMessageCount> counters_{};
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(ReceiveStageTest, Scalars, ScalarName);

// The supervision's questions do not depend on the scalar: asked of the double stage.
class ReceiveStageSupervisionTest : public ReceiveStageTest<double> {};

// ---- Decoding, message by message --------------------------------------------------------

TYPED_TEST(ReceiveStageTest, EngineDataGivesTheEngineSpeedInRadPerSecondAndTheTorques) {
  this->template receive<can::ECU_EngineData>(1, engine_data_a());
  expect_decoded(this->signals(), engine_data_a());
  this->template receive<can::ECU_EngineData>(6, engine_data_b());
  expect_decoded(this->signals(), engine_data_b());
}

TYPED_TEST(ReceiveStageTest, EngineStatusGivesThePedalAsAFractionAndTheFaultState) {
  this->template receive<can::ECU_EngineStatus>(1, engine_status_a());
  expect_decoded(this->signals(), engine_status_a());
  this->template receive<can::ECU_EngineStatus>(11, engine_status_b());
  expect_decoded(this->signals(), engine_status_b());
}

// 0 and 100 % are the ends of 0..1 to the bit. In Q40_24 the DBC's 0.1 % step is rounded up
// (0.1 x 2^24 = 1677721.6), so 1000 steps decode a little above 100 %: the clamp keeps the
// pedal at 1.
TYPED_TEST(ReceiveStageTest, ThePedalIsClampedToZeroToOne) {
  using S = TypeParam;
  can::ECU_EngineStatus::Physical<double> m = engine_status_a();
  m.AcceleratorPedal_pct = 100.0;
  this->template receive<can::ECU_EngineStatus>(1, m);
  EXPECT_EQ(to_double(this->signals().pedal), to_double(from_double<S>(1.0)));
  m.AcceleratorPedal_pct = 0.0;
  this->template receive<can::ECU_EngineStatus>(11, m);
  EXPECT_EQ(to_double(this->signals().pedal), 0.0);
}

TYPED_TEST(ReceiveStageTest, ClutchStatusGivesCapacityPositionAndFault) {
  this->template receive<can::CLU_ClutchStatus>(1, clutch_status_a());
  expect_decoded(this->signals(), clutch_status_a());
  this->template receive<can::CLU_ClutchStatus>(6, clutch_status_b());
  expect_decoded(this->signals(), clutch_status_b());
}

TYPED_TEST(ReceiveStageTest, GearStatusGivesTheGearAndItsFlags) {
  this->template receive<can::GEA_GearStatus>(1, gear_status_a());
  expect_decoded(this->signals(), gear_status_a());
  this->template receive<can::GEA_GearStatus>(6, gear_status_b());
  expect_decoded(this->signals(), gear_status_b());
  // Every gear the box has, and no gear without neutral (moving between gears): valid.
  for (int gear = 1; gear <= kGearCount; ++gear) {
    this->template receive<can::GEA_GearStatus>(6 + 5 * gear, gear_status(gear, false));
    expect_decoded(this->signals(), gear_status(gear, false));
  }
  this->template receive<can::GEA_GearStatus>(50, gear_status(0, false));
  expect_decoded(this->signals(), gear_status(0, false));
}

TYPED_TEST(ReceiveStageTest, SpeedSensorsGiveTheirSpeedsInRadPerSecond) {
  this->template receive<can::SPD_PrimarySpeed>(1, primary_speed(1850.75));
  expect_decoded(this->signals(), primary_speed(1850.75));
  this->template receive<can::SPD_OutputSpeed>(2, output_speed(-420.5));  // rolling back
  expect_decoded(this->signals(), output_speed(-420.5));
  this->template receive<can::SPD_FlywheelSpeed>(3, flywheel_speed(5432.5));
  expect_decoded(this->signals(), flywheel_speed(5432.5));
  // Each speed went to its own signal: the others kept theirs.
  expect_rad_s(this->signals().w_p_rad_s, 1850.75);
  expect_rad_s(this->signals().w_l_rad_s, -420.5);
  this->template receive<can::SPD_PrimarySpeed>(11, primary_speed(3200.25));
  this->template receive<can::SPD_OutputSpeed>(12, output_speed(1010.0));
  this->template receive<can::SPD_FlywheelSpeed>(13, flywheel_speed(-250.5));
  expect_rad_s(this->signals().w_p_rad_s, 3200.25);
  expect_rad_s(this->signals().w_l_rad_s, 1010.0);
  expect_rad_s(this->signals().w_f_measured_rad_s, -250.5);
}

TYPED_TEST(ReceiveStageTest, DriverControlsGiveSelectorSwitchesAndBrake) {
  this->template receive<can::DRV_DriverControls>(1, driver_controls_a());
  expect_decoded(this->signals(), driver_controls_a());
  this->template receive<can::DRV_DriverControls>(11, driver_controls_b());
  expect_decoded(this->signals(), driver_controls_b());
  for (unsigned position = 0; position <= 4U; ++position) {  // Park, Reverse, ..., Manual
    this->template receive<can::DRV_DriverControls>(21 + 10 * position, driver_controls(position));
    expect_decoded(this->signals(), driver_controls(position));
  }
}

// ---- Invalid contents of intact frames -----------------------------------------------------

// Engaged and neutral at once, or a gear the box does not have: the report is accepted (the
// sender is alive) but invalid, and the last valid gear stands.
TYPED_TEST(ReceiveStageTest, AnInvalidGearReportKeepsTheLastValidGear) {
  this->template receive<can::GEA_GearStatus>(1, gear_status(3, false));
  ASSERT_EQ(this->signals().engaged_gear, 3);
  ASSERT_TRUE(this->signals().gear_report_valid);

  this->template receive<can::GEA_GearStatus>(6, gear_status(2, true));  // engaged and neutral
  EXPECT_EQ(this->signals().engaged_gear, 3);
  EXPECT_FALSE(this->signals().gear_report_valid);

  this->template receive<can::GEA_GearStatus>(11, gear_status(4, false));
  EXPECT_EQ(this->signals().engaged_gear, 4);
  EXPECT_TRUE(this->signals().gear_report_valid);

  for (const int gear : {kGearCount + 1, 7, 15}) {  // 6: the DBC's Reverse; 15: NotAvailable
    this->template receive<can::GEA_GearStatus>(11 + 5 * gear, gear_status(gear, false));
    EXPECT_EQ(this->signals().engaged_gear, 4) << "gear " << gear;
    EXPECT_FALSE(this->signals().gear_report_valid) << "gear " << gear;
  }
  // Neutral reported with no gear: valid again.
  this->template receive<can::GEA_GearStatus>(100, gear_status(0, true));
  EXPECT_EQ(this->signals().engaged_gear, 0);
  EXPECT_TRUE(this->signals().gear_report_valid);
}

// Park..Manual are the selector's positions; 5 and 6 are none, 7 is NotAvailable.
TYPED_TEST(ReceiveStageTest, ASelectorPositionAboveManualIsUnknown) {
  std::int64_t ms = 1;
  for (const unsigned position : {5U, 6U, 7U}) {
    this->template receive<can::DRV_DriverControls>(ms, driver_controls(3));  // Drive
    ASSERT_EQ(this->signals().selector, Selector::drive);
    this->template receive<can::DRV_DriverControls>(ms + 10, driver_controls(position));
    EXPECT_EQ(this->signals().selector, Selector::unknown) << "position " << position;
    ms += 20;
  }
}

// Valid (0) and Degraded (1) are usable readings, Invalid (2) and NotAvailable (3) not; the
// speed is taken either way.
TYPED_TEST(ReceiveStageTest, ASpeedIsValidOnlyWithQualityValidOrDegraded) {
  std::int64_t ms = 1;
  for (const unsigned quality : {0U, 2U, 1U, 3U, 0U}) {
    const bool usable = quality <= 1U;
    this->template receive<can::SPD_PrimarySpeed>(ms, primary_speed(1000.0 + quality, quality));
    this->template receive<can::SPD_OutputSpeed>(ms + 1, output_speed(400.0 + quality, quality));
    this->template receive<can::SPD_FlywheelSpeed>(ms + 2,
                                                   flywheel_speed(3000.0 + quality, quality));
    EXPECT_EQ(this->signals().primary_speed_valid, usable) << "quality " << quality;
    EXPECT_EQ(this->signals().output_speed_valid, usable) << "quality " << quality;
    EXPECT_EQ(this->signals().flywheel_speed_valid, usable) << "quality " << quality;
    expect_rad_s(this->signals().w_p_rad_s, 1000.0 + quality);
    expect_rad_s(this->signals().w_l_rad_s, 400.0 + quality);
    expect_rad_s(this->signals().w_f_measured_rad_s, 3000.0 + quality);
    ms += 10;
  }
}

// ---- Refused frames ----------------------------------------------------------------------

// A corrupted frame (CRC byte or a data bit) or a frame of the wrong length, of every message:
// refused, no signal changes, no fresh bit; the frame in sequence after them is taken.
TYPED_TEST(ReceiveStageTest, ABadCrcOrAWrongLengthIsRefused) {
  this->step(kT0Ns + kMs, this->all_frames());
  const VehicleSignals<TypeParam> before = this->signals();

  // The second set of values, so that a frame let through would show.
  std::vector<hal::CanFrame> good = {
      this->template frame<can::ECU_EngineData>(engine_data_b()),
      this->template frame<can::ECU_EngineStatus>(engine_status_b()),
      this->template frame<can::CLU_ClutchStatus>(clutch_status_b()),
      this->template frame<can::GEA_GearStatus>(gear_status_b()),
      this->template frame<can::SPD_PrimarySpeed>(primary_speed(3333.25, 2)),
      this->template frame<can::SPD_OutputSpeed>(output_speed(777.75, 2)),
      this->template frame<can::SPD_FlywheelSpeed>(flywheel_speed(-1111.5, 2)),
      this->template frame<can::DRV_DriverControls>(driver_controls_b()),
  };
  std::int64_t now = kT0Ns + 2 * kMs;
  for (hal::CanFrame& frame : good) {
    hal::CanFrame bad_crc = frame;
    bad_crc.data[0] ^= 0x5AU;  // the CRC byte of every message of the contract
    hal::CanFrame bad_data = frame;
    bad_data.data[frame.length - 1U] ^= 0x10U;  // a data bit
    hal::CanFrame shorter = frame;
    --shorter.length;
    hal::CanFrame longer = frame;
    ++longer.length;
    for (const hal::CanFrame& bad : {bad_crc, bad_data, shorter, longer}) {
      const Reception& r = this->step(now, bad);
      EXPECT_EQ(r.fresh_bits, 0U) << "id 0x" << std::hex << frame.id;
      expect_unchanged(this->signals(), before);
      now += 1;  // a nanosecond: every message stays in time
    }
  }
  for (const RxMessage which : kAllMessages) {
    const RxCounters& counters = this->stage_.supervisor(which).counters();
    EXPECT_EQ(counters.bad_crc, 2U);
    EXPECT_EQ(counters.wrong_length, 2U);
    EXPECT_EQ(counters.accepted, 1U);
  }
  // The frames themselves, intact, are taken: the refused copies spent no alive counter.
  const Reception& r = this->step(now, good);
  EXPECT_EQ(r.fresh_bits, kAllRxMessages);
  expect_decoded(this->signals(), engine_data_b());
  expect_decoded(this->signals(), driver_controls_b());
}

// An intact frame with a value outside its DBC range (a pedal at 100.1 %, a clutch position
// at 102.375 %): refused like a corrupted one.
TYPED_TEST(ReceiveStageTest, AValueOutsideItsDbcRangeIsRefused) {
  this->step(kT0Ns + kMs, this->all_frames());
  const VehicleSignals<TypeParam> before = this->signals();

  can::ECU_EngineStatus::Raw status{};
  status.AcceleratorPedal_pct = 1001U;  // 100.1 %
  status.EngineFaultState = 0U;
  const Reception& r1 =
      this->step(kT0Ns + 2 * kMs, this->template raw_frame<can::ECU_EngineStatus>(status));
  EXPECT_EQ(r1.fresh_bits, 0U);
  expect_unchanged(this->signals(), before);
  EXPECT_EQ(this->stage_.supervisor(RxMessage::engine_status).counters().out_of_range, 1U);

  can::CLU_ClutchStatus::Raw clutch{};
  clutch.ClutchPosition_pct = 4095U;  // 102.375 %
  clutch.ClutchCapacityMeasured_Nm = 100U;
  const Reception& r2 =
      this->step(kT0Ns + 3 * kMs, this->template raw_frame<can::CLU_ClutchStatus>(clutch));
  EXPECT_EQ(r2.fresh_bits, 0U);
  expect_unchanged(this->signals(), before);
  EXPECT_EQ(this->stage_.supervisor(RxMessage::clutch_status).counters().out_of_range, 1U);

  // At the DBC's limit the value is taken.
  status.AcceleratorPedal_pct = 1000U;  // 100 %
  const Reception& r3 =
      this->step(kT0Ns + 4 * kMs, this->template raw_frame<can::ECU_EngineStatus>(status));
  EXPECT_EQ(r3.fresh_bits, bit_of(RxMessage::engine_status));
  EXPECT_EQ(to_double(this->signals().pedal), to_double(from_double<TypeParam>(1.0)));
}

// Remote and FD frames with a contract identifier are no frames of the contract: refused
// (malformed), not decoded, and not counted as foreign.
TEST_F(ReceiveStageSupervisionTest, RemoteAndFdFramesWithAContractIdAreRefused) {
  step(kT0Ns + kMs, frame_of(RxMessage::engine_data));
  const VehicleSignals<double> before = signals();
  hal::CanFrame fd = frame<can::ECU_EngineData>(engine_data_b());
  fd.set(hal::CanFlag::kFd);
  hal::CanFrame remote = frame<can::ECU_EngineData>(engine_data_b());
  remote.set(hal::CanFlag::kRtr);
  const Reception& r = step(kT0Ns + 2 * kMs, {fd, remote});
  EXPECT_EQ(r.fresh_bits, 0U);
  expect_unchanged(signals(), before);
  EXPECT_EQ(stage_.supervisor(RxMessage::engine_data).counters().malformed, 2U);
  EXPECT_EQ(stage_.foreign_frames(), 0U);
}

// ---- Fresh, ok, timeouts -------------------------------------------------------------------

// A frame sets its own message's fresh bit, and only in its step.
TEST_F(ReceiveStageSupervisionTest, EachFrameSetsExactlyItsFreshBitForThatStepOnly) {
  std::int64_t now = kT0Ns;
  for (const RxMessage which : kAllMessages) {
    now += kMs;
    const Reception& r = step(now, frame_of(which));
    EXPECT_EQ(r.fresh_bits, bit_of(which));
    EXPECT_TRUE(r.fresh(which));
    now += kMs;
    EXPECT_EQ(step(now).fresh_bits, 0U);
    EXPECT_FALSE(stage_.reception().fresh(which));
  }
  // Every message in one step: all fresh together, and none in the next.
  EXPECT_EQ(step(now + kMs, all_frames()).fresh_bits, kAllRxMessages);
  EXPECT_EQ(step(now + 2 * kMs).fresh_bits, 0U);
}

// Ok from the first accepted frame; a message not received for more than three of its cycles
// has timed out (RxSupervisor: now > last accepted + 3 cycles) and its ok bit clears; the
// next frame brings it back.
TEST_F(ReceiveStageSupervisionTest, OkFromTheFirstFrameUntilThreeCyclesWithoutOne) {
  for (const RxMessage which : kAllMessages) {
    restart(kAllRxMessages);
    const std::int64_t timeout_ns = 3 * cycle_ns(which);
    EXPECT_EQ(step(kT0Ns + kMs).ok_bits, 0U) << "nothing received yet";
    const std::int64_t t1 = kT0Ns + 2 * kMs;
    EXPECT_EQ(step(t1, frame_of(which)).ok_bits, bit_of(which));
    EXPECT_EQ(step(t1 + timeout_ns).ok_bits, bit_of(which)) << "at the timeout: still in time";
    EXPECT_EQ(step(t1 + timeout_ns + 1).ok_bits, 0U) << "a nanosecond later: timed out";
    EXPECT_TRUE(stage_.supervisor(which).timed_out());
    EXPECT_EQ(stage_.supervisor(which).counters().timeouts, 1U);
    const std::int64_t t2 = t1 + timeout_ns + kMs;
    const Reception& r = step(t2, frame_of(which));
    EXPECT_TRUE(r.ok(which));
    EXPECT_TRUE(r.usable(which));
    // On its cycle it stays ok for good.
    for (std::int64_t t = t2 + cycle_ns(which); t < t2 + 20 * cycle_ns(which);
         t += cycle_ns(which)) {
      EXPECT_EQ(step(t, frame_of(which)).ok_bits, bit_of(which));
    }
  }
}

// Each message times out on its own cycle: 15 ms for the 5-ms messages, 30 ms for the 10-ms.
TEST_F(ReceiveStageSupervisionTest, EachMessageTimesOutOnItsOwnCycle) {
  const std::int64_t t1 = kT0Ns + kMs;
  ASSERT_EQ(step(t1, all_frames()).ok_bits, kAllRxMessages);
  std::uint32_t five_ms_messages = 0;
  for (const RxMessage which : kAllMessages) {
    if (cycle_ns(which) == 5 * kMs) five_ms_messages |= bit_of(which);
  }
  ASSERT_NE(five_ms_messages, 0U);
  ASSERT_NE(five_ms_messages, kAllRxMessages);
  EXPECT_EQ(step(t1 + 15 * kMs).ok_bits, kAllRxMessages);
  EXPECT_EQ(step(t1 + 15 * kMs + 1).ok_bits, kAllRxMessages & ~five_ms_messages);
  EXPECT_EQ(step(t1 + 30 * kMs).ok_bits, kAllRxMessages & ~five_ms_messages);
  EXPECT_EQ(step(t1 + 30 * kMs + 1).ok_bits, 0U);
}

// Init ends once every required message (the constructor's bits) was received once: a car
// without the planetary has no flywheel speed sensor and does not wait for it.
TEST_F(ReceiveStageSupervisionTest, RequiredReceivedOnceWhenEveryRequiredMessageWasReceived) {
  const std::uint32_t without_flywheel = kAllRxMessages & ~bit_of(RxMessage::flywheel_speed);
  restart(without_flywheel);
  std::int64_t now = kT0Ns;
  std::uint32_t received = 0;
  for (const RxMessage which : kAllMessages) {
    if (which == RxMessage::flywheel_speed) continue;
    EXPECT_FALSE(step(now += kMs).required_received_once) << "missing " << bit_of(which);
    received |= bit_of(which);
    const Reception& r = step(now += kMs, frame_of(which));
    EXPECT_EQ(r.required_received_once, received == without_flywheel);
  }
  EXPECT_TRUE(stage_.reception().required_received_once);
  // Once received, always: it stays after every message has timed out.
  const Reception& later = step(now + 1000 * kMs);
  EXPECT_EQ(later.ok_bits, 0U);
  EXPECT_TRUE(later.required_received_once);

  // The default stage needs all eight: the same seven are not enough.
  restart(kAllRxMessages);
  std::vector<hal::CanFrame> seven;
  for (const RxMessage which : kAllMessages) {
    if (which != RxMessage::flywheel_speed) seven.push_back(frame_of(which));
  }
  EXPECT_FALSE(step(kT0Ns + kMs, seven).required_received_once);
  EXPECT_TRUE(step(kT0Ns + 2 * kMs, frame_of(RxMessage::flywheel_speed)).required_received_once);
  // The default constructor's stage is the same.
  ReceiveStage<double> by_default{};
  by_default.start(kT0Ns);
  EXPECT_FALSE(by_default.run(kT0Ns + kMs, seven).required_received_once);
}

// ---- Foreign frames ------------------------------------------------------------------------

// Extended frames (even with a contract identifier) and standard identifiers outside the RX
// set (our own TX echoed, other nodes) are counted and read no further: no signal, no bit, no
// supervisor judges them (the alive counter is not spent).
TEST_F(ReceiveStageSupervisionTest, ExtendedAndUnknownFramesAreCountedAndChangeNothing) {
  step(kT0Ns + kMs, all_frames());
  const VehicleSignals<double> before = signals();
  const std::uint32_t ok_before = stage_.reception().ok_bits;

  const hal::CanFrame good = frame<can::ECU_EngineData>(engine_data_b());
  hal::CanFrame extended = good;
  extended.set(hal::CanFlag::kExtended);
  hal::CanFrame own_tx = good;
  own_tx.id = can::TCU_ClutchCommand::kFrameId;
  hal::CanFrame other = good;
  other.id = 0x7FFU;
  hal::CanFrame next_to_ours = good;
  next_to_ours.id = can::ECU_EngineData::kFrameId + 1U;
  const Reception& r = step(kT0Ns + 2 * kMs, {extended, own_tx, other, next_to_ours});
  EXPECT_EQ(stage_.foreign_frames(), 4U);
  EXPECT_EQ(r.fresh_bits, 0U);
  EXPECT_EQ(r.ok_bits, ok_before);
  expect_unchanged(signals(), before);
  const RxCounters& counters = stage_.supervisor(RxMessage::engine_data).counters();
  EXPECT_EQ(counters.accepted, 1U);
  EXPECT_EQ(counters.malformed, 0U);

  // The standard frame itself is taken: its counter is the next in sequence.
  EXPECT_EQ(step(kT0Ns + 3 * kMs, good).fresh_bits, bit_of(RxMessage::engine_data));
  expect_decoded(signals(), engine_data_b());
  EXPECT_EQ(stage_.foreign_frames(), 4U);
}

// ---- The bus state -------------------------------------------------------------------------

// Bus-off (the controller's error frame): nothing is usable at once, whatever the timeouts say,
// while ok keeps reporting the messages' own state; the restart ends it. Error frames are
// neither foreign nor data.
TEST_F(ReceiveStageSupervisionTest, BusOffMakesNothingUsableWhileOkKeepsItsValue) {
  const std::int64_t t1 = kT0Ns + kMs;
  const std::uint32_t some = bit_of(RxMessage::engine_data) | bit_of(RxMessage::gear_status) |
                             bit_of(RxMessage::driver_controls);
  Reception r = step(
      t1, frames_of({RxMessage::engine_data, RxMessage::gear_status, RxMessage::driver_controls}));
  ASSERT_EQ(r.ok_bits, some);
  EXPECT_EQ(r.usable_bits, r.ok_bits);
  EXPECT_FALSE(r.bus_off);
  const VehicleSignals<double> before = signals();

  r = step(t1 + kMs, error_frame(hal::can_error::kBusOff));
  EXPECT_TRUE(r.bus_off);
  EXPECT_EQ(r.usable_bits, 0U);
  EXPECT_EQ(r.ok_bits, some);
  EXPECT_TRUE(r.ok(RxMessage::engine_data));
  EXPECT_FALSE(r.usable(RxMessage::engine_data));
  EXPECT_EQ(stage_.bus_state().state(), hal::BusState::kBusOff);
  EXPECT_EQ(stage_.foreign_frames(), 0U);
  expect_unchanged(signals(), before);

  // Still off in the next steps without error frames; ok follows the timeouts meanwhile.
  r = step(t1 + 2 * kMs);
  EXPECT_TRUE(r.bus_off);
  EXPECT_EQ(r.usable_bits, 0U);
  EXPECT_EQ(r.ok_bits, some);
  r = step(t1 + 15 * kMs + 1);  // the 5-ms messages timed out, driver controls (10 ms) not
  EXPECT_EQ(r.ok_bits, bit_of(RxMessage::driver_controls));
  EXPECT_EQ(r.usable_bits, 0U);

  // The restart: usable is ok again.
  r = step(t1 + 16 * kMs, frames_of({RxMessage::engine_data}));
  EXPECT_TRUE(r.bus_off) << "a frame is no restart";
  r = step(t1 + 17 * kMs, error_frame(hal::can_error::kRestarted));
  EXPECT_FALSE(r.bus_off);
  EXPECT_EQ(r.ok_bits, bit_of(RxMessage::engine_data) | bit_of(RxMessage::driver_controls));
  EXPECT_EQ(r.usable_bits, r.ok_bits);
}

// Error-warning and error-passive are no loss: usable is ok.
TEST_F(ReceiveStageSupervisionTest, UsableIsOkUnlessTheBusIsOff) {
  const std::int64_t t1 = kT0Ns + kMs;
  Reception r = step(t1, frames_of({RxMessage::clutch_status, RxMessage::output_speed}));
  EXPECT_EQ(r.usable_bits, r.ok_bits);
  r = step(t1 + kMs, error_frame(hal::can_error::kController, hal::can_error::kCtrlTxWarning));
  EXPECT_EQ(stage_.bus_state().state(), hal::BusState::kErrorWarning);
  EXPECT_FALSE(r.bus_off);
  EXPECT_NE(r.ok_bits, 0U);
  EXPECT_EQ(r.usable_bits, r.ok_bits);
  r = step(t1 + 2 * kMs, error_frame(hal::can_error::kController, hal::can_error::kCtrlRxPassive));
  EXPECT_EQ(stage_.bus_state().state(), hal::BusState::kErrorPassive);
  EXPECT_FALSE(r.bus_off);
  EXPECT_EQ(r.usable_bits, r.ok_bits);
  for (const RxMessage which : kAllMessages)
    EXPECT_EQ(r.usable(which), r.ok(which));
  // And as the messages time out one by one (clutch 5 ms, output speed 10 ms).
  r = step(t1 + 15 * kMs + 1);
  EXPECT_EQ(r.ok_bits, bit_of(RxMessage::output_speed));
  EXPECT_EQ(r.usable_bits, r.ok_bits);
  r = step(t1 + 30 * kMs + 1);
  EXPECT_EQ(r.ok_bits, 0U);
  EXPECT_EQ(r.usable_bits, 0U);
}

}  // namespace
}  // namespace flyshift::firmware
