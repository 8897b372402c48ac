// OutputGuard (tcu/output_guard.hpp): what may leave the TCU. Init holds the clutch, SafeState
// opens it and asks nothing; LimpHome in Drive holds the clutch command it had when it began
// (latched, not re-read); the gear moves only against an open clutch, commanded and reported;
// the engine is asked only during a shift, finite and within the ECU's limits. For double,
// float and Q40_24; NaN (floating point only) never leaves.
#include <gtest/gtest.h>

#include <limits>
#include <type_traits>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/tcu/output_guard.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::next_above;
using test::next_below;
using test::ScalarName;

template <typename Scalar>
Scalar s(double value) {
  return from_double<Scalar>(value);
}

template <typename Scalar>
class OutputGuardTest : public ::testing::Test {
 protected:
  // One step: the sequencer ran (an active mode) with the outputs q_, after `before`.
  void step(OperatingMode mode, Scalar capacity_before_nm, bool in_drive_before) {
    ShiftStep<Scalar> shift{};
    shift.sequencer_ran = mode != OperatingMode::init && mode != OperatingMode::safe_state;
    shift.clutch_capacity_before_nm = capacity_before_nm;
    shift.in_drive_before = in_drive_before;
    guard_.run(mode, shift, q_);
  }
  void step(OperatingMode mode) { step(mode, q_.clutch_capacity_nm, true); }

