// ShiftScheduler (scheduler.hpp), rule by rule, as a specification, for each scalar the firmware
// is built with (double, float, Q40_24). Every threshold is checked at its value and one
// representable step beyond it (std::nextafter; one raw step of Q40_24): the comparisons are
// exact, so a `<` written as `<=` fails here. Speeds on the maps are taken at pedals that are
// dyadic fractions between the breakpoints, so the hand-interpolated map speed is exact in
// every scalar. Order of the rules, as the code applies them: gear out of 1..5, shifts not
// allowed, hard braking -> hold; over-rev protection -> up; manual mode (paddles, lugging
// protection); kickdown; the dwell; the speed maps or the rpm rule.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/scheduler.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::next_above;
using test::next_below;
using test::ScalarName;

// The default ratios (calibration.hpp): the engine speed a paddle or kickdown would give in
// another gear is engine_rpm * ratio(new) / ratio(engaged).
constexpr std::array<double, kGearCount> kRatio{3.9, 2.2, 1.4, 1.0, 0.7};
double ratio(int gear) {
  return kRatio[static_cast<std::size_t>(gear - 1)];
}
// Relative margin around thresholds that go through a ratio quotient (not exact in float or
// Q40_24, whose rounding is ~1e-7 relative): far above the rounding, far below any rule.
constexpr double kRatioMargin = 1e-4;

template <typename Scalar>
class ShiftSchedulerTest : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }

  // Driving in `gear` at `v_kmh` with `pedal`, long after the last shift, no brake, level road,
  // automatic mode. The engine speed (3000 rpm by default) is in neither protection band, so
  // only the speed maps speak unless a test says otherwise.
  static SchedulerInputs<Scalar> driving(int gear, double v_kmh, double pedal,
                                         double engine_rpm = 3000.0) {
    SchedulerInputs<Scalar> in{};
    in.gear = gear;
    in.v_kmh = s(v_kmh);
    in.pedal = s(pedal);
    in.engine_rpm = s(engine_rpm);
    in.grade_pct = s(0.0);
    in.brake_bar = s(0.0);
    in.time_since_last_shift_s = s(10.0);
    return in;
  }
  // Manual mode in `gear` at `engine_rpm`; speed and pedal where the maps would shift up.
  static SchedulerInputs<Scalar> manual(int gear, double engine_rpm) {
    SchedulerInputs<Scalar> in = driving(gear, 250.0, 0.0, engine_rpm);
    in.manual = true;
    return in;
  }

  int target(const SchedulerInputs<Scalar>& in) {
    scheduler_.configure(calibration_);
    return scheduler_.target(in);
  }

  Calibration<Scalar> calibration_{};
  ShiftScheduler<Scalar> scheduler_;
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(ShiftSchedulerTest, Scalars, ScalarName);

// ---- Speed maps ---------------------------------------------------------------------------

struct MapPoint {
  int gear;  // engaged gear
  double pedal;
  double kmh;  // the map speed, interpolated by hand from calibration.hpp's tables
};

// Up from gear g at upshift_kmh[g - 1](pedal).
constexpr std::array<MapPoint, 10> kUpshiftPoints{{
    {1, 0.0, 20.0},      // first breakpoint
    {1, 0.375, 28.0},    // 24 + (32 - 24) / 2
    {1, 0.5, 32.0},      // a breakpoint
    {1, 1.0, 44.0},      // last breakpoint
    {2, 0.125, 31.5},    // 28 + (35 - 28) / 2
    {2, 0.875, 66.0},    // 62 + (70 - 62) / 2
    {3, 0.625, 83.5},    // 72 + (95 - 72) / 2
    {3, 0.25, 52.0},     // a breakpoint
    {4, 0.375, 81.5},    // 68 + (95 - 68) / 2
    {4, 0.9375, 145.0},  // 130 + (150 - 130) * 3 / 4
}};

TYPED_TEST(ShiftSchedulerTest, SpeedMapShiftsUpAtExactlyTheInterpolatedMapSpeedNotBelow) {
  using S = TypeParam;
  for (const MapPoint& p : kUpshiftPoints) {
    auto in = this->driving(p.gear, p.kmh, p.pedal);
    EXPECT_EQ(this->target(in), p.gear + 1) << "gear " << p.gear << " pedal " << p.pedal;
    in.v_kmh = next_below(from_double<S>(p.kmh));
    EXPECT_EQ(this->target(in), p.gear) << "gear " << p.gear << " pedal " << p.pedal;
  }
}

