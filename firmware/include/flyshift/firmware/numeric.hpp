// Scalar-generic helpers for the firmware's numeric code, written once for double, float and
// a fixed-point type: constants come in through from_double (evaluated at compile time where
// the caller is constexpr).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace flyshift::firmware {

// Speeds travel in rpm on CAN (the DBC) and in rad/s in the equations (the paper).
inline constexpr double kRadSPerRpm = 3.14159265358979323846 / 30.0;

template <typename Scalar>
[[nodiscard]] constexpr Scalar from_double(double value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return static_cast<Scalar>(value);
  } else {
    return Scalar::from_double(value);
  }
}

template <typename Scalar>
[[nodiscard]] constexpr double to_double(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return static_cast<double>(value);
  } else {
    return value.to_double();
  }
}

// rpm (CAN) to rad/s (the equations) and back, in the firmware's scalar.
template <typename Scalar>
[[nodiscard]] constexpr Scalar rpm_to_rad_s(Scalar rpm) {
  return rpm * from_double<Scalar>(kRadSPerRpm);
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar rad_s_to_rpm(Scalar w_rad_s) {
  return w_rad_s / from_double<Scalar>(kRadSPerRpm);
}

// Every value leaves the TCU finite: NaN and infinities (floating point only) become zero.
template <typename Scalar>
[[nodiscard]] constexpr Scalar finite_or_zero(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    const Scalar huge = std::numeric_limits<Scalar>::max();
    if (!(value >= -huge && value <= huge)) return Scalar{};
  }
  return value;
}

// A time interval in nanoseconds as seconds: from_double(ns * 1e-9). The whole milliseconds up
// to kSecondsTableMs (the intervals a 1-kHz step meets) come from a table computed at compile
// time by the same expression, hence the same values: a target without a double-precision
// FPU (Cortex-M4F) is spared the software double multiply and conversions each time.
inline constexpr std::int64_t kSecondsTableMs = 32;
template <typename Scalar>
// constexpr, hence constant-initialised: clang-tidy 14 flags every variable template here.
// NOLINTNEXTLINE(bugprone-dynamic-static-initializers)
inline constexpr std::array<Scalar, kSecondsTableMs> kSecondsOfWholeMs = [] {
  std::array<Scalar, kSecondsTableMs> table{};
  for (std::int64_t ms = 0; ms < kSecondsTableMs; ++ms) {
    table[static_cast<std::size_t>(ms)] =
        from_double<Scalar>(static_cast<double>(ms * 1'000'000) * 1e-9);
  }
  return table;
}();
template <typename Scalar>
[[nodiscard]] constexpr Scalar seconds_from_ns(std::int64_t ns) {
  if (ns >= 0 && ns < kSecondsTableMs * 1'000'000) {
    // In 32 bits: a 64-bit division is a library call on a 32-bit core.
    const auto ns32 = static_cast<std::uint32_t>(ns);
    if (ns32 % 1'000'000U == 0U) return kSecondsOfWholeMs<Scalar>[ns32 / 1'000'000U];
  }
  return from_double<Scalar>(static_cast<double>(ns) * 1e-9);
}

// Seconds (a calibration value) as nanoseconds, rounded to the microsecond: the firmware keeps
// its deadlines in the step's time base (int64 ns), which neither drifts nor saturates as a
// sum of step_s would. To the microsecond, so that 0.06 s is 60 ms in every scalar (float
// holds 0.0599999987, Q40_24 0.0600000024). For configuration only (a double multiply).
template <typename Scalar>
[[nodiscard]] inline std::int64_t nanoseconds_of(Scalar seconds) {
  return static_cast<std::int64_t>(std::llround(to_double(seconds) * 1e6)) * 1000;
}

template <typename Scalar>
[[nodiscard]] constexpr Scalar abs_of(Scalar value) {
  return value < Scalar{} ? -value : value;
}
// The limits are trusted (calibration, constants) and the value is not: each comparison is
// written so that a NaN value (float and double; the fixed-point type has none) gives the
// limit, never NaN. A NaN passed on here reached the clutch command, where a rate limiter
// starting from NaN stays NaN for ever. For every other value the result is the plain
// minimum, maximum or clamp (of equal arguments, the value).
template <typename Scalar>
[[nodiscard]] constexpr Scalar min_of(Scalar value, Scalar limit) {
  return value <= limit ? value : limit;
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar max_of(Scalar value, Scalar limit) {
  return limit <= value ? value : limit;
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar clamp_of(Scalar value, Scalar low, Scalar high) {
  if (!(low <= value)) return low;  // below, or NaN
  return value <= high ? value : high;
}
// Square root: std::sqrt for floating point, the type's own (found by ADL) otherwise.
template <typename Scalar>
[[nodiscard]] inline Scalar sqrt_of(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return std::sqrt(value);
  } else {
    return sqrt(value);
  }
}
// Moves `value` towards `target` by at most `step` (a rate limiter's one step). A NaN value or
// step lands on the target (through min_of / max_of), so a rate limiter recovers.
template <typename Scalar>
[[nodiscard]] constexpr Scalar step_towards(Scalar value, Scalar target, Scalar step) {
  if (value < target) return min_of(value + step, target);
  return max_of(value - step, target);
}
// Piecewise-linear interpolation over a table with strictly increasing x (clamped ends).
template <typename Scalar, typename Table>
[[nodiscard]] constexpr Scalar interpolate(const Table& x, const Table& y, Scalar at) {
  if (!(x[0] < at)) return y[0];
  for (unsigned k = 1; k < x.size(); ++k) {
    if (at < x[k]) return y[k - 1] + (y[k] - y[k - 1]) * ((at - x[k - 1]) / (x[k] - x[k - 1]));
  }
  return y[x.size() - 1];
}

}  // namespace flyshift::firmware
