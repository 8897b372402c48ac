// Q-format fixed-point scalar for the firmware's numeric code (observer, controller) on
// targets without an FPU. Header-only and firmware-clean: no heap, no exceptions, no RTTI,
// no OS header, no <cmath>; every operation is constexpr and noexcept.
//
// Fixed<F, Storage> holds value = raw / 2^F in a signed integer `raw`. Names QM_N give M
// integer bits (sign included) and N fraction bits. The two formats the firmware uses:
//
//   type    storage  range                     resolution  for
//   Q16_16  int32    [-32768, 32768 - 2^-16]   1.53e-5     signals at the CAN boundary and
//                                                          32-bit-only code: speeds (rad/s,
//                                                          to ~1000), torques (N·m, to
//                                                          ~1000), energies in kJ (to ~100),
//                                                          inertias 0.01..10 kg·m² (but 0.01
//                                                          is only 655 raw: 0.15 % steps).
//                                                          Not for w² (1e6 overflows), energy
//                                                          in J, or dt = 1 ms (raw 65.5 -> 66:
//                                                          a 0.7 % error in every integration)
//                                                          nor CAN signals with raw counts
//                                                          beyond +-32767 (fixed_point_can.hpp)
//   Q40_24  int64    [-5.5e11, 5.5e11]         5.96e-8     observer and controller states in
//                                                          SI units: w² and J·w² (to ~1e7),
//                                                          energies in J, dt = 1 ms (relative
//                                                          error 1.3e-5), products of two
//                                                          such quantities up to 5.5e11
//
// Arithmetic rules (one rule for every operator and format):
// - Saturation: every result that does not fit the storage is clamped to lowest() or
//   highest(), which are the storage limits (-2^(B-1) and 2^(B-1)-1 raw). Nothing wraps,
//   nothing is undefined: sums are formed in a wider type (int64 for storage of 32 bits and
//   less) or with a modular overflow test (int64); products and quotients are formed as
//   unsigned magnitudes in 64 bits (storage of 32 bits and less) or in a portable 128-bit
//   limb type (int64 storage), so 32-bit targets without __int128 give the same bits as the
//   host. -lowest() and abs(lowest()) saturate to highest().
// - Rounding: + and - are exact (or saturate). *, /, sqrt, from_double and
//   round_to_integer round to nearest, ties away from zero (symmetric: -(a*b) == (-a)*b).
//   Truncation would bias every integrating observer state towards zero (or -inf for
//   arithmetic shifts); ties away from zero is also what the CAN codecs use.
// - Division by zero: x/0 gives highest() for x > 0, lowest() for x < 0 and 0 for 0/0,
//   i.e. the limit a saturating quotient approaches; no trap, no errno, no global state.
// - sqrt(x) of x <= 0 gives 0; otherwise the exactly rounded root (nearest raw value; no
//   ties exist, since (k + 1/2)² is never an integer).
// - from_double: NaN gives 0, +-infinity and out-of-range values saturate.
#pragma once

#include <compare>
#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

namespace flyshift::firmware {

namespace detail {

// Unsigned 128-bit integer as two 64-bit limbs, with just the operations the int64-storage
// formats need. Written out instead of unsigned __int128 so that 32-bit targets (where GCC
// has no __int128) compute exactly what the host computes; the tests check it against
// __int128.
struct Uint128 {
  std::uint64_t high = 0;
  std::uint64_t low = 0;

  constexpr Uint128() noexcept = default;
  constexpr Uint128(std::uint64_t high_limb, std::uint64_t low_limb) noexcept
      : high(high_limb), low(low_limb) {}
  // Implicit on purpose: the generic algorithms below mix the limb type with uint64 constants.
  constexpr Uint128(std::uint64_t value) noexcept : low(value) {}