// Down from gear g + 1 to g at downshift_kmh[g - 1](pedal).
constexpr std::array<MapPoint, 7> kDownshiftPoints{{
    {2, 0.0, 14.0},    // first breakpoint
    {2, 0.375, 18.0},  // 16 + (20 - 16) / 2
    {3, 0.625, 38.5},  // 32 + (45 - 32) / 2
    {3, 0.75, 45.0},   // a breakpoint
    {4, 0.875, 77.5},  // 70 + (85 - 70) / 2
    {5, 0.125, 48.0},  // 46 + (50 - 46) / 2
    {5, 1.0, 115.0},   // last breakpoint
}};

TYPED_TEST(ShiftSchedulerTest, SpeedMapShiftsDownAtExactlyTheDownMapSpeedNotAbove) {
  using S = TypeParam;
  for (const MapPoint& p : kDownshiftPoints) {
    auto in = this->driving(p.gear, p.kmh, p.pedal);
    EXPECT_EQ(this->target(in), p.gear - 1) << "gear " << p.gear << " pedal " << p.pedal;
    in.v_kmh = next_above(from_double<S>(p.kmh));
    EXPECT_EQ(this->target(in), p.gear) << "gear " << p.gear << " pedal " << p.pedal;
  }
}

// The maps are read at the pedal: at one speed, lifting the pedal moves the up shift earlier.
TYPED_TEST(ShiftSchedulerTest, SpeedMapUpShiftSpeedFallsAsThePedalIsLifted) {
  auto in = this->driving(2, 40.0, 0.5);  // gear 2 -> 3 at 48 km/h with half pedal
  EXPECT_EQ(this->target(in), 2);
  in.pedal = this->s(0.25);  // ... and at 35 km/h with a quarter
  EXPECT_EQ(this->target(in), 3);
  // Beyond the table the end values hold.
  in = this->driving(1, 43.0, 1.5);  // pedal clamped to 1: 44 km/h
  EXPECT_EQ(this->target(in), 1);
  in = this->driving(1, 20.0, -0.5);  // pedal clamped to 0: 20 km/h
  EXPECT_EQ(this->target(in), 2);
}

// Between the down map of gear g and its up map the gear is held: in gear 3 with half pedal,
// down at 32 km/h, up at 72 km/h.
TYPED_TEST(ShiftSchedulerTest, HysteresisBandBetweenTheMapsHoldsTheGear) {
  using S = TypeParam;
  auto in = this->driving(3, 32.0, 0.5);
  EXPECT_EQ(this->target(in), 2);
  for (const S v : {next_above(from_double<S>(32.0)), from_double<S>(40.0), from_double<S>(52.0),
                    from_double<S>(71.5), next_below(from_double<S>(72.0))}) {
    in.v_kmh = v;
    EXPECT_EQ(this->target(in), 3) << to_double(v) << " km/h";
  }
  in.v_kmh = from_double<S>(72.0);
  EXPECT_EQ(this->target(in), 4);
}

// No hunting: right after a shift at its map speed, the new gear is inside its own band.
TYPED_TEST(ShiftSchedulerTest, NewGearIsHeldAtTheSpeedThatShiftedIntoIt) {
  EXPECT_EQ(this->target(this->driving(2, 32.0, 0.5)), 2);  // came up from 1 at 32 km/h
  EXPECT_EQ(this->target(this->driving(1, 20.0, 0.5)), 1);  // came down from 2 at 20 km/h
  EXPECT_EQ(this->target(this->driving(4, 72.0, 0.5)), 4);  // came up from 3 at 72 km/h
  EXPECT_EQ(this->target(this->driving(3, 50.0, 0.5)), 3);  // came down from 4 at 50 km/h
}

// ---- The paper's rpm rule ------------------------------------------------------------------

// schedule_mode rpm_rule: up at upshift_rpm (5000), down at downshift_rpm (1500), whatever
// the maps say (speed 0 and speed 250 km/h: the maps would shift down and up).
TYPED_TEST(ShiftSchedulerTest, RpmRuleShiftsUpAtUpshiftRpmAndDownAtDownshiftRpm) {
  using S = TypeParam;
  this->calibration_.schedule_mode = ScheduleMode::rpm_rule;
  for (const double v_kmh : {0.0, 250.0}) {
    auto in = this->driving(3, v_kmh, 0.5, 3000.0);
    EXPECT_EQ(this->target(in), 3) << v_kmh;
    in.engine_rpm = from_double<S>(5000.0);
    EXPECT_EQ(this->target(in), 4) << v_kmh;
    in.engine_rpm = next_below(from_double<S>(5000.0));
    EXPECT_EQ(this->target(in), 3) << v_kmh;
    in.engine_rpm = from_double<S>(1500.0);
    EXPECT_EQ(this->target(in), 2) << v_kmh;
    in.engine_rpm = next_above(from_double<S>(1500.0));
    EXPECT_EQ(this->target(in), 3) << v_kmh;
  }
}

