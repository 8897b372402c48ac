// The shift sequencer (sequencer.hpp) as a unit, against a stub driveline model: every
// transition of the phase machine, every abort cause and its recovery, the safe state, the
// launch logic, and the limits - each timeout on the step's time (late steps do not stretch
// it), every wait of the abort bounded, no NaN in a command. In double, float and Q40_24.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "sequencer_rig.hpp"

namespace flyshift::firmware {
namespace {

using test::kMs;
using test::Rig;

template <typename Scalar>
class Sequencer : public ::testing::Test {};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(Sequencer, Scalars);

// --- Drive ------------------------------------------------------------------------------

TYPED_TEST(Sequencer, LockedDriveHoldsTheClutchAndTheGear) {
  Rig<TypeParam> rig;
  for (int k = 0; k < 10; ++k)
    rig.step();
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
  EXPECT_EQ(rig.capacity_nm(), to_double(rig.c.clutch_hold_capacity_nm));
  EXPECT_FALSE(rig.out().clutch_open);
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);
  EXPECT_EQ(rig.out().gear_target, 1);
  EXPECT_FALSE(rig.out().shift_in_progress);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
}

TYPED_TEST(Sequencer, DriveToClutchReleaseOnAnAdjacentTarget) {
  Rig<TypeParam> rig;
  rig.in.target_gear = 2;
  const auto& out = rig.step();
  EXPECT_EQ(out.phase, ShiftPhase::clutch_release);
  EXPECT_EQ(out.direction, ShiftDirection::up);
  EXPECT_EQ(out.from_gear, 1);
  EXPECT_EQ(out.to_gear, 2);
  EXPECT_TRUE(out.shift_in_progress);
  EXPECT_EQ(out.last_abort, AbortCause::none);
}

TYPED_TEST(Sequencer, DownShiftStartsTheSameWay) {
  Rig<TypeParam> rig;
  rig.in.engaged_gear = 3;
  rig.sequencer.resume(3, rig.c.clutch_hold_capacity_nm, true);
  rig.synchronise(3);
  rig.in.target_gear = 2;
  EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_release);
  EXPECT_EQ(rig.out().direction, ShiftDirection::down);
}

TYPED_TEST(Sequencer, DriveStartsNoShiftWhenNotAllowedOrNotAdjacent) {
  Rig<TypeParam> rig;
  rig.in.target_gear = 3;  // two gears away
  EXPECT_EQ(rig.step().phase, ShiftPhase::drive);
  rig.in.target_gear = 0;
  EXPECT_EQ(rig.step().phase, ShiftPhase::drive);
  rig.in.target_gear = 2;
  rig.in.allow_shift = false;
  EXPECT_EQ(rig.step().phase, ShiftPhase::drive);
  rig.in.allow_shift = true;
  rig.in.feedback_ok = false;
  EXPECT_EQ(rig.step().phase, ShiftPhase::drive);
}

TYPED_TEST(Sequencer, LockedClutchOpensForStallProtection) {
  Rig<TypeParam> rig;
  rig.set_engine_rpm(to_double(rig.c.stall_protect_rpm) - 50.0);
  rig.synchronise(1);
  rig.step();
  // Unlocked: the launch logic, which asks for nothing below launch_engage_rpm.
  EXPECT_EQ(rig.capacity_nm(), 0.0);
  EXPECT_TRUE(rig.out().clutch_open);
}

TYPED_TEST(Sequencer, LaunchCapacityFollowsTheEngineSpeed) {
  Rig<TypeParam> rig;
  rig.sequencer.resume(1, TypeParam{}, false);
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.echo_clutch = false;
  rig.set_engine_rpm(1500.0);
  rig.in.w_l_rad_s = TypeParam{};  // standing: all slip
  rig.step();
  // launch_capacity_per_rpm (rpm - launch_engage_rpm) = 0.3 N m/rpm x 500 rpm.
  EXPECT_NEAR(rig.capacity_nm(), 150.0, 0.05);
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
  rig.set_engine_rpm(900.0);
  rig.step();
  EXPECT_EQ(rig.capacity_nm(), 0.0);
}

TYPED_TEST(Sequencer, LaunchLocksOnceSynchronous) {
  Rig<TypeParam> rig;
  rig.sequencer.resume(1, TypeParam{}, false);  // stopped, the clutch open
  rig.in.clutch_capacity_nm = rig.s(150.0);     // biting
  rig.set_engine_rpm(1500.0);
  rig.synchronise(1);
  rig.step();
  // Locked: the capacity rises to hold from here on (a shift may start).
  rig.in.target_gear = 2;
  EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_release);
}

