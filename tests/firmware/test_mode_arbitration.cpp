// ModeArbitration (tcu/mode_arbitration.hpp): the monitor's verdict on a step's inputs, the
// selector obeyed only while it is plausible and the driver controls are there, and what the
// mode lets the shift machine do (start shifts; use the feedback in LimpHome).
#include <gtest/gtest.h>

#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/tcu/mode_arbitration.hpp"

namespace flyshift::firmware {
namespace {

// Every input good: the monitor's Normal.
MonitorInputs healthy() {
  MonitorInputs m{};
  m.calibration_valid = true;
  m.all_received_once = true;
  m.engine_data_ok = true;
  m.engine_status_ok = true;
  m.clutch_status_ok = true;
  m.gear_status_ok = true;
  m.output_speed_ok = true;
  m.primary_speed_ok = true;
  m.flywheel_speed_ok = true;
  m.driver_controls_ok = true;
  return m;
}

// ModeArbitration::run is always_inline (with evaluate_safety, for the step's cost): called from
// one place here, its branches are counted once by the coverage report, not at every call.
[[gnu::noinline]] const Arbitration& arbitrate(ModeArbitration& arbitration,
                                               const MonitorInputs& monitor, Selector selector,
                                               bool gear_fault_reported) {
  return arbitration.run(monitor, selector, gear_fault_reported);
}

MonitorInputs limp_home_for_engine_data() {
  MonitorInputs m = healthy();
  m.engine_data_ok = false;
  return m;
}

TEST(ModeArbitration, TheVerdictIsTheMonitors) {
  ModeArbitration arbitration;
  MonitorInputs inputs[] = {healthy(), limp_home_for_engine_data(), healthy(), healthy(),
                            healthy()};
  inputs[2].primary_speed_ok = false;   // Degraded
  inputs[3].all_received_once = false;  // Init
  inputs[4].calibration_valid = false;  // SafeState
  const OperatingMode expected[] = {OperatingMode::normal, OperatingMode::limp_home,
                                    OperatingMode::degraded, OperatingMode::init,
                                    OperatingMode::safe_state};
  for (std::size_t k = 0; k < std::size(inputs); ++k) {
    const Arbitration& a = arbitrate(arbitration, inputs[k], Selector::drive, false);
    const MonitorOutputs verdict = evaluate_safety(inputs[k]);
    EXPECT_EQ(a.verdict.mode, expected[k]) << k;
    EXPECT_EQ(a.verdict.mode, verdict.mode);
    EXPECT_EQ(a.verdict.faults.active_code, verdict.faults.active_code);
    EXPECT_EQ(a.verdict.faults.count, verdict.faults.count);
    EXPECT_EQ(&arbitration.arbitration(), &a);
  }
}

TEST(ModeArbitration, ShiftsStartOnlyInNormalAndDegraded) {
  ModeArbitration arbitration;
  MonitorInputs degraded = healthy();
  degraded.engine_status_ok = false;
  MonitorInputs init = healthy();
  init.all_received_once = false;
  MonitorInputs safe = healthy();
  safe.sequencer_safe_state = true;
  EXPECT_TRUE(arbitrate(arbitration, healthy(), Selector::drive, false).shifts_allowed);
  EXPECT_TRUE(arbitrate(arbitration, degraded, Selector::drive, false).shifts_allowed);
  EXPECT_FALSE(
      arbitrate(arbitration, limp_home_for_engine_data(), Selector::drive, false).shifts_allowed);
  EXPECT_FALSE(arbitrate(arbitration, init, Selector::drive, false).shifts_allowed);
  EXPECT_FALSE(arbitrate(arbitration, safe, Selector::drive, false).shifts_allowed);
}

TEST(ModeArbitration, TheSelectorIsUnknownUntilReported) {
  ModeArbitration arbitration;
  MonitorInputs no_controls = healthy();
  no_controls.driver_controls_ok = false;
  const Arbitration& a = arbitrate(arbitration, no_controls, Selector::drive, false);
  EXPECT_EQ(a.selector, Selector::unknown);
  EXPECT_FALSE(a.drive_selected);
}

TEST(ModeArbitration, APlausibleSelectorIsObeyed) {
  ModeArbitration arbitration;
  for (const Selector selector :
       {Selector::park, Selector::reverse, Selector::neutral, Selector::drive, Selector::manual}) {
    const Arbitration& a = arbitrate(arbitration, healthy(), selector, false);
    EXPECT_EQ(a.selector, selector);
    EXPECT_EQ(a.drive_selected, selector == Selector::drive || selector == Selector::manual);
  }
}

TEST(ModeArbitration, AnImplausibleSelectorLeavesTheLastPlausibleOne) {
  ModeArbitration arbitration;
  static_cast<void>(arbitrate(arbitration, healthy(), Selector::drive, false));
  MonitorInputs implausible = healthy();
  implausible.selector_plausible = false;  // e.g. Park at speed
  const Arbitration& a = arbitrate(arbitration, implausible, Selector::park, false);
  EXPECT_EQ(a.selector, Selector::drive);
  EXPECT_TRUE(a.drive_selected);
}

TEST(ModeArbitration, LostDriverControlsLeaveTheLastSelector) {
  ModeArbitration arbitration;
  static_cast<void>(arbitrate(arbitration, healthy(), Selector::manual, false));
  MonitorInputs lost = healthy();
  lost.driver_controls_ok = false;
  // The signals keep the last frame's selector; even a different value is not obeyed.
  EXPECT_EQ(arbitrate(arbitration, lost, Selector::neutral, false).selector, Selector::manual);
  EXPECT_EQ(arbitrate(arbitration, healthy(), Selector::neutral, false).selector,
            Selector::neutral);
}

TEST(ModeArbitration, FeedbackIsUsableOutsideLimpHome) {
  ModeArbitration arbitration;
  MonitorInputs degraded = healthy();
  degraded.driver_controls_ok = false;
  EXPECT_TRUE(arbitrate(arbitration, healthy(), Selector::drive, true).feedback_ok);
  EXPECT_TRUE(arbitrate(arbitration, degraded, Selector::drive, true).feedback_ok);
}

TEST(ModeArbitration, InLimpHomeFeedbackNeedsEverySpeedAndActuatorReport) {
  ModeArbitration arbitration;
  // LimpHome for a gear actuator that timed out: everything else is there, the feedback is.
  MonitorInputs timed_out = healthy();
  timed_out.gear_fault = true;
  timed_out.gear_engage_timeout = true;
  const Arbitration& a = arbitrate(arbitration, timed_out, Selector::drive, false);
  ASSERT_EQ(a.verdict.mode, OperatingMode::limp_home);
  EXPECT_TRUE(a.feedback_ok);
  // The actuator's own fault report, each lost message and a fault of the clutch: not.
  EXPECT_FALSE(arbitrate(arbitration, timed_out, Selector::drive, true).feedback_ok);
  bool MonitorInputs::*const needed[] = {
      &MonitorInputs::engine_data_ok,         &MonitorInputs::clutch_status_ok,
      &MonitorInputs::gear_status_ok,         &MonitorInputs::output_speed_ok,
      &MonitorInputs::output_speed_plausible,
  };
  for (bool MonitorInputs::*input : needed) {
    MonitorInputs m = healthy();
    m.*input = false;
    const Arbitration& lost = arbitrate(arbitration, m, Selector::drive, false);
    ASSERT_EQ(lost.verdict.mode, OperatingMode::limp_home);
    EXPECT_FALSE(lost.feedback_ok);
  }
  MonitorInputs clutch = healthy();
  clutch.clutch_fault = true;
  EXPECT_FALSE(arbitrate(arbitration, clutch, Selector::drive, false).feedback_ok);
}

}  // namespace
}  // namespace flyshift::firmware