// ---- Limits on the automatic mode -----------------------------------------------------------

// max_auto_gear caps the automatic up shifts (maps and rpm rule); it does not cap the
// over-rev protection nor the driver's paddles, and it does not force a down shift.
TYPED_TEST(ShiftSchedulerTest, MaxAutoGearCapsAutomaticUpShiftsOnly) {
  this->calibration_.max_auto_gear = 3;
  EXPECT_EQ(this->target(this->driving(2, 150.0, 0.0)), 3);
  EXPECT_EQ(this->target(this->driving(3, 150.0, 0.0)), 3);
  EXPECT_EQ(this->target(this->driving(4, 150.0, 0.0)), 4);          // above the cap: no down shift
  EXPECT_EQ(this->target(this->driving(3, 20.0, 0.0)), 2);           // down shifts unchanged
  EXPECT_EQ(this->target(this->driving(3, 150.0, 0.0, 6000.0)), 4);  // over-rev protection
  auto paddle = this->manual(3, 3000.0);
  paddle.paddle_up = true;
  EXPECT_EQ(this->target(paddle), 4);
  this->calibration_.schedule_mode = ScheduleMode::rpm_rule;
  EXPECT_EQ(this->target(this->driving(2, 100.0, 0.5, 5500.0)), 3);
  EXPECT_EQ(this->target(this->driving(3, 100.0, 0.5, 5500.0)), 3);
}

// Uphill beyond grade_hold_pct (8 %) no automatic up shift, in either schedule; down shifts
// go on. Exactly at the limit, and downhill, up shifts are allowed.
TYPED_TEST(ShiftSchedulerTest, GradeHoldBlocksUpShiftsAboveGradeHoldPctButNotDownShifts) {
  using S = TypeParam;
  for (const ScheduleMode mode : {ScheduleMode::speed_maps, ScheduleMode::rpm_rule}) {
    this->calibration_.schedule_mode = mode;
    // Gear 2 at 60 km/h, 5200 rpm: above the up map (48) and upshift_rpm.
    auto up = this->driving(2, 60.0, 0.5, 5200.0);
    up.grade_pct = from_double<S>(8.0);
    EXPECT_EQ(this->target(up), 3);
    up.grade_pct = next_above(from_double<S>(8.0));
    EXPECT_EQ(this->target(up), 2);
    up.grade_pct = from_double<S>(20.0);
    EXPECT_EQ(this->target(up), 2);
    up.grade_pct = from_double<S>(-12.0);
    EXPECT_EQ(this->target(up), 3);
    // Gear 3 at 20 km/h, 1200 rpm: below the down map (32) and downshift_rpm.
    auto down = this->driving(3, 20.0, 0.5, 1200.0);
    down.grade_pct = from_double<S>(20.0);
    EXPECT_EQ(this->target(down), 2);
  }
}

// Braking harder than hard_braking_bar (30 bar) holds the gear against every rule, the
// protections and the driver's requests included; at 30 bar exactly the rules apply.
TYPED_TEST(ShiftSchedulerTest, HardBrakingAboveHardBrakingBarInhibitsEveryShift) {
  using S = TypeParam;
  auto map_up = this->driving(2, 60.0, 0.5);
  auto map_down = this->driving(3, 20.0, 0.5);
  auto over_rev = this->driving(3, 50.0, 0.5, 6000.0);
  auto kickdown = this->driving(4, 100.0, 1.0, 3000.0);
  kickdown.kickdown = true;
  auto paddle_up = this->manual(3, 3000.0);
  paddle_up.paddle_up = true;
  auto paddle_down = this->manual(3, 3000.0);
  paddle_down.paddle_down = true;
  auto lugging = this->manual(3, 900.0);
  const std::array<std::pair<SchedulerInputs<S>, int>, 7> cases{{{map_up, 3},
                                                                 {map_down, 2},
                                                                 {over_rev, 4},
                                                                 {kickdown, 3},
                                                                 {paddle_up, 4},
                                                                 {paddle_down, 2},
                                                                 {lugging, 2}}};
  int index = 0;
  for (auto [in, shifted] : cases) {
    in.brake_bar = from_double<S>(30.0);
    EXPECT_EQ(this->target(in), shifted) << "case " << index;
    in.brake_bar = next_above(from_double<S>(30.0));
    EXPECT_EQ(this->target(in), in.gear) << "case " << index;
    ++index;
  }
}