TYPED_TEST(Sequencer, NeutralSelectedOpensTheClutchThenTakesTheGearOut) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.in.drive_selected = false;
  rig.step();
  EXPECT_LT(rig.capacity_nm(), to_double(rig.c.clutch_hold_capacity_nm));
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);  // not against a closed clutch
  int steps = 0;
  while (rig.out().gear_request != GearRequest::disengage && steps < 1000) {
    rig.step();
    ++steps;
  }
  EXPECT_TRUE(rig.out().clutch_open);
  EXPECT_EQ(rig.out().gear_request, GearRequest::disengage);
  EXPECT_EQ(rig.out().gear_target, 0);
  // 400 N m at 2000 N m/s: 0.2 s.
  EXPECT_NEAR(steps, 200, 2);
}

TYPED_TEST(Sequencer, DriveSelectedInNeutralEngagesFirstWithTheClutchOpen) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.in.engaged_gear = 0;
  rig.in.neutral = true;
  rig.in.target_gear = 0;
  rig.in.w_l_rad_s = TypeParam{};
  rig.sequencer.resume(0, TypeParam{}, false);
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::engage);
  EXPECT_EQ(rig.out().gear_target, 1);
  EXPECT_TRUE(rig.out().clutch_open);
}

// --- Clutch release ---------------------------------------------------------------------

// Entry action: the capacity drops to a little above the torque the clutch carries
// (1.1 |T_cl| + the open threshold), then ramps down at the release rate.
TYPED_TEST(Sequencer, ReleaseEntryDropsToTheCarriedTorqueThenRamps) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.step();  // the release's first step: its entry action
  const double entry = 1.1 * 100.0 + 2.0 - 2000.0 * 1e-3;
  EXPECT_NEAR(rig.capacity_nm(), entry, 0.01);
  rig.step();
  EXPECT_NEAR(rig.capacity_nm(), entry - 2.0, 0.01);  // no second entry drop
}

TYPED_TEST(Sequencer, BaselineReleaseCutsTheEngineTorque) {
  Rig<TypeParam> rig(ShiftStrategy::amt_baseline);
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.step();
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::set);
  // 100 N m over torque_cut_time_s (0.15 s): one step takes 0.667 N m off.
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), 100.0 - 100.0 / 0.15 * 1e-3, 0.01);
  // No entry drop for the baseline: the clutch ramps from hold.
  EXPECT_NEAR(rig.capacity_nm(), 400.0 - 2.0, 0.01);
}

TYPED_TEST(Sequencer, ReleaseToNeutralOnceCommandedAndReportedOpen) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  const int steps = rig.run_until(ShiftPhase::neutral);
  // (112 - 2 N m) at 2 N m a step, and one step for the report.
  EXPECT_NEAR(steps, 57, 2);
  EXPECT_TRUE(rig.out().clutch_open);
}

TYPED_TEST(Sequencer, ReleaseTimesOutIntoAbortWhenTheClutchNeverReportsOpen) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(100.0);  // stuck
  const int steps = rig.run_until(ShiftPhase::abort);
  EXPECT_EQ(steps, 601);  // release_timeout_s 0.6: the first step beyond it
  EXPECT_EQ(rig.out().last_abort, AbortCause::release_timeout);
}

// The phase timeouts run on the step's time: steps 10 ms apart reach the 0.6-s release
// timeout after 61 steps, not 601 (a per-step sum of step_s stretched it tenfold).
TYPED_TEST(Sequencer, LateStepsDoNotStretchAPhaseTimeout) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(100.0);
  EXPECT_EQ(rig.run_until(ShiftPhase::abort, 1000, 10 * kMs), 61);
  EXPECT_EQ(rig.out().last_abort, AbortCause::release_timeout);
}

// --- Neutral ----------------------------------------------------------------------------

TYPED_TEST(Sequencer, NeutralAsksForNeutralAndEngagesOnceReported) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.upshift_into(ShiftPhase::neutral);
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::disengage);
  EXPECT_EQ(rig.out().gear_target, 0);
  EXPECT_EQ(rig.capacity_nm(), 0.0);
  rig.in.engaged_gear = 0;
  rig.in.neutral = true;
  EXPECT_EQ(rig.step().phase, ShiftPhase::gear_engage);
}

TYPED_TEST(Sequencer, NeutralTimesOutIntoAbort) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.upshift_into(ShiftPhase::neutral);
  EXPECT_EQ(rig.run_until(ShiftPhase::abort), 401);  // neutral_timeout_s 0.4
  EXPECT_EQ(rig.out().last_abort, AbortCause::neutral_timeout);
}

