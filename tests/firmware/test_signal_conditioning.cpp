// SignalConditioning (tcu/signal_conditioning.hpp) as a specification, for each scalar the
// firmware is built with (double, float, Q40_24): the engine and output speeds sampled when
// their messages are fresh and carried to the step's time with their limited rate, at most two
// of their cycles; the clutch actuator's model between its reports; the observer's inputs and
// topology; the speed plausibility check's inputs. Speeds, capacities and intervals are chosen
// exact in every scalar (integers, dyadic fractions; intervals of 2^-8 s and 2^-7 s, which are
// whole nanoseconds), and the actuator's step and lag too (2^-10 s), so that rates,
// extrapolations and the model are checked to the last bit; only what runs over whole
// milliseconds (the carry windows' ends, the default 1-ms step: no dyadic fractions of a
// second) is checked within a tolerance.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/observer.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/tcu/receive_stage.hpp"
#include "flyshift/firmware/tcu/signal_conditioning.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::next_above;
using test::next_below;
using test::ScalarName;

constexpr std::int64_t kMs = 1'000'000;
// Intervals exact in every scalar: 2^-8 s and 2^-7 s.
constexpr std::int64_t k256thNs = 3'906'250;
constexpr std::int64_t k128thNs = 7'812'500;
// Some instant two hours after power-up, not on a millisecond.
constexpr std::int64_t kT0Ns = 7'200'000 * kMs + 123'457;
// Extrapolations over whole milliseconds (0.01 s is not exact): far above the rounding of
// 0.01 s times a rate of a few hundred rad/s^2, far below any step the test looks for.
constexpr double kCarryTolerance = 1e-3;

constexpr std::uint32_t kEngine = bit_of(RxMessage::engine_data);
constexpr std::uint32_t kOutput = bit_of(RxMessage::output_speed);
constexpr std::uint32_t kClutch = bit_of(RxMessage::clutch_status);

// ---- SampledSpeed -------------------------------------------------------------------------

template <typename Scalar>
class SampledSpeedTest : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }
  // The calibration's default rate limit (1000 rad/s^2).
  Scalar limit_ = Calibration<Scalar>{}.speed_rate_limit_rad_s2;
  SampledSpeed<Scalar> speed_{};
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(SampledSpeedTest, Scalars, ScalarName);

// One sample has no rate: it is carried unchanged.
TYPED_TEST(SampledSpeedTest, OneSampleIsCarriedUnchanged) {
  EXPECT_FALSE(this->speed_.have);
  this->speed_.sample(this->s(100.0), kT0Ns, this->limit_);
  EXPECT_TRUE(this->speed_.have);
  EXPECT_EQ(to_double(this->speed_.rate), 0.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns)), 100.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + k128thNs)), 100.0);
}

// The rate is the difference quotient of the last two samples (4 rad/s in 2^-7 s: 512 rad/s^2,
// within the limit), and a later instant is extrapolated with it; either sign.
TYPED_TEST(SampledSpeedTest, RateIsTheQuotientOfTheLastTwoSamples) {
  this->speed_.sample(this->s(100.0), kT0Ns, this->limit_);
  this->speed_.sample(this->s(104.0), kT0Ns + k128thNs, this->limit_);
  EXPECT_EQ(to_double(this->speed_.rate), 512.0);
  EXPECT_EQ(to_double(this->speed_.value), 104.0);
  EXPECT_EQ(this->speed_.time_ns, kT0Ns + k128thNs);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + k128thNs)), 104.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + 2 * k128thNs)), 108.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + k128thNs + k256thNs)), 106.0);

  // The rate of the last two samples only: falling from 104 to 100.
  this->speed_.sample(this->s(100.0), kT0Ns + 2 * k128thNs, this->limit_);
  EXPECT_EQ(to_double(this->speed_.rate), -512.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + 3 * k128thNs)), 96.0);
}

// A glitched sample cannot throw the extrapolation far: the rate is limited to the limit given,
// either way, and a rate exactly at the limit is kept to the last bit.
TYPED_TEST(SampledSpeedTest, RateIsLimitedEitherWay) {
  using S = TypeParam;
  // 16 rad/s in 2^-7 s: 2048 rad/s^2, beyond the default 1000.
  this->speed_.sample(this->s(100.0), kT0Ns, this->limit_);
  this->speed_.sample(this->s(116.0), kT0Ns + k128thNs, this->limit_);
  EXPECT_EQ(to_double(this->speed_.rate), 1000.0);
  EXPECT_EQ(to_double(this->speed_.value), 116.0) << "the sample itself is kept";
  this->speed_.sample(this->s(100.0), kT0Ns + 2 * k128thNs, this->limit_);
  EXPECT_EQ(to_double(this->speed_.rate), -1000.0);

  // The limit is the one given: 512 rad/s^2 exactly passes, a bit less limits it.
  SampledSpeed<S> at_limit{};
  at_limit.sample(this->s(100.0), kT0Ns, this->s(512.0));
  at_limit.sample(this->s(104.0), kT0Ns + k128thNs, this->s(512.0));
  EXPECT_EQ(at_limit.rate, this->s(512.0));
  SampledSpeed<S> beyond{};
  beyond.sample(this->s(100.0), kT0Ns, next_below(this->s(512.0)));
  beyond.sample(this->s(104.0), kT0Ns + k128thNs, next_below(this->s(512.0)));
  EXPECT_EQ(beyond.rate, next_below(this->s(512.0)));
  SampledSpeed<S> falling{};
  falling.sample(this->s(104.0), kT0Ns, next_below(this->s(512.0)));
  falling.sample(this->s(100.0), kT0Ns + k128thNs, next_below(this->s(512.0)));
  EXPECT_EQ(falling.rate, -next_below(this->s(512.0)));
}

