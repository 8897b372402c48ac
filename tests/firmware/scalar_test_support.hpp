// What the firmware's typed tests share: the names of the three scalars in test names, and
// the finest step each resolves (a threshold is tested at it and one step beyond).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::firmware::test {

// gtest's name generator for the typed suites over double, float and Q40_24.
struct ScalarName {
  template <typename T>
  static std::string GetName(int /*index*/) {
    if constexpr (std::is_same_v<T, double>) {
      return "double";
    } else if constexpr (std::is_same_v<T, float>) {
      return "float";
    } else {
      return "Q40_24";
    }
  }
};

// The next representable value above / below `value`: the finest step the scalar resolves.
template <typename Scalar>
Scalar next_above(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return std::nextafter(value, std::numeric_limits<Scalar>::infinity());
  } else {
    return Scalar::from_raw(value.raw() + 1);
  }
}
template <typename Scalar>
Scalar next_below(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    return std::nextafter(value, -std::numeric_limits<Scalar>::infinity());
  } else {
    return Scalar::from_raw(value.raw() - 1);
  }
}

}  // namespace flyshift::firmware::test
