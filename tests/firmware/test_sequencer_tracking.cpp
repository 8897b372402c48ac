// max_power's up shift with the output torque tracked (calibration upshift_fill_fraction):
// from the release to the lock-up the engine torque is the one the driveline model says keeps
// the vehicle's acceleration at a share of what it was before the shift. Against the stub
// driveline of sequencer_rig.hpp with a planetary share of the engine torque (0.5), so every
// request can be checked by hand: with the clutch carrying 5 N m locked in I (tau 3.9), the
// acceleration before the shift is (3.9 * 5 + 0.5 * 100) / J_l = 69.5 / J_l.
#include <gtest/gtest.h>

#include "sequencer_rig.hpp"

namespace flyshift::firmware {
namespace {

using test::Rig;

template <typename Scalar>
class SequencerTracking : public ::testing::Test {};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(SequencerTracking, Scalars);

// 0.5 N m: Q40_24 and float round the two predictions' difference.
constexpr double kTorqueToleranceNm = 0.5;

template <typename Scalar>
void with_planetary(Rig<Scalar>& rig, double fill) {
  rig.c.upshift_fill_fraction = from_double<Scalar>(fill);
  rig.configure();
  rig.model.planetary_share = from_double<Scalar>(0.5);
  rig.model.clutch_torque_nm = from_double<Scalar>(5.0);
  rig.echo_acknowledgement = true;
}

TYPED_TEST(SequencerTracking, OffByDefaultTheEngineKeepsTheDriversTorque) {
  Rig<TypeParam> rig;
  rig.model.planetary_share = from_double<TypeParam>(0.5);
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
}

// Release, neutral and gear engage: the clutch about to open or open, the engine alone
// drives the vehicle: T_e = fill * 69.5 / 0.5, on the fast path.
TYPED_TEST(SequencerTracking, WithTheClutchOpenTheEngineTorqueKeepsTheShareOfTheAcceleration) {
  for (const double fill : {0.8, 1.0}) {
    Rig<TypeParam> rig;
    with_planetary(rig, fill);
    const double expected_nm = fill * 69.5 / 0.5;
    rig.in.target_gear = 2;
    ASSERT_EQ(rig.step().phase, ShiftPhase::clutch_release);
    rig.step();  // the release's first step
    ASSERT_EQ(rig.phase(), ShiftPhase::clutch_release);
    EXPECT_EQ(rig.out().engine.mode, InterventionMode::set) << fill;
    EXPECT_NEAR(to_double(rig.out().engine.torque_nm), expected_nm, kTorqueToleranceNm) << fill;
    EXPECT_TRUE(rig.out().engine.fast_path);
    ASSERT_GT(rig.run_until(ShiftPhase::neutral), 0);
    EXPECT_NEAR(to_double(rig.out().engine.torque_nm), expected_nm, kTorqueToleranceNm) << fill;
    ASSERT_GT(rig.run_until(ShiftPhase::gear_engage), 0);
    EXPECT_NEAR(to_double(rig.out().engine.torque_nm), expected_nm, kTorqueToleranceNm) << fill;
  }
}

// The engagement, new gear II (tau 2.2): the clutch's torque drives the vehicle too, so the
// engine gives what is missing: T_e = (0.8 * 69.5 - 2.2 T_cl) / 0.5; as the clutch takes
// over, the request goes to its lower limit, and a request above the upper limit is held there.
TYPED_TEST(SequencerTracking, WhileTheClutchClosesTheEngineGivesWhatTheClutchDoesNot) {
  Rig<TypeParam> rig;
  with_planetary(rig, 0.8);
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.model.clutch_torque_nm = from_double<TypeParam>(5.0);
  rig.step();
  ASSERT_EQ(rig.phase(), ShiftPhase::clutch_engage);
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), (0.8 * 69.5 - 2.2 * 5.0) / 0.5,
              kTorqueToleranceNm);
  rig.model.clutch_torque_nm = from_double<TypeParam>(100.0);
  rig.step();
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), to_double(rig.c.engine_request_min_nm),
              kTorqueToleranceNm);
  rig.model.clutch_torque_nm = from_double<TypeParam>(-100.0);
  rig.step();
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), to_double(rig.c.engine_request_max_nm),
              kTorqueToleranceNm);
}