// A second sample at the same instant has no interval to divide by: the value is taken, the
// rate stays the last one.
TYPED_TEST(SampledSpeedTest, SampleAtTheSameInstantKeepsTheRate) {
  this->speed_.sample(this->s(100.0), kT0Ns, this->limit_);
  this->speed_.sample(this->s(104.0), kT0Ns + k128thNs, this->limit_);
  this->speed_.sample(this->s(110.0), kT0Ns + k128thNs, this->limit_);
  EXPECT_EQ(to_double(this->speed_.rate), 512.0);
  EXPECT_EQ(to_double(this->speed_.value), 110.0);
  EXPECT_EQ(to_double(this->speed_.at(kT0Ns + 2 * k128thNs)), 114.0);
}

// carried(): extrapolated while the sample is at most the window old (exactly the window
// included), the fallback one nanosecond later, and the fallback before any sample.
TYPED_TEST(SampledSpeedTest, CarriedAtMostTheWindowThenTheFallback) {
  const std::int64_t window = 2 * k128thNs;
  const auto fallback = this->s(-1.0);
  EXPECT_EQ(to_double(this->speed_.carried(kT0Ns, window, fallback)), -1.0) << "no sample yet";
  this->speed_.sample(this->s(100.0), kT0Ns - k128thNs, this->limit_);
  this->speed_.sample(this->s(104.0), kT0Ns, this->limit_);
  EXPECT_EQ(to_double(this->speed_.carried(kT0Ns, window, fallback)), 104.0);
  EXPECT_EQ(to_double(this->speed_.carried(kT0Ns + k128thNs, window, fallback)), 108.0);
  EXPECT_EQ(to_double(this->speed_.carried(kT0Ns + window, window, fallback)), 112.0)
      << "exactly the window: still extrapolated";
  EXPECT_EQ(to_double(this->speed_.carried(kT0Ns + window + 1, window, fallback)), -1.0)
      << "one nanosecond beyond: the fallback";
}

// ---- SignalConditioning -------------------------------------------------------------------

// Two cycles of each message: ECU_EngineData every 5 ms, SPD_OutputSpeed every 10 ms.
TEST(SignalConditioningCarry, WindowsAreTwoCyclesOfEachMessage) {
  EXPECT_EQ(can::ECU_EngineData::kCycleTime_ms, 5U);
  EXPECT_EQ(can::SPD_OutputSpeed::kCycleTime_ms, 10U);
  EXPECT_EQ(kEngineSpeedCarryNs, 10 * kMs);
  EXPECT_EQ(kOutputSpeedCarryNs, 20 * kMs);
}

template <typename Scalar>
class SignalConditioningTest : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }

  // A car with every signal valid and every message received (ok); none fresh unless asked.
  void SetUp() override {
    signals_.engine_speed_valid = true;
    signals_.primary_speed_valid = true;
    signals_.output_speed_valid = true;
    signals_.flywheel_speed_valid = true;
    signals_.engaged_gear = 2;
    signals_.clutch_capacity_nm = s(400.0);
  }
  // An actuator whose numbers are exact in every scalar: a step of 2^-10 s, the setpoint
  // slewing 4 N m a step (4096 N m/s), a lag of three steps, so the model closes a quarter of
  // the way to the setpoint each step: dt / (T + dt) = 1 / 4.
  void exact_actuator() {
    calibration_.step_s = s(1.0 / 1024.0);
    calibration_.clutch_actuator_rate_nm_s = s(4096.0);
    calibration_.clutch_actuator_time_constant_s = s(3.0 / 1024.0);
  }
  Reception reception(std::uint32_t fresh_bits) const {
    Reception r{};
    r.fresh_bits = fresh_bits;
    r.ok_bits = ok_bits_ | fresh_bits;
    r.usable_bits = r.ok_bits;
    r.required_received_once = true;
    return r;
  }
  const ConditionedSignals<Scalar>& run(std::int64_t now_ns, std::uint32_t fresh_bits = 0) {
    return conditioning_.run(now_ns, signals_, reception(fresh_bits), sent_, calibration_);
  }
  // The engine sampled at `w_e` and `now_ns` (ECU_EngineData fresh).
  const ConditionedSignals<Scalar>& engine_sample(double w_e, std::int64_t now_ns) {
    signals_.w_e_rad_s = s(w_e);
    return run(now_ns, kEngine);
  }
  const ConditionedSignals<Scalar>& output_sample(double w_l, std::int64_t now_ns) {
    signals_.w_l_rad_s = s(w_l);
    return run(now_ns, kOutput);
  }
  // A command of `capacity_nm` going out (Position; Open is 0).
  void command(double capacity_nm) {
    sent_.commanded = true;
    sent_.capacity_nm = s(capacity_nm);
  }
  // The topology one step of a new conditioning unit gives, every message fresh: the engine
  // speed is then the sample itself (no rate yet).
  ObserverTopology topology_of(Scalar w_e, Scalar w_p, int gear, Scalar reported_capacity_nm) {
    SignalConditioning<Scalar> conditioning{};
    signals_.w_e_rad_s = w_e;
    signals_.w_p_rad_s = w_p;
    signals_.engaged_gear = gear;
    signals_.clutch_capacity_nm = reported_capacity_nm;
    const ConditionedSignals<Scalar>& out =
        conditioning.run(kT0Ns, signals_, reception(kAllRxMessages), sent_, calibration_);
    EXPECT_EQ(out.w_e_rad_s, w_e);
    return out.topology;
  }

  Calibration<Scalar> calibration_{};
  SignalConditioning<Scalar> conditioning_{};
  VehicleSignals<Scalar> signals_{};
  SentClutchCommand<Scalar> sent_{};
  std::uint32_t ok_bits_ = kAllRxMessages;
};