  friend constexpr bool operator==(const Uint128&, const Uint128&) noexcept = default;
  friend constexpr std::strong_ordering operator<=>(const Uint128& a, const Uint128& b) noexcept {
    if (a.high != b.high) return a.high <=> b.high;
    return a.low <=> b.low;
  }
  friend constexpr Uint128 operator+(const Uint128& a, const Uint128& b) noexcept {
    const std::uint64_t sum_low = a.low + b.low;
    const std::uint64_t carry = sum_low < a.low ? 1U : 0U;
    return {a.high + b.high + carry, sum_low};
  }
  friend constexpr Uint128 operator-(const Uint128& a, const Uint128& b) noexcept {
    const std::uint64_t borrow = a.low < b.low ? 1U : 0U;
    return {a.high - b.high - borrow, a.low - b.low};
  }
  friend constexpr Uint128 operator<<(const Uint128& a, int shift) noexcept {
    if (shift == 0) return a;
    if (shift >= 64) return {a.low << (shift - 64), 0};
    return {(a.high << shift) | (a.low >> (64 - shift)), a.low << shift};
  }
  friend constexpr Uint128 operator>>(const Uint128& a, int shift) noexcept {
    if (shift == 0) return a;
    if (shift >= 64) return {0, a.high >> (shift - 64)};
    return {a.high >> shift, (a.low >> shift) | (a.high << (64 - shift))};
  }
};

// Full 64 x 64 -> 128-bit product from four 32 x 32 -> 64-bit partial products.
constexpr Uint128 multiply_wide(std::uint64_t a, std::uint64_t b) noexcept {
  constexpr std::uint64_t kLow32 = 0xFFFF'FFFFU;
  const std::uint64_t a_low = a & kLow32;
  const std::uint64_t a_high = a >> 32U;
  const std::uint64_t b_low = b & kLow32;
  const std::uint64_t b_high = b >> 32U;
  const std::uint64_t low_low = a_low * b_low;
  const std::uint64_t low_high = a_low * b_high;
  const std::uint64_t high_low = a_high * b_low;
  const std::uint64_t high_high = a_high * b_high;
  // Bits 32..95 of the sum; three terms below 2^32 each cannot overflow 64 bits.
  const std::uint64_t middle = (low_low >> 32U) + (low_high & kLow32) + (high_low & kLow32);
  return {high_high + (low_high >> 32U) + (high_low >> 32U) + (middle >> 32U),
          (middle << 32U) | (low_low & kLow32)};
}

// What converts to Fixed exactly (or saturating): any integer type but bool.
template <typename T>
concept NonBoolIntegral = std::integral<T> && !std::same_as<T, bool>;

// The unsigned type wide enough for the magnitude of a product or a shifted dividend.
template <typename Storage>
using WideMagnitude = std::conditional_t<(sizeof(Storage) <= 4), std::uint64_t, Uint128>;

constexpr std::uint64_t low_limb(std::uint64_t value) noexcept {
  return value;
}
constexpr std::uint64_t low_limb(const Uint128& value) noexcept {
  return value.low;
}
constexpr bool fits_uint64(std::uint64_t /*value*/) noexcept {
  return true;
}
constexpr bool fits_uint64(const Uint128& value) noexcept {
  return value.high == 0;
}

template <typename Wide>
constexpr Wide multiply_magnitudes(std::uint64_t a, std::uint64_t b) noexcept {
  if constexpr (std::is_same_v<Wide, std::uint64_t>) {
    return a * b;  // both below 2^32 for storage of 32 bits or less
  } else {
    return multiply_wide(a, b);
  }
}

// round(value / 2^shift), ties away from zero (the value is a magnitude, so "up").
template <typename Wide>
constexpr Wide shift_right_rounded(const Wide& value, int shift) noexcept {
  if (shift == 0) return value;
  return (value + (Wide{1} << (shift - 1))) >> shift;
}

struct Quotient {
  std::uint64_t value;
  bool overflow;  // the rounded quotient is above `limit`
};

// round(numerator / denominator) for denominator > 0, ties away from zero, or `overflow` if
// the result exceeds `limit` (< 2^64 - 1).
constexpr Quotient divide_rounded(std::uint64_t numerator, std::uint64_t denominator,
                                  std::uint64_t limit) noexcept {
  std::uint64_t quotient = numerator / denominator;
  const std::uint64_t remainder = numerator % denominator;
  if (quotient > limit) return {0, true};
  // 2 * remainder >= denominator, written so that it cannot overflow.
  if (remainder >= denominator - remainder) ++quotient;
  if (quotient > limit) return {0, true};
  return {quotient, false};
}

// The same for a 128-bit numerator: restoring long division, one quotient bit per step.
constexpr Quotient divide_rounded(const Uint128& numerator, std::uint64_t denominator,
                                  std::uint64_t limit) noexcept {
  if (numerator.high >= denominator) return {0, true};  // quotient >= 2^64
  std::uint64_t remainder = numerator.high;
  std::uint64_t quotient = 0;
  for (int bit = 63; bit >= 0; --bit) {
    // remainder < denominator before the shift, so 2 * remainder + 1 < 2 * denominator; the
    // bit shifted out on the left is the 65th bit of that value.
    const bool carry = (remainder >> 63U) != 0;
    remainder = (remainder << 1U) | ((numerator.low >> static_cast<unsigned>(bit)) & 1U);
    quotient <<= 1U;
    if (carry || remainder >= denominator) {
      remainder -= denominator;  // modulo 2^64, exact because the true difference < 2^64
      quotient |= 1U;
    }
  }
  if (quotient > limit) return {0, true};
  if (remainder >= denominator - remainder) ++quotient;
  if (quotient > limit) return {0, true};
  return {quotient, false};
}

// round(sqrt(radicand)) to nearest: the bit-by-bit method gives floor(sqrt) and the
// remainder radicand - root², and the root rounds up iff remainder > root.
template <typename Wide>
constexpr std::uint64_t sqrt_rounded(const Wide& radicand) noexcept {
  constexpr int kWidth = std::is_same_v<Wide, std::uint64_t> ? 64 : 128;
  Wide remainder = radicand;
  Wide root{0};
  Wide bit = Wide{1} << (kWidth - 2);
  while (bit > remainder) {
    bit = bit >> 2;
  }
  while (bit != Wide{0}) {
    const Wide trial = root + bit;
    if (remainder >= trial) {
      remainder = remainder - trial;
      root = (root >> 1) + bit;
    } else {
      root = root >> 1;
    }
    bit = bit >> 2;
  }
  if (remainder > root) root = root + Wide{1};
  return low_limb(root);
}

}  // namespace detail

template <int FractionBits, typename Storage = std::int32_t>
class Fixed {
  static_assert(std::is_integral_v<Storage> && std::is_signed_v<Storage> && sizeof(Storage) <= 8,
                "Fixed needs a signed integer storage of at most 64 bits");
  // The class constants are constexpr, hence constant-initialized; clang-tidy 14's
  // bugprone-dynamic-static-initializers cannot evaluate initializers that depend on the
  // template parameters and reports them anyway.
  // NOLINTBEGIN(bugprone-dynamic-static-initializers)
  static constexpr int kStorageBits = std::numeric_limits<Storage>::digits + 1;
  static_assert(FractionBits >= 0 && FractionBits <= kStorageBits - 2,
                "Fixed needs 0 <= FractionBits <= storage bits - 2 (so that 1 is representable)");

