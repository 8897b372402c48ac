// The scalar helpers every firmware unit limits its values with (numeric.hpp): the plain
// minimum, maximum, clamp and rate limit in double, float and the Q format, and a NaN value
// that gives the limit, never NaN (a NaN clutch command used to latch in the rate limiter).
#include <gtest/gtest.h>

#include <limits>
#include <type_traits>

#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {
namespace {

template <typename Scalar>
class Numeric : public ::testing::Test {};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(Numeric, Scalars);

template <typename Scalar>
Scalar s(double value) {
  return from_double<Scalar>(value);
}

TYPED_TEST(Numeric, MinMaxAndClampOfOrdinaryValues) {
  using S = TypeParam;
  EXPECT_EQ(to_double(min_of(s<S>(1.5), s<S>(2.0))), 1.5);
  EXPECT_EQ(to_double(min_of(s<S>(2.5), s<S>(2.0))), 2.0);
  EXPECT_EQ(to_double(max_of(s<S>(1.5), s<S>(2.0))), 2.0);
  EXPECT_EQ(to_double(max_of(s<S>(2.5), s<S>(2.0))), 2.5);
  EXPECT_EQ(to_double(clamp_of(s<S>(-3.0), s<S>(-1.0), s<S>(1.0))), -1.0);
  EXPECT_EQ(to_double(clamp_of(s<S>(0.25), s<S>(-1.0), s<S>(1.0))), 0.25);
  EXPECT_EQ(to_double(clamp_of(s<S>(3.0), s<S>(-1.0), s<S>(1.0))), 1.0);
  // The limits themselves are inside.
  EXPECT_EQ(to_double(clamp_of(s<S>(-1.0), s<S>(-1.0), s<S>(1.0))), -1.0);
  EXPECT_EQ(to_double(clamp_of(s<S>(1.0), s<S>(-1.0), s<S>(1.0))), 1.0);
  EXPECT_EQ(to_double(abs_of(s<S>(-2.5))), 2.5);
  EXPECT_EQ(to_double(abs_of(s<S>(2.5))), 2.5);
}

TYPED_TEST(Numeric, StepTowardsMovesByAtMostTheStepAndStopsAtTheTarget) {
  using S = TypeParam;
  EXPECT_EQ(to_double(step_towards(s<S>(0.0), s<S>(10.0), s<S>(4.0))), 4.0);
  EXPECT_EQ(to_double(step_towards(s<S>(8.0), s<S>(10.0), s<S>(4.0))), 10.0);
  EXPECT_EQ(to_double(step_towards(s<S>(10.0), s<S>(0.0), s<S>(4.0))), 6.0);
  EXPECT_EQ(to_double(step_towards(s<S>(2.0), s<S>(0.0), s<S>(4.0))), 0.0);
  EXPECT_EQ(to_double(step_towards(s<S>(3.0), s<S>(3.0), s<S>(4.0))), 3.0);
}

TYPED_TEST(Numeric, InterpolateIsLinearBetweenBreakpointsAndHeldBeyondTheEnds) {
  using S = TypeParam;
  const std::array<S, 3> x{s<S>(0.0), s<S>(1.0), s<S>(3.0)};
  const std::array<S, 3> y{s<S>(10.0), s<S>(20.0), s<S>(0.0)};
  EXPECT_EQ(to_double(interpolate(x, y, s<S>(-1.0))), 10.0);
  EXPECT_EQ(to_double(interpolate(x, y, s<S>(0.5))), 15.0);
  EXPECT_EQ(to_double(interpolate(x, y, s<S>(1.0))), 20.0);
  EXPECT_EQ(to_double(interpolate(x, y, s<S>(2.0))), 10.0);
  EXPECT_EQ(to_double(interpolate(x, y, s<S>(5.0))), 0.0);
}

TYPED_TEST(Numeric, SecondsFromNanosecondsTableAndGeneralPathAgree) {
  using S = TypeParam;
  for (const std::int64_t ns : {0LL, 1'000'000LL, 31'000'000LL, 32'000'000LL, 1'234'567LL}) {
    EXPECT_EQ(seconds_from_ns<S>(ns), from_double<S>(static_cast<double>(ns) * 1e-9)) << ns;
  }
}

// Calibration seconds become deadlines in the step's nanoseconds, to the microsecond: the
// same in every scalar, although none of them holds 0.06 exactly.
TYPED_TEST(Numeric, NanosecondsOfACalibrationTimeAreWholeMicroseconds) {
  using S = TypeParam;
  EXPECT_EQ(nanoseconds_of(s<S>(0.06)), 60'000'000);
  EXPECT_EQ(nanoseconds_of(s<S>(0.6)), 600'000'000);
  EXPECT_EQ(nanoseconds_of(s<S>(3.0)), 3'000'000'000);
  EXPECT_EQ(nanoseconds_of(s<S>(1e-3)), 1'000'000);
  EXPECT_EQ(nanoseconds_of(s<S>(0.0)), 0);
}

template <typename Scalar>
class NumericNan : public ::testing::Test {};
using FloatingScalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(NumericNan, FloatingScalars);

// A NaN value gives the limit: the trusted argument.
TYPED_TEST(NumericNan, NanValueGivesTheLimit) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(min_of(nan, S{2}), S{2});
  EXPECT_EQ(max_of(nan, S{2}), S{2});
  EXPECT_EQ(clamp_of(nan, S{-1}, S{1}), S{-1});  // the low side: a clutch command opens
}

// A rate limiter that met a NaN once recovers on the target instead of staying NaN.
TYPED_TEST(NumericNan, RateLimiterRecoversFromNan) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  EXPECT_EQ(step_towards(nan, S{400}, S{2}), S{400});
  EXPECT_EQ(step_towards(nan, S{0}, S{2}), S{0});
  EXPECT_EQ(step_towards(S{10}, S{400}, nan), S{400});
  EXPECT_EQ(step_towards(S{10}, S{0}, nan), S{0});
}

}  // namespace
}  // namespace flyshift::firmware