// Less than min_time_between_shifts_s (1 s) after a shift, the automatic schedule (maps and
// rpm rule, up and down) waits; at 1 s exactly it may shift.
TYPED_TEST(ShiftSchedulerTest, DwellBlocksAutomaticShiftsUntilMinTimeBetweenShifts) {
  using S = TypeParam;
  for (const ScheduleMode mode : {ScheduleMode::speed_maps, ScheduleMode::rpm_rule}) {
    this->calibration_.schedule_mode = mode;
    for (auto [in, shifted] : {std::pair{this->driving(2, 60.0, 0.5, 5200.0), 3},
                               std::pair{this->driving(3, 20.0, 0.5, 1200.0), 2}}) {
      in.time_since_last_shift_s = from_double<S>(0.0);
      EXPECT_EQ(this->target(in), in.gear);
      in.time_since_last_shift_s = next_below(from_double<S>(1.0));
      EXPECT_EQ(this->target(in), in.gear);
      in.time_since_last_shift_s = from_double<S>(1.0);
      EXPECT_EQ(this->target(in), shifted);
    }
  }
}

// The dwell is the automatic schedule's only: right after a shift (0 s) the over-rev
// protection, the kickdown, the paddles and the manual lugging protection still act.
TYPED_TEST(ShiftSchedulerTest, DwellDoesNotDelayProtectionKickdownOrPaddles) {
  using S = TypeParam;
  auto over_rev = this->driving(3, 50.0, 0.5, 6000.0);
  auto kickdown = this->driving(4, 100.0, 1.0, 3000.0);
  kickdown.kickdown = true;
  auto paddle_up = this->manual(3, 3000.0);
  paddle_up.paddle_up = true;
  auto paddle_down = this->manual(3, 3000.0);
  paddle_down.paddle_down = true;
  auto lugging = this->manual(3, 900.0);
  auto manual_over_rev = this->manual(3, 6000.0);
  const std::array<std::pair<SchedulerInputs<S>, int>, 6> cases{{{over_rev, 4},
                                                                 {kickdown, 3},
                                                                 {paddle_up, 4},
                                                                 {paddle_down, 2},
                                                                 {lugging, 2},
                                                                 {manual_over_rev, 4}}};
  int index = 0;
  for (auto [in, shifted] : cases) {
    in.time_since_last_shift_s = from_double<S>(0.0);
    EXPECT_EQ(this->target(in), shifted) << "case " << index;
    ++index;
  }
}

// ---- Kickdown --------------------------------------------------------------------------------

// Kickdown (automatic mode) goes one gear down, not more, if the engine speed in the lower
// gear stays within max_engine_rpm (5800): in gear 4 the limit is 5800 / 1.4 rpm now.
TYPED_TEST(ShiftSchedulerTest, KickdownGoesOneGearDownOnlyIfTheEngineWouldNotOverRev) {
  using S = TypeParam;
  // 100 km/h with the pedal floored: inside gear 4's band (85..150 km/h), so only the
  // kickdown shifts.
  auto in = this->driving(4, 100.0, 1.0, 2000.0);
  EXPECT_EQ(this->target(in), 4);
  in.kickdown = true;
  EXPECT_EQ(this->target(in), 3);  // one gear, though gear 2 would not over-rev either (4400 rpm)
  const double limit_rpm = 5800.0 * ratio(4) / ratio(3);
  in.engine_rpm = from_double<S>(limit_rpm * (1.0 - kRatioMargin));
  EXPECT_EQ(this->target(in), 3);
  in.engine_rpm = from_double<S>(limit_rpm * (1.0 + kRatioMargin));
  EXPECT_EQ(this->target(in), 4);
  // Every gear pair: just within and just beyond the limit.
  for (int gear = 2; gear <= kGearCount; ++gear) {
    const double gear_limit_rpm = 5800.0 * ratio(gear) / ratio(gear - 1);
    auto k = this->driving(gear, 0.0, 1.0, gear_limit_rpm * (1.0 - kRatioMargin));
    k.kickdown = true;
    // A speed inside the band of `gear` at full pedal (down map 28, 55, 85, 115 km/h; up
    // map 44, 70, 110, 150 km/h).
    constexpr std::array<double, kGearCount> kInBandKmh{30.0, 50.0, 75.0, 100.0, 130.0};
    k.v_kmh = from_double<S>(kInBandKmh[static_cast<std::size_t>(gear - 1)]);
    EXPECT_EQ(this->target(k), gear - 1) << "gear " << gear;
    k.engine_rpm = from_double<S>(gear_limit_rpm * (1.0 + kRatioMargin));
    EXPECT_EQ(this->target(k), gear) << "gear " << gear;
  }
}

