// SpeedPlausibility (speed_plausibility.hpp) as a specification, for each scalar the firmware is
// built with (double, float, Q40_24). The speeds are made here, in double, from the two
// relations the unit checks: the primary shaft geared to the output, w_p = tau(g) w_l, and the
// planetary's kinematics, w_f = alpha_p w_e - alpha_s w_l (paper eq. 6), with the calibration's
// own ratios read back from the scalar. A wrong sensor is one reading moved off by a chosen
// multiple q of its residual's tolerance (absolute + ratio x |expected|): q > 1 bad, q < 1/2
// clearly good, between ambiguous. The verdict's time is counted in updates (one a control step,
// step_s): a leaky count, +2 a suspect step, -1 another, judged at 2 round(time / step).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::ScalarName;

// The speeds as the TCU passes them, in double (rad/s).
struct Reading {
  double w_e_rad_s = 0.0;
  double w_p_rad_s = 0.0;
  double w_l_rad_s = 0.0;
  double w_f_measured_rad_s = 0.0;
  double w_f_kinematic_rad_s = 0.0;  // the observer's eq. 6 from the engine and output readings
  int engaged_gear = 0;
  bool engine_valid = true;
  bool primary_valid = true;
  bool output_valid = true;
  bool flywheel_valid = true;
};

// Which verdicts are set, as a readable list ("" when none).
std::string verdicts_of(const SpeedPlausibilityVerdict& v) {
  std::string names;
  const auto add = [&names](bool set, const char* name) {
    if (set) names += names.empty() ? name : std::string{" "} + name;
  };
  add(v.output_implausible, "output");
  add(v.primary_implausible, "primary");
  add(v.flywheel_implausible, "flywheel");
  add(v.unattributed, "unattributed");
  return names;
}

// Quotients of a residual over its tolerance (see the top comment).
constexpr double kBad = 2.0;
constexpr double kJustBad = 1.01;
constexpr double kJustNotBad = 0.99;  // ambiguous
constexpr double kAmbiguous = 0.75;
constexpr double kJustNotGood = 0.51;  // ambiguous
constexpr double kJustGood = 0.49;

template <typename Scalar>
class SpeedPlausibilityTest : public ::testing::Test {
 protected:
  void SetUp() override { configure(); }
  void configure() { unit_.configure(calibration_); }

  // Updates the leaky count needs for a steady fault: round(time / step) (the calibration's
  // values as the scalar holds them).
  int steps_to_verdict() const {
    return static_cast<int>(std::lround(to_double(calibration_.speed_plausibility_time_s) /
                                        to_double(calibration_.step_s)));
  }
  double ratio(int gear) const {
    return to_double(calibration_.gear_ratios[static_cast<std::size_t>(gear - 1)]);
  }
  // eq. 6: the flywheel's speed from the engine's and the output's.
  double kinematic_flywheel(double w_e_rad_s, double w_l_rad_s) const {
    return to_double(calibration_.alpha_p) * w_e_rad_s -
           to_double(calibration_.alpha_s) * w_l_rad_s;
  }
  double tolerance(double expected_rad_s) const {
    return to_double(calibration_.speed_plausibility_tolerance_rad_s) +
           to_double(calibration_.speed_plausibility_tolerance_ratio) * std::abs(expected_rad_s);
  }

