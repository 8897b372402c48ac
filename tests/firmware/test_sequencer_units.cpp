// The shift sequencer's own units, each on its own: the engagement's slip profile and slip
// loop (engagement_profile.hpp), the launch and stall control (launch_control.hpp) and the
// ratio change's engine-speed control (engine_speed_control.hpp). In double, float and
// Q40_24.
#include <gtest/gtest.h>

#include <cmath>

#include "flyshift/firmware/engagement_profile.hpp"
#include "flyshift/firmware/engine_speed_control.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/launch_control.hpp"

namespace flyshift::firmware {
namespace {

template <typename Scalar>
class SequencerUnits : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }
  // Float and the Q format carry the profile's polynomials with less precision.
  static double tolerance(double scale) {
    return (std::is_same_v<Scalar, double> ? 1e-9 : 2e-4) * (1.0 + scale);
  }
};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(SequencerUnits, Scalars);

// --- Engagement profile -----------------------------------------------------------------

template <typename Scalar>
typename EngagementProfile<Scalar>::Plan plan(double slip_rad_s, double rate_now_rad_s2) {
  typename EngagementProfile<Scalar>::Plan p{};
  p.slip_rad_s = from_double<Scalar>(slip_rad_s);
  p.duration_s = from_double<Scalar>(0.45);
  p.longest_duration_s = from_double<Scalar>(2.0);
  p.usable_capacity_nm = from_double<Scalar>(280.0);
  // s' = a + b T_cl with b = -2 rad/s^2 per N m; the clutch reports 50 N m now, so the rate
  // now is a - 100.
  p.dynamics = {from_double<Scalar>(rate_now_rad_s2 + 100.0), from_double<Scalar>(-2.0)};
  p.capacity_now_nm = from_double<Scalar>(50.0);
  p.lockup_slip_rate_rad_s2 = from_double<Scalar>(100.0 * kRadSPerRpm);
  return p;
}

// s(0) = s0 and s'(0) = v0 (the clutch torque continues, no step); at the end the slip is
// -d (just beyond synchronism) with zero rate: the quintic's boundary conditions.
TYPED_TEST(SequencerUnits, ProfileStartsAtTheSlipAndItsRateAndEndsAtRestBeyondSynchronism) {
  EngagementProfile<TypeParam> profile;
  profile.begin(plan<TypeParam>(100.0, -50.0));
  const double T = to_double(profile.duration_s());
  EXPECT_NEAR(T, 0.45, 1e-6);  // 1.875 x 100 / (2 x 280 - 50 ...) is reachable within 0.45
  const auto start = profile.reference(TypeParam{}, TypeParam{});
  EXPECT_NEAR(to_double(start.slip_rad_s), 100.0, this->tolerance(100.0));
  EXPECT_NEAR(to_double(start.slip_rate_rad_s2), -50.0, this->tolerance(50.0));
  EXPECT_NEAR(to_double(profile.start_rate_term_rad_s()), -50.0 * 0.45, this->tolerance(22.5));
  const auto end = profile.reference(this->s(T), TypeParam{});
  const double d = to_double(profile.overshoot_rad_s());
  EXPECT_GT(d, 0.0);
  EXPECT_LT(d, 1.0 * kRadSPerRpm);  // a fraction of an rpm
  EXPECT_NEAR(to_double(end.slip_rad_s), -d, this->tolerance(1.0));
  EXPECT_NEAR(to_double(end.slip_rate_rad_s2), 0.0, this->tolerance(1.0));
  EXPECT_EQ(to_double(end.progress), 1.0);
  // Beyond the end it stays there.
  const auto after = profile.reference(this->s(2.0 * T), TypeParam{});
  EXPECT_EQ(after.slip_rad_s, end.slip_rad_s);
}

// The rate is read ahead: with the lead the reference rate is the profile's rate later.
TYPED_TEST(SequencerUnits, ProfileRateIsReadOneLeadAhead) {
  EngagementProfile<TypeParam> profile;
  profile.begin(plan<TypeParam>(100.0, 0.0));
  const auto later = profile.reference(this->s(0.2), TypeParam{});
  const auto led = profile.reference(this->s(0.18), this->s(0.02));
  EXPECT_NEAR(to_double(led.slip_rate_rad_s2), to_double(later.slip_rate_rad_s2),
              this->tolerance(300.0));
  EXPECT_NE(to_double(led.slip_rad_s), to_double(later.slip_rad_s));
}

