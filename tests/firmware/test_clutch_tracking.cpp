// ClutchTracking (clutch_tracking.hpp) as a specification, for each scalar the firmware is built
// with (double, float, Q40_24). The unit is given, report by report, the capacity the clutch
// actuator reports and the capacity of the TCU's model of the actuator driven by the commands
// sent (SignalConditioning, tcu/signal_conditioning.hpp): apart by more than
// clutch_tracking_error_nm in every report for clutch_tracking_time_s, timed by the reports' own
// timestamps, the actuator is stuck or slow and faulty, latched until reset. Reports while no
// capacity is commanded are not judged. Capacities and times are chosen exact in every scalar
// (integers, dyadic fractions), so that the boundaries are the specification's to the last bit and
// the nanosecond.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/clutch_tracking.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::next_above;
using test::next_below;
using test::ScalarName;

constexpr std::int64_t kMs = 1'000'000;
// The clutch actuator reports every 5 ms (CLU_ClutchStatus).
constexpr std::int64_t kReportPeriodNs =
    static_cast<std::int64_t>(can::CLU_ClutchStatus::kCycleTime_ms) * kMs;
// A tracking time exact in every scalar (2^-3 s): the fault's instant is t0 + 125 ms sharp.
constexpr double kExactTime_s = 0.125;
constexpr std::int64_t kExactTimeNs = 125 * kMs;
// Some arbitrary instant, not on a millisecond, for the first report apart.
constexpr std::int64_t kT0Ns = 7 * kMs + 123'457;

// Capacities: a model at 128 N m; the default error is 40 N m.
constexpr double kModel_nm = 128.0;
constexpr double kApart_nm = 128.0 + 100.0;  // stuck closed: reported far above the model
constexpr double kWithin_nm = 128.0 + 40.0;  // exactly the error: not "more than"

template <typename Scalar>
class ClutchTrackingTest : public ::testing::Test {
 protected:
  void SetUp() override { configure(); }
  void configure() { tracking_.configure(calibration_); }
  void configure_exact_time() {
    calibration_.clutch_tracking_time_s = from_double<Scalar>(kExactTime_s);
    configure();
  }

  // One report; true if the actuator is faulty after it.
  bool report_scalar(std::int64_t now_ns, Scalar reported_nm, Scalar model_nm,
                     bool commanding = true) {
    tracking_.report(now_ns, reported_nm, model_nm, commanding);
    return tracking_.faulty();
  }
  bool report(std::int64_t now_ns, double reported_nm, double model_nm = kModel_nm,
              bool commanding = true) {
    return report_scalar(now_ns, from_double<Scalar>(reported_nm), from_double<Scalar>(model_nm),
                         commanding);
  }
  // Reports every 5 ms from `from_ns` while before `until_ns`; true if faulty after any.
  bool reports(std::int64_t from_ns, std::int64_t until_ns, double reported_nm,
               double model_nm = kModel_nm, bool commanding = true) {
    bool faulty = false;
    for (std::int64_t t = from_ns; t < until_ns; t += kReportPeriodNs) {
      faulty = report(t, reported_nm, model_nm, commanding) || faulty;
    }
    return faulty;
  }