  // Every sensor right: in `gear` at output speed w_l, the clutch locked (w_e = w_p), the
  // flywheel at eq. 6.
  Reading consistent(int gear, double w_l_rad_s) const {
    Reading r{};
    r.engaged_gear = gear;
    r.w_l_rad_s = w_l_rad_s;
    r.w_p_rad_s = ratio(gear) * w_l_rad_s;
    r.w_e_rad_s = r.w_p_rad_s;
    r.w_f_measured_rad_s = kinematic_flywheel(r.w_e_rad_s, r.w_l_rad_s);
    r.w_f_kinematic_rad_s = r.w_f_measured_rad_s;
    return r;
  }
  // The gear residual at q times its tolerance: the primary sensor off.
  Reading primary_off(Reading r, double q) const {
    const double expected = ratio(r.engaged_gear) * r.w_l_rad_s;
    r.w_p_rad_s = expected + q * tolerance(expected);
    return r;
  }
  // The kinematic residual at q times its tolerance: the flywheel sensor off.
  Reading flywheel_off(Reading r, double q) const {
    r.w_f_measured_rad_s = r.w_f_kinematic_rad_s + q * tolerance(r.w_f_kinematic_rad_s);
    return r;
  }
  // The output sensor off by `error`: both expectations move (the observer's eq. 6 takes the
  // output reading too).
  Reading output_off(Reading r, double error_rad_s) const {
    r.w_l_rad_s += error_rad_s;
    r.w_f_kinematic_rad_s = kinematic_flywheel(r.w_e_rad_s, r.w_l_rad_s);
    return r;
  }

  SpeedPlausibilityVerdict update(const Reading& r) {
    SpeedPlausibilityInputs<Scalar> in{};
    in.w_e_rad_s = from_double<Scalar>(r.w_e_rad_s);
    in.w_p_rad_s = from_double<Scalar>(r.w_p_rad_s);
    in.w_l_rad_s = from_double<Scalar>(r.w_l_rad_s);
    in.w_f_measured_rad_s = from_double<Scalar>(r.w_f_measured_rad_s);
    in.w_f_kinematic_rad_s = from_double<Scalar>(r.w_f_kinematic_rad_s);
    in.engaged_gear = r.engaged_gear;
    in.engine_valid = r.engine_valid;
    in.primary_valid = r.primary_valid;
    in.output_valid = r.output_valid;
    in.flywheel_valid = r.flywheel_valid;
    return unit_.update(in);
  }
  // `steps` updates with the same reading; the verdicts after the last.
  std::string run(const Reading& r, int steps) {
    for (int k = 0; k < steps; ++k)
      static_cast<void>(update(r));
    return verdicts_of(unit_.verdict());
  }
  // A steady fault: nothing one update before the time, `expected` at it.
  void expect_verdict_after_exactly_the_time(const Reading& r, const std::string& expected,
                                             const std::string& what) {
    const int steps = steps_to_verdict();
    EXPECT_EQ(run(r, steps - 1), "") << what << ": one step before the time";
    EXPECT_FALSE(unit_.verdict().any()) << what;
    EXPECT_EQ(verdicts_of(update(r)), expected) << what << ": at the time";
    EXPECT_TRUE(unit_.verdict().any()) << what;
  }
  // Long enough for any verdict (ten times the time): none.
  void expect_never(const Reading& r, const std::string& what) {
    EXPECT_EQ(run(r, 10 * steps_to_verdict()), "") << what;
  }

  Calibration<Scalar> calibration_{};
  SpeedPlausibility<Scalar> unit_;
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(SpeedPlausibilityTest, Scalars, ScalarName);

// ---- Consistent speeds ------------------------------------------------------------------

TYPED_TEST(SpeedPlausibilityTest, ConsistentSpeedsNeverFlagInAnyGearAtAnySpeed) {
  EXPECT_EQ(this->steps_to_verdict(), 50);  // 0.05 s at 1 ms: the defaults
  for (int gear = 1; gear <= kGearCount; ++gear) {
    for (const double w_l_rad_s : {0.0, 5.0, 60.0, 250.0, -15.0}) {
      this->unit_.reset();
      this->expect_never(this->consistent(gear, w_l_rad_s),
                         "gear " + std::to_string(gear) + " at " + std::to_string(w_l_rad_s));
    }
  }
  // Both residuals just clearly good: still nothing.
  this->unit_.reset();
  this->expect_never(
      this->flywheel_off(this->primary_off(this->consistent(3, 80.0), kJustGood), -kJustGood),
      "both residuals just below half their tolerance");
}

// ---- Attribution, each after exactly the time -----------------------------------------

// The gear residual bad, the kinematic one good: the primary sensor, in every gear (the ratio
// of the engaged gear, not another's).
TYPED_TEST(SpeedPlausibilityTest, PrimaryWrongIsPrimaryImplausibleAfterExactlyTheTime) {
  for (int gear = 1; gear <= kGearCount; ++gear) {
    this->unit_.reset();
    this->expect_verdict_after_exactly_the_time(
        this->primary_off(this->consistent(gear, 60.0), kBad), "primary",
        "gear " + std::to_string(gear));
  }
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->primary_off(this->consistent(2, 60.0), -kBad),
                                              "primary", "primary reading low");
}