// A slip the clutch cannot close in the calibrated time (the model: the usable capacity
// gives too low a rate) stretches the profile to what it can do, never past the timeout.
TYPED_TEST(SequencerUnits, ProfileIsStretchedToWhatTheClutchCanDo) {
  EngagementProfile<TypeParam> profile;
  auto p = plan<TypeParam>(300.0, 0.0);
  // a = 100, b = -2: with 280 N m the slip falls at -(100 - 560) = 460 rad/s^2; the steepest
  // rate of the profile is 1.875 s0 / T: T = 1.875 x 300 / 460 = 1.223 s.
  profile.begin(p);
  EXPECT_NEAR(to_double(profile.duration_s()), 1.875 * 300.0 / 460.0, 1e-3);
  p.longest_duration_s = this->s(1.0);
  profile.begin(p);
  EXPECT_NEAR(to_double(profile.duration_s()), 1.0, 1e-6);
}

// The starting rate is limited to twice the mean closing rate either way.
TYPED_TEST(SequencerUnits, ProfileStartRateIsLimited) {
  EngagementProfile<TypeParam> profile;
  profile.begin(plan<TypeParam>(10.0, -1000.0));
  EXPECT_NEAR(to_double(profile.start_rate_term_rad_s()), -20.0, 1e-4);
  profile.begin(plan<TypeParam>(10.0, 1000.0));
  EXPECT_NEAR(to_double(profile.start_rate_term_rad_s()), 20.0, 1e-4);
}

// The negative slip (a down shift's engine below synchronism) mirrors the profile.
TYPED_TEST(SequencerUnits, NegativeSlipMirrorsTheProfile) {
  EngagementProfile<TypeParam> up;
  EngagementProfile<TypeParam> down;
  up.begin(plan<TypeParam>(80.0, -40.0));
  // The clutch's torque now pushes the slip up: s' = a + b (-C); with a mirrored, the rate
  // now (a - 2 x -50 = 40) and the reachable rate mirror the up shift's.
  auto p = plan<TypeParam>(-80.0, 40.0);
  p.dynamics = {this->s(-60.0), this->s(-2.0)};
  down.begin(p);
  for (const double t : {0.0, 0.1, 0.3, 0.45}) {
    EXPECT_NEAR(to_double(down.reference(this->s(t), TypeParam{}).slip_rad_s),
                -to_double(up.reference(this->s(t), TypeParam{}).slip_rad_s), this->tolerance(80.0))
        << t;
  }
}

// The slip loop: on the profile it wants the profile's rate; off it, proportional plus an
// integral that grows with the error (k^2 / 4 per second).
TYPED_TEST(SequencerUnits, SlipLoopIsTheProfileRatePlusAPiOnTheError) {
  EngagementProfile<TypeParam> profile;
  profile.begin(plan<TypeParam>(100.0, 0.0));
  const auto r = profile.reference(this->s(0.1), TypeParam{});
  EXPECT_NEAR(to_double(profile.wanted_slip_rate(r, r.slip_rad_s, this->s(12.0), this->s(1e-3))),
              to_double(r.slip_rate_rad_s2), this->tolerance(300.0));
  // 1 rad/s above the profile for 10 steps: -12 - 36 x 0.001 x k for the k-th step.
  double wanted = 0.0;
  for (int k = 1; k <= 10; ++k) {
    wanted = to_double(
        profile.wanted_slip_rate(r, r.slip_rad_s + this->s(1.0), this->s(12.0), this->s(1e-3)));
  }
  EXPECT_NEAR(wanted - to_double(r.slip_rate_rad_s2), -12.0 - 36.0 * 0.010, 2e-3);
  // begin() clears the integral.
  profile.begin(plan<TypeParam>(100.0, 0.0));
  const auto again = profile.reference(this->s(0.1), TypeParam{});
  EXPECT_NEAR(to_double(profile.wanted_slip_rate(again, again.slip_rad_s + this->s(1.0),
                                                 this->s(12.0), this->s(1e-3))) -
                  to_double(again.slip_rate_rad_s2),
              -12.0 - 36.0 * 0.001, 2e-3);
}

// --- Launch control ---------------------------------------------------------------------

TYPED_TEST(SequencerUnits, LaunchCapacityFollowsTheEngineSpeedAboveTheBite) {
  LaunchControl<TypeParam> launch;
  launch.configure(Calibration<TypeParam>{});
  // 0.3 N m/rpm above 1000 rpm.
  EXPECT_NEAR(to_double(launch.capacity_nm(this->s(1500.0))), 150.0, 0.01);
  EXPECT_NEAR(to_double(launch.capacity_nm(this->s(1000.0))), 0.0, 0.01);
  EXPECT_LT(to_double(launch.capacity_nm(this->s(900.0))), 0.0);  // the caller clamps
  EXPECT_FALSE(launch.locked());
}