// --- Gear engage ------------------------------------------------------------------------

TYPED_TEST(Sequencer, GearEngageOnlyAgainstAReportedOpenClutch) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.upshift_into(ShiftPhase::neutral);
  rig.in.engaged_gear = 0;
  rig.in.neutral = true;
  ASSERT_EQ(rig.step().phase, ShiftPhase::gear_engage);
  rig.in.clutch_capacity_nm = rig.s(10.0);  // reported closed
  rig.echo_clutch = false;
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::engage);
  EXPECT_EQ(rig.out().gear_target, 2);
}

TYPED_TEST(Sequencer, MaxPowerGoesFromGearEngageStraightToTheClutch) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_GT(rig.run_until(ShiftPhase::clutch_engage, 5), 0);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);  // max_power keeps the driver's
}

TYPED_TEST(Sequencer, MinSlipGoesFromGearEngageToTheRatioChange) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_GT(rig.run_until(ShiftPhase::ratio_change, 5), 0);
}

TYPED_TEST(Sequencer, BaselineUpShiftLetsTheClutchPullTheEngineDown) {
  Rig<TypeParam> rig(ShiftStrategy::amt_baseline);
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_GT(rig.run_until(ShiftPhase::clutch_engage, 5), 0);
}

TYPED_TEST(Sequencer, GearEngageTimesOutIntoAbort) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  rig.echo_gear = false;
  rig.in.engaged_gear = 0;
  EXPECT_EQ(rig.run_until(ShiftPhase::abort), 801);  // gear_engage_timeout_s 0.8
  EXPECT_EQ(rig.out().last_abort, AbortCause::gear_engage_timeout);
}

// --- Ratio change -----------------------------------------------------------------------

// The engine-speed loop: w_e' = tau w_l' + k (tau w_l - w_e), the torque solved from the
// model's w_e' = (T_e - T_cl) / J_e with T_cl = 0 (the clutch is open), w_l' = 0.
TYPED_TEST(Sequencer, RatioChangeAsksForTheTorqueThatSteersTheEngineSpeed) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.upshift_into(ShiftPhase::ratio_change);
  rig.engine_at_gear(2, 200.0);                                      // 200 rpm above synchronism
  rig.in.w_e_rad_s = rig.in.w_e_rad_s + rig.s(600.0 * kRadSPerRpm);  // 800 rpm: stays here
  rig.step();
  const double wanted_w_e_dot = 12.0 * (-800.0 * kRadSPerRpm);
  const double expected = std::max(-40.0, wanted_w_e_dot * 0.25);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::set);
  EXPECT_TRUE(rig.out().engine.fast_path);
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), expected, 0.05);
  EXPECT_EQ(rig.phase(), ShiftPhase::ratio_change);
  EXPECT_EQ(rig.capacity_nm(), 0.0);
}

TYPED_TEST(Sequencer, RatioChangeEndsNearSynchronism) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.upshift_into(ShiftPhase::ratio_change);
  rig.engine_at_gear(2, 250.0);  // below min_slip_exit_rpm (300)
  EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_engage);
}

// Into the up shift's ratio change, then the steps it stays there with the engine kept 1000 rpm
// from the new gear's speed (it does not follow the speed control).
template <typename Scalar>
int steps_in_a_ratio_change_that_does_not_converge(Rig<Scalar>& rig) {
  rig.upshift_into(ShiftPhase::ratio_change);
  rig.engine_at_gear(2, 1000.0);
  int steps = 0;
  while (rig.step().phase == ShiftPhase::ratio_change && steps < 5000) {
    rig.engine_at_gear(2, 1000.0);
    ++steps;
  }
  return steps;
}

// By design: where the engine does not reach the new gear's speed within the plan
// (ratio_change_time_s 0.5 s), the clutch takes over on time, not on the timeout.
TYPED_TEST(Sequencer, RatioChangeHandsOverToTheClutchAtItsPlannedEnd) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  const int steps = steps_in_a_ratio_change_that_does_not_converge(rig);
  EXPECT_EQ(rig.phase(), ShiftPhase::clutch_engage);
  EXPECT_EQ(rig.out().last_transition.cause, TransitionCause::handover_planned);
  // The engagement begins in the step 0.5 s after the phase's first (which upshift_into
  // took): 499 more steps stay in the ratio change (the timeout below: past 1.2 s, 1200).
  EXPECT_EQ(steps, 499);
}