  OutputGuard<Scalar> guard_{};
  SequencerOutputs<Scalar> q_{};
  VehicleSignals<Scalar> signals_{};
  Calibration<Scalar> calibration_{};
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(OutputGuardTest, Scalars, ScalarName);

TYPED_TEST(OutputGuardTest, InitHoldsTheClutchAndAsksNothing) {
  this->q_.clutch_capacity_nm = s<TypeParam>(300.0);
  this->q_.engine.mode = InterventionMode::set;
  this->q_.shift_in_progress = true;
  this->q_.gear_request = GearRequest::engage;
  this->step(OperatingMode::init);
  EXPECT_FALSE(this->guard_.active());
  const ClutchCommand<TypeParam> clutch = this->guard_.clutch();
  EXPECT_EQ(clutch.control, ClutchControl::hold);
  EXPECT_EQ(clutch.capacity_nm, TypeParam{});
  EXPECT_EQ(this->guard_.gear(this->q_, this->signals_, this->calibration_).request,
            GearRequest::hold);
  const EngineCommand<TypeParam> engine = this->guard_.engine(this->q_, this->calibration_);
  EXPECT_EQ(engine.mode, InterventionMode::none);
  EXPECT_EQ(engine.torque_nm, TypeParam{});
  EXPECT_FALSE(engine.tcu_ready);
}

TYPED_TEST(OutputGuardTest, SafeStateOpensTheClutchAndHoldsTheGear) {
  this->step(OperatingMode::normal);  // an active mode first, with a capacity
  this->q_.clutch_capacity_nm = s<TypeParam>(300.0);
  this->step(OperatingMode::normal);
  ASSERT_EQ(this->guard_.clutch().control, ClutchControl::position);
  this->q_.gear_request = GearRequest::disengage;
  this->q_.engine.mode = InterventionMode::limit;
  this->q_.shift_in_progress = true;
  this->step(OperatingMode::safe_state);
  const ClutchCommand<TypeParam> clutch = this->guard_.clutch();
  EXPECT_EQ(clutch.control, ClutchControl::open);
  EXPECT_EQ(clutch.capacity_nm, TypeParam{});
  this->signals_.engaged_gear = 3;
  const GearCommand gear = this->guard_.gear(this->q_, this->signals_, this->calibration_);
  EXPECT_EQ(gear.request, GearRequest::hold);
  EXPECT_EQ(gear.target, 3);  // holding: the gear the box reports
  const EngineCommand<TypeParam> engine = this->guard_.engine(this->q_, this->calibration_);
  EXPECT_EQ(engine.mode, InterventionMode::none);
  EXPECT_FALSE(engine.tcu_ready);
  EXPECT_TRUE(engine.shift_in_progress);  // reported as the sequencer has it
}

TYPED_TEST(OutputGuardTest, AnActiveModeSendsThePositionOfACapacityAndOpenForNone) {
  for (const OperatingMode mode :
       {OperatingMode::normal, OperatingMode::degraded, OperatingMode::limp_home}) {
    OutputGuard<TypeParam> guard{};
    ShiftStep<TypeParam> shift{};
    shift.sequencer_ran = true;
    this->q_.clutch_capacity_nm = s<TypeParam>(250.0);
    guard.run(mode, shift, this->q_);
    EXPECT_TRUE(guard.active());
    EXPECT_EQ(guard.clutch().control, ClutchControl::position);
    EXPECT_EQ(guard.clutch().capacity_nm, s<TypeParam>(250.0));
    this->q_.clutch_capacity_nm = TypeParam{};
    guard.run(mode, shift, this->q_);
    EXPECT_EQ(guard.clutch().control, ClutchControl::open);
    // A negative capacity: Open, with 0 (not the negative value for the codec to saturate).
    this->q_.clutch_capacity_nm = s<TypeParam>(-30.0);
    guard.run(mode, shift, this->q_);
    EXPECT_EQ(guard.clutch().control, ClutchControl::open);
    EXPECT_EQ(guard.clutch().capacity_nm, TypeParam{});
    // The smallest capacity there is: a position.
    this->q_.clutch_capacity_nm = next_above(TypeParam{});
    guard.run(mode, shift, this->q_);
    EXPECT_EQ(guard.clutch().control, ClutchControl::position);
  }
}

TYPED_TEST(OutputGuardTest, LimpHomeInDriveHoldsTheCommandItHadWhenItBegan) {
  this->q_.clutch_capacity_nm = s<TypeParam>(320.0);
  this->step(OperatingMode::normal);
  // LimpHome begins: the sequencer, still running, moves its command (the launch logic).
  this->q_.clutch_capacity_nm = s<TypeParam>(100.0);
  this->step(OperatingMode::limp_home, s<TypeParam>(320.0), true);
  EXPECT_TRUE(this->guard_.limp_hold());
  EXPECT_EQ(this->guard_.clutch().capacity_nm, s<TypeParam>(320.0));
  // Latched: later steps do not re-read the sequencer's output (before or after its step).
  for (const double wanted : {50.0, 0.0, 400.0}) {
    this->q_.clutch_capacity_nm = s<TypeParam>(wanted);
    this->step(OperatingMode::limp_home, s<TypeParam>(wanted), true);
    EXPECT_EQ(this->guard_.clutch().capacity_nm, s<TypeParam>(320.0)) << wanted;
    EXPECT_EQ(this->guard_.clutch().control, ClutchControl::position);
  }
  // Out of LimpHome: the sequencer's command again, at once.
  this->q_.clutch_capacity_nm = s<TypeParam>(150.0);
  this->step(OperatingMode::normal);
  EXPECT_FALSE(this->guard_.limp_hold());
  EXPECT_EQ(this->guard_.clutch().capacity_nm, s<TypeParam>(150.0));
}

TYPED_TEST(OutputGuardTest, LimpHomeDuringAShiftFollowsTheSequencer) {
  // Not in Drive when LimpHome came: the sequencer's abort path drives the clutch.
  this->q_.clutch_capacity_nm = s<TypeParam>(60.0);
  this->step(OperatingMode::limp_home, s<TypeParam>(200.0), false);
  EXPECT_FALSE(this->guard_.limp_hold());
  EXPECT_EQ(this->guard_.clutch().capacity_nm, s<TypeParam>(60.0));
}

TYPED_TEST(OutputGuardTest, InitAndSafeStateKeepTheHoldUntouched) {
  this->q_.clutch_capacity_nm = s<TypeParam>(320.0);
  this->step(OperatingMode::limp_home, s<TypeParam>(320.0), true);
  ASSERT_TRUE(this->guard_.limp_hold());
  this->q_.clutch_capacity_nm = s<TypeParam>(10.0);
  this->step(OperatingMode::safe_state);  // the sequencer did not run: nothing re-read
  EXPECT_EQ(this->guard_.clutch().capacity_nm, TypeParam{});
  EXPECT_TRUE(this->guard_.limp_hold());
}

TYPED_TEST(OutputGuardTest, TheGearMovesOnlyAgainstAnOpenClutch) {
  const TypeParam threshold = this->calibration_.clutch_open_threshold_nm;
  this->q_.gear_request = GearRequest::engage;
  this->q_.gear_target = 3;
  this->signals_.engaged_gear = 0;
  // Commanded open, reported below the threshold: the request goes out.
  this->q_.clutch_capacity_nm = TypeParam{};
  this->step(OperatingMode::normal);
  this->signals_.clutch_capacity_nm = next_below(threshold);
  GearCommand gear = this->guard_.gear(this->q_, this->signals_, this->calibration_);
  EXPECT_EQ(gear.request, GearRequest::engage);
  EXPECT_EQ(gear.target, 3);
  // Reported at the threshold: held, on the gear the box has.
  this->signals_.clutch_capacity_nm = threshold;
  gear = this->guard_.gear(this->q_, this->signals_, this->calibration_);
  EXPECT_EQ(gear.request, GearRequest::hold);
  EXPECT_EQ(gear.target, 0);
  // Commanded above the threshold (reported open): held.
  this->signals_.clutch_capacity_nm = TypeParam{};
  this->q_.clutch_capacity_nm = next_above(threshold);
  this->step(OperatingMode::normal);
  EXPECT_EQ(this->guard_.gear(this->q_, this->signals_, this->calibration_).request,
            GearRequest::hold);
  // Commanded exactly at the threshold: still open enough.
  this->q_.clutch_capacity_nm = threshold;
  this->step(OperatingMode::normal);
  EXPECT_EQ(this->guard_.gear(this->q_, this->signals_, this->calibration_).request,
            GearRequest::engage);
}

TYPED_TEST(OutputGuardTest, TheEngineIsAskedOnlyDuringAShift) {
  this->q_.engine.mode = InterventionMode::limit;
  this->q_.engine.torque_nm = s<TypeParam>(80.0);
  this->q_.engine.fast_path = true;
  this->q_.shift_in_progress = false;
  this->step(OperatingMode::normal);
  EngineCommand<TypeParam> engine = this->guard_.engine(this->q_, this->calibration_);
  EXPECT_EQ(engine.mode, InterventionMode::none);
  EXPECT_EQ(engine.torque_nm, TypeParam{});
  EXPECT_FALSE(engine.fast_path);
  EXPECT_TRUE(engine.tcu_ready);
  this->q_.shift_in_progress = true;
  engine = this->guard_.engine(this->q_, this->calibration_);
  EXPECT_EQ(engine.mode, InterventionMode::limit);
  EXPECT_EQ(engine.torque_nm, s<TypeParam>(80.0));
  EXPECT_TRUE(engine.fast_path);
  EXPECT_TRUE(engine.shift_in_progress);
  this->q_.engine.mode = InterventionMode::set;
  EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).mode, InterventionMode::set);
  this->q_.engine.mode = InterventionMode::none;
  EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).mode, InterventionMode::none);
}