  Calibration<Scalar> calibration_{};
  ClutchTracking<Scalar> tracking_;
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(ClutchTrackingTest, Scalars, ScalarName);

TYPED_TEST(ClutchTrackingTest, NotFaultyBeforeAnyReport) {
  EXPECT_FALSE(this->tracking_.faulty());
}

// Exactly the error (40 N m) either way, for a long time: tracking.
TYPED_TEST(ClutchTrackingTest, WithinTheErrorNeverFaults) {
  EXPECT_FALSE(this->reports(0, 2000 * kMs, kWithin_nm));
  EXPECT_FALSE(this->reports(2000 * kMs, 4000 * kMs, kModel_nm - 40.0));
  EXPECT_FALSE(this->reports(4000 * kMs, 6000 * kMs, kModel_nm));
}

// "More than the error" to the scalar's last bit: the next value beyond 40 N m either way is
// apart (a fault after the time), 40 N m itself is not.
TYPED_TEST(ClutchTrackingTest, TheErrorIsStrictToTheLastBitEitherWay) {
  using S = TypeParam;
  this->configure_exact_time();
  const S model = from_double<S>(kModel_nm);
  const S above = from_double<S>(kModel_nm + 40.0);
  const S below = from_double<S>(kModel_nm - 40.0);
  EXPECT_FALSE(this->report_scalar(kT0Ns, above, model));
  EXPECT_FALSE(this->report_scalar(kT0Ns + kExactTimeNs, above, model)) << "exactly 40 N m above";
  EXPECT_FALSE(this->report_scalar(kT0Ns + 2 * kExactTimeNs, below, model));
  EXPECT_FALSE(this->report_scalar(kT0Ns + 3 * kExactTimeNs, below, model))
      << "exactly 40 N m below";

  const std::int64_t t1 = kT0Ns + 4 * kExactTimeNs;
  EXPECT_FALSE(this->report_scalar(t1, next_above(above), model));
  EXPECT_TRUE(this->report_scalar(t1 + kExactTimeNs, next_above(above), model)) << "just above";
  this->tracking_.reset();
  EXPECT_FALSE(this->report_scalar(t1, next_below(below), model));
  EXPECT_TRUE(this->report_scalar(t1 + kExactTimeNs, next_below(below), model)) << "just below";
}

// The error is the calibration's: 10 N m configured, 10.5 N m apart is a fault.
TYPED_TEST(ClutchTrackingTest, TheErrorIsTheCalibrations) {
  this->calibration_.clutch_tracking_error_nm = from_double<TypeParam>(10.0);
  this->configure_exact_time();
  EXPECT_FALSE(this->report(kT0Ns, kModel_nm + 10.0));
  EXPECT_FALSE(this->report(kT0Ns + kExactTimeNs, kModel_nm + 10.0));
  EXPECT_FALSE(this->report(kT0Ns + 2 * kExactTimeNs, kModel_nm + 10.5));
  EXPECT_TRUE(this->report(kT0Ns + 3 * kExactTimeNs, kModel_nm + 10.5));
}

// Faulty at the first report at or after the first apart report's timestamp + the time, not a
// nanosecond earlier; how many reports came between does not matter (their stamps do).
TYPED_TEST(ClutchTrackingTest, FaultyExactlyTheTrackingTimeAfterTheFirstReportApart) {
  this->configure_exact_time();
  // Tracking before: the time counts from the first report apart, not from these.
  EXPECT_FALSE(this->reports(0, kT0Ns, kWithin_nm));
  EXPECT_FALSE(this->report(kT0Ns, kApart_nm));
  EXPECT_FALSE(this->report(kT0Ns + kExactTimeNs - 1, kApart_nm)) << "a nanosecond before";
  EXPECT_TRUE(this->report(kT0Ns + kExactTimeNs, kApart_nm)) << "at the time";
  // Stuck open (reported below the model): the same.
  this->tracking_.reset();
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + kExactTimeNs, 0.0));  // 5-ms reports up to 120 ms
  EXPECT_TRUE(this->report(kT0Ns + kExactTimeNs, 0.0));
}

// The first report apart at time zero: the timer starts at zero (a valid instant).
TYPED_TEST(ClutchTrackingTest, ATimerStartedAtTimeZeroRuns) {
  this->configure_exact_time();
  EXPECT_FALSE(this->report(0, kApart_nm));
  EXPECT_FALSE(this->report(kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(kExactTimeNs, kApart_nm));
}

// The default calibration, 0.1 s at the actuator's 5-ms reports: not after the report 95 ms on,
// faulty after the one 105 ms on, in every scalar.
TYPED_TEST(ClutchTrackingTest, DefaultTimeAtTheReportCycle) {
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + 96 * kMs, kApart_nm));
  EXPECT_TRUE(this->reports(kT0Ns + 100 * kMs, kT0Ns + 106 * kMs, kApart_nm));
}

// 0.1 s is 100 ms in every scalar (the time converted to whole microseconds, nanoseconds_of):
// float holds 0.100000001 s and Q40_24 0.100000024 s, and a conversion to the nanosecond made
// the fault come a whole report (5 ms) later than in double.
TYPED_TEST(ClutchTrackingTest, DefaultTimeIsHundredMillisecondsInEveryScalar) {
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + 100 * kMs, kApart_nm));
  EXPECT_TRUE(this->report(kT0Ns + 100 * kMs, kApart_nm));
}