// The timeout guards a plan beyond it (a calibration the check refuses).
TYPED_TEST(Sequencer, RatioChangeTimesOutIntoTheEngagement) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.c.ratio_change_time_s = from_double<TypeParam>(5.0);
  rig.configure();
  const int steps = steps_in_a_ratio_change_that_does_not_converge(rig);
  EXPECT_EQ(rig.phase(), ShiftPhase::clutch_engage);
  EXPECT_EQ(rig.out().last_transition.cause, TransitionCause::ratio_change_timeout);
  EXPECT_EQ(steps, 1200);  // ratio_change_timeout_s 1.2: the engagement takes over
}

TYPED_TEST(Sequencer, SilentEcuEndsTheRatioChangeAfterTheAcknowledgementDeadline) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.echo_acknowledgement = false;
  rig.upshift_into(ShiftPhase::gear_engage);
  ASSERT_GT(rig.run_until(ShiftPhase::ratio_change, 5), 0);
  rig.engine_at_gear(2, 1000.0);
  const int steps = rig.run_until(ShiftPhase::clutch_engage, 500);
  EXPECT_GT(steps, 0);
  EXPECT_LE(steps, 70);  // ack_timeout_s 0.06 from the request's first step
  EXPECT_EQ(rig.sequencer.handshake_state(), HandshakeState::unavailable);
}

// --- Clutch engagement and torque restore -----------------------------------------------

TYPED_TEST(Sequencer, EngagementCommandsAFiniteCapacityWithinHold) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  for (int k = 0; k < 200; ++k) {
    rig.engine_at_gear(2, 500.0);
    rig.step();
    ASSERT_EQ(rig.phase(), ShiftPhase::clutch_engage);
    ASSERT_TRUE(std::isfinite(rig.capacity_nm()));
    ASSERT_GE(rig.capacity_nm(), 0.0);
    ASSERT_LE(rig.capacity_nm(), 400.0);
  }
}

TYPED_TEST(Sequencer, EngagementLocksAtSynchronismWithCapacityToHold) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.engine_at_gear(2, 0.0);
  rig.echo_clutch = false;
  // The lock torque -a/b = (100 / 0.25) / (4 + 2.2^2 / 9) = 88.1 N m.
  rig.in.clutch_capacity_nm = rig.s(80.0);
  EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_engage);  // cannot hold yet
  rig.in.clutch_capacity_nm = rig.s(90.0);
  const auto& out = rig.step();
  EXPECT_EQ(out.phase, ShiftPhase::torque_restore);
  EXPECT_TRUE(out.lockup_commanded);
  EXPECT_FALSE(out.clutch_open);
  // At least lockup_margin x the lock torque.
  EXPECT_GE(rig.capacity_nm(), 1.3 * 88.1 - 0.5);
}

TYPED_TEST(Sequencer, EngagementTimesOutIntoAbort) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  int steps = 0;
  while (rig.phase() == ShiftPhase::clutch_engage && steps < 5000) {
    rig.engine_at_gear(2, 500.0);  // the slip never closes
    rig.step();
    ++steps;
  }
  EXPECT_EQ(rig.phase(), ShiftPhase::abort);
  EXPECT_EQ(rig.out().last_abort, AbortCause::clutch_engage_timeout);
  EXPECT_EQ(steps, 2001);  // clutch_engage_timeout_s 2.0
}

TYPED_TEST(Sequencer, TorqueRestoreRampsToHoldThenDrive) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.engine_at_gear(2, 0.0);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(120.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::torque_restore);
  const double start = rig.capacity_nm();
  rig.step();
  EXPECT_NEAR(rig.capacity_nm(), start + 1.5, 0.01);  // clutch_apply_rate_nm_s 1500
  const int steps = rig.run_until(ShiftPhase::drive);
  // The ramp to 400 N m takes (400 - start) / 1.5 steps, the torque restore 250.
  EXPECT_NEAR(steps, std::max((400.0 - start) / 1.5, 250.0), 2.0);
  EXPECT_FALSE(rig.out().shift_in_progress);
  EXPECT_EQ(rig.out().direction, ShiftDirection::none);
  EXPECT_EQ(rig.capacity_nm(), 400.0);
  // The dwell before the next shift starts now.
  EXPECT_LT(to_double(rig.sequencer.time_since_last_shift_s()), 0.01);
}