// The kinematic residual bad, the gear one good: the flywheel sensor.
TYPED_TEST(SpeedPlausibilityTest, FlywheelWrongIsFlywheelImplausibleAfterExactlyTheTime) {
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(this->consistent(2, 60.0), kBad),
                                              "flywheel", "flywheel reading high");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(this->consistent(4, 90.0), -kBad),
                                              "flywheel", "flywheel reading low");
}

// The output sensor is in both residuals: both bad.
TYPED_TEST(SpeedPlausibilityTest, OutputWrongIsOutputImplausibleAfterExactlyTheTime) {
  // Gear 2 at 50 rad/s: w_p 110; reading 60 gives expected 132, residual 22 over 13.96; eq. 6
  // gives 5.71 for a flywheel at 25.71, residual 20 over 10.17. Both bad.
  const Reading high = this->output_off(this->consistent(2, 50.0), 10.0);
  this->expect_verdict_after_exactly_the_time(high, "output", "output reading high");
  this->unit_.reset();
  const Reading low = this->output_off(this->consistent(2, 50.0), -10.0);
  this->expect_verdict_after_exactly_the_time(low, "output", "output reading low");
}

// One residual bad and the other not clearly good (ambiguous): the output too, the sensor in
// both (a growing output error reaches the two tolerances at different times).
TYPED_TEST(SpeedPlausibilityTest, OneResidualBadTheOtherAmbiguousIsTheOutput) {
  const Reading base = this->consistent(3, 70.0);
  this->expect_verdict_after_exactly_the_time(
      this->flywheel_off(this->primary_off(base, kBad), kAmbiguous), "output",
      "gear bad, kinematic ambiguous");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(
      this->flywheel_off(this->primary_off(base, kAmbiguous), kBad), "output",
      "kinematic bad, gear ambiguous");
}

// "Clearly good" is below half the tolerance, exactly: just below, the other residual's sensor;
// just above, ambiguous, hence the output.
TYPED_TEST(SpeedPlausibilityTest, ClearlyGoodIsBelowHalfTheTolerance) {
  const Reading base = this->consistent(2, 60.0);
  this->expect_verdict_after_exactly_the_time(
      this->flywheel_off(this->primary_off(base, kBad), kJustGood), "primary",
      "kinematic just clearly good");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(
      this->flywheel_off(this->primary_off(base, kBad), kJustNotGood), "output",
      "kinematic just not clearly good");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(
      this->primary_off(this->flywheel_off(base, kBad), -kJustGood), "flywheel",
      "gear just clearly good");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(
      this->primary_off(this->flywheel_off(base, kBad), -kJustNotGood), "output",
      "gear just not clearly good");
}

// An ambiguous residual (between half and the whole tolerance) is nobody's fault, alone or
// with the other ambiguous too.
TYPED_TEST(SpeedPlausibilityTest, AmbiguousResidualsBlameNobody) {
  const Reading base = this->consistent(3, 70.0);
  this->expect_never(this->primary_off(base, kAmbiguous), "gear ambiguous, kinematic good");
  this->expect_never(this->flywheel_off(base, kAmbiguous), "kinematic ambiguous, gear good");
  this->expect_never(this->flywheel_off(this->primary_off(base, kJustNotBad), kJustNotBad),
                     "both just inside the tolerance");
}