TYPED_TEST_SUITE(SignalConditioningTest, Scalars, ScalarName);

// ---- Engine and output speed ----

// Only a fresh ECU_EngineData is a sample: a value the signals hold between frames is not
// (here a different one, which the extrapolation must not see).
TYPED_TEST(SignalConditioningTest, EngineSpeedIsSampledOnlyFromAFreshMessage) {
  EXPECT_EQ(to_double(this->engine_sample(100.0, kT0Ns).w_e_rad_s), 100.0);
  this->signals_.w_e_rad_s = this->s(200.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + k256thNs, kOutput | kClutch).w_e_rad_s), 100.0)
      << "other messages fresh, the engine's not: the last sample carried";
  // The next sample's rate is from the last sample (100), not from the value in between:
  // 2 rad/s in 2^-7 s, 256 rad/s^2.
  EXPECT_EQ(to_double(this->engine_sample(102.0, kT0Ns + 2 * k256thNs).w_e_rad_s), 102.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 3 * k256thNs).w_e_rad_s), 103.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 4 * k256thNs).w_e_rad_s), 104.0);
}

TYPED_TEST(SignalConditioningTest, OutputSpeedIsSampledOnlyFromAFreshMessage) {
  EXPECT_EQ(to_double(this->output_sample(50.0, kT0Ns).w_l_rad_s), 50.0);
  this->signals_.w_l_rad_s = this->s(60.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + k128thNs, kEngine | kClutch).w_l_rad_s), 50.0)
      << "other messages fresh, the output speed's not: the last sample carried";
  // 4 rad/s in 2^-6 s: 256 rad/s^2.
  EXPECT_EQ(to_double(this->output_sample(54.0, kT0Ns + 2 * k128thNs).w_l_rad_s), 54.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 3 * k128thNs).w_l_rad_s), 56.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 3 * k128thNs + k256thNs).w_l_rad_s), 57.0);
}

// Each speed is sampled from its own message only.
TYPED_TEST(SignalConditioningTest, EachSpeedIsSampledFromItsOwnMessage) {
  this->signals_.w_e_rad_s = this->s(100.0);
  this->signals_.w_l_rad_s = this->s(50.0);
  static_cast<void>(this->run(kT0Ns, kEngine | kOutput));
  this->signals_.w_e_rad_s = this->s(101.0);
  this->signals_.w_l_rad_s = this->s(51.0);
  const ConditionedSignals<TypeParam>& engine_only = this->run(kT0Ns + k256thNs, kEngine);
  EXPECT_EQ(to_double(engine_only.w_e_rad_s), 101.0);
  EXPECT_EQ(to_double(engine_only.w_l_rad_s), 50.0);
  this->signals_.w_e_rad_s = this->s(102.0);
  this->signals_.w_l_rad_s = this->s(52.0);
  const ConditionedSignals<TypeParam>& output_only = this->run(kT0Ns + 2 * k256thNs, kOutput);
  EXPECT_EQ(to_double(output_only.w_e_rad_s), 102.0) << "101 carried at 256 rad/s^2";
  EXPECT_EQ(to_double(output_only.w_l_rad_s), 52.0);
}

// Between samples the speeds are extrapolated with the calibration's limited rate: 16 rad/s in
// 2^-7 s is 2048 rad/s^2, carried at 1000 (the default) or 512 (calibrated).
TYPED_TEST(SignalConditioningTest, SpeedsAreCarriedWithTheCalibratedRateLimit) {
  static_cast<void>(this->engine_sample(100.0, kT0Ns));
  static_cast<void>(this->engine_sample(116.0, kT0Ns + k128thNs));
  EXPECT_EQ(to_double(this->run(kT0Ns + k128thNs + k256thNs).w_e_rad_s), 116.0 + 1000.0 / 256.0);

  this->calibration_.speed_rate_limit_rad_s2 = this->s(512.0);
  const std::int64_t t1 = kT0Ns + 4 * k128thNs;
  static_cast<void>(this->output_sample(50.0, t1));
  static_cast<void>(this->output_sample(34.0, t1 + k128thNs));
  EXPECT_EQ(to_double(this->run(t1 + k128thNs + k256thNs).w_l_rad_s), 34.0 - 2.0);
}