// The kickdown switch is the automatic mode's: in manual mode only the paddles shift down.
TYPED_TEST(ShiftSchedulerTest, KickdownIsIgnoredInManualMode) {
  auto in = this->manual(4, 2000.0);
  in.kickdown = true;
  EXPECT_EQ(this->target(in), 4);
}

// ---- Manual mode -----------------------------------------------------------------------------

// Manual mode follows the paddles only: no map, no rpm rule, no dwell.
TYPED_TEST(ShiftSchedulerTest, ManualModeShiftsOnPaddlesOnly) {
  using S = TypeParam;
  auto in = this->manual(2, 3000.0);  // at 250 km/h, where the maps would shift up
  EXPECT_EQ(this->target(in), 2);
  in.v_kmh = from_double<S>(0.0);  // ... and where they would shift down
  EXPECT_EQ(this->target(in), 2);
  in.paddle_up = true;
  EXPECT_EQ(this->target(in), 3);
  in.paddle_up = false;
  in.paddle_down = true;
  EXPECT_EQ(this->target(in), 1);
  this->calibration_.schedule_mode = ScheduleMode::rpm_rule;
  auto high = this->manual(2, 5500.0);  // above upshift_rpm
  EXPECT_EQ(this->target(high), 2);
  auto low = this->manual(2, 1200.0);  // below downshift_rpm, above lugging_rpm
  EXPECT_EQ(this->target(low), 2);
}

// Paddle up is refused if the engine would fall below lugging_rpm (1100) in the next gear.
TYPED_TEST(ShiftSchedulerTest, PaddleUpIsRefusedWhenTheNewGearWouldLug) {
  for (int gear = 1; gear < kGearCount; ++gear) {
    const double limit_rpm = 1100.0 * ratio(gear) / ratio(gear + 1);
    auto in = this->manual(gear, limit_rpm * (1.0 + kRatioMargin));
    in.paddle_up = true;
    EXPECT_EQ(this->target(in), gear + 1) << "gear " << gear;
    in = this->manual(gear, limit_rpm * (1.0 - kRatioMargin));
    in.paddle_up = true;
    EXPECT_EQ(this->target(in), gear) << "gear " << gear;
  }
}

// Paddle down is refused if the engine would exceed max_engine_rpm (5800) in the lower gear.
TYPED_TEST(ShiftSchedulerTest, PaddleDownIsRefusedWhenTheNewGearWouldOverRev) {
  for (int gear = 2; gear <= kGearCount; ++gear) {
    const double limit_rpm = 5800.0 * ratio(gear) / ratio(gear - 1);
    auto in = this->manual(gear, limit_rpm * (1.0 - kRatioMargin));
    in.paddle_down = true;
    EXPECT_EQ(this->target(in), gear - 1) << "gear " << gear;
    in = this->manual(gear, limit_rpm * (1.0 + kRatioMargin));
    in.paddle_down = true;
    EXPECT_EQ(this->target(in), gear) << "gear " << gear;
  }
}

// Lugging protection (manual mode): below lugging_rpm (1100) one gear down, with or without a
// paddle up (which the lugging refuses anyway); exactly at 1100 rpm the gear is held.
TYPED_TEST(ShiftSchedulerTest, ManualLuggingProtectionShiftsDownBelowLuggingRpm) {
  using S = TypeParam;
  auto in = this->manual(3, 1100.0);
  EXPECT_EQ(this->target(in), 3);
  in.engine_rpm = next_below(from_double<S>(1100.0));
  EXPECT_EQ(this->target(in), 2);
  in.paddle_up = true;
  EXPECT_EQ(this->target(in), 2);
  // The automatic mode has no lugging rule: its down map decides (here inside the band).
  auto automatic = this->driving(3, 40.0, 0.0, 900.0);
  EXPECT_EQ(this->target(automatic), 3);
}

