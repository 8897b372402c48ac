// Scalar-generic helpers for the firmware's numeric code, written once for double, float and
// a fixed-point type: constants come in through from_double (evaluated at compile time where
// the caller is constexpr).
#pragma once

#include <cmath>
#include <type_traits>

namespace flyshift::firmware {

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

template <typename Scalar>
[[nodiscard]] constexpr Scalar abs_of(Scalar value) {
  return value < Scalar{} ? -value : value;
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar min_of(Scalar a, Scalar b) {
  return b < a ? b : a;
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar max_of(Scalar a, Scalar b) {
  return a < b ? b : a;
}
template <typename Scalar>
[[nodiscard]] constexpr Scalar clamp_of(Scalar value, Scalar low, Scalar high) {
  return value < low ? low : (high < value ? high : value);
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
// Moves `value` towards `target` by at most `step` (a rate limiter's one step).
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