// The engine speed is carried two cycles (10 ms) of ECU_EngineData, exactly 10 ms included;
// beyond, the last value received (the supervision reports the loss).
TYPED_TEST(SignalConditioningTest, EngineSpeedIsCarriedTwoCyclesThenTheLastValue) {
  static_cast<void>(this->engine_sample(100.0, kT0Ns));
  const std::int64_t last = kT0Ns + k256thNs;
  static_cast<void>(this->engine_sample(102.0, last));  // 512 rad/s^2
  EXPECT_EQ(to_double(this->run(last + 5 * k256thNs / 2).w_e_rad_s), 107.0);
  EXPECT_NEAR(to_double(this->run(last + 10 * kMs).w_e_rad_s), 102.0 + 512.0 * 0.01,
              kCarryTolerance)
      << "exactly two cycles: still extrapolated";
  EXPECT_EQ(to_double(this->run(last + 10 * kMs + 1).w_e_rad_s), 102.0)
      << "beyond two cycles: the last value";
  EXPECT_EQ(to_double(this->run(last + 40 * kMs).w_e_rad_s), 102.0);
  // A new sample is carried again, with the rate from the last one.
  EXPECT_EQ(to_double(this->engine_sample(112.0, last + 20 * k256thNs).w_e_rad_s), 112.0);
  EXPECT_EQ(to_double(this->run(last + 21 * k256thNs).w_e_rad_s), 112.0 + 0.5);
}

TYPED_TEST(SignalConditioningTest, OutputSpeedIsCarriedTwoCyclesThenTheLastValue) {
  static_cast<void>(this->output_sample(50.0, kT0Ns));
  const std::int64_t last = kT0Ns + k128thNs;
  static_cast<void>(this->output_sample(48.0, last));  // -256 rad/s^2
  EXPECT_EQ(to_double(this->run(last + 2 * k128thNs).w_l_rad_s), 44.0);
  EXPECT_NEAR(to_double(this->run(last + 20 * kMs).w_l_rad_s), 48.0 - 256.0 * 0.02, kCarryTolerance)
      << "exactly two cycles: still extrapolated";
  EXPECT_EQ(to_double(this->run(last + 20 * kMs + 1).w_l_rad_s), 48.0)
      << "beyond two cycles: the last value";
}

// ---- The clutch actuator's model ----

// Without a command (Hold, or none yet) the model is the reported capacity, whatever capacity
// the command would name.
TYPED_TEST(SignalConditioningTest, WithoutACommandTheModelIsTheReportedCapacity) {
  this->sent_.commanded = false;
  this->sent_.capacity_nm = this->s(300.0);
  this->signals_.clutch_capacity_nm = this->s(150.0);
  const ConditionedSignals<TypeParam>& out = this->run(kT0Ns, kClutch);
  EXPECT_EQ(to_double(out.clutch_model_nm), 150.0);
  EXPECT_EQ(to_double(out.clutch_capacity_nm), 150.0);
  this->signals_.clutch_capacity_nm = this->s(75.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + kMs, kClutch).clutch_model_nm), 75.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 2 * kMs).clutch_capacity_nm), 75.0);
}

// With a command the setpoint slews towards the capacity sent at clutch_actuator_rate_nm_s,
// and the model lags behind it: model += (setpoint - model) dt / (T + dt), here a quarter of
// the way each step.
TYPED_TEST(SignalConditioningTest, ACommandSlewsTheSetpointAndTheModelLagsBehind) {
  this->exact_actuator();
  this->signals_.clutch_capacity_nm = this->s(0.0);
  static_cast<void>(this->run(kT0Ns, kClutch));  // no command yet: the model at 0
  this->command(100.0);
  // Setpoints 4, 8, 12; the model 1, 1 + 7/4, 2.75 + 9.25/4.
  const std::array<double, 3> model = {1.0, 2.75, 5.0625};
  for (std::size_t k = 0; k < model.size(); ++k) {
    const ConditionedSignals<TypeParam>& out =
        this->run(kT0Ns + static_cast<std::int64_t>(k + 1) * kMs);
    EXPECT_EQ(to_double(out.clutch_model_nm), model[k]) << "step " << k + 1;
    EXPECT_EQ(to_double(out.clutch_capacity_nm), model[k]) << "step " << k + 1;
  }
}