// Without the planetary there is no kinematic residual: a bad gear residual is the primary or
// the output sensor, not told apart; the flywheel reading is not judged.
TYPED_TEST(SpeedPlausibilityTest, WithoutPlanetaryABadGearResidualIsUnattributed) {
  this->calibration_.has_planetary = false;
  this->configure();
  const Reading base = this->consistent(2, 60.0);
  this->expect_verdict_after_exactly_the_time(this->primary_off(base, kBad), "unattributed",
                                              "primary wrong");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->output_off(base, 10.0), "unattributed",
                                              "output wrong");
  this->unit_.reset();
  this->expect_never(this->flywheel_off(base, 100.0), "flywheel wrong: not judged");
  this->expect_never(this->primary_off(base, kAmbiguous), "gear ambiguous");
  Reading output_invalid = this->primary_off(base, kBad);
  output_invalid.output_valid = false;  // the gear residual needs the output speed
  this->expect_never(output_invalid, "primary wrong, output speed invalid");
  // Back to the planetary: the same primary fault is the primary's again.
  this->calibration_.has_planetary = true;
  this->configure();
  this->expect_verdict_after_exactly_the_time(this->primary_off(base, kBad), "primary",
                                              "with the planetary again");
}

// ---- The tolerance: absolute + ratio x |expected| -------------------------------------

// At rest (expected 0) only the absolute part: 10 rad/s.
TYPED_TEST(SpeedPlausibilityTest, ToleranceAbsolutePartAtRest) {
  const Reading rest = this->consistent(1, 0.0);
  ASSERT_DOUBLE_EQ(this->tolerance(0.0), 10.0);
  this->expect_verdict_after_exactly_the_time(this->primary_off(rest, kJustBad), "primary",
                                              "gear residual 10.1 rad/s at rest");
  this->unit_.reset();
  this->expect_never(this->primary_off(rest, kJustNotBad), "gear residual 9.9 rad/s at rest");
  // Exactly the tolerance (10 / 10, exact in every scalar) is not beyond it.
  this->expect_never(this->primary_off(rest, 1.0), "gear residual exactly 10 rad/s at rest");
  // Exactly half (5 / 10) is not below half: not clearly good, so the output is suspected.
  this->expect_verdict_after_exactly_the_time(
      this->flywheel_off(this->primary_off(rest, kBad), 0.5), "output",
      "gear bad, kinematic residual exactly half its tolerance");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(rest, -kJustBad), "flywheel",
                                              "kinematic residual 10.1 rad/s at rest");
  this->unit_.reset();
  this->expect_never(this->flywheel_off(rest, -kJustNotBad), "kinematic residual 9.9 at rest");
  this->expect_never(this->flywheel_off(rest, -1.0), "kinematic residual exactly 10 at rest");
  this->expect_verdict_after_exactly_the_time(
      this->primary_off(this->flywheel_off(rest, kBad), 0.5), "output",
      "kinematic bad, gear residual exactly half its tolerance");
}

// At speed the ratio part adds: in first at 200 rad/s (w_p 780) the tolerance is
// 10 + 0.03 x 780 = 33.4 rad/s; just inside is far beyond either part alone (10, 23.4), so a
// tolerance missing either part fails. Forwards and backwards (|expected|).
TYPED_TEST(SpeedPlausibilityTest, ToleranceRatioPartAtSpeedEitherDirection) {
  for (const double w_l_rad_s : {200.0, -200.0}) {
    const std::string at = " at w_l " + std::to_string(w_l_rad_s);
    const Reading fast = this->consistent(1, w_l_rad_s);
    ASSERT_NEAR(this->tolerance(this->ratio(1) * w_l_rad_s), 33.4, 1e-4);
    this->unit_.reset();
    this->expect_verdict_after_exactly_the_time(this->primary_off(fast, kJustBad), "primary",
                                                "gear residual just outside" + at);
    this->unit_.reset();
    this->expect_never(this->primary_off(fast, kJustNotBad), "gear residual just inside" + at);
  }
  // The kinematic residual's tolerance at its own expected speed: the engine at 600 rad/s with
  // the car at rest, the flywheel at alpha_p 600 = 685.7 rad/s (eq. 6), tolerance 30.6 rad/s.
  Reading revving = this->consistent(1, 0.0);  // in first at rest, the clutch open
  revving.w_e_rad_s = 600.0;
  revving.w_f_kinematic_rad_s = this->kinematic_flywheel(600.0, 0.0);
  revving.w_f_measured_rad_s = revving.w_f_kinematic_rad_s;
  ASSERT_NEAR(this->tolerance(revving.w_f_kinematic_rad_s), 30.571, 1e-3);
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(revving, kJustBad), "flywheel",
                                              "kinematic residual just outside");
  this->unit_.reset();
  this->expect_never(this->flywheel_off(revving, kJustNotBad), "kinematic residual just inside");
}