// A report within the error restarts the timer: the time counts again from the next report
// apart.
TYPED_TEST(ClutchTrackingTest, AReportWithinTheErrorRestartsTheTimer) {
  this->configure_exact_time();
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + 120 * kMs, kApart_nm));
  EXPECT_FALSE(this->report(kT0Ns + 120 * kMs, kWithin_nm));  // the gap
  const std::int64_t t1 = kT0Ns + 125 * kMs;
  EXPECT_FALSE(this->reports(t1, t1 + kExactTimeNs, kApart_nm));
  EXPECT_FALSE(this->report(t1 + kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(t1 + kExactTimeNs, kApart_nm));
}

// A report while no capacity is commanded (Hold: the model follows the reports) is not judged
// and restarts the timer too.
TYPED_TEST(ClutchTrackingTest, AReportNotCommandedRestartsTheTimer) {
  this->configure_exact_time();
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + 120 * kMs, kApart_nm));
  EXPECT_FALSE(this->report(kT0Ns + 120 * kMs, kApart_nm, kModel_nm, false));
  const std::int64_t t1 = kT0Ns + 125 * kMs;
  EXPECT_FALSE(this->report(t1, kApart_nm));
  EXPECT_FALSE(this->report(t1 + kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(t1 + kExactTimeNs, kApart_nm));
}

// Nothing commanded yet (after power-up or reset, before the first command): however far apart,
// never judged; judging starts with the first commanded report, the time from it.
TYPED_TEST(ClutchTrackingTest, NotCommandedIsNotJudged) {
  this->configure_exact_time();
  EXPECT_FALSE(this->reports(0, 2000 * kMs, 400.0, 0.0, false));
  const std::int64_t first_commanded_ns = 2000 * kMs;
  EXPECT_FALSE(this->report(first_commanded_ns, 400.0, 0.0));
  EXPECT_FALSE(this->report(first_commanded_ns + kExactTimeNs - 1, 400.0, 0.0));
  EXPECT_TRUE(this->report(first_commanded_ns + kExactTimeNs, 400.0, 0.0));
}

// Faulty stays faulty whatever the reports say (tracking again, or not commanded), until reset
// or configure; after either the timer starts afresh (no fault at the next report apart).
TYPED_TEST(ClutchTrackingTest, FaultyLatchesUntilResetOrConfigure) {
  this->configure_exact_time();
  ASSERT_FALSE(this->report(kT0Ns, kApart_nm));
  ASSERT_TRUE(this->report(kT0Ns + kExactTimeNs, kApart_nm));
  const std::int64_t later = kT0Ns + 2 * kExactTimeNs;
  EXPECT_TRUE(this->reports(later, later + 1000 * kMs, kWithin_nm));
  EXPECT_TRUE(this->report(later + 1000 * kMs, kApart_nm, kModel_nm, false));
  // Apart again after the gap: a new timer, but the fault is not taken back meanwhile.
  EXPECT_TRUE(this->report(later + 1005 * kMs, kApart_nm));
  EXPECT_TRUE(this->tracking_.faulty());

  this->tracking_.reset();
  EXPECT_FALSE(this->tracking_.faulty());
  const std::int64_t t1 = later + 2000 * kMs;
  EXPECT_FALSE(this->report(t1, kApart_nm)) << "the timer from before the reset is gone";
  EXPECT_FALSE(this->report(t1 + kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(t1 + kExactTimeNs, kApart_nm));

  // configure() too, in the middle of a timer run.
  const std::int64_t t2 = t1 + 2000 * kMs;
  EXPECT_TRUE(this->report(t2 - kExactTimeNs, kApart_nm));  // still faulty, the timer running
  this->configure();
  EXPECT_FALSE(this->tracking_.faulty());
  EXPECT_FALSE(this->report(t2, kApart_nm)) << "the timer from before configure is gone";
  EXPECT_FALSE(this->report(t2 + kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(t2 + kExactTimeNs, kApart_nm));
}

// reset() in the middle of a timer run: the time counts from the next report apart.
TYPED_TEST(ClutchTrackingTest, ResetRestartsARunningTimer) {
  this->configure_exact_time();
  EXPECT_FALSE(this->reports(kT0Ns, kT0Ns + 120 * kMs, kApart_nm));
  this->tracking_.reset();
  const std::int64_t t1 = kT0Ns + 125 * kMs;
  EXPECT_FALSE(this->report(t1, kApart_nm));
  EXPECT_FALSE(this->report(t1 + kExactTimeNs - 1, kApart_nm));
  EXPECT_TRUE(this->report(t1 + kExactTimeNs, kApart_nm));
}

}  // namespace
}  // namespace flyshift::firmware