// The setpoint stops at the capacity sent; and slews down as well (Open: towards 0).
TYPED_TEST(SignalConditioningTest, TheSetpointStopsAtTheCommandAndSlewsDownToo) {
  this->exact_actuator();
  this->signals_.clutch_capacity_nm = this->s(0.0);
  static_cast<void>(this->run(kT0Ns, kClutch));
  this->command(6.0);
  // Setpoints 4, 6, 6: the model 1, 1 + 5/4, 2.25 + 3.75/4.
  EXPECT_EQ(to_double(this->run(kT0Ns + kMs).clutch_model_nm), 1.0);
  EXPECT_EQ(to_double(this->run(kT0Ns + 2 * kMs).clutch_model_nm), 2.25);
  EXPECT_EQ(to_double(this->run(kT0Ns + 3 * kMs).clutch_model_nm), 3.1875);

  // From the reported 100: setpoints 96, 92; the model 99, 99 - 7/4.
  SignalConditioning<TypeParam> opening{};
  const auto step = [&](std::int64_t now_ns, std::uint32_t fresh_bits) {
    return to_double(opening
                         .run(now_ns, this->signals_, this->reception(fresh_bits), this->sent_,
                              this->calibration_)
                         .clutch_model_nm);
  };
  this->signals_.clutch_capacity_nm = this->s(100.0);
  this->sent_ = {};
  EXPECT_EQ(step(kT0Ns, kClutch), 100.0);
  this->command(0.0);
  EXPECT_EQ(step(kT0Ns + kMs, 0), 99.0);
  EXPECT_EQ(step(kT0Ns + 2 * kMs, 0), 97.25);
}

// The calibration's own actuator (4000 N m/s, 20 ms, 1-ms step): the first step from 0 towards
// 400 N m is 4 N m of setpoint, 4 x 1/21 of model; in the long run the model reaches 400.
TYPED_TEST(SignalConditioningTest, TheDefaultActuatorResponse) {
  this->signals_.clutch_capacity_nm = this->s(0.0);
  static_cast<void>(this->run(kT0Ns, kClutch));
  this->command(400.0);
  EXPECT_NEAR(to_double(this->run(kT0Ns + kMs).clutch_model_nm), 4.0 * 0.001 / 0.021, 1e-4);
  // 100 steps of slew, then the lag: after a second it has settled within a milli N m.
  for (int k = 2; k <= 1000; ++k)
    static_cast<void>(this->run(kT0Ns + k * kMs));
  EXPECT_NEAR(to_double(this->conditioning_.conditioned().clutch_model_nm), 400.0, 1e-3);
}

// A fresh CLU_ClutchStatus sets the offset between report and model; the capacity is the model
// plus the last offset until the next report (a report between frames is not read).
TYPED_TEST(SignalConditioningTest, TheLastFreshReportSetsTheOffset) {
  this->exact_actuator();
  this->signals_.clutch_capacity_nm = this->s(0.0);
  static_cast<void>(this->run(kT0Ns, kClutch));
  this->command(100.0);
  this->signals_.clutch_capacity_nm = this->s(11.0);
  const ConditionedSignals<TypeParam>& first = this->run(kT0Ns + kMs, kClutch);
  EXPECT_TRUE(first.clutch_report_fresh);
  EXPECT_EQ(to_double(first.clutch_model_nm), 1.0);
  EXPECT_EQ(to_double(first.clutch_capacity_nm), 11.0) << "the report, at the report";

  this->signals_.clutch_capacity_nm = this->s(50.0);
  const ConditionedSignals<TypeParam>& between = this->run(kT0Ns + 2 * kMs);
  EXPECT_FALSE(between.clutch_report_fresh);
  EXPECT_EQ(to_double(between.clutch_model_nm), 2.75);
  EXPECT_EQ(to_double(between.clutch_capacity_nm), 12.75) << "the model plus the offset 10";

  this->signals_.clutch_capacity_nm = this->s(5.0);
  const ConditionedSignals<TypeParam>& next = this->run(kT0Ns + 3 * kMs, kClutch);
  EXPECT_EQ(to_double(next.clutch_model_nm), 5.0625);
  EXPECT_EQ(to_double(next.clutch_capacity_nm), 5.0) << "an offset of -1/16";
}

// The capacity is never below 0, however far below the model the last report was; the model
// itself is not clamped (clutch tracking compares it).
TYPED_TEST(SignalConditioningTest, CapacityIsNeverBelowZero) {
  this->exact_actuator();
  this->signals_.clutch_capacity_nm = this->s(100.0);
  static_cast<void>(this->run(kT0Ns, kClutch));
  this->command(0.0);
  this->signals_.clutch_capacity_nm = this->s(0.0);
  const ConditionedSignals<TypeParam>& report = this->run(kT0Ns + kMs, kClutch);
  EXPECT_EQ(to_double(report.clutch_model_nm), 99.0);
  EXPECT_EQ(to_double(report.clutch_capacity_nm), 0.0);
  const ConditionedSignals<TypeParam>& after = this->run(kT0Ns + 2 * kMs);
  EXPECT_EQ(to_double(after.clutch_model_nm), 97.25);
  EXPECT_EQ(to_double(after.clutch_capacity_nm), 0.0) << "97.25 - 99 would be -1.75";
}

TYPED_TEST(SignalConditioningTest, ClutchReportFreshOnlyWithAFreshClutchStatus) {
  EXPECT_TRUE(this->run(kT0Ns, kClutch).clutch_report_fresh);
  EXPECT_FALSE(this->run(kT0Ns + kMs, kAllRxMessages & ~kClutch).clutch_report_fresh);
  EXPECT_FALSE(this->run(kT0Ns + 2 * kMs, 0).clutch_report_fresh) << "ok, not fresh";
  EXPECT_TRUE(this->run(kT0Ns + 3 * kMs, kAllRxMessages).clutch_report_fresh);
}

// ---- The observer's inputs ----