TYPED_TEST(Sequencer, WholeUpShiftWithIdealActuatorsEndsInDriveInSecond) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  // The engine falls to synchronism as the clutch closes.
  for (int k = 0; k < 3000 && rig.phase() != ShiftPhase::drive; ++k) {
    const double slip_rpm = std::max(0.0, 800.0 - 2.0 * k);
    rig.engine_at_gear(2, slip_rpm);
    rig.step();
  }
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
  EXPECT_EQ(rig.out().gear_target, 2);
  EXPECT_EQ(rig.out().last_abort, AbortCause::none);
}

// --- Feedback loss and the shift timer --------------------------------------------------

TYPED_TEST(Sequencer, FeedbackLossAbortsTheRelease) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.in.feedback_ok = false;
  EXPECT_EQ(rig.step().phase, ShiftPhase::abort);
  EXPECT_EQ(rig.out().last_abort, AbortCause::feedback_lost);
}

TYPED_TEST(Sequencer, EngagementWithoutInterventionHoldsForFeedbackHoldThenAborts) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.engine_at_gear(2, 500.0);
  rig.step();
  const double held = rig.capacity_nm();
  rig.in.feedback_ok = false;
  for (int ms = 1; ms <= 100; ++ms) {
    rig.step();
    ASSERT_EQ(rig.phase(), ShiftPhase::clutch_engage) << ms << " ms";
    ASSERT_EQ(rig.capacity_nm(), held);
  }
  EXPECT_EQ(rig.step().phase, ShiftPhase::abort);  // feedback_hold_s 0.1
  EXPECT_EQ(rig.out().last_abort, AbortCause::feedback_lost);
}

TYPED_TEST(Sequencer, EngagementWithInterventionAbortsAtOnceWithoutFeedback) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.upshift_into(ShiftPhase::ratio_change);
  rig.engine_at_gear(2, 250.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_engage);
  rig.step();
  ASSERT_EQ(rig.sequencer.handshake_state(), HandshakeState::active);
  rig.in.feedback_ok = false;
  EXPECT_EQ(rig.step().phase, ShiftPhase::abort);
}

TYPED_TEST(Sequencer, TorqueRestoreRidesThroughAFeedbackLoss) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.engine_at_gear(2, 0.0);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(120.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::torque_restore);
  rig.in.feedback_ok = false;
  EXPECT_GT(rig.run_until(ShiftPhase::drive), 0);
  EXPECT_EQ(rig.out().last_abort, AbortCause::none);
}

TYPED_TEST(Sequencer, ShiftTimerAbortsAShiftThatTakesTooLong) {
  Rig<TypeParam> rig;
  rig.c.shift_timeout_s = rig.s(1.0);
  rig.configure();
  rig.upshift_into(ShiftPhase::clutch_engage);
  int steps = 0;
  while (rig.phase() == ShiftPhase::clutch_engage && steps < 3000) {
    rig.engine_at_gear(2, 500.0);
    rig.step();
    ++steps;
  }
  EXPECT_EQ(rig.out().last_abort, AbortCause::shift_timeout);
}

// --- Abort and its recoveries -----------------------------------------------------------

// Aborted in neutral (the gear actuator did not engage): the clutch stays open and, once it
// reports open, the origin gear is engaged (the target is what failed).
TYPED_TEST(Sequencer, AbortInNeutralRecoversIntoTheOriginGearAfterAGearFailure) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  rig.echo_gear = false;
  rig.in.engaged_gear = 0;
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
  const int steps = rig.run_until(ShiftPhase::gear_engage);
  EXPECT_EQ(steps, 50);  // the abort's dwell: 50 ms
  EXPECT_EQ(rig.out().to_gear, 1);
}

// Aborted in neutral for a lost message that came back: into the shift's own gear.
TYPED_TEST(Sequencer, AbortForLostFeedbackInNeutralGoesOnIntoTheTargetGear) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  rig.in.w_l_rad_s = rig.s(2500.0 * kRadSPerRpm / 2.2);  // 2500 rpm in II: fits
  rig.echo_gear = false;
  rig.in.feedback_ok = false;
  ASSERT_EQ(rig.step().phase, ShiftPhase::abort);
  for (int k = 0; k < 100; ++k)
    rig.step();
  EXPECT_EQ(rig.phase(), ShiftPhase::abort);  // coasts while the feedback is missing
  rig.in.feedback_ok = true;
  EXPECT_EQ(rig.step().phase, ShiftPhase::gear_engage);
  EXPECT_EQ(rig.out().to_gear, 2);
}

