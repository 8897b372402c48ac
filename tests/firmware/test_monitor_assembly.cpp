// MonitorAssembly (tcu/monitor_assembly.hpp): the safety monitor's inputs from a step's
// reception, signals, speed plausibility verdict and the other units' evidence. Each message
// counts only while usable (received, in time, the bus on) and its own validity bits say so;
// a gear actuator that timed out stays faulty; an E2E error names a lost ECU_EngineData only;
// the selector is judged against the vehicle speed. For double, float and Q40_24.
#include <gtest/gtest.h>

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/tcu/monitor_assembly.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::next_below;
using test::ScalarName;

// Every message usable, every signal valid, the car in Drive at 36 rad/s of output speed.
template <typename Scalar>
VehicleSignals<Scalar> healthy_signals() {
  VehicleSignals<Scalar> s{};
  s.engine_speed_valid = true;
  s.engine_fault_state = 0;
  s.primary_speed_valid = true;
  s.output_speed_valid = true;
  s.flywheel_speed_valid = true;
  s.gear_report_valid = true;
  s.engaged_gear = 2;
  s.selector = Selector::drive;
  s.w_l_rad_s = from_double<Scalar>(36.0);
  return s;
}

Reception all_usable() {
  Reception r{};
  r.ok_bits = kAllRxMessages;
  r.usable_bits = kAllRxMessages;
  r.required_received_once = true;
  return r;
}

Reception without(RxMessage which) {
  Reception r = all_usable();
  r.ok_bits &= ~bit_of(which);
  r.usable_bits &= ~bit_of(which);
  return r;
}

template <typename Scalar>
class MonitorAssemblyTest : public ::testing::Test {
 protected:
  MonitorInputs run() { return assembly_.run(s_, reception_, speeds_, evidence_, calibration_); }