// Over-rev protection: above max_engine_rpm (5800) one gear up, in the automatic and the
// manual mode, ahead of a paddle down, the grade hold, the dwell and max_auto_gear.
TYPED_TEST(ShiftSchedulerTest, OverRevProtectionShiftsUpAboveMaxEngineRpmInBothModes) {
  using S = TypeParam;
  for (const bool manual_mode : {false, true}) {
    // Gear 3 at 50 km/h, half pedal: inside the band, so only the protection can shift.
    auto in = this->driving(3, 50.0, 0.5, 5800.0);
    in.manual = manual_mode;
    EXPECT_EQ(this->target(in), 3) << manual_mode;
    in.engine_rpm = next_above(from_double<S>(5800.0));
    EXPECT_EQ(this->target(in), 4) << manual_mode;
    in.paddle_down = true;
    in.grade_pct = from_double<S>(20.0);
    in.time_since_last_shift_s = from_double<S>(0.0);
    this->calibration_.max_auto_gear = 3;
    EXPECT_EQ(this->target(in), 4) << manual_mode;
    this->calibration_ = Calibration<S>{};
  }
}

// ---- Gear limits and inhibits -----------------------------------------------------------------

// Nothing shifts beyond the top gear (5) nor below the bottom gear (1).
TYPED_TEST(ShiftSchedulerTest, NoShiftBeyondTheTopOrBottomGear) {
  auto top = this->driving(kGearCount, 300.0, 0.0, 7000.0);  // map, over-rev
  EXPECT_EQ(this->target(top), kGearCount);
  auto top_paddle = this->manual(kGearCount, 3000.0);
  top_paddle.paddle_up = true;
  EXPECT_EQ(this->target(top_paddle), kGearCount);
  auto bottom = this->driving(1, 0.0, 1.0, 3000.0);  // map, kickdown
  bottom.kickdown = true;
  EXPECT_EQ(this->target(bottom), 1);
  auto bottom_paddle = this->manual(1, 900.0);  // paddle down, lugging
  bottom_paddle.paddle_down = true;
  EXPECT_EQ(this->target(bottom_paddle), 1);
  this->calibration_.schedule_mode = ScheduleMode::rpm_rule;
  EXPECT_EQ(this->target(this->driving(kGearCount, 100.0, 0.5, 5500.0)), kGearCount);
  EXPECT_EQ(this->target(this->driving(1, 10.0, 0.5, 800.0)), 1);
}

// Neutral (0) and anything outside 1..5 is returned as it is, whatever else is asked.
TYPED_TEST(ShiftSchedulerTest, NeutralOrAGearOutsideTheBoxIsReturnedUnchanged) {
  for (const int gear : {0, -1, kGearCount + 1}) {
    auto in = this->driving(gear, 60.0, 1.0, 6000.0);
    in.kickdown = true;
    EXPECT_EQ(this->target(in), gear);
    auto manual_in = this->manual(gear, 900.0);
    manual_in.paddle_up = true;
    manual_in.paddle_down = true;
    EXPECT_EQ(this->target(manual_in), gear);
  }
}

// shifts_allowed false (degraded modes, a shift running) returns the engaged gear for every
// request that would otherwise shift.
TYPED_TEST(ShiftSchedulerTest, ShiftsNotAllowedReturnsTheEngagedGear) {
  using S = TypeParam;
  auto kickdown = this->driving(4, 100.0, 1.0, 3000.0);
  kickdown.kickdown = true;
  auto paddle_up = this->manual(3, 3000.0);
  paddle_up.paddle_up = true;
  auto paddle_down = this->manual(3, 3000.0);
  paddle_down.paddle_down = true;
  const std::array<std::pair<SchedulerInputs<S>, int>, 8> cases{
      {{this->driving(2, 60.0, 0.5), 3},
       {this->driving(3, 20.0, 0.5), 2},
       {this->driving(3, 50.0, 0.5, 6000.0), 4},
       {kickdown, 3},
       {paddle_up, 4},
       {paddle_down, 2},
       {this->manual(3, 900.0), 2},
       {this->manual(3, 6000.0), 4}}};
  int index = 0;
  for (auto [in, shifted] : cases) {
    EXPECT_EQ(this->target(in), shifted) << "case " << index;
    in.shifts_allowed = false;
    EXPECT_EQ(this->target(in), in.gear) << "case " << index;
    ++index;
  }
}

}  // namespace
}  // namespace flyshift::firmware