  using Wide = detail::WideMagnitude<Storage>;
  static constexpr Storage kRawMax = std::numeric_limits<Storage>::max();
  static constexpr Storage kRawMin = std::numeric_limits<Storage>::min();
  static constexpr Storage kRawOne = Storage{1} << FractionBits;
  // Largest magnitude of a positive (negative) result.
  static constexpr std::uint64_t kPositiveLimit = static_cast<std::uint64_t>(kRawMax);
  static constexpr std::uint64_t kNegativeLimit = kPositiveLimit + 1U;
  static constexpr double kScale = static_cast<double>(std::uint64_t{1} << FractionBits);

 public:
  using storage_type = Storage;
  static constexpr int fraction_bits = FractionBits;
  static constexpr int integer_bits = kStorageBits - FractionBits;
  // NOLINTEND(bugprone-dynamic-static-initializers)

  constexpr Fixed() noexcept = default;

  // Integers convert exactly, or saturate. Implicit like int -> double, so that generic code
  // (`x * 2`, `x < 0`, Eigen's Scalar(0)) reads the same for every scalar; floating-point
  // values have no such constructor (their conversion rounds, so it is spelled from_double).
  template <detail::NonBoolIntegral Integer>
  constexpr Fixed(Integer value) noexcept : raw_(saturate_integer(value)) {}
  template <std::floating_point Floating>
  Fixed(Floating) = delete;  // use from_double / from_float