// ---- The leaky count -------------------------------------------------------------------

// One good step takes back half a bad one: after 49 bad steps (98) and a good one (97), two more
// bad steps are needed (99, then the limit 100), not one.
TYPED_TEST(SpeedPlausibilityTest, AGoodStepTakesBackHalfABadOne) {
  const Reading consistent = this->consistent(2, 60.0);
  const Reading faulty = this->primary_off(consistent, kBad);
  const int steps = this->steps_to_verdict();
  EXPECT_EQ(this->run(faulty, steps - 1), "");
  EXPECT_EQ(verdicts_of(this->update(consistent)), "");
  EXPECT_EQ(verdicts_of(this->update(faulty)), "");
  EXPECT_EQ(verdicts_of(this->update(faulty)), "primary");
  // A step suspecting another sensor counts as good for this one.
  this->unit_.reset();
  const Reading output_suspect = this->flywheel_off(faulty, kAmbiguous);
  EXPECT_EQ(this->run(faulty, steps - 1), "");
  EXPECT_EQ(verdicts_of(this->update(output_suspect)), "");
  EXPECT_EQ(verdicts_of(this->update(faulty)), "");
  EXPECT_EQ(verdicts_of(this->update(faulty)), "primary");
}

// The count does not go below zero: a long good spell gives no credit against a later fault.
TYPED_TEST(SpeedPlausibilityTest, GoodStepsGiveNoCreditBelowZero) {
  const Reading consistent = this->consistent(2, 60.0);
  static_cast<void>(this->run(consistent, 10 * this->steps_to_verdict()));
  this->expect_verdict_after_exactly_the_time(this->primary_off(consistent, kBad), "primary",
                                              "after a long good spell");
}

// Bad two steps in five (40 %, more than a third): +2 -1 +2 -1 -1, one up a period, the peak
// at each period's third step; the limit L = 2 x 50 = 100 is reached at the third step of the
// period that starts at L - 3: update 5 (L - 3) + 3 = 488.
TYPED_TEST(SpeedPlausibilityTest, NoiseBadTwoStepsInFiveIsCaught) {
  const Reading consistent = this->consistent(2, 60.0);
  const Reading faulty = this->primary_off(consistent, kBad);
  const int limit = 2 * this->steps_to_verdict();
  const int expected_update = 5 * (limit - 3) + 3;
  const std::array<bool, 5> bad_in_period{true, false, true, false, false};
  int flagged_at = 0;
  for (int k = 1; k <= 2 * expected_update && flagged_at == 0; ++k) {
    const bool bad = bad_in_period[static_cast<std::size_t>((k - 1) % 5)];
    if (this->update(bad ? faulty : consistent).primary_implausible) flagged_at = k;
  }
  EXPECT_EQ(flagged_at, expected_update);
}

// Bad one step in four: +2 -1 -1 -1 and the floor at zero: the count never passes 2.
TYPED_TEST(SpeedPlausibilityTest, NoiseBadAQuarterOfTheTimeIsNotCaught) {
  const Reading consistent = this->consistent(2, 60.0);
  const Reading faulty = this->primary_off(consistent, kBad);
  for (int k = 0; k < 40 * this->steps_to_verdict(); ++k) {
    ASSERT_EQ(verdicts_of(this->update(k % 4 == 0 ? faulty : consistent)), "") << "update " << k;
  }
}

