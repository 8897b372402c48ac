// ShiftMachineStage (tcu/shift_machine_stage.hpp) as a specification, for each scalar the
// firmware is built with (double, float, Q40_24), against the stub driveline of the sequencer's
// tests (sequencer_rig.hpp) configured from the default calibration. What the stage adds to the
// scheduler and the sequencer, each tested on its own elsewhere: the paddles' rising edges;
// shifts allowed by the mode and the driver controls together; the sequencer kept still in
// Init and in its safe state in SafeState; the take-over of the car as reported on the first
// active step (locked or not, to the last bit of the engine speed and the clutch capacity);
// the sequencer's command and phase from before its step, for the output guard.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/shift_transitions.hpp"
#include "flyshift/firmware/tcu/mode_arbitration.hpp"
#include "flyshift/firmware/tcu/shift_machine_stage.hpp"
#include "flyshift/firmware/tcu/signal_conditioning.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "scalar_test_support.hpp"
#include "sequencer_rig.hpp"

namespace flyshift::firmware {
namespace {

using test::kMs;
using test::next_above;
using test::next_below;
using test::ScalarName;

template <typename Scalar>
class ShiftMachineStageTest : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }

  // Normal mode, Drive, every message there; gear II at 1500 rpm and 22 km/h with the pedal
  // released (the speed maps hold II there: up at 28, down at 14 km/h), the clutch locked at
  // its holding capacity.
  void SetUp() override {
    arbitration_.verdict.mode = OperatingMode::normal;
    arbitration_.selector = Selector::drive;
    arbitration_.drive_selected = true;
    arbitration_.shifts_allowed = true;
    arbitration_.feedback_ok = true;
    monitor_.all_received_once = true;
    monitor_.engine_data_ok = true;
    monitor_.engine_status_ok = true;
    monitor_.clutch_status_ok = true;
    monitor_.gear_status_ok = true;
    monitor_.output_speed_ok = true;
    monitor_.driver_controls_ok = true;
    signals_.T_driver_nm = s(100.0);
    signals_.T_e_nm = s(100.0);
    signals_.engine_speed_valid = true;
    signals_.output_speed_valid = true;
    signals_.clutch_capacity_nm = calibration_.clutch_hold_capacity_nm;
    conditioned_.clutch_capacity_nm = calibration_.clutch_hold_capacity_nm;
    configure();
    drive_at(2, 1500.0);
  }
  void configure() {
    model_.configure(calibration_);
    stage_.configure(calibration_);
  }
  // Gear `gear` engaged, the engine at `engine_rpm` and the output `slip_rpm` behind it
  // (w_e - tau w_l), as received and as conditioned.
  void drive_at(int gear, double engine_rpm, double slip_rpm = 0.0) {
    signals_.engaged_gear = gear;
    signals_.gear_neutral = gear == 0;
    signals_.w_e_rad_s = s(engine_rpm * kRadSPerRpm);
    const Scalar tau = gear >= 1 ? model_.gear_ratio(gear) : s(1.0);
    signals_.w_l_rad_s = (signals_.w_e_rad_s - s(slip_rpm * kRadSPerRpm)) / tau;
    conditioned_.w_e_rad_s = signals_.w_e_rad_s;
    conditioned_.w_l_rad_s = signals_.w_l_rad_s;
  }
  // Manual mode in gear II at 3000 rpm: a paddle up asks for III (1909 rpm there, above the
  // lugging 1100), a paddle down for I (5318 rpm, below the over-rev 5800).
  void manual_in_second() {
    arbitration_.selector = Selector::manual;
    drive_at(2, 3000.0);
  }
  // The reported clutch capacity (the take-over reads it; the conditioned one it must not).
  void report_capacity(Scalar capacity_nm) {
    signals_.clutch_capacity_nm = capacity_nm;
    conditioned_.clutch_capacity_nm = s(0.0);
  }