  [[nodiscard]] static constexpr Fixed from_raw(Storage raw) noexcept {
    Fixed result;
    result.raw_ = raw;
    return result;
  }
  // Nearest representable value, ties away from zero; NaN -> 0; saturates. Meant for
  // constants (constexpr/consteval contexts) and start-up conversion of calibration; on an
  // FPU-less target it costs a soft-float call at run time.
  [[nodiscard]] static constexpr Fixed from_double(double value) noexcept {
    if (value != value) return Fixed{};
    // Exact: multiplying by a power of two only changes the exponent.
    const double scaled = value * kScale;
    constexpr double kStorageSpan = 2.0 * static_cast<double>(Storage{1} << (kStorageBits - 2));
    if (scaled >= kStorageSpan) return highest();
    if (scaled <= -kStorageSpan) return lowest();
    // |scaled| < 2^(B-1): the truncation fits int64, and scaled - truncated is exact.
    auto truncated = static_cast<std::int64_t>(scaled);
    const double fraction = scaled - static_cast<double>(truncated);
    if (fraction >= 0.5) {
      ++truncated;
    } else if (fraction <= -0.5) {
      --truncated;
    }
    if (truncated > static_cast<std::int64_t>(kRawMax)) return highest();
    return from_raw(static_cast<Storage>(truncated));
  }
  [[nodiscard]] static constexpr Fixed from_float(float value) noexcept {
    return from_double(static_cast<double>(value));
  }

  [[nodiscard]] static constexpr Fixed highest() noexcept { return from_raw(kRawMax); }
  [[nodiscard]] static constexpr Fixed lowest() noexcept { return from_raw(kRawMin); }
  // The resolution, one raw step.
  [[nodiscard]] static constexpr Fixed epsilon() noexcept { return from_raw(1); }

  [[nodiscard]] constexpr Storage raw() const noexcept { return raw_; }
  // Exact for |raw| < 2^53; otherwise rounded once (to nearest even, as the FPU does).
  [[nodiscard]] constexpr double to_double() const noexcept {
    return static_cast<double>(raw_) / kScale;
  }
  [[nodiscard]] constexpr float to_float() const noexcept {
    return static_cast<float>(raw_) / static_cast<float>(kScale);
  }
  explicit constexpr operator double() const noexcept { return to_double(); }
  explicit constexpr operator float() const noexcept { return to_float(); }
  // Nearest integer, ties away from zero.
  [[nodiscard]] constexpr std::int64_t round_to_integer() const noexcept {
    const std::uint64_t rounded =
        detail::shift_right_rounded<std::uint64_t>(magnitude(raw_), FractionBits);
    // rounded <= 2^(B-1-F); with F = 0 and int64 storage that is 2^63 for lowest(), which
    // only the unsigned negation (then the modular conversion) turns into INT64_MIN.
    return raw_ < 0 ? static_cast<std::int64_t>(std::uint64_t{0} - rounded)
                    : static_cast<std::int64_t>(rounded);
  }