// Bad one step in three balances the leaky count (+2 -1 -1): never caught, as the header
// says (more than a third is).
TYPED_TEST(SpeedPlausibilityTest, NoiseBadOneStepInThreeBalancesTheCount) {
  const Reading consistent = this->consistent(2, 60.0);
  const Reading faulty = this->primary_off(consistent, kBad);
  bool caught = false;
  for (int k = 0; k < 100 * this->steps_to_verdict() && !caught; ++k) {
    caught = this->update(k % 3 == 0 ? faulty : consistent).primary_implausible;
  }
  EXPECT_FALSE(caught);
}

// ---- Latching ---------------------------------------------------------------------------

TYPED_TEST(SpeedPlausibilityTest, VerdictsLatchUntilResetOrConfigure) {
  const Reading consistent = this->consistent(2, 60.0);
  const Reading faulty = this->primary_off(consistent, kBad);
  ASSERT_EQ(this->run(faulty, this->steps_to_verdict()), "primary");
  EXPECT_EQ(this->run(consistent, 10 * this->steps_to_verdict()), "primary");
  EXPECT_TRUE(this->unit_.verdict().any());
  // Another sensor's verdict adds to it.
  EXPECT_EQ(this->run(this->output_off(consistent, 10.0), this->steps_to_verdict()),
            "output primary");
  EXPECT_EQ(this->run(consistent, 10 * this->steps_to_verdict()), "output primary");
  this->unit_.reset();
  EXPECT_EQ(verdicts_of(this->unit_.verdict()), "");
  EXPECT_FALSE(this->unit_.verdict().any());
  EXPECT_EQ(verdicts_of(this->update(consistent)), "");
  ASSERT_EQ(this->run(this->flywheel_off(consistent, kBad), this->steps_to_verdict()), "flywheel");
  EXPECT_EQ(this->run(consistent, 10 * this->steps_to_verdict()), "flywheel");
  // configure() resets too.
  this->configure();
  EXPECT_EQ(verdicts_of(this->unit_.verdict()), "");
  // The no-planetary car's verdict latches the same.
  this->calibration_.has_planetary = false;
  this->configure();
  ASSERT_EQ(this->run(faulty, this->steps_to_verdict()), "unattributed");
  EXPECT_EQ(this->run(consistent, 10 * this->steps_to_verdict()), "unattributed");
  this->unit_.reset();
  EXPECT_EQ(verdicts_of(this->unit_.verdict()), "");
}

// The counts are reset with the verdicts: a fault one step short before the reset needs its
// whole time again after it.
TYPED_TEST(SpeedPlausibilityTest, ResetAndConfigureClearThePartialCounts) {
  const Reading faulty = this->primary_off(this->consistent(2, 60.0), kBad);
  const int steps = this->steps_to_verdict();
  ASSERT_EQ(this->run(faulty, steps - 1), "");
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(faulty, "primary", "after reset");
  this->configure();
  ASSERT_EQ(this->run(faulty, steps - 1), "");
  this->configure();
  this->expect_verdict_after_exactly_the_time(faulty, "primary", "after configure");
}

// Each suspect has its own count: steps suspecting the primary do not advance the flywheel's.
TYPED_TEST(SpeedPlausibilityTest, EverySuspectHasItsOwnCount) {
  const Reading consistent = this->consistent(2, 60.0);
  const int steps = this->steps_to_verdict();
  // Primary suspected for all but one step, then the flywheel: neither count carries over.
  ASSERT_EQ(this->run(this->primary_off(consistent, kBad), steps - 1), "");
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(consistent, kBad), "flywheel",
                                              "the flywheel after the primary's count");
}

// ---- Sensors not available: the residuals that need them are not formed -----------------