TYPED_TEST(OutputGuardTest, TheEngineRequestStaysWithinTheEcusLimits) {
  this->q_.engine.mode = InterventionMode::set;
  this->q_.shift_in_progress = true;
  this->step(OperatingMode::normal);
  const TypeParam low = this->calibration_.engine_request_min_nm;
  const TypeParam high = this->calibration_.engine_request_max_nm;
  this->q_.engine.torque_nm = next_below(low);
  EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).torque_nm, low);
  this->q_.engine.torque_nm = next_above(high);
  EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).torque_nm, high);
  this->q_.engine.torque_nm = high;
  EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).torque_nm, high);
}

TYPED_TEST(OutputGuardTest, TheClutchPositionFollowsTheCalibratedCurve) {
  const auto& capacity = this->calibration_.clutch_curve_capacity_nm;
  const auto& position = this->calibration_.clutch_curve_position_pct;
  for (std::size_t k = 0; k < capacity.size(); ++k) {
    EXPECT_EQ(clutch_position_pct(capacity[k], this->calibration_), position[k]) << k;
  }
  // Below and beyond the curve: its ends.
  EXPECT_EQ(clutch_position_pct(next_below(capacity[0]), this->calibration_), position[0]);
  EXPECT_EQ(clutch_position_pct(next_above(capacity[capacity.size() - 1]), this->calibration_),
            position[position.size() - 1]);
}

// NaN and infinities exist in floating point only (a fixed-point value is always finite).
template <typename Scalar>
class OutputGuardFloatingTest : public OutputGuardTest<Scalar> {};
using FloatingScalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(OutputGuardFloatingTest, FloatingScalars, ScalarName);

TYPED_TEST(OutputGuardFloatingTest, ANotFiniteClutchCommandLeavesAsOpen) {
  for (const TypeParam bad :
       {std::numeric_limits<TypeParam>::quiet_NaN(), std::numeric_limits<TypeParam>::infinity(),
        -std::numeric_limits<TypeParam>::infinity()}) {
    this->q_.clutch_capacity_nm = bad;
    this->step(OperatingMode::normal);
    EXPECT_EQ(this->guard_.clutch().control, ClutchControl::open);
    EXPECT_EQ(this->guard_.clutch().capacity_nm, TypeParam{});
  }
}

TYPED_TEST(OutputGuardFloatingTest, ANotFiniteEngineRequestLeavesAsZero) {
  this->q_.engine.mode = InterventionMode::set;
  this->q_.shift_in_progress = true;
  this->step(OperatingMode::normal);
  for (const TypeParam bad :
       {std::numeric_limits<TypeParam>::quiet_NaN(), std::numeric_limits<TypeParam>::infinity()}) {
    this->q_.engine.torque_nm = bad;
    // Zero, not the upper limit an infinity would clamp to.
    EXPECT_EQ(this->guard_.engine(this->q_, this->calibration_).torque_nm, TypeParam{});
  }
}

}  // namespace
}  // namespace flyshift::firmware