// A new speed sample for the observer: a fresh, valid output speed with valid engine data (in
// time, not necessarily fresh); any one missing and it is not.
TYPED_TEST(SignalConditioningTest, SpeedsFreshNeedsAFreshValidOutputSpeedAndValidEngineData) {
  struct Case {
    const char* what;
    std::uint32_t fresh_bits;
    std::uint32_t ok_bits;
    bool output_valid;
    bool engine_valid;
    bool speeds_fresh;
  };
  const std::array<Case, 6> cases{{
      {"all there", kOutput, kAllRxMessages, true, true, true},
      {"engine data fresh too", kOutput | kEngine, kAllRxMessages, true, true, true},
      {"output speed not fresh", kEngine, kAllRxMessages, true, true, false},
      {"output speed invalid", kOutput, kAllRxMessages, false, true, false},
      {"engine data lost", kOutput, kAllRxMessages & ~kEngine, true, true, false},
      {"engine speed invalid", kOutput, kAllRxMessages, true, false, false},
  }};
  for (const Case& c : cases) {
    SignalConditioning<TypeParam> conditioning{};
    this->signals_.output_speed_valid = c.output_valid;
    this->signals_.engine_speed_valid = c.engine_valid;
    Reception r{};
    r.fresh_bits = c.fresh_bits;
    r.ok_bits = c.ok_bits;
    const ConditionedSignals<TypeParam>& out =
        conditioning.run(kT0Ns, this->signals_, r, this->sent_, this->calibration_);
    EXPECT_EQ(out.observer.speeds_fresh, c.speeds_fresh) << c.what;
  }
}

// dt_since_sample_s: 0 at the first sample, then the time since the last sample the observer
// was given (an invalid one in between does not count); 0 in a step without a sample.
TYPED_TEST(SignalConditioningTest, DtSinceSampleIsTheTimeSinceTheLastFreshSpeeds) {
  const ConditionedSignals<TypeParam>& first = this->run(kT0Ns, kOutput);
  EXPECT_TRUE(first.observer.speeds_fresh);
  EXPECT_EQ(to_double(first.observer.dt_since_sample_s), 0.0);
  const ConditionedSignals<TypeParam>& between = this->run(kT0Ns + k256thNs, kEngine);
  EXPECT_FALSE(between.observer.speeds_fresh);
  EXPECT_EQ(to_double(between.observer.dt_since_sample_s), 0.0);
  const ConditionedSignals<TypeParam>& second = this->run(kT0Ns + k128thNs, kOutput);
  EXPECT_TRUE(second.observer.speeds_fresh);
  EXPECT_EQ(to_double(second.observer.dt_since_sample_s), 1.0 / 128.0);

  this->signals_.output_speed_valid = false;
  const ConditionedSignals<TypeParam>& invalid = this->run(kT0Ns + 2 * k128thNs, kOutput);
  EXPECT_FALSE(invalid.observer.speeds_fresh);
  EXPECT_EQ(to_double(invalid.observer.dt_since_sample_s), 0.0);
  this->signals_.output_speed_valid = true;
  const ConditionedSignals<TypeParam>& third = this->run(kT0Ns + 3 * k128thNs, kOutput);
  EXPECT_TRUE(third.observer.speeds_fresh);
  EXPECT_EQ(to_double(third.observer.dt_since_sample_s), 2.0 / 128.0)
      << "since the last sample the observer had";
}

// The observer sees the speeds at the step's time, the primary speed and the engine torque as
// received, the modelled capacity and the engaged gear.
TYPED_TEST(SignalConditioningTest, ObserverInputsAreTheConditionedSignals) {
  this->exact_actuator();
  this->signals_.clutch_capacity_nm = this->s(0.0);
  this->signals_.w_e_rad_s = this->s(100.0);
  this->signals_.w_l_rad_s = this->s(50.0);
  static_cast<void>(this->run(kT0Ns, kEngine | kOutput | kClutch));
  this->command(100.0);
  this->signals_.w_e_rad_s = this->s(102.0);
  this->signals_.w_l_rad_s = this->s(51.0);
  this->signals_.clutch_capacity_nm = this->s(11.0);
  static_cast<void>(this->run(kT0Ns + k256thNs, kEngine | kOutput | kClutch));
  this->signals_.w_p_rad_s = this->s(45.0);
  this->signals_.T_e_nm = this->s(120.0);
  this->signals_.engaged_gear = 3;
  const ConditionedSignals<TypeParam>& out = this->run(kT0Ns + 2 * k256thNs);
  const ObserverInputs<TypeParam>& in = out.observer;
  EXPECT_EQ(to_double(in.w_e_rad_s), 104.0);  // 512 rad/s^2 carried 2^-8 s
  EXPECT_EQ(to_double(in.w_l_rad_s), 52.0);   // 256 rad/s^2
  EXPECT_EQ(to_double(in.w_p_rad_s), 45.0);
  EXPECT_EQ(to_double(in.T_e_reported_nm), 120.0);
  EXPECT_EQ(to_double(in.clutch_capacity_nm), 12.75);  // model 2.75, offset 10
  EXPECT_EQ(in.clutch_capacity_nm, out.clutch_capacity_nm);
  EXPECT_EQ(in.gear, 3);
}