// Aborted with the origin gear still in (lost feedback in the release) and the scheduler
// still asking: the release again, not a second engagement into the origin gear.
TYPED_TEST(Sequencer, AbortForLostFeedbackInTheOriginGearRestartsTheRelease) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_gear = false;
  rig.in.feedback_ok = false;
  ASSERT_EQ(rig.step().phase, ShiftPhase::abort);
  rig.in.feedback_ok = true;
  EXPECT_GT(rig.run_until(ShiftPhase::clutch_release, 300), 0);
  EXPECT_EQ(rig.out().to_gear, 2);
}

// Aborted with a gear in for any other reason: the clutch closes on the gear the box has.
TYPED_TEST(Sequencer, AbortWithAGearInClosesTheClutchOnIt) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_gear = false;
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(100.0);
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);  // release timeout
  rig.in.clutch_capacity_nm = TypeParam{};         // opens at last
  rig.echo_clutch = true;
  EXPECT_GT(rig.run_until(ShiftPhase::clutch_engage, 300), 0);
  EXPECT_EQ(rig.out().to_gear, 1);
}

TYPED_TEST(Sequencer, SecondAbortInAShiftLatchesTheSafeState) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  rig.echo_gear = false;
  rig.in.engaged_gear = 0;
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);        // gear engage timeout
  ASSERT_GT(rig.run_until(ShiftPhase::gear_engage), 0);  // into I
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);        // fails again
  EXPECT_GT(rig.run_until(ShiftPhase::safe_state, 100), 0);
  EXPECT_TRUE(rig.sequencer.in_safe_state());
}

// Every wait of the abort is bounded: a clutch that never reports open (stuck closed) leaves
// the abort for the safe state after abort_timeout_s; it used to wait for ever.
TYPED_TEST(Sequencer, AbortWaitingForTheClutchToOpenEndsInTheSafeState) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(100.0);
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);
  EXPECT_EQ(rig.run_until(ShiftPhase::safe_state, 10000), 3001);  // abort_timeout_s 3.0
}

// ... and feedback that never comes back does too.
TYPED_TEST(Sequencer, AbortWaitingForFeedbackEndsInTheSafeState) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::neutral);
  rig.in.feedback_ok = false;
  ASSERT_EQ(rig.step().phase, ShiftPhase::abort);
  EXPECT_EQ(rig.run_until(ShiftPhase::safe_state, 10000), 3001);
}

// --- Safe state and restart -------------------------------------------------------------

TYPED_TEST(Sequencer, SafeStateIsAPhaseThatHoldsEverythingSafe) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.sequencer.enter_safe_state();
  EXPECT_EQ(rig.phase(), ShiftPhase::safe_state);
  rig.in.target_gear = 3;
  for (int k = 0; k < 50; ++k) {
    const auto& out = rig.step();
    ASSERT_EQ(out.phase, ShiftPhase::safe_state);
    ASSERT_TRUE(out.clutch_open);
    ASSERT_EQ(rig.capacity_nm(), 0.0);
    ASSERT_EQ(out.gear_request, GearRequest::hold);
    ASSERT_EQ(out.engine.mode, InterventionMode::none);
    ASSERT_FALSE(out.shift_in_progress);
  }
  // Latched until a reset.
  rig.sequencer.reset(1);
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
}

TYPED_TEST(Sequencer, ResumeInTheMiddleOfAnEngagementTakesTheAbortPath) {
  Rig<TypeParam> rig;
  rig.sequencer.resume(2, rig.s(150.0), false);
  EXPECT_EQ(rig.phase(), ShiftPhase::abort);
  EXPECT_TRUE(rig.out().shift_in_progress);
  rig.sequencer.resume(0, rig.s(150.0), false);
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
  rig.sequencer.resume(2, rig.s(400.0), true);
  EXPECT_EQ(rig.phase(), ShiftPhase::drive);
  EXPECT_FALSE(rig.out().shift_in_progress);
}

// --- Strategies and directions ---------------------------------------------------------