  friend constexpr bool operator==(const Fixed&, const Fixed&) noexcept = default;
  friend constexpr std::strong_ordering operator<=>(const Fixed&, const Fixed&) noexcept = default;

  [[nodiscard]] constexpr Fixed operator+() const noexcept { return *this; }
  [[nodiscard]] constexpr Fixed operator-() const noexcept {
    return raw_ == kRawMin ? highest() : from_raw(static_cast<Storage>(-raw_));
  }

  friend constexpr Fixed operator+(Fixed a, Fixed b) noexcept {
    if constexpr (sizeof(Storage) <= 4) {
      return from_wide_sum(std::int64_t{a.raw_} + std::int64_t{b.raw_});
    } else {
      // Two's complement wrap-around sum (defined for unsigned, and the conversion back is
      // modular in C++20); it overflowed iff both operands have one sign and the sum the other.
      const auto sum = static_cast<Storage>(static_cast<std::uint64_t>(a.raw_) +
                                            static_cast<std::uint64_t>(b.raw_));
      if ((a.raw_ < 0) == (b.raw_ < 0) && (sum < 0) != (a.raw_ < 0)) {
        return a.raw_ < 0 ? lowest() : highest();
      }
      return from_raw(sum);
    }
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) noexcept {
    if constexpr (sizeof(Storage) <= 4) {
      return from_wide_sum(std::int64_t{a.raw_} - std::int64_t{b.raw_});
    } else {
      // Overflow iff the operands have different signs and the difference not a's sign.
      const auto difference = static_cast<Storage>(static_cast<std::uint64_t>(a.raw_) -
                                                   static_cast<std::uint64_t>(b.raw_));
      if ((a.raw_ < 0) != (b.raw_ < 0) && (difference < 0) != (a.raw_ < 0)) {
        return a.raw_ < 0 ? lowest() : highest();
      }
      return from_raw(difference);
    }
  }
  friend constexpr Fixed operator*(Fixed a, Fixed b) noexcept {
    const bool negative = (a.raw_ < 0) != (b.raw_ < 0);
    const Wide product = detail::multiply_magnitudes<Wide>(magnitude(a.raw_), magnitude(b.raw_));
    const Wide rounded = detail::shift_right_rounded(product, FractionBits);
    if (!detail::fits_uint64(rounded)) return negative ? lowest() : highest();
    return from_magnitude(negative, detail::low_limb(rounded));
  }
  friend constexpr Fixed operator/(Fixed a, Fixed b) noexcept {
    const bool negative = (a.raw_ < 0) != (b.raw_ < 0);
    if (b.raw_ == 0) {
      if (a.raw_ == 0) return Fixed{};
      return a.raw_ < 0 ? lowest() : highest();
    }
    const Wide numerator = Wide{magnitude(a.raw_)} << FractionBits;
    const detail::Quotient quotient = detail::divide_rounded(
        numerator, magnitude(b.raw_), negative ? kNegativeLimit : kPositiveLimit);
    if (quotient.overflow) return negative ? lowest() : highest();
    return from_magnitude(negative, quotient.value);
  }

  constexpr Fixed& operator+=(Fixed other) noexcept { return *this = *this + other; }
  constexpr Fixed& operator-=(Fixed other) noexcept { return *this = *this - other; }
  constexpr Fixed& operator*=(Fixed other) noexcept { return *this = *this * other; }
  constexpr Fixed& operator/=(Fixed other) noexcept { return *this = *this / other; }