// ---- The observer's topology ----

// Neutral without a gear, whatever the clutch and the speeds.
TYPED_TEST(SignalConditioningTest, TopologyIsNeutralWithoutAGear) {
  const auto w = this->s(150.0);
  EXPECT_EQ(this->topology_of(w, w, 0, this->s(400.0)), ObserverTopology::neutral);
  EXPECT_EQ(this->topology_of(w, w, 0, this->s(0.0)), ObserverTopology::neutral);
  EXPECT_EQ(this->topology_of(w, this->s(50.0), 0, this->s(400.0)), ObserverTopology::neutral);
  EXPECT_EQ(this->topology_of(w, w, 1, this->s(400.0)), ObserverTopology::locked);
}

// Open with a gear and the reported capacity below clutch_open_threshold_nm (2 N m), to the last
// bit, whatever the speeds; at the threshold the speeds decide.
TYPED_TEST(SignalConditioningTest, TopologyIsOpenBelowTheOpenThreshold) {
  using S = TypeParam;
  const S w = this->s(150.0);
  const S threshold = this->calibration_.clutch_open_threshold_nm;
  EXPECT_EQ(to_double(threshold), 2.0);
  EXPECT_EQ(this->topology_of(w, w, 2, next_below(threshold)), ObserverTopology::open);
  EXPECT_EQ(this->topology_of(w, this->s(50.0), 2, next_below(threshold)), ObserverTopology::open);
  EXPECT_EQ(this->topology_of(w, w, 2, this->s(0.0)), ObserverTopology::open);
  EXPECT_EQ(this->topology_of(w, w, 2, threshold), ObserverTopology::locked);
  EXPECT_EQ(this->topology_of(w, this->s(50.0), 2, threshold), ObserverTopology::slipping);
}

// The reported capacity decides, not the model: a report of 1 N m while the model says 100.
TYPED_TEST(SignalConditioningTest, TopologyOpenIsJudgedOnTheReportedCapacity) {
  this->signals_.w_e_rad_s = this->s(150.0);
  this->signals_.w_p_rad_s = this->s(150.0);
  this->signals_.clutch_capacity_nm = this->s(100.0);
  static_cast<void>(this->run(kT0Ns, kAllRxMessages));
  this->command(100.0);
  this->signals_.clutch_capacity_nm = this->s(1.0);
  const ConditionedSignals<TypeParam>& out = this->run(kT0Ns + kMs);
  EXPECT_EQ(to_double(out.clutch_capacity_nm), 100.0);
  EXPECT_EQ(out.topology, ObserverTopology::open);
}

// Locked below 10 rpm of slip between the engine and the primary shaft, to the last bit of the
// engine speed, either way; slipping from 10 rpm. The subtraction near 128 rad/s is exact
// (Sterbenz), so the slip the unit judges is the one chosen here; a slip of exactly 10 rpm
// (the scalar's value of it) is checked from speeds near 0, where every scalar has it.
TYPED_TEST(SignalConditioningTest, TopologyIsLockedBelowTenRpmOfSlipEitherWay) {
  using S = TypeParam;
  const S w_p = this->s(128.0);
  const S slip_seen = rpm_to_rad_s(this->s(10.0));
  const S capacity = this->s(400.0);
  // The engine speeds just at 10 rpm from the primary speed, above and below.
  S above = w_p + slip_seen;
  while (above - w_p < slip_seen)
    above = next_above(above);
  while (!(next_below(above) - w_p < slip_seen))
    above = next_below(above);
  S below = w_p - slip_seen;
  while (w_p - below < slip_seen)
    below = next_below(below);
  while (!(w_p - next_above(below) < slip_seen))
    below = next_above(below);
  EXPECT_EQ(this->topology_of(above, w_p, 2, capacity), ObserverTopology::slipping);
  EXPECT_EQ(this->topology_of(next_below(above), w_p, 2, capacity), ObserverTopology::locked);
  EXPECT_EQ(this->topology_of(below, w_p, 2, capacity), ObserverTopology::slipping);
  EXPECT_EQ(this->topology_of(next_above(below), w_p, 2, capacity), ObserverTopology::locked);
  EXPECT_NEAR(to_double(above - w_p) / kRadSPerRpm, 10.0, 1e-3);
  // Near 128 rad/s a float or double engine speed does not come to exactly 10 rpm of slip;
  // against a primary shaft at rest it does: 10 rpm is slipping already.
  EXPECT_EQ(this->topology_of(slip_seen, S{}, 2, capacity), ObserverTopology::slipping);
  EXPECT_EQ(this->topology_of(next_below(slip_seen), S{}, 2, capacity), ObserverTopology::locked);
  EXPECT_EQ(this->topology_of(S{}, slip_seen, 2, capacity), ObserverTopology::slipping);
  EXPECT_EQ(this->topology_of(S{}, next_below(slip_seen), 2, capacity), ObserverTopology::locked);

  // In rpm, at driving speeds: 9 rpm locked, 11 rpm slipping.
  const auto rpm = [this](double value) { return this->s(value * kRadSPerRpm); };
  EXPECT_EQ(this->topology_of(rpm(1509.0), rpm(1500.0), 2, capacity), ObserverTopology::locked);
  EXPECT_EQ(this->topology_of(rpm(1511.0), rpm(1500.0), 2, capacity), ObserverTopology::slipping);
  EXPECT_EQ(this->topology_of(rpm(1489.0), rpm(1500.0), 2, capacity), ObserverTopology::slipping);
}