// Over the profile's last upshift_torque_lead_s the request goes back to the driver's torque
// (the engine's rise lags): past the profile's end it is at least the driver's.
TYPED_TEST(SequencerTracking, TheTorqueIsHandedBackBeforeTheLockUp) {
  Rig<TypeParam> rig;
  with_planetary(rig, 0.8);
  rig.upshift_into(ShiftPhase::clutch_engage);
  rig.echo_clutch = false;  // no capacity to hold: the clutch never locks, the engagement goes on
  rig.model.clutch_torque_nm = from_double<TypeParam>(100.0);  // the tracking alone: -40
  rig.in.clutch_capacity_nm = from_double<TypeParam>(0.0);
  double early_nm = 0.0;
  for (int k = 0; k < 20; ++k)
    early_nm = to_double(rig.step().engine.torque_nm);
  EXPECT_NEAR(early_nm, to_double(rig.c.engine_request_min_nm), kTorqueToleranceNm);
  // The profile lasts at most clutch_engage_timeout_s (2 s); 1.9 s in, it is over.
  for (int k = 0; k < 1880 && rig.phase() == ShiftPhase::clutch_engage; ++k)
    rig.step();
  ASSERT_EQ(rig.phase(), ShiftPhase::clutch_engage);
  EXPECT_GE(to_double(rig.out().engine.torque_nm),
            to_double(rig.in.T_driver_nm) - kTorqueToleranceNm);
}

// Only max_power's up shifts track: a down shift, and min_slip's up shift, do what they did.
TYPED_TEST(SequencerTracking, OnlyMaxPowersUpShiftsTrack) {
  {
    Rig<TypeParam> rig;
    with_planetary(rig, 1.0);
    rig.in.engaged_gear = 3;
    rig.sequencer.resume(3, rig.c.clutch_hold_capacity_nm, true);
    rig.synchronise(3);
    rig.in.target_gear = 2;
    EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_release);
    rig.step();
    EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
  }
  {
    Rig<TypeParam> rig(ShiftStrategy::min_slip);
    with_planetary(rig, 1.0);
    rig.in.target_gear = 2;
    EXPECT_EQ(rig.step().phase, ShiftPhase::clutch_release);
    rig.step();
    EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
  }
}

// An engine the TCU may not ask (no interventions) is not tracked: the shift goes on with
// the driver's torque.
TYPED_TEST(SequencerTracking, NoTrackingWithoutTheEngine) {
  Rig<TypeParam> rig;
  with_planetary(rig, 1.0);
  rig.in.engine_available = false;
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
}

// Without the engine's authority over the vehicle (no planetary: an AMT's driveline) the
// model cannot say which torque keeps the acceleration: the driver's torque is asked for.
TYPED_TEST(SequencerTracking, WithoutAuthorityTheDriversTorqueIsAskedFor) {
  Rig<TypeParam> rig;
  with_planetary(rig, 1.0);
  rig.model.planetary_share = TypeParam{};
  rig.upshift_into(ShiftPhase::gear_engage);
  EXPECT_NEAR(to_double(rig.out().engine.torque_nm), to_double(rig.in.T_driver_nm),
              kTorqueToleranceNm);
}

// An abort ends the tracking: the abort drops the request.
TYPED_TEST(SequencerTracking, AnAbortDropsTheRequest) {
  Rig<TypeParam> rig;
  with_planetary(rig, 1.0);
  rig.echo_gear = false;  // neutral never reported: the neutral phase times out
  rig.upshift_into(ShiftPhase::clutch_release);
  ASSERT_GT(rig.run_until(ShiftPhase::abort), 0);
  for (int k = 0; k < 10; ++k)
    rig.step();
  EXPECT_EQ(rig.out().engine.mode, InterventionMode::none);
}

}  // namespace
}  // namespace flyshift::firmware