 private:
  template <std::integral Integer>
  static constexpr Storage saturate_integer(Integer value) noexcept {
    // The integer range that fits, [kRawMin >> F, kRawMax >> F] (arithmetic shift: floor).
    constexpr Storage kHighestInteger = kRawMax >> FractionBits;
    constexpr Storage kLowestInteger = kRawMin >> FractionBits;
    if (std::cmp_greater(value, kHighestInteger)) return kRawMax;
    if (std::cmp_less(value, kLowestInteger)) return kRawMin;
    return static_cast<Storage>(static_cast<Storage>(value) * kRawOne);
  }
  static constexpr std::uint64_t magnitude(Storage raw) noexcept {
    // Modular negation in unsigned arithmetic: also right for the most negative value.
    const auto bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(raw));
    return raw < 0 ? std::uint64_t{0} - bits : bits;
  }
  static constexpr Fixed from_magnitude(bool negative, std::uint64_t value) noexcept {
    if (negative) {
      if (value >= kNegativeLimit) return lowest();
      return from_raw(static_cast<Storage>(-static_cast<std::int64_t>(value)));
    }
    if (value > kPositiveLimit) return highest();
    return from_raw(static_cast<Storage>(value));
  }
  static constexpr Fixed from_wide_sum(std::int64_t sum) noexcept {
    if (sum > std::int64_t{kRawMax}) return highest();
    if (sum < std::int64_t{kRawMin}) return lowest();
    return from_raw(static_cast<Storage>(sum));
  }

  Storage raw_ = 0;
};

using Q16_16 = Fixed<16, std::int32_t>;
using Q40_24 = Fixed<24, std::int64_t>;

template <typename T>
inline constexpr bool is_fixed_point_v = false;
template <int FractionBits, typename Storage>
inline constexpr bool is_fixed_point_v<Fixed<FractionBits, Storage>> = true;

// ---- Functions (found by argument-dependent lookup, also from Eigen's numext) -----------

template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> abs(Fixed<F, S> value) noexcept {
  return value < Fixed<F, S>{} ? -value : value;
}
template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> min(Fixed<F, S> a, Fixed<F, S> b) noexcept {
  return b < a ? b : a;
}
template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> max(Fixed<F, S> a, Fixed<F, S> b) noexcept {
  return a < b ? b : a;
}
// `value` limited to [low, high]. low <= high is a precondition (limits come from a
// validated calibration); with low > high, values below low give low and all others high.
template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> clamp(Fixed<F, S> value, Fixed<F, S> low,
                                          Fixed<F, S> high) noexcept {
  if (value < low) return low;
  if (high < value) return high;
  return value;
}
// -1, 0 or +1.
template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> sign(Fixed<F, S> value) noexcept {
  if (value < Fixed<F, S>{}) return Fixed<F, S>{-1};
  if (Fixed<F, S>{} < value) return Fixed<F, S>{1};
  return Fixed<F, S>{};
}
// Nearest representable root (see the header comment); 0 for value <= 0.
template <int F, typename S>
[[nodiscard]] constexpr Fixed<F, S> sqrt(Fixed<F, S> value) noexcept {
  if (value.raw() <= 0) return Fixed<F, S>{};
  // sqrt(raw / 2^F) * 2^F = sqrt(raw * 2^F); the root is below 2^63, so it fits the storage.
  using Wide = detail::WideMagnitude<S>;
  const Wide radicand = Wide{static_cast<std::uint64_t>(value.raw())} << F;
  return Fixed<F, S>::from_raw(static_cast<S>(detail::sqrt_rounded(radicand)));
}
// For generic code and Eigen's allFinite(): fixed point has no infinity and no NaN.
template <int F, typename S>
[[nodiscard]] constexpr bool isfinite(Fixed<F, S> /*value*/) noexcept {
  return true;
}
template <int F, typename S>
[[nodiscard]] constexpr bool isnan(Fixed<F, S> /*value*/) noexcept {
  return false;
}
template <int F, typename S>
[[nodiscard]] constexpr bool isinf(Fixed<F, S> /*value*/) noexcept {
  return false;
}

}  // namespace flyshift::firmware