TYPED_TEST(SpeedPlausibilityTest, AnInvalidSensorDisablesTheResidualsThatNeedIt) {
  const Reading base = this->consistent(2, 60.0);
  Reading r = this->primary_off(base, kBad);
  r.primary_valid = false;  // no gear residual
  this->expect_never(r, "primary wrong, reported invalid");
  r = this->flywheel_off(base, kBad);
  r.flywheel_valid = false;  // no kinematic residual
  this->expect_never(r, "flywheel wrong, reported invalid");
  r = this->flywheel_off(base, kBad);
  r.engine_valid = false;  // no kinematic residual: eq. 6 needs the engine speed
  this->expect_never(r, "flywheel wrong, engine speed invalid");
  r = this->output_off(base, 10.0);
  r.output_valid = false;  // in both residuals: neither
  this->expect_never(r, "output wrong, reported invalid");
  // With the planetary, a bad gear residual and no kinematic one (flywheel or engine speed
  // invalid) blames nobody: unattributed is the no-planetary car's verdict (see the header).
  for (const bool flywheel_invalid : {true, false}) {
    r = this->primary_off(base, kBad);
    (flywheel_invalid ? r.flywheel_valid : r.engine_valid) = false;
    this->expect_never(r, flywheel_invalid ? "primary wrong, flywheel speed invalid"
                                           : "primary wrong, engine speed invalid");
  }
  // The same readings valid again: judged (so the flags, not the readings, disabled them).
  this->expect_verdict_after_exactly_the_time(this->flywheel_off(base, kBad), "flywheel",
                                              "flywheel wrong, all valid");
}

// No gear engaged (neutral) or a gear outside 1..5: no gear residual; the kinematic one alone is
// attributed to nobody.
TYPED_TEST(SpeedPlausibilityTest, NeutralOrAGearOutsideOneToFiveHasNoGearResidual) {
  for (const int gear : {0, -1, kGearCount + 1}) {
    const std::string in_gear = " in gear " + std::to_string(gear);
    Reading r = this->consistent(2, 60.0);
    r.engaged_gear = gear;
    this->unit_.reset();
    this->expect_never(this->flywheel_off(r, kBad), "flywheel wrong" + in_gear);
    Reading primary_wild = r;
    primary_wild.w_p_rad_s = 5000.0;  // beyond any gear's expectation
    this->expect_never(primary_wild, "primary wild" + in_gear);
  }
  // Fifth gear (the last) is judged with its own ratio.
  this->unit_.reset();
  this->expect_verdict_after_exactly_the_time(this->primary_off(this->consistent(5, 60.0), kBad),
                                              "primary", "gear 5");
}

// ---- The time from the calibration ----------------------------------------------------

TYPED_TEST(SpeedPlausibilityTest, TheTimeIsTheCalibrationsRoundedToSteps) {
  this->calibration_.speed_plausibility_time_s = from_double<TypeParam>(0.02);
  this->configure();
  ASSERT_EQ(this->steps_to_verdict(), 20);
  const Reading faulty = this->primary_off(this->consistent(2, 60.0), kBad);
  this->expect_verdict_after_exactly_the_time(faulty, "primary", "0.02 s at 1 ms");
  // A slower step: 0.02 s at 2 ms is 10 updates.
  this->calibration_.step_s = from_double<TypeParam>(0.002);
  this->configure();
  ASSERT_EQ(this->steps_to_verdict(), 10);
  this->expect_verdict_after_exactly_the_time(faulty, "primary", "0.02 s at 2 ms");
  // Rounded, not truncated: 20.6 steps are 21.
  this->calibration_.step_s = from_double<TypeParam>(0.001);
  this->calibration_.speed_plausibility_time_s = from_double<TypeParam>(0.0206);
  this->configure();
  ASSERT_EQ(this->steps_to_verdict(), 21);
  this->expect_verdict_after_exactly_the_time(faulty, "primary", "0.0206 s at 1 ms");
}

// A time shorter than half a step rounds to no step; the limit stays one bad step (a limit of
// zero would flag consistent speeds at once).
TYPED_TEST(SpeedPlausibilityTest, ATimeShorterThanAStepNeedsOneBadStep) {
  this->calibration_.speed_plausibility_time_s = from_double<TypeParam>(0.005);
  this->calibration_.step_s = from_double<TypeParam>(0.02);
  this->configure();
  const Reading consistent = this->consistent(2, 60.0);
  EXPECT_EQ(verdicts_of(this->update(consistent)), "");
  EXPECT_EQ(verdicts_of(this->update(this->primary_off(consistent, kBad))), "primary");
}

}  // namespace
}  // namespace flyshift::firmware