// Comfort limits the rate of the clutch command and of the engine request (the jerk either
// could cause), and closes the clutch over comfort_engage_time_s.
TYPED_TEST(Sequencer, ComfortLimitsTheRatesOfTheClutchCommandAndTheEngineRequest) {
  Rig<TypeParam> rig(ShiftStrategy::comfort);
  rig.upshift_into(ShiftPhase::ratio_change);
  // From the driver's torque into the intervention, and between its set points.
  bool was_requesting = rig.out().engine.mode != InterventionMode::none;
  double last_request =
      was_requesting ? to_double(rig.out().engine.torque_nm) : to_double(rig.in.T_driver_nm);
  int requesting_steps = 0;
  for (int k = 0; k < 100 && rig.phase() == ShiftPhase::ratio_change; ++k) {
    rig.engine_at_gear(2, 1000.0);
    rig.step();
    const double request = to_double(rig.out().engine.torque_nm);
    if (rig.out().engine.mode != InterventionMode::none) {
      // comfort_torque_rate_nm_s 400: 0.4 N m a step.
      ASSERT_LE(std::abs(request - last_request), 0.4 + 1e-3) << k;
      ++requesting_steps;
      last_request = request;
    }
  }
  EXPECT_GT(requesting_steps, 50);
  rig.engine_at_gear(2, 250.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_engage);
  double last_capacity = rig.capacity_nm();
  for (int k = 0; k < 300 && rig.phase() == ShiftPhase::clutch_engage; ++k) {
    rig.engine_at_gear(2, 250.0 - 0.8 * k);
    rig.step();
    // comfort_capacity_rate_nm_s 1000: 1 N m a step.
    ASSERT_LE(std::abs(rig.capacity_nm() - last_capacity), 1.0 + 1e-3) << k;
    last_capacity = rig.capacity_nm();
  }
}

// A down shift steers the engine up to the new gear's speed first, whatever the strategy
// (max_power included): the clutch alone would pay for it with a lurch.
TYPED_TEST(Sequencer, DownShiftsAlwaysChangeTheRatioWithTheEngine) {
  Rig<TypeParam> rig;  // max_power
  rig.in.engaged_gear = 3;
  rig.sequencer.resume(3, rig.c.clutch_hold_capacity_nm, true);
  rig.synchronise(3);
  rig.in.target_gear = 2;
  ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_release);
  EXPECT_GT(rig.run_until(ShiftPhase::ratio_change, 300), 0);
  EXPECT_EQ(rig.out().direction, ShiftDirection::down);
  // The engine below the new gear's speed and falling (the intervention ended): the slip is
  // negative, and the clutch pulls it up towards synchronism (its capacity acts in the
  // direction of the slip).
  rig.in.T_e_nm = rig.s(-100.0);  // the stub: s' = -400 rad/s^2 without the clutch
  rig.engine_at_gear(2, -250.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_engage);
  for (int k = 0; k < 20; ++k) {
    rig.step();
    ASSERT_GT(rig.capacity_nm(), 0.0) << k;
  }
}

// A model that gives the clutch no authority over the slip (b >= 0): no clutch torque is
// asked of it, and lock-up needs only the capacity the clutch has.
TYPED_TEST(Sequencer, AModelWithoutClutchAuthorityAsksNoTorque) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.model.J_e = rig.s(-0.25);  // b = -(1 / J_e + tau^2 / J_l) > 0
  rig.model.J_l = rig.s(1e6);
  rig.engine_at_gear(2, 500.0);
  rig.step();
  EXPECT_EQ(rig.capacity_nm(), 0.0);
  rig.engine_at_gear(2, 0.0);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(10.0);
  EXPECT_EQ(rig.step().phase, ShiftPhase::torque_restore);
}

// The torque restore ends after its time and a grace even if the clutch never reached the
// holding capacity (a slow apply rate), and hands the engine back on the way.
TYPED_TEST(Sequencer, TorqueRestoreEndsAfterItsGraceAndHandsTheEngineBack) {
  Rig<TypeParam> rig(ShiftStrategy::min_slip);
  rig.c.clutch_apply_rate_nm_s = rig.s(50.0);
  rig.configure();
  rig.upshift_into(ShiftPhase::ratio_change);
  rig.engine_at_gear(2, 250.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_engage);
  rig.engine_at_gear(2, 0.0);
  rig.echo_clutch = false;
  rig.in.clutch_capacity_nm = rig.s(120.0);
  rig.in.T_driver_nm = rig.s(150.0);
  ASSERT_EQ(rig.step().phase, ShiftPhase::torque_restore);
  rig.step();
  ASSERT_EQ(rig.out().engine.mode, InterventionMode::set);
  const double first = to_double(rig.out().engine.torque_nm);
  for (int k = 0; k < 100; ++k)
    rig.step();
  EXPECT_GT(to_double(rig.out().engine.torque_nm), first);  // towards the driver's 150
  // 0.25 s and the 1-s grace: 1250 steps in the restore, then Drive.
  const int steps = rig.run_until(ShiftPhase::drive, 2000);
  EXPECT_NEAR(steps + 102, 1251, 2);
  EXPECT_LT(rig.capacity_nm(), 400.0);
}

// --- More recoveries --------------------------------------------------------------------