TYPED_TEST(SequencerUnits, LaunchLocksWhenSynchronousAboveStallProtection) {
  LaunchControl<TypeParam> launch;
  launch.configure(Calibration<TypeParam>{});
  const TypeParam small_slip = this->s(20.0 * kRadSPerRpm);  // below lockup_slip_rpm (25)
  EXPECT_FALSE(launch.locks(this->s(800.0), small_slip));    // below stall protection (850)
  EXPECT_FALSE(launch.locks(this->s(1500.0), this->s(30.0 * kRadSPerRpm)));  // slipping
  EXPECT_TRUE(launch.locks(this->s(1500.0), small_slip));
  EXPECT_TRUE(launch.locked());
}

TYPED_TEST(SequencerUnits, LockedClutchUnlocksForStallProtectionOrABreakaway) {
  LaunchControl<TypeParam> launch;
  launch.configure(Calibration<TypeParam>{});
  launch.set_locked(true);
  // Up to four times the lock-up slip (100 rpm) it stays locked.
  EXPECT_TRUE(launch.stays_locked(this->s(2000.0), this->s(99.0 * kRadSPerRpm)));
  EXPECT_FALSE(launch.stays_locked(this->s(2000.0), this->s(101.0 * kRadSPerRpm)));
  EXPECT_FALSE(launch.locked());
  launch.set_locked(true);
  EXPECT_FALSE(launch.stays_locked(this->s(840.0), TypeParam{}));  // stall protection
  launch.set_locked(true);
  launch.configure(Calibration<TypeParam>{});
  EXPECT_FALSE(launch.locked());  // configure starts unlocked
}

// --- Engine speed control ---------------------------------------------------------------

// A model the test knows: w_e' = (T_e - T_cl) / J_e, w_l' = tau T_cl / J_l.
template <typename Scalar>
class LinearModel final : public DrivelineModel<Scalar> {
 public:
  [[nodiscard]] Scalar gear_ratio(int gear) const override {
    return gear == 2 ? from_double<Scalar>(2.2) : Scalar{};
  }
  void predict_slipping(Scalar /*w_e*/, Scalar /*w_l*/, Scalar T_e, Scalar T_cl, int gear,
                        Scalar& w_e_dot, Scalar& w_l_dot) const override {
    w_e_dot = (T_e - T_cl) / J_e + offset;
    w_l_dot = gear_ratio(gear) * T_cl / from_double<Scalar>(9.0);
  }
  [[nodiscard]] SlipDynamics<Scalar> slip_dynamics(Scalar, Scalar, Scalar, int) const override {
    return {};
  }
  [[nodiscard]] Scalar clutch_torque_estimate_nm() const override { return Scalar{}; }
  Scalar J_e = from_double<Scalar>(0.9);
  Scalar offset = from_double<Scalar>(-5.0);  // drag: the engine decelerates at 5 rad/s^2
};

// The torque that gives w_e' = k (tau w_l - w_e) (w_l' = 0 with the clutch open), solved
// from the model: T_e = J_e (w_e' - offset).
TYPED_TEST(SequencerUnits, SpeedControlSolvesTheTorqueForTheWantedEngineAcceleration) {
  const LinearModel<TypeParam> model;
  const EngineSpeedControl<TypeParam> control{this->s(12.0)};
  const double w_l = 100.0;
  const double w_e = 2.2 * w_l + 30.0;  // 30 rad/s above synchronism
  const double wanted = 12.0 * (-30.0);
  const double expected = 0.9 * (wanted + 5.0);
  EXPECT_NEAR(to_double(control.torque_nm(model, this->s(w_e), this->s(w_l), 2, this->s(77.0))),
              expected, 0.05);
}

TYPED_TEST(SequencerUnits, SpeedControlFallsBackWithoutAuthority) {
  LinearModel<TypeParam> model;
  model.J_e = this->s(-1.0);  // torque slows the engine: the model gives no authority
  const EngineSpeedControl<TypeParam> control{this->s(12.0)};
  EXPECT_EQ(to_double(control.torque_nm(model, this->s(250.0), this->s(100.0), 2, this->s(77.0))),
            77.0);
}

}  // namespace
}  // namespace flyshift::firmware