// The slip is the engine speed at the step's time against the primary speed: carried at
// 512 rad/s^2 the engine is at 104 rad/s, the primary's speed, though the last sample said 102
// (19 rpm of slip).
TYPED_TEST(SignalConditioningTest, TopologyJudgesTheEngineSpeedAtTheStepsTime) {
  this->signals_.w_p_rad_s = this->s(104.0);
  static_cast<void>(this->engine_sample(100.0, kT0Ns));
  EXPECT_EQ(this->engine_sample(102.0, kT0Ns + k256thNs).topology, ObserverTopology::slipping);
  const ConditionedSignals<TypeParam>& out = this->run(kT0Ns + 2 * k256thNs);
  EXPECT_EQ(to_double(out.w_e_rad_s), 104.0);
  EXPECT_EQ(out.topology, ObserverTopology::locked);
}

// ---- The speed plausibility check's inputs ----

// Each speed is valid when its message is received in time (ok) and its sensor says valid;
// either alone is not, and a message's bit speaks for that message only.
TYPED_TEST(SignalConditioningTest, PlausibilityValidityIsTheMessageOkAndTheSignalValid) {
  using S = TypeParam;
  using Signals = VehicleSignals<S>;
  using Inputs = SpeedPlausibilityInputs<S>;
  struct Speed {
    RxMessage message;
    bool Signals::*signal_valid;
    bool Inputs::*input_valid;
  };
  const std::array<Speed, 4> speeds{{
      {RxMessage::engine_data, &Signals::engine_speed_valid, &Inputs::engine_valid},
      {RxMessage::primary_speed, &Signals::primary_speed_valid, &Inputs::primary_valid},
      {RxMessage::output_speed, &Signals::output_speed_valid, &Inputs::output_valid},
      {RxMessage::flywheel_speed, &Signals::flywheel_speed_valid, &Inputs::flywheel_valid},
  }};
  const ConditionedSignals<S> conditioned{};
  for (const Speed& speed : speeds) {
    const auto name = static_cast<int>(speed.message);
    // Only this speed's message ok, only its signal valid.
    Signals received{};
    received.*speed.signal_valid = true;
    Reception r{};
    r.ok_bits = bit_of(speed.message);
    const Inputs both = speed_plausibility_inputs(received, r, conditioned, S{});
    for (const Speed& other : speeds)
      EXPECT_EQ(both.*other.input_valid, other.message == speed.message) << name;
    // Valid but the message lost (fresh does not stand for ok), and ok but invalid.
    Reception lost{};
    lost.fresh_bits = bit_of(speed.message);
    lost.ok_bits = kAllRxMessages & ~bit_of(speed.message);
    lost.usable_bits = bit_of(speed.message);
    EXPECT_FALSE(speed_plausibility_inputs(received, lost, conditioned, S{}).*speed.input_valid)
        << name;
    Signals invalid{};
    invalid.engine_speed_valid = true;
    invalid.primary_speed_valid = true;
    invalid.output_speed_valid = true;
    invalid.flywheel_speed_valid = true;
    invalid.*speed.signal_valid = false;
    Reception all{};
    all.ok_bits = kAllRxMessages;
    const Inputs ok_invalid = speed_plausibility_inputs(invalid, all, conditioned, S{});
    for (const Speed& other : speeds)
      EXPECT_EQ(ok_invalid.*other.input_valid, other.message != speed.message) << name;
  }
}

// The engine speed at the step's time; the primary, output and flywheel speeds as received (not
// the carried output speed); the kinematic flywheel speed as given; the gear.
TYPED_TEST(SignalConditioningTest, PlausibilityValuesAreTheEngineAtTheStepsTimeOthersAsReceived) {
  using S = TypeParam;
  VehicleSignals<S> received{};
  received.w_e_rad_s = this->s(102.0);
  received.w_p_rad_s = this->s(45.0);
  received.w_l_rad_s = this->s(54.0);
  received.w_f_measured_rad_s = this->s(300.0);
  received.engaged_gear = 4;
  ConditionedSignals<S> conditioned{};
  conditioned.w_e_rad_s = this->s(104.0);
  conditioned.w_l_rad_s = this->s(56.0);
  Reception r{};
  r.ok_bits = kAllRxMessages;
  const SpeedPlausibilityInputs<S> in =
      speed_plausibility_inputs(received, r, conditioned, this->s(299.5));
  EXPECT_EQ(to_double(in.w_e_rad_s), 104.0);
  EXPECT_EQ(to_double(in.w_p_rad_s), 45.0);
  EXPECT_EQ(to_double(in.w_l_rad_s), 54.0);
  EXPECT_EQ(to_double(in.w_f_measured_rad_s), 300.0);
  EXPECT_EQ(to_double(in.w_f_kinematic_rad_s), 299.5);
  EXPECT_EQ(in.engaged_gear, 4);
}

}  // namespace
}  // namespace flyshift::firmware