// Aborted in neutral for lost feedback, but the road speed does not suit the target gear any
// more (the engine would lug in it): the origin gear instead.
TYPED_TEST(Sequencer, AbortInNeutralTakesTheOriginGearWhenTheTargetDoesNotFit) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::gear_engage);
  rig.echo_gear = false;
  rig.in.w_l_rad_s = rig.s(800.0 * kRadSPerRpm / 2.2);  // 800 rpm in II: below lugging
  rig.in.feedback_ok = false;
  ASSERT_EQ(rig.step().phase, ShiftPhase::abort);
  for (int k = 0; k < 60; ++k)
    rig.step();
  rig.in.feedback_ok = true;
  EXPECT_EQ(rig.step().phase, ShiftPhase::gear_engage);
  EXPECT_EQ(rig.out().to_gear, 1);
}

// Aborted for lost feedback in the origin gear, and the scheduler no longer wants the shift:
// the clutch closes on the origin gear.
TYPED_TEST(Sequencer, AbortForLostFeedbackClosesOnTheOriginGearWhenTheShiftIsNoLongerWanted) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_release);
  rig.echo_gear = false;
  rig.in.feedback_ok = false;
  ASSERT_EQ(rig.step().phase, ShiftPhase::abort);
  rig.in.feedback_ok = true;
  rig.in.target_gear = 1;
  EXPECT_GT(rig.run_until(ShiftPhase::clutch_engage, 300), 0);
  EXPECT_EQ(rig.out().to_gear, 1);
}

// Not locked, the clutch open (stopped): a gear change needs no release and starts at once.
TYPED_TEST(Sequencer, WithTheClutchOpenAShiftStartsWithoutARelease) {
  Rig<TypeParam> rig;
  rig.sequencer.resume(1, TypeParam{}, false);
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.set_engine_rpm(900.0);  // below the launch bite: the clutch stays open
  rig.in.w_l_rad_s = TypeParam{};
  rig.step();
  rig.in.target_gear = 2;
  EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_release);
  EXPECT_GT(rig.run_until(ShiftPhase::neutral, 5), 0);  // the clutch is already open
}

// Neutral selected in neutral: nothing to take out; Drive selected with the clutch still
// reported closed: no gear is engaged against it.
TYPED_TEST(Sequencer, SelectorInNeutralAndAClosedClutchMoveNoGear) {
  Rig<TypeParam> rig;
  rig.echo_gear = false;
  rig.echo_clutch = false;
  rig.in.engaged_gear = 0;
  rig.in.neutral = true;
  rig.sequencer.resume(0, TypeParam{}, false);
  rig.in.drive_selected = false;
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);
  rig.in.drive_selected = true;
  rig.in.clutch_capacity_nm = rig.s(50.0);  // reported closed
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::hold);
  rig.in.clutch_capacity_nm = TypeParam{};
  rig.step();
  EXPECT_EQ(rig.out().gear_request, GearRequest::engage);
}

// --- Sanitising -------------------------------------------------------------------------

template <typename Scalar>
class SequencerNan : public ::testing::Test {};
using FloatingScalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(SequencerNan, FloatingScalars);

// A model that answers NaN (a diverged observer) must not put NaN on the clutch command:
// the limiters give their limit, and the command recovers once the model does.
TYPED_TEST(SequencerNan, NanFromTheModelNeverReachesTheClutchCommand) {
  Rig<TypeParam> rig;
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.model.nan_dynamics = true;
  for (int k = 0; k < 50; ++k) {
    rig.engine_at_gear(2, 500.0);
    rig.step();
    ASSERT_TRUE(std::isfinite(rig.capacity_nm())) << k;
  }
  // The model is back, the slip above the profile (which began at 1308 rpm): the loop asks
  // the clutch for torque again.
  rig.model.nan_dynamics = false;
  rig.engine_at_gear(2, 2000.0);
  rig.step();
  EXPECT_EQ(rig.phase(), ShiftPhase::clutch_engage);
  EXPECT_TRUE(std::isfinite(rig.capacity_nm()));
  EXPECT_GT(rig.capacity_nm(), 0.0);
}

TYPED_TEST(SequencerNan, NanCapacityReportInDriveRecoversToHold) {
  Rig<TypeParam> rig;
  rig.echo_clutch = false;
  rig.sequencer.resume(1, std::numeric_limits<TypeParam>::quiet_NaN(), true);
  rig.step();
  EXPECT_TRUE(std::isfinite(rig.capacity_nm()));
}

}  // namespace
}  // namespace flyshift::firmware