  const ShiftStep<Scalar>& run(OperatingMode mode = OperatingMode::normal) {
    now_ns_ += kMs;
    arbitration_.verdict.mode = mode;
    return stage_.run(now_ns_, arbitration_, monitor_, signals_, conditioned_, v_kmh_, grade_pct_,
                      model_, calibration_);
  }
  int target(OperatingMode mode = OperatingMode::normal) { return run(mode).target_gear; }
  [[nodiscard]] const SequencerOutputs<Scalar>& out() const { return stage_.sequencer().outputs(); }

  Calibration<Scalar> calibration_{};
  test::StubDriveline<Scalar> model_{};
  ShiftMachineStage<Scalar> stage_{};
  Arbitration arbitration_{};
  MonitorInputs monitor_{};
  VehicleSignals<Scalar> signals_{};
  ConditionedSignals<Scalar> conditioned_{};
  Scalar v_kmh_ = s(22.0);
  Scalar grade_pct_ = s(0.0);
  std::int64_t now_ns_ = 7'200'000 * kMs;  // two hours after power-up
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(ShiftMachineStageTest, Scalars, ScalarName);

// ---- The scheduler's inputs ---------------------------------------------------------------

// A paddle counts once, as it is pressed: held it asks for nothing more; released and pressed
// again it asks again. Either paddle.
TYPED_TEST(ShiftMachineStageTest, TheSchedulerSeesRisingPaddleEdgesOnly) {
  this->manual_in_second();
  EXPECT_EQ(this->target(), 2);
  this->signals_.paddle_up = true;
  EXPECT_EQ(this->target(), 3) << "pressed";
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(this->target(), 2) << "held";
  this->signals_.paddle_up = false;
  EXPECT_EQ(this->target(), 2) << "released";
  this->signals_.paddle_up = true;
  EXPECT_EQ(this->target(), 3) << "pressed again";
  this->signals_.paddle_up = false;

  this->signals_.paddle_down = true;
  EXPECT_EQ(this->target(), 1) << "pressed";
  EXPECT_EQ(this->target(), 2) << "held";
  this->signals_.paddle_down = false;
  EXPECT_EQ(this->target(), 2);
  this->signals_.paddle_down = true;
  EXPECT_EQ(this->target(), 1) << "pressed again";
}

// The edges are followed in every mode: a paddle held while the TCU starts (Init) is no request
// once it is active, and one pressed while shifts are not allowed is not kept for later.
TYPED_TEST(ShiftMachineStageTest, APaddleHeldSinceItWasPressedIsNoRequestLater) {
  this->manual_in_second();
  this->arbitration_.shifts_allowed = false;  // as the arbitration has it in Init
  this->signals_.paddle_up = true;
  EXPECT_EQ(this->target(OperatingMode::init), 2);
  this->arbitration_.shifts_allowed = true;
  EXPECT_EQ(this->target(), 2) << "held since Init";

  this->signals_.paddle_up = false;
  static_cast<void>(this->run());
  this->arbitration_.shifts_allowed = false;
  this->signals_.paddle_up = true;
  EXPECT_EQ(this->target(OperatingMode::limp_home), 2);
  this->arbitration_.shifts_allowed = true;
  EXPECT_EQ(this->target(), 2) << "held since LimpHome";
}

// A paddle up in manual mode shifts up only when the mode allows shifts and the driver controls
// are received in time.
TYPED_TEST(ShiftMachineStageTest, ShiftsAreAllowedByTheModeAndTheDriverControlsTogether) {
  struct Case {
    bool mode_allows;
    bool driver_controls_ok;
    int target;
  };
  const std::array<Case, 4> cases{
      {{true, true, 3}, {false, true, 2}, {true, false, 2}, {false, false, 2}}};
  for (const Case& c : cases) {
    this->configure();
    this->manual_in_second();
    this->arbitration_.shifts_allowed = c.mode_allows;
    this->monitor_.driver_controls_ok = c.driver_controls_ok;
    this->signals_.paddle_up = false;
    static_cast<void>(this->run());
    this->signals_.paddle_up = true;
    EXPECT_EQ(this->target(), c.target)
        << "mode allows: " << c.mode_allows << ", driver controls: " << c.driver_controls_ok;
  }
}

// Without the driver controls the scheduler holds the gear in the automatic mode too, the
// over-rev protection included (scheduler.hpp: no shifts allowed is checked first).
TYPED_TEST(ShiftMachineStageTest, WithoutTheDriverControlsTheGearIsHeldAgainstOverRev) {
  this->drive_at(2, 6000.0);
  EXPECT_EQ(this->target(), 3) << "over-rev protection";
  this->configure();
  this->monitor_.driver_controls_ok = false;
  EXPECT_EQ(this->target(), 2);
}

// ---- Init and SafeState -------------------------------------------------------------------

// In Init the car's state is not known: the sequencer neither takes over nor steps; its outputs
// stay what they were (the defaults, or the last active step's).
TYPED_TEST(ShiftMachineStageTest, InitDoesNotRunTheSequencer) {
  for (int k = 0; k < 5; ++k) {
    const ShiftStep<TypeParam>& step = this->run(OperatingMode::init);
    EXPECT_FALSE(step.sequencer_ran);
    EXPECT_EQ(step.target_gear, 2);
  }
  EXPECT_FALSE(this->stage_.resumed());
  EXPECT_EQ(this->out().phase, ShiftPhase::drive);
  EXPECT_EQ(this->out().transition_count, 0U);
  EXPECT_EQ(to_double(this->out().clutch_capacity_nm), 0.0);
  EXPECT_TRUE(this->out().clutch_open);

  EXPECT_TRUE(this->run().sequencer_ran);
  EXPECT_TRUE(this->stage_.resumed());
  EXPECT_EQ(to_double(this->out().clutch_capacity_nm), 400.0);
  const SequencerOutputs<TypeParam> active = this->out();
  // A car that would make a stepped sequencer act (the clutch reported open, the engine far
  // from the output): nothing moves in Init.
  this->drive_at(2, 1500.0, 300.0);
  this->report_capacity(this->s(0.0));
  EXPECT_FALSE(this->run(OperatingMode::init).sequencer_ran);
  EXPECT_EQ(this->out().phase, active.phase);
  EXPECT_EQ(this->out().transition_count, active.transition_count);
  EXPECT_EQ(this->out().clutch_capacity_nm, active.clutch_capacity_nm);
  EXPECT_EQ(this->out().clutch_open, active.clutch_open);
}

// SafeState: the sequencer enters its safe state (clutch open, gear held, no request) without
// stepping, once; it stays there when the mode lets it step again (latched until reset).
TYPED_TEST(ShiftMachineStageTest, SafeStateEntersTheSequencersSafeStateWithoutRunningIt) {
  ASSERT_TRUE(this->run().sequencer_ran);
  ASSERT_FALSE(this->out().clutch_open);
  const std::uint32_t transitions = this->out().transition_count;

  const ShiftStep<TypeParam>& step = this->run(OperatingMode::safe_state);
  EXPECT_FALSE(step.sequencer_ran);
  EXPECT_EQ(this->out().phase, ShiftPhase::safe_state);
  EXPECT_EQ(this->out().last_transition.cause, TransitionCause::safe_state_requested);
  EXPECT_EQ(this->out().transition_count, transitions + 1);
  EXPECT_EQ(to_double(this->out().clutch_capacity_nm), 0.0);
  EXPECT_TRUE(this->out().clutch_open);
  EXPECT_EQ(this->out().gear_request, GearRequest::hold);
  EXPECT_EQ(this->out().engine.mode, InterventionMode::none);

  EXPECT_FALSE(this->run(OperatingMode::safe_state).sequencer_ran);
  EXPECT_EQ(this->out().transition_count, transitions + 1) << "entered once";
  EXPECT_TRUE(this->run().sequencer_ran);
  EXPECT_EQ(this->out().phase, ShiftPhase::safe_state) << "latched";
}

// SafeState before any active step: the safe state, and no take-over.
TYPED_TEST(ShiftMachineStageTest, SafeStateFromTheStartDoesNotTakeOver) {
  static_cast<void>(this->run(OperatingMode::init));
  EXPECT_FALSE(this->run(OperatingMode::safe_state).sequencer_ran);
  EXPECT_EQ(this->out().phase, ShiftPhase::safe_state);
  EXPECT_FALSE(this->stage_.resumed());
}

// ---- The take-over on the first active step -----------------------------------------------

// Locked (a gear, the clutch closed, 20 rpm of slip, below the lock-up slip of 25): Drive,
// locked, the clutch command taken from the reported capacity and ramped on to the holding
// capacity (no launch lock-up, no abort), in every active mode. The slip is the conditioned
// speeds' (the speeds as received say 200 rpm), the capacity the reported one (the conditioned
// one says 0).
TYPED_TEST(ShiftMachineStageTest, TheFirstActiveStepTakesOverALockedClutch) {
  for (const OperatingMode mode :
       {OperatingMode::normal, OperatingMode::degraded, OperatingMode::limp_home}) {
    this->configure();
    this->drive_at(2, 1500.0, 20.0);
    this->signals_.w_e_rad_s = this->conditioned_.w_e_rad_s + this->s(180.0 * kRadSPerRpm);
    this->report_capacity(this->s(300.0));
    EXPECT_FALSE(this->stage_.resumed());
    const ShiftStep<TypeParam>& step = this->run(mode);
    const char* name = operating_mode_name(mode);
    EXPECT_TRUE(this->stage_.resumed()) << name;
    EXPECT_TRUE(step.sequencer_ran) << name;
    EXPECT_EQ(to_double(step.clutch_capacity_before_nm), 300.0) << name << ": from the report";
    EXPECT_TRUE(step.in_drive_before) << name;
    EXPECT_EQ(this->out().phase, ShiftPhase::drive) << name;
    EXPECT_EQ(this->out().transition_count, 0U) << name;
    EXPECT_FALSE(this->out().lockup_commanded) << name << ": locked already";
    EXPECT_NEAR(to_double(this->out().clutch_capacity_nm), 300.0 + 1500.0 * 0.001, 1e-3)
        << name << ": on at clutch_apply_rate_nm_s";
  }
}

// The take-over happens once: a slip that would have been taken over as an unfinished shift
// (50 rpm) is, on a later step, the locked clutch's to hold (its breakaway is at 100 rpm).
TYPED_TEST(ShiftMachineStageTest, TheTakeOverHappensOnce) {
  static_cast<void>(this->run());
  ASSERT_TRUE(this->stage_.resumed());
  this->drive_at(2, 1500.0, 50.0);
  for (int k = 0; k < 3; ++k)
    static_cast<void>(this->run());
  EXPECT_EQ(this->out().phase, ShiftPhase::drive);
  EXPECT_EQ(this->out().transition_count, 0U);

  ShiftMachineStage<TypeParam> fresh{};
  fresh.configure(this->calibration_);
  static_cast<void>(fresh.run(this->now_ns_ + kMs, this->arbitration_, this->monitor_,
                              this->signals_, this->conditioned_, this->v_kmh_, this->grade_pct_,
                              this->model_, this->calibration_));
  EXPECT_EQ(fresh.sequencer().outputs().phase, ShiftPhase::abort) << "taken over at 50 rpm";
}

// A gear engaged with the clutch slipping (beyond the lock-up slip, either way) is taken over
// as an unfinished shift: the abort from the reported capacity (the clutch opens).
TYPED_TEST(ShiftMachineStageTest, TheFirstActiveStepTakesOverASlippingClutchAsAnAbort) {
  for (const double slip_rpm : {30.0, -30.0}) {
    this->configure();
    this->drive_at(2, 1500.0, slip_rpm);
    this->report_capacity(this->s(300.0));
    const ShiftStep<TypeParam>& step = this->run();
    EXPECT_TRUE(this->stage_.resumed()) << slip_rpm;
    EXPECT_EQ(this->out().phase, ShiftPhase::abort) << slip_rpm;
    EXPECT_EQ(this->out().last_transition.cause, TransitionCause::resumed_mid_shift) << slip_rpm;
    EXPECT_TRUE(this->out().shift_in_progress) << slip_rpm;
    EXPECT_FALSE(step.in_drive_before) << slip_rpm << ": in the abort already";
    EXPECT_EQ(to_double(step.clutch_capacity_before_nm), 300.0) << slip_rpm;
    EXPECT_LT(to_double(this->out().clutch_capacity_nm), 300.0) << slip_rpm << ": opening";
  }
}

// Locked below lockup_slip_rpm (25 rpm), to the last bit of the engine speed, the engine
// ahead of the output or behind it. Near 141 rad/s the slip's subtraction is exact
// (Sterbenz), so the slip the stage judges is the one chosen here.
TYPED_TEST(ShiftMachineStageTest, TakenOverLockedBelowTheLockupSlipToTheLastBit) {
  using S = TypeParam;
  const S w_l = this->s(64.0);
  const S synchronous = this->model_.gear_ratio(2) * w_l;  // 140.8 rad/s, 1345 rpm
  const S lockup = rpm_to_rad_s(this->calibration_.lockup_slip_rpm);
  S ahead = synchronous + lockup;  // the first engine speed 25 rpm or more ahead
  while (ahead - synchronous < lockup)
    ahead = next_above(ahead);
  while (!(next_below(ahead) - synchronous < lockup))
    ahead = next_below(ahead);
  S behind = synchronous - lockup;  // the first engine speed 25 rpm or more behind
  while (synchronous - behind < lockup)
    behind = next_below(behind);
  while (!(synchronous - next_above(behind) < lockup))
    behind = next_above(behind);
  EXPECT_NEAR(to_double(ahead - synchronous) / kRadSPerRpm, 25.0, 1e-3);

  const auto phase_after_take_over = [&](S w_e) {
    this->configure();
    this->conditioned_.w_e_rad_s = w_e;
    this->conditioned_.w_l_rad_s = w_l;
    static_cast<void>(this->run());
    return this->out().phase;
  };
  EXPECT_EQ(phase_after_take_over(next_below(ahead)), ShiftPhase::drive);
  EXPECT_EQ(phase_after_take_over(ahead), ShiftPhase::abort);
  EXPECT_EQ(phase_after_take_over(next_above(behind)), ShiftPhase::drive);
  EXPECT_EQ(phase_after_take_over(behind), ShiftPhase::abort);

  // Near 141 rad/s a float or double engine speed does not come to exactly 25 rpm of slip;
  // with the output at rest it does (the engine at 25 rpm): 25 rpm is not locked.
  this->configure();
  this->conditioned_.w_e_rad_s = lockup;
  this->conditioned_.w_l_rad_s = S{};
  static_cast<void>(this->run());
  EXPECT_EQ(this->out().phase, ShiftPhase::abort) << "exactly the lock-up slip";
  this->configure();
  this->conditioned_.w_e_rad_s = next_below(lockup);
  static_cast<void>(this->run());
  EXPECT_EQ(this->out().phase, ShiftPhase::drive) << "just below the lock-up slip";
}

// Locked only with the reported capacity above clutch_open_threshold_nm (2 N m), to the last
// bit. At the threshold the clutch counts as open: Drive, not locked, and the launch logic
// locks it in its first step (lock-up commanded, the launch capacity 0.3 (1500 - 1000) N m);
// just above, the take-over's lock holds it (no lock-up, the command ramping on from 2 N m).
TYPED_TEST(ShiftMachineStageTest, TakenOverLockedOnlyAboveTheOpenThreshold) {
  using S = TypeParam;
  const S threshold = this->calibration_.clutch_open_threshold_nm;
  this->report_capacity(threshold);
  static_cast<void>(this->run());
  EXPECT_EQ(this->out().phase, ShiftPhase::drive);
  EXPECT_TRUE(this->out().lockup_commanded) << "at the threshold: not locked";
  EXPECT_NEAR(to_double(this->out().clutch_capacity_nm), 150.0, 1e-2);

  this->configure();
  this->report_capacity(next_above(threshold));
  static_cast<void>(this->run());
  EXPECT_EQ(this->out().phase, ShiftPhase::drive);
  EXPECT_FALSE(this->out().lockup_commanded) << "just above: locked";
  EXPECT_NEAR(to_double(this->out().clutch_capacity_nm), 2.0 + 1.5, 1e-3);
}

// No gear: Drive in neutral, not an abort however closed the clutch is; the clutch opens from
// where it is before a gear is engaged.
TYPED_TEST(ShiftMachineStageTest, TheFirstActiveStepInNeutralIsDriveWithTheClutchOpening) {
  this->drive_at(0, 1500.0);
  this->report_capacity(this->s(400.0));
  const ShiftStep<TypeParam>& step = this->run();
  EXPECT_EQ(step.target_gear, 0);
  EXPECT_TRUE(this->stage_.resumed());
  EXPECT_TRUE(step.in_drive_before);
  EXPECT_EQ(this->out().phase, ShiftPhase::drive);
  EXPECT_FALSE(this->out().shift_in_progress);
  EXPECT_EQ(this->out().gear_request, GearRequest::hold) << "the clutch not reported open yet";
  EXPECT_NEAR(to_double(this->out().clutch_capacity_nm), 400.0 - 2000.0 * 0.001, 1e-3)
      << "opening at clutch_release_rate_nm_s";
}

// ---- What the step reports ----------------------------------------------------------------

// The clutch command and the phase from before the sequencer's step (after the take-over):
// the reported 300 N m on the first step; a paddle's shift starts from Drive; the step after
// it reports the release phase's command from before its step.
TYPED_TEST(ShiftMachineStageTest, TheStepRecordsTheCommandAndPhaseFromBeforeTheSequencerStep) {
  this->manual_in_second();
  this->report_capacity(this->s(300.0));
  const ShiftStep<TypeParam> first = this->run();
  EXPECT_EQ(first.target_gear, 2);
  EXPECT_EQ(to_double(first.clutch_capacity_before_nm), 300.0);
  EXPECT_TRUE(first.in_drive_before);
  const TypeParam after_first = this->out().clutch_capacity_nm;
  EXPECT_NE(after_first, first.clutch_capacity_before_nm);

  this->signals_.paddle_up = true;
  const ShiftStep<TypeParam> second = this->run();
  EXPECT_EQ(second.target_gear, 3);
  EXPECT_EQ(second.clutch_capacity_before_nm, after_first);
  EXPECT_TRUE(second.in_drive_before);
  EXPECT_EQ(this->out().phase, ShiftPhase::clutch_release);
  const TypeParam after_second = this->out().clutch_capacity_nm;

  const ShiftStep<TypeParam> third = this->run();
  EXPECT_TRUE(third.sequencer_ran);
  EXPECT_EQ(third.clutch_capacity_before_nm, after_second);
  EXPECT_FALSE(third.in_drive_before) << "in the release";
  EXPECT_NE(this->out().clutch_capacity_nm, after_second);

  EXPECT_EQ(this->stage_.last_step().clutch_capacity_before_nm, after_second);
}

// ---- configure() --------------------------------------------------------------------------

// configure() forgets the paddles' positions (a paddle held is an edge again) and the take-over
// (the next active step takes over the car again, here as an unfinished shift).
TYPED_TEST(ShiftMachineStageTest, ConfigureForgetsThePaddleEdgesAndTheTakeOver) {
  this->manual_in_second();
  this->signals_.paddle_up = true;
  EXPECT_EQ(this->target(), 3);
  EXPECT_EQ(this->target(), 2);
  ASSERT_TRUE(this->stage_.resumed());

  this->configure();
  EXPECT_FALSE(this->stage_.resumed());
  this->drive_at(2, 3000.0, 50.0);
  EXPECT_EQ(this->target(), 3) << "the held paddle seen as pressed";
  EXPECT_TRUE(this->stage_.resumed());
  EXPECT_EQ(this->out().phase, ShiftPhase::abort);
  EXPECT_EQ(this->out().last_transition.cause, TransitionCause::resumed_mid_shift);
}

}  // namespace
}  // namespace flyshift::firmware
