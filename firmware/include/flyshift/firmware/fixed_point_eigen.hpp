// Eigen::NumTraits for flyshift::firmware::Fixed, so that fixed-size Eigen matrices of
// fixed-point scalars add, multiply and invert (2x2 and 3x3 by cofactors). Eigen's packet
// (SIMD) paths do not apply to this type; every coefficient goes through Fixed's saturating,
// rounding operators. Decompositions that need Literal(0.5)-style constants from double
// (LU with pivoting, QR, eigenvalues) are not meant for it: the firmware solves its small
// systems in closed form.
//
// Eigen's inverse() of a 2x2 matrix rounds twice (1/det, then each cofactor times that);
// code that needs one rounding divides the cofactors by the determinant itself.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "flyshift/firmware/fixed_point.hpp"

namespace Eigen {

template <int FractionBits, typename Storage>
struct NumTraits<flyshift::firmware::Fixed<FractionBits, Storage>>
    : GenericNumTraits<flyshift::firmware::Fixed<FractionBits, Storage>> {
  using Fixed = flyshift::firmware::Fixed<FractionBits, Storage>;
  using Real = Fixed;
  using NonInteger = Fixed;  // what Eigen divides in (mean(), inverse()): the type itself
  using Literal = Fixed;
  using Nested = Fixed;

  enum {
    IsComplex = 0,
    IsInteger = 0,  // it has a fraction: Eigen must not take integer shortcuts
    IsSigned = 1,
    // The default constructor zeroes the value; let Eigen run it.
    RequireInitialization = 1,
    ReadCost = 1,
    // Rough cycle ratios to an integer add, for Eigen's unrolling heuristics: a saturating
    // add is a few instructions, a multiply a wide product plus a rounding shift.
    AddCost = 3,
    MulCost = 6,
  };

  // One raw step: the resolution.
  static constexpr Real epsilon() noexcept { return Fixed::epsilon(); }
  // Relative tolerance for isApprox() and friends: 2^(-F/2), i.e. half the fraction bits,
  // so that values around 1 compare equal within 2^(F/2) raw steps of accumulated rounding.
  static constexpr Real dummy_precision() noexcept {
    return Fixed::from_raw(static_cast<Storage>(Storage{1} << (FractionBits - FractionBits / 2)));
  }
  static constexpr Real highest() noexcept { return Fixed::highest(); }
  static constexpr Real lowest() noexcept { return Fixed::lowest(); }
  // Saturation stands in for infinity; 0/0 is 0, so that is the "NaN".
  static constexpr Real infinity() noexcept { return Fixed::highest(); }
  static constexpr Real quiet_NaN() noexcept { return Fixed{}; }
  // Significant binary / decimal digits of the storage (sign excluded), for printing.
  static constexpr int digits() noexcept { return std::numeric_limits<Storage>::digits; }
  static constexpr int digits10() noexcept { return std::numeric_limits<Storage>::digits10; }
};

}  // namespace Eigen