  MonitorAssembly<Scalar> assembly_{};
  Calibration<Scalar> calibration_{};
  VehicleSignals<Scalar> s_ = healthy_signals<Scalar>();
  Reception reception_ = all_usable();
  SpeedPlausibilityVerdict speeds_{};
  MonitorEvidence evidence_{};
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(MonitorAssemblyTest, Scalars, ScalarName);

TYPED_TEST(MonitorAssemblyTest, AHealthyCarGivesEveryInputGood) {
  const MonitorInputs m = this->run();
  EXPECT_TRUE(m.calibration_valid);
  EXPECT_FALSE(m.sequencer_safe_state);
  EXPECT_FALSE(m.shift_aborted);
  EXPECT_TRUE(m.all_received_once);
  EXPECT_TRUE(m.engine_data_ok);
  EXPECT_TRUE(m.engine_status_ok);
  EXPECT_FALSE(m.engine_degraded);
  EXPECT_TRUE(m.clutch_status_ok);
  EXPECT_TRUE(m.gear_status_ok);
  EXPECT_TRUE(m.output_speed_ok);
  EXPECT_TRUE(m.primary_speed_ok);
  EXPECT_TRUE(m.flywheel_speed_ok);
  EXPECT_TRUE(m.speeds_plausible);
  EXPECT_TRUE(m.output_speed_plausible);
  EXPECT_TRUE(m.driver_controls_ok);
  EXPECT_TRUE(m.selector_plausible);
  EXPECT_FALSE(m.clutch_fault);
  EXPECT_FALSE(m.gear_fault);
  EXPECT_FALSE(m.gear_engage_timeout);
  EXPECT_FALSE(m.observer_fault);
  EXPECT_FALSE(m.ecu_e2e_errors);
  EXPECT_FALSE(m.step_timing_fault);
  EXPECT_TRUE(this->assembly_.selector_plausible());
}

TYPED_TEST(MonitorAssemblyTest, EachLostMessageClearsItsOwnInputOnly) {
  struct Case {
    RxMessage message;
    bool MonitorInputs::*input;
  };
  const Case cases[] = {
      {RxMessage::engine_data, &MonitorInputs::engine_data_ok},
      {RxMessage::engine_status, &MonitorInputs::engine_status_ok},
      {RxMessage::clutch_status, &MonitorInputs::clutch_status_ok},
      {RxMessage::gear_status, &MonitorInputs::gear_status_ok},
      {RxMessage::primary_speed, &MonitorInputs::primary_speed_ok},
      {RxMessage::output_speed, &MonitorInputs::output_speed_ok},
      {RxMessage::flywheel_speed, &MonitorInputs::flywheel_speed_ok},
      {RxMessage::driver_controls, &MonitorInputs::driver_controls_ok},
  };
  for (const Case& lost : cases) {
    this->reception_ = without(lost.message);
    const MonitorInputs m = this->run();
    for (const Case& other : cases) {
      EXPECT_EQ(m.*other.input, other.message != lost.message)
          << "message " << static_cast<int>(lost.message) << " lost, input of message "
          << static_cast<int>(other.message);
    }
  }
}

TYPED_TEST(MonitorAssemblyTest, ASignalsOwnValidityBitCounts) {
  struct Case {
    bool VehicleSignals<TypeParam>::*valid;
    bool MonitorInputs::*input;
  };
  const Case cases[] = {
      {&VehicleSignals<TypeParam>::engine_speed_valid, &MonitorInputs::engine_data_ok},
      {&VehicleSignals<TypeParam>::gear_report_valid, &MonitorInputs::gear_status_ok},
      {&VehicleSignals<TypeParam>::output_speed_valid, &MonitorInputs::output_speed_ok},
      {&VehicleSignals<TypeParam>::primary_speed_valid, &MonitorInputs::primary_speed_ok},
      {&VehicleSignals<TypeParam>::flywheel_speed_valid, &MonitorInputs::flywheel_speed_ok},
  };
  for (const Case& c : cases) {
    this->s_ = healthy_signals<TypeParam>();
    this->s_.*c.valid = false;
    EXPECT_FALSE(this->run().*c.input);
    this->s_.*c.valid = true;
    EXPECT_TRUE(this->run().*c.input);
  }
}

TYPED_TEST(MonitorAssemblyTest, BusOffLosesEveryMessageAtOnce) {
  // Bus-off: the supervisors still say "ok" (no timeout yet), the usable bits are clear.
  this->reception_.usable_bits = 0;
  this->reception_.bus_off = true;
  this->evidence_.engine_e2e_error_recent = true;
  const MonitorInputs m = this->run();
  EXPECT_FALSE(m.engine_data_ok);
  EXPECT_FALSE(m.engine_status_ok);
  EXPECT_FALSE(m.clutch_status_ok);
  EXPECT_FALSE(m.gear_status_ok);
  EXPECT_FALSE(m.primary_speed_ok);
  EXPECT_FALSE(m.output_speed_ok);
  EXPECT_FALSE(m.flywheel_speed_ok);
  EXPECT_FALSE(m.driver_controls_ok);
  // ECU_EngineData itself is not missing: an E2E error is not the reason for the loss.
  EXPECT_FALSE(m.ecu_e2e_errors);
}

TYPED_TEST(MonitorAssemblyTest, ACarWithoutThePlanetaryNeedsNoFlywheelSpeed) {
  this->calibration_.has_planetary = false;
  this->reception_ = without(RxMessage::flywheel_speed);
  this->s_.flywheel_speed_valid = false;
  EXPECT_TRUE(this->run().flywheel_speed_ok);
}

TYPED_TEST(MonitorAssemblyTest, EngineDegradedFromFaultState2To6) {
  for (std::uint8_t state = 0; state <= 7; ++state) {
    this->s_.engine_fault_state = state;
    EXPECT_EQ(this->run().engine_degraded, state >= 2 && state <= 6) << int{state};
  }
}

TYPED_TEST(MonitorAssemblyTest, SpeedPlausibilityVerdictsMapToTwoInputs) {
  bool SpeedPlausibilityVerdict::*const others[] = {&SpeedPlausibilityVerdict::primary_implausible,
                                                    &SpeedPlausibilityVerdict::flywheel_implausible,
                                                    &SpeedPlausibilityVerdict::unattributed};
  for (bool SpeedPlausibilityVerdict::*verdict : others) {
    this->speeds_ = SpeedPlausibilityVerdict{};
    this->speeds_.*verdict = true;
    const MonitorInputs m = this->run();
    EXPECT_FALSE(m.speeds_plausible);
    EXPECT_TRUE(m.output_speed_plausible);
  }
  this->speeds_ = SpeedPlausibilityVerdict{};
  this->speeds_.output_implausible = true;
  const MonitorInputs m = this->run();
  EXPECT_TRUE(m.speeds_plausible);
  EXPECT_FALSE(m.output_speed_plausible);
}

TYPED_TEST(MonitorAssemblyTest, EvidencePassesThrough) {
  this->evidence_.calibration_valid = false;
  this->evidence_.sequencer_safe_state = true;
  this->evidence_.observer_diverged = true;
  this->evidence_.step_timing_fault = true;
  this->evidence_.last_abort = AbortCause::clutch_engage_timeout;
  this->reception_.required_received_once = false;
  const MonitorInputs m = this->run();
  EXPECT_FALSE(m.calibration_valid);
  EXPECT_TRUE(m.sequencer_safe_state);
  EXPECT_TRUE(m.observer_fault);
  EXPECT_TRUE(m.step_timing_fault);
  EXPECT_TRUE(m.shift_aborted);
  EXPECT_FALSE(m.all_received_once);
}

TYPED_TEST(MonitorAssemblyTest, TheClutchIsFaultyReportedOrTrackedSo) {
  this->s_.clutch_fault = true;
  EXPECT_TRUE(this->run().clutch_fault);
  this->s_.clutch_fault = false;
  this->evidence_.clutch_tracking_fault = true;
  EXPECT_TRUE(this->run().clutch_fault);
  this->evidence_.clutch_tracking_fault = false;
  EXPECT_FALSE(this->run().clutch_fault);
}

TYPED_TEST(MonitorAssemblyTest, AGearActuatorTimeoutIsLatched) {
  for (const AbortCause cause : {AbortCause::neutral_timeout, AbortCause::gear_engage_timeout}) {
    MonitorAssembly<TypeParam> assembly{};
    this->evidence_.last_abort = cause;
    MonitorInputs m = assembly.run(this->s_, this->reception_, this->speeds_, this->evidence_,
                                   this->calibration_);
    EXPECT_TRUE(m.gear_fault);
    EXPECT_TRUE(m.gear_engage_timeout);
    EXPECT_TRUE(assembly.gear_actuator_timeout());
    // The next shift clears the abort cause; the actuator stays faulty until a restart.
    this->evidence_.last_abort = AbortCause::none;
    m = assembly.run(this->s_, this->reception_, this->speeds_, this->evidence_,
                     this->calibration_);
    EXPECT_TRUE(m.gear_fault);
    EXPECT_TRUE(m.gear_engage_timeout);
    assembly = MonitorAssembly<TypeParam>{};
    m = assembly.run(this->s_, this->reception_, this->speeds_, this->evidence_,
                     this->calibration_);
    EXPECT_FALSE(m.gear_fault);
  }
}

TYPED_TEST(MonitorAssemblyTest, OtherAbortsAreNoGearActuatorFault) {
  for (const AbortCause cause : {AbortCause::release_timeout, AbortCause::clutch_engage_timeout,
                                 AbortCause::shift_timeout, AbortCause::feedback_lost}) {
    MonitorAssembly<TypeParam> assembly{};
    this->evidence_.last_abort = cause;
    const MonitorInputs m = assembly.run(this->s_, this->reception_, this->speeds_, this->evidence_,
                                         this->calibration_);
    EXPECT_FALSE(m.gear_fault) << static_cast<int>(cause);
    EXPECT_FALSE(m.gear_engage_timeout);
    EXPECT_TRUE(m.shift_aborted);
  }
}

TYPED_TEST(MonitorAssemblyTest, TheActuatorsOwnGearFaultIsNoTimeout) {
  this->s_.gear_fault = true;
  const MonitorInputs m = this->run();
  EXPECT_TRUE(m.gear_fault);
  EXPECT_FALSE(m.gear_engage_timeout);
}

TYPED_TEST(MonitorAssemblyTest, AnE2eErrorCountsOnlyWhileEngineDataIsLost) {
  this->evidence_.engine_e2e_error_recent = true;
  EXPECT_FALSE(this->run().ecu_e2e_errors);  // received in time: the error is history
  this->reception_ = without(RxMessage::engine_data);
  EXPECT_TRUE(this->run().ecu_e2e_errors);
  this->evidence_.engine_e2e_error_recent = false;
  EXPECT_FALSE(this->run().ecu_e2e_errors);  // lost, but not for E2E errors
}

TYPED_TEST(MonitorAssemblyTest, VehicleSpeedFromTheOutputShaft) {
  static_cast<void>(this->run());
  const TypeParam expected = this->s_.w_l_rad_s * this->calibration_.wheel_radius_m /
                             this->calibration_.final_drive_ratio * from_double<TypeParam>(3.6);
  EXPECT_EQ(this->assembly_.v_kmh(), expected);
  EXPECT_NEAR(to_double(this->assembly_.v_kmh()), 36.0 * 0.3 / 3.5 * 3.6, 1e-3);
}

TYPED_TEST(MonitorAssemblyTest, AnUndefinedSelectorIsImplausible) {
  this->s_.selector = Selector::unknown;
  EXPECT_FALSE(this->run().selector_plausible);
  EXPECT_FALSE(this->assembly_.selector_plausible());
}

TYPED_TEST(MonitorAssemblyTest, ParkOrReverseAtSpeedIsImplausibleFromTheThresholdOn) {
  for (const Selector selector : {Selector::park, Selector::reverse}) {
    for (const double sign : {1.0, -1.0}) {  // rolling forwards or backwards
      this->s_.selector = selector;
      this->s_.w_l_rad_s = from_double<TypeParam>(sign * 36.0);
      static_cast<void>(this->run());
      const TypeParam speed = abs_of(this->assembly_.v_kmh());
      // At exactly the threshold: obeyed; beyond it by the finest step: not.
      this->calibration_.selector_plausible_kmh = speed;
      EXPECT_TRUE(this->run().selector_plausible);
      this->calibration_.selector_plausible_kmh = next_below(speed);
      EXPECT_FALSE(this->run().selector_plausible)
          << static_cast<int>(selector) << " at " << to_double(speed) << " km/h";
    }
  }
}

TYPED_TEST(MonitorAssemblyTest, DriveNeutralAndManualArePlausibleAtAnySpeed) {
  this->calibration_.selector_plausible_kmh = from_double<TypeParam>(1.0);
  for (const Selector selector : {Selector::drive, Selector::neutral, Selector::manual}) {
    this->s_.selector = selector;
    EXPECT_TRUE(this->run().selector_plausible) << static_cast<int>(selector);
  }
}

TYPED_TEST(MonitorAssemblyTest, TheSelectorIsNotJudgedWithoutDriverControls) {
  this->s_.selector = Selector::unknown;
  this->reception_ = without(RxMessage::driver_controls);
  EXPECT_TRUE(this->run().selector_plausible);
}

}  // namespace
}  // namespace flyshift::firmware
