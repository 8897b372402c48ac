// Tests of the firmware's fixed-point scalar (flyshift/firmware/fixed_point.hpp) against the
// contract in the header's comment: exact + and -, saturation of every operator at both ends,
// rounding to nearest with ties away from zero (symmetric) for *, /, sqrt, from_double and
// round_to_integer, the division-by-zero rule, sqrt of values <= 0, from_double of NaN,
// infinities and out-of-range values, constexpr use; then a randomized comparison with an
// exact __int128 reference (host only), Eigen products and inverses against double, the CAN
// codecs through ScalarTraits, and the same functions compiled under the firmware's flags.
//
// This translation unit is compiled with the host's ordinary flags (exceptions and RTTI on);
// firmware_flags_check.cpp is compiled under flyshift::firmware_flags.
#if !defined(__cpp_exceptions) || !defined(__cpp_rtti)
#error "the reference translation unit must be compiled with exceptions and RTTI"
#endif

#include "flyshift/firmware/fixed_point.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ostream>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>

#include "firmware_flags_check.hpp"
#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/fixed_point_eigen.hpp"

namespace flyshift::firmware {

// Failure messages show both the raw value and what it means.
template <int F, typename S>
void PrintTo(const Fixed<F, S>& value, std::ostream* out) {
  *out << value.to_double() << " (raw " << static_cast<std::int64_t>(value.raw()) << ")";
}

namespace {

// ---- Constexpr use: the whole contract holds at compile time too ------------------------

static_assert(Q16_16{1} + Q16_16{2} == Q16_16{3});
static_assert(Q16_16::highest() + Q16_16::epsilon() == Q16_16::highest());
static_assert(Q40_24::lowest() - Q40_24::epsilon() == Q40_24::lowest());
static_assert(-Q16_16::lowest() == Q16_16::highest());
static_assert(abs(Q40_24::lowest()) == Q40_24::highest());
static_assert((Q16_16::epsilon() * Q16_16::from_double(0.5)).raw() == 1);    // 0.5 raw -> 1
static_assert((-Q16_16::epsilon() * Q16_16::from_double(0.5)).raw() == -1);  // symmetric
static_assert((Q16_16::epsilon() * Q16_16::from_double(0.25)).raw() == 0);
static_assert((Q40_24{1} / Q40_24{3}).raw() == 5592405);   // 2^24 / 3 = 5592405.33
static_assert((Q40_24{2} / Q40_24{3}).raw() == 11184811);  // 11184810.67
static_assert(Q40_24{1} / Q40_24{} == Q40_24::highest());
static_assert(Q40_24{-1} / Q40_24{} == Q40_24::lowest());
static_assert(Q40_24{} / Q40_24{} == Q40_24{});
static_assert(sqrt(Q40_24{4}) == Q40_24{2});
static_assert(sqrt(Q16_16{2}).raw() == 92682);  // sqrt(2) * 2^16 = 92681.90
static_assert(sqrt(Q16_16{-4}) == Q16_16{});
static_assert(Q16_16::from_double(2.5).round_to_integer() == 3);
static_assert(Q16_16::from_double(-2.5).round_to_integer() == -3);
static_assert(Q16_16::from_double(0.1).raw() == 6554);  // 6553.6
static_assert(Q16_16::from_double(1e9) == Q16_16::highest());
static_assert(Q16_16::from_double(std::numeric_limits<double>::quiet_NaN()) == Q16_16{});
static_assert(Q16_16{40000} == Q16_16::highest());
static_assert(clamp(Q16_16{7}, Q16_16{-1}, Q16_16{2}) == Q16_16{2});
// The codecs are constexpr with the fixed-point scalar as well: 1000.125 rpm is 4000.5 raw,
// a tie, which rounds away from zero.
static_assert([] {
  can::ECU_EngineData::Physical<Q16_16> physical;
  physical.EngineSpeed_rpm = Q16_16::from_double(1000.125);
  can::ECU_EngineData::Raw raw;
  const can::CodecResult result = can::ECU_EngineData::encode(physical, raw);
  return result.ok() && raw.EngineSpeed_rpm == 4001U;
}());
static_assert(noexcept(Q40_24{} * Q40_24{}) && noexcept(Q40_24{} / Q40_24{}) && noexcept(
    sqrt(Q40_24{})) && noexcept(Q40_24::from_double(0.0)));
static_assert(std::is_trivially_copyable_v<Q40_24> && sizeof(Q40_24) == 8 && sizeof(Q16_16) == 4);
static_assert(!std::is_constructible_v<Q16_16, double> && !std::is_convertible_v<Q16_16, double>);

// ---- The exact reference: __int128 arithmetic, host only --------------------------------

__extension__ using Int128 = __int128;
__extension__ using Uint128 = unsigned __int128;

template <typename Fx>
constexpr int kBits = std::numeric_limits<typename Fx::storage_type>::digits + 1;
template <typename Fx>
constexpr Int128 kOneRaw = Int128{1} << Fx::fraction_bits;

template <typename Fx>
Fx saturate(Int128 value) {
  if (value > Int128{Fx::highest().raw()}) return Fx::highest();
  if (value < Int128{Fx::lowest().raw()}) return Fx::lowest();
  return Fx::from_raw(static_cast<typename Fx::storage_type>(value));
}

// numerator / denominator (denominator > 0) to nearest, ties away from zero, from the
// truncating quotient and its remainder.
Int128 divide_nearest(Int128 numerator, Int128 denominator) {
  Int128 quotient = numerator / denominator;
  const Int128 remainder = numerator % denominator;
  const Int128 remainder_magnitude = remainder < 0 ? -remainder : remainder;
  if (2 * remainder_magnitude >= denominator) quotient += numerator < 0 ? -1 : 1;
  return quotient;
}

template <typename Fx>
Fx reference_add(Fx a, Fx b) {
  return saturate<Fx>(Int128{a.raw()} + Int128{b.raw()});
}
template <typename Fx>
Fx reference_subtract(Fx a, Fx b) {
  return saturate<Fx>(Int128{a.raw()} - Int128{b.raw()});
}
template <typename Fx>
Fx reference_multiply(Fx a, Fx b) {
  return saturate<Fx>(divide_nearest(Int128{a.raw()} * Int128{b.raw()}, kOneRaw<Fx>));
}
template <typename Fx>
Fx reference_divide(Fx a, Fx b) {
  if (b.raw() == 0) {
    if (a.raw() == 0) return Fx{};
    return a.raw() > 0 ? Fx::highest() : Fx::lowest();
  }
  Int128 numerator = Int128{a.raw()} * kOneRaw<Fx>;
  Int128 denominator = Int128{b.raw()};
  if (denominator < 0) {
    numerator = -numerator;
    denominator = -denominator;
  }
  return saturate<Fx>(divide_nearest(numerator, denominator));
}
// Nearest integer root of raw * 2^F: floor from a long-double estimate corrected exactly,
// then up iff (root + 1/2)^2 <= radicand, i.e. (2 root + 1)^2 <= 4 radicand.
template <typename Fx>
Fx reference_sqrt(Fx a) {
  if (a.raw() <= 0) return Fx{};
  const Uint128 radicand = static_cast<Uint128>(a.raw()) << Fx::fraction_bits;
  auto root = static_cast<Uint128>(std::sqrt(static_cast<long double>(radicand)));
  while (root * root > radicand)
    --root;
  while ((root + 1) * (root + 1) <= radicand)
    ++root;
  if ((2 * root + 1) * (2 * root + 1) <= 4 * radicand) ++root;
  return saturate<Fx>(static_cast<Int128>(root));
}
// std::round is round-half-away-from-zero, and scaling by 2^F is exact.
template <typename Fx>
Fx reference_from_double(double value) {
  if (std::isnan(value)) return Fx{};
  const double scaled = std::round(std::ldexp(value, Fx::fraction_bits));
  const double limit = std::ldexp(1.0, kBits<Fx> - 1);
  if (scaled >= limit) return Fx::highest();
  if (scaled < -limit) return Fx::lowest();
  return saturate<Fx>(static_cast<Int128>(scaled));
}
template <typename Fx>
std::int64_t reference_round_to_integer(Fx a) {
  return static_cast<std::int64_t>(divide_nearest(a.raw(), kOneRaw<Fx>));
}

// ---- Random operands --------------------------------------------------------------------

// Raw values with a random bit length (so that small, large and overflowing combinations
// all occur), a random sign, and now and then one of the edge values.
template <typename Fx>
class RawSource {
 public:
  using Storage = typename Fx::storage_type;

  explicit RawSource(std::uint64_t seed) : engine_(seed) {}

  Fx next() {
    const std::uint64_t choice = engine_();
    if (choice % 8U == 0U) return edge_value((choice >> 8U) % kEdgeCount);
    const auto length = static_cast<int>((choice >> 8U) % (kBits<Fx> + 1U));
    if (length == 0) return Fx{};
    const std::uint64_t bits = engine_() >> (64 - length);
    if (length == kBits<Fx>) return Fx::from_raw(static_cast<Storage>(bits));  // any sign
    const auto magnitude = static_cast<Storage>(bits);
    return Fx::from_raw(((choice >> 40U) & 1U) != 0U ? static_cast<Storage>(-magnitude)
                                                     : magnitude);
  }

  // A double with up to 12 bits below the format's resolution (ties among them), over the
  // whole range and beyond it, or a special value.
  double next_double() {
    const std::uint64_t choice = engine_();
    switch (choice % 16U) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return ((choice >> 8U) & 1U) != 0U ? std::numeric_limits<double>::infinity()
                                           : -std::numeric_limits<double>::infinity();
      case 2: {
        // Around the range limits +-2^(B-1-F).
        const double limit = std::ldexp(1.0, kBits<Fx> - 1 - Fx::fraction_bits);
        const double edge = ((choice >> 8U) & 1U) != 0U ? limit : -limit;
        const double step =
            std::ldexp(static_cast<double>((choice >> 16U) % 9U) - 4.0, -Fx::fraction_bits - 1);
        return edge + step;
      }
      default: {
        const Fx base = next();
        const auto extra_bits = static_cast<int>((choice >> 8U) % 13U);
        const auto below = static_cast<double>(engine_() >> (64 - 12));  // 12 bits
        const double fraction = std::ldexp(below, -12 - Fx::fraction_bits);
        const double rounded_fraction =
            std::ldexp(std::round(std::ldexp(fraction, Fx::fraction_bits + extra_bits)),
                       -Fx::fraction_bits - extra_bits);
        const double value =
            base.to_double() + (base.raw() < 0 ? -rounded_fraction : rounded_fraction);
        return ((choice >> 12U) & 7U) == 0U ? value * 1e3 : value;
      }
    }
  }

  std::uint64_t bits() { return engine_(); }

 private:
  static constexpr std::uint64_t kEdgeCount = 12;
  static Fx edge_value(std::uint64_t index) {
    constexpr Storage kMax = std::numeric_limits<Storage>::max();
    constexpr Storage kMin = std::numeric_limits<Storage>::min();
    constexpr auto kOne = static_cast<Storage>(kOneRaw<Fx>);
    const std::array<Storage, kEdgeCount> edges = {0,
                                                   1,
                                                   -1,
                                                   kMax,
                                                   kMin,
                                                   static_cast<Storage>(kMax - 1),
                                                   static_cast<Storage>(kMin + 1),
                                                   kOne,
                                                   static_cast<Storage>(-kOne),
                                                   static_cast<Storage>(kOne / 2),
                                                   static_cast<Storage>(-(kOne / 2)),
                                                   static_cast<Storage>(kOne + 1)};
    return Fx::from_raw(edges.at(index));
  }

  std::mt19937_64 engine_;
};

// Counts mismatches and keeps the first few for the failure message.
class Mismatches {
 public:
  template <typename... Parts>
  void add(Parts... parts) {  // by value: string literals arrive as pointers
    ++count_;
    if (count_ > 5) return;
    std::ostringstream line;
    ((line << parts << ' '), ...);
    text_ += line.str() + '\n';
  }
  [[nodiscard]] int count() const { return count_; }
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  int count_ = 0;
  std::string text_;
};

template <typename Fx>
std::string show(Fx value) {
  std::ostringstream out;
  PrintTo(value, &out);
  return out.str();
}

// ---- The contract, for every format ------------------------------------------------------

template <typename Fx>
class FixedPointContract : public ::testing::Test {};

// The firmware's two formats, the extremes of the template (no fraction bits, all but two)
// and storage narrower than 32 bits.
using AllFormats = ::testing::Types<Q16_16, Q40_24, Fixed<0, std::int64_t>, Fixed<62, std::int64_t>,
                                    Fixed<0, std::int32_t>, Fixed<30, std::int32_t>,
                                    Fixed<8, std::int16_t>, Fixed<3, std::int8_t>>;
TYPED_TEST_SUITE(FixedPointContract, AllFormats);

TYPED_TEST(FixedPointContract, AdditionAndSubtractionAreExactOrSaturate) {
  using Fx = TypeParam;
  const Fx eps = Fx::epsilon();
  const Fx max = Fx::highest();
  const Fx min = Fx::lowest();
  EXPECT_EQ(max + eps, max);
  EXPECT_EQ(max + max, max);
  EXPECT_EQ(min + min, min);
  EXPECT_EQ(min - eps, min);
  EXPECT_EQ(max - min, max);
  EXPECT_EQ(min - max, min);
  EXPECT_EQ(eps - min, max);
  // Right at the limits nothing saturates.
  EXPECT_EQ((max - eps) + eps, max);
  EXPECT_EQ((min + eps) - eps, min);
  EXPECT_EQ(max + min, -eps);
  EXPECT_EQ(min - (-eps), Fx::from_raw(static_cast<typename Fx::storage_type>(min.raw() + 1)));
  EXPECT_EQ(Fx{} - max, Fx::from_raw(static_cast<typename Fx::storage_type>(min.raw() + 1)));
  Fx accumulator = max;
  accumulator += eps;
  EXPECT_EQ(accumulator, max);
  accumulator = min;
  accumulator -= eps;
  EXPECT_EQ(accumulator, min);
}

TYPED_TEST(FixedPointContract, NegationAndAbsSaturateOnlyAtLowest) {
  using Fx = TypeParam;
  using Storage = typename Fx::storage_type;
  EXPECT_EQ(-Fx::lowest(), Fx::highest());
  EXPECT_EQ(abs(Fx::lowest()), Fx::highest());
  EXPECT_EQ(-Fx::highest(), Fx::from_raw(static_cast<Storage>(Fx::lowest().raw() + 1)));
  EXPECT_EQ(abs(-Fx::highest()), Fx::highest());
  EXPECT_EQ(abs(-Fx::epsilon()), Fx::epsilon());
  EXPECT_EQ(-Fx{}, Fx{});
  EXPECT_EQ(+Fx::lowest(), Fx::lowest());
}

TYPED_TEST(FixedPointContract, MultiplicationRoundsHalfAwayFromZeroAndSaturates) {
  using Fx = TypeParam;
  using Storage = typename Fx::storage_type;
  const Fx max = Fx::highest();
  const Fx min = Fx::lowest();
  EXPECT_EQ(max * max, max);
  EXPECT_EQ(min * min, max);
  EXPECT_EQ(min * max, min);
  EXPECT_EQ(max * min, min);
  EXPECT_EQ(min * Fx{-1}, max);  // the one unit product that saturates
  EXPECT_EQ(max * Fx{-1}, -max);
  EXPECT_EQ(min * Fx{1}, min);
  Fx product = max;
  product *= max;
  EXPECT_EQ(product, max);
  if constexpr (Fx::fraction_bits >= 2) {
    const Fx half = Fx::from_raw(static_cast<Storage>(kOneRaw<Fx> / 2));
    const Fx quarter = Fx::from_raw(static_cast<Storage>(kOneRaw<Fx> / 4));
    const Fx three_quarters = Fx::from_raw(static_cast<Storage>(3 * (kOneRaw<Fx> / 4)));
    const Fx eps = Fx::epsilon();
    // eps * k/4 is k/4 of a raw step; the exact ties go away from zero.
    EXPECT_EQ((eps * half).raw(), 1);
    EXPECT_EQ((-eps * half).raw(), -1);
    EXPECT_EQ((eps * -half).raw(), -1);
    EXPECT_EQ((eps * quarter).raw(), 0);
    EXPECT_EQ((-eps * quarter).raw(), 0);  // not -1, as an arithmetic shift would give
    EXPECT_EQ((eps * three_quarters).raw(), 1);
    EXPECT_EQ((-eps * three_quarters).raw(), -1);
    EXPECT_EQ((Fx::from_raw(3) * half).raw(), 2);  // 1.5 -> 2
    EXPECT_EQ((Fx::from_raw(5) * half).raw(), 3);  // 2.5 -> 3, not 2 (no ties-to-even)
    EXPECT_EQ((Fx::from_raw(-5) * half).raw(), -3);
  }
}

TYPED_TEST(FixedPointContract, DivisionRoundsHalfAwayFromZeroAndSaturates) {
  using Fx = TypeParam;
  using Storage = typename Fx::storage_type;
  const Fx max = Fx::highest();
  const Fx min = Fx::lowest();
  const Fx eps = Fx::epsilon();
  EXPECT_EQ(min / Fx{-1}, max);
  EXPECT_EQ(min / Fx{1}, min);
  EXPECT_EQ(max / Fx{-1}, -max);
  EXPECT_EQ(Fx{-1} / Fx{-1}, Fx{1});
  if constexpr (Fx::fraction_bits >= 1) {
    EXPECT_EQ(max / eps, max);
    EXPECT_EQ(min / eps, min);
    EXPECT_EQ(max / -eps, min);
    EXPECT_EQ(min / -eps, max);
    const Fx half = Fx::from_raw(static_cast<Storage>(kOneRaw<Fx> / 2));
    EXPECT_EQ(max / half, max);
    EXPECT_EQ(min / half, min);
    EXPECT_EQ(min / -half, max);
  }
  if constexpr (Fx::integer_bits < 3) return;  // 3 is not representable
  const Fx two{2};
  const Fx three{3};
  EXPECT_EQ((eps / two).raw(), 1);  // 0.5 raw -> 1
  EXPECT_EQ((-eps / two).raw(), -1);
  EXPECT_EQ((eps / -two).raw(), -1);
  EXPECT_EQ((eps / three).raw(), 0);              // 0.33
  EXPECT_EQ((Fx::from_raw(2) / three).raw(), 1);  // 0.67
  EXPECT_EQ((Fx::from_raw(-2) / three).raw(), -1);
  EXPECT_EQ((Fx::from_raw(5) / two).raw(), 3);  // 2.5 -> 3
  EXPECT_EQ((Fx::from_raw(-5) / two).raw(), -3);
  Fx quotient = Fx::from_raw(7);
  quotient /= two;
  EXPECT_EQ(quotient.raw(), 4);  // 3.5 -> 4
}

TYPED_TEST(FixedPointContract, DivisionByZeroGivesTheSaturatedLimit) {
  using Fx = TypeParam;
  const Fx zero{};
  EXPECT_EQ(Fx::epsilon() / zero, Fx::highest());
  EXPECT_EQ(Fx::highest() / zero, Fx::highest());
  EXPECT_EQ(-Fx::epsilon() / zero, Fx::lowest());
  EXPECT_EQ(Fx::lowest() / zero, Fx::lowest());
  EXPECT_EQ(zero / zero, zero);
  Fx value{1};
  value /= zero;
  EXPECT_EQ(value, Fx::highest());
}

TYPED_TEST(FixedPointContract, SqrtIsTheNearestRootAndZeroForNonPositive) {
  using Fx = TypeParam;
  EXPECT_EQ(sqrt(Fx{}), Fx{});
  EXPECT_EQ(sqrt(-Fx::epsilon()), Fx{});
  EXPECT_EQ(sqrt(Fx::lowest()), Fx{});
  EXPECT_EQ(sqrt(Fx{1}), Fx{1});
  if constexpr (Fx::integer_bits >= 4) {
    EXPECT_EQ(sqrt(Fx{4}), Fx{2});
  }
  // sqrt(highest) needs no saturation, and is the reference's value.
  EXPECT_EQ(sqrt(Fx::highest()), reference_sqrt(Fx::highest()));
  EXPECT_GT(sqrt(Fx::highest()), Fx{});
  if constexpr (Fx::fraction_bits == 16) {
    EXPECT_EQ(sqrt(Fx::epsilon()).raw(), 256);  // exactly 2^-8
    EXPECT_EQ(sqrt(Fx{2}).raw(), 92682);        // 92681.90: nearest, not the floor 92681
    EXPECT_EQ(sqrt(Fx{5}).raw(), 146543);       // 146542.95
    EXPECT_EQ(sqrt(Fx{11}).raw(), 217358);      // 217358.32: the floor is the nearest
  }
}

TYPED_TEST(FixedPointContract, FromDoubleRoundsHalfAwayFromZeroAndSaturates) {
  using Fx = TypeParam;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double eps = Fx::epsilon().to_double();
  const double limit = std::ldexp(1.0, kBits<Fx> - 1 - Fx::fraction_bits);
  EXPECT_EQ(Fx::from_double(kNaN), Fx{});
  EXPECT_EQ(Fx::from_double(-kNaN), Fx{});
  EXPECT_EQ(Fx::from_double(kInf), Fx::highest());
  EXPECT_EQ(Fx::from_double(-kInf), Fx::lowest());
  EXPECT_EQ(Fx::from_double(1e300), Fx::highest());
  EXPECT_EQ(Fx::from_double(-1e300), Fx::lowest());
  EXPECT_EQ(Fx::from_double(limit), Fx::highest());
  EXPECT_EQ(Fx::from_double(-limit), Fx::lowest());  // exactly representable
  EXPECT_EQ(Fx::from_double(-limit - eps), Fx::lowest());
  EXPECT_EQ(Fx::from_double(-0.0), Fx{});
  EXPECT_EQ(Fx::from_double(std::numeric_limits<double>::denorm_min()), Fx{});
  EXPECT_EQ(Fx::from_double(0.5 * eps).raw(), 1);
  EXPECT_EQ(Fx::from_double(-0.5 * eps).raw(), -1);
  EXPECT_EQ(Fx::from_double(std::nextafter(0.5 * eps, 0.0)).raw(), 0);
  EXPECT_EQ(Fx::from_double(std::nextafter(-0.5 * eps, 0.0)).raw(), 0);
  EXPECT_EQ(Fx::from_double(1.5 * eps).raw(), 2);
  EXPECT_EQ(Fx::from_double(2.5 * eps).raw(), 3);  // not 2: no ties-to-even
  EXPECT_EQ(Fx::from_double(-2.5 * eps).raw(), -3);
  EXPECT_EQ(Fx::from_float(-2.5F * static_cast<float>(eps)).raw(), -3);
  if constexpr (kBits<Fx> <= 32) {
    // Just below the top: rounds to highest(), or would round beyond it and saturates.
    EXPECT_EQ(Fx::from_double(limit - 0.75 * eps), Fx::highest());
    EXPECT_EQ(Fx::from_double(limit - 0.25 * eps), Fx::highest());
    EXPECT_EQ(Fx::from_double(limit - 1.5 * eps), Fx::highest());  // a tie, away from zero
    EXPECT_EQ(Fx::from_double(limit - 1.75 * eps).raw(), Fx::highest().raw() - 1);
    EXPECT_EQ(Fx::from_double(-limit + 0.25 * eps), Fx::lowest());
    EXPECT_EQ(Fx::from_double(-limit - 0.25 * eps), Fx::lowest());
  }
}

TYPED_TEST(FixedPointContract, RoundToIntegerIsSymmetric) {
  using Fx = TypeParam;
  EXPECT_EQ(Fx::highest().round_to_integer(), reference_round_to_integer(Fx::highest()));
  EXPECT_EQ(Fx::lowest().round_to_integer(), reference_round_to_integer(Fx::lowest()));
  EXPECT_EQ(Fx{-1}.round_to_integer(), -1);
  if constexpr (Fx::fraction_bits >= 2) {
    using Storage = typename Fx::storage_type;
    const auto half = static_cast<Storage>(kOneRaw<Fx> / 2);
    EXPECT_EQ(Fx::from_raw(half).round_to_integer(), 1);
    EXPECT_EQ(Fx::from_raw(static_cast<Storage>(-half)).round_to_integer(), -1);
    EXPECT_EQ(Fx::from_raw(static_cast<Storage>(half - 1)).round_to_integer(), 0);
    EXPECT_EQ(Fx::from_raw(static_cast<Storage>(1 - half)).round_to_integer(), 0);
    EXPECT_EQ(Fx::from_raw(static_cast<Storage>(3 * half)).round_to_integer(), 2);
    EXPECT_EQ(Fx::from_raw(static_cast<Storage>(-3 * half)).round_to_integer(), -2);
  }
  if constexpr (Fx::integer_bits >= 4 && Fx::fraction_bits >= 1) {
    EXPECT_EQ(Fx::from_double(2.5).round_to_integer(), 3);  // not 2
    EXPECT_EQ(Fx::from_double(-2.5).round_to_integer(), -3);
  }
  if constexpr (Fx::fraction_bits == 0) {
    EXPECT_EQ(Fx::lowest().round_to_integer(),
              static_cast<std::int64_t>(std::numeric_limits<typename Fx::storage_type>::min()));
  }
}

TYPED_TEST(FixedPointContract, IntegersConvertExactlyOrSaturate) {
  using Fx = TypeParam;
  constexpr std::int64_t kLargestInteger = Fx::highest().raw() >> Fx::fraction_bits;
  constexpr std::int64_t kLowestInteger = Fx::lowest().raw() >> Fx::fraction_bits;
  static_assert(kLowestInteger == -kLargestInteger - 1);
  EXPECT_EQ(Fx{kLargestInteger}.raw(), kLargestInteger * static_cast<std::int64_t>(kOneRaw<Fx>));
  EXPECT_EQ(Fx{kLowestInteger}, Fx::lowest());  // exactly the lowest value
  if constexpr (Fx::integer_bits < 64) {
    EXPECT_EQ(Fx{kLargestInteger + 1}, Fx::highest());
    EXPECT_EQ(Fx{kLowestInteger - 1}, Fx::lowest());
  }
  EXPECT_EQ(Fx{std::numeric_limits<std::int64_t>::min()}, Fx::lowest());
  EXPECT_EQ(Fx{std::numeric_limits<std::uint64_t>::max()}, Fx::highest());
  EXPECT_EQ(Fx{0U}, Fx{});
  EXPECT_EQ(Fx{-1}.to_double(), -1.0);
}

TYPED_TEST(FixedPointContract, HelpersAndComparisons) {
  using Fx = TypeParam;
  const Fx a{-1};
  const Fx b = Fx::epsilon();
  EXPECT_LT(a, b);
  EXPECT_LT(Fx::lowest(), a);
  EXPECT_EQ(min(a, b), a);
  EXPECT_EQ(max(a, b), b);
  EXPECT_EQ(clamp(Fx::highest(), a, b), b);
  EXPECT_EQ(clamp(Fx::lowest(), a, b), a);
  EXPECT_EQ(clamp(Fx{}, a, b), Fx{});
  EXPECT_EQ(sign(Fx::lowest()), Fx{-1});
  EXPECT_EQ(sign(b), Fx{1});
  EXPECT_EQ(sign(Fx{}), Fx{});
  EXPECT_TRUE(isfinite(Fx::highest()));
  EXPECT_FALSE(isnan(Fx{} / Fx{}));
  EXPECT_FALSE(isinf(Fx{1} / Fx{}));
  EXPECT_EQ(Fx::from_raw(-3).to_double(), std::ldexp(-3.0, -Fx::fraction_bits));
  EXPECT_EQ(static_cast<double>(Fx::from_raw(-3)), std::ldexp(-3.0, -Fx::fraction_bits));
  EXPECT_EQ(static_cast<float>(Fx::from_raw(-3)), std::ldexp(-3.0F, -Fx::fraction_bits));
}

// ---- Randomized comparison with the exact reference ------------------------------------

template <typename Fx>
class FixedPointProperty : public ::testing::Test {
 protected:
  // 10^5 cases per operation for the firmware's formats, 2 * 10^4 for the others.
  static constexpr int kCases =
      std::is_same_v<Fx, Q16_16> || std::is_same_v<Fx, Q40_24> ? 100'000 : 20'000;
  static constexpr std::uint64_t kSeed =
      0x5EED'F1A5'0000'0000U + kBits<Fx> * 64U + static_cast<std::uint64_t>(Fx::fraction_bits);

  template <typename Operation, typename Reference>
  static void compare_binary(const char* name, Operation operation, Reference reference) {
    RawSource<Fx> source(kSeed);
    Mismatches mismatches;
    for (int i = 0; i < kCases; ++i) {
      const Fx a = source.next();
      const Fx b = source.next();
      const Fx got = operation(a, b);
      const Fx want = reference(a, b);
      if (got != want) mismatches.add(show(a), name, show(b), "=", show(got), "want", show(want));
    }
    EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
  }
};
TYPED_TEST_SUITE(FixedPointProperty, AllFormats);

TYPED_TEST(FixedPointProperty, AddMatchesReference) {
  using Fx = TypeParam;
  TestFixture::compare_binary(
      "+", [](Fx a, Fx b) { return a + b; }, [](Fx a, Fx b) { return reference_add(a, b); });
}

TYPED_TEST(FixedPointProperty, SubtractMatchesReference) {
  using Fx = TypeParam;
  TestFixture::compare_binary(
      "-", [](Fx a, Fx b) { return a - b; }, [](Fx a, Fx b) { return reference_subtract(a, b); });
}

TYPED_TEST(FixedPointProperty, MultiplyMatchesReference) {
  using Fx = TypeParam;
  TestFixture::compare_binary(
      "*", [](Fx a, Fx b) { return a * b; }, [](Fx a, Fx b) { return reference_multiply(a, b); });
}

TYPED_TEST(FixedPointProperty, DivideMatchesReference) {
  using Fx = TypeParam;
  TestFixture::compare_binary(
      "/", [](Fx a, Fx b) { return a / b; }, [](Fx a, Fx b) { return reference_divide(a, b); });
}

TYPED_TEST(FixedPointProperty, MultiplicationAndDivisionAreSymmetric) {
  using Fx = TypeParam;
  // -(a*b) == (-a)*b == a*(-b) whenever nothing saturates (the range is asymmetric, so
  // saturated results are not: -highest() is not lowest()); likewise for /.
  TestFixture::compare_binary(
      "*/sym",
      [](Fx a, Fx b) {
        const auto saturated = [](Fx value) {
          return value == Fx::highest() || value == Fx::lowest();
        };
        if (a == Fx::lowest() || b == Fx::lowest()) return Fx{};
        const Fx product = a * b;
        if (!saturated(product) && (-product != (-a) * b || -product != a * (-b))) {
          return Fx::epsilon();
        }
        const Fx quotient = a / b;
        if (!saturated(quotient) && (-quotient != (-a) / b || -quotient != a / (-b))) {
          return -Fx::epsilon();
        }
        return Fx{};
      },
      [](Fx /*a*/, Fx /*b*/) { return Fx{}; });
}

TYPED_TEST(FixedPointProperty, SqrtMatchesReference) {
  using Fx = TypeParam;
  RawSource<Fx> source(TestFixture::kSeed);
  Mismatches mismatches;
  for (int i = 0; i < TestFixture::kCases; ++i) {
    const Fx a = source.next();
    const Fx got = sqrt(a);
    const Fx want = reference_sqrt(a);
    if (got != want) mismatches.add("sqrt", show(a), "=", show(got), "want", show(want));
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

TYPED_TEST(FixedPointProperty, NegateAndRoundToIntegerMatchReference) {
  using Fx = TypeParam;
  RawSource<Fx> source(TestFixture::kSeed);
  Mismatches mismatches;
  for (int i = 0; i < TestFixture::kCases; ++i) {
    const Fx a = source.next();
    if (-a != saturate<Fx>(-Int128{a.raw()})) mismatches.add("negate", show(a), show(-a));
    if (abs(a) != saturate<Fx>(a.raw() < 0 ? -Int128{a.raw()} : Int128{a.raw()})) {
      mismatches.add("abs", show(a), show(abs(a)));
    }
    if (a.round_to_integer() != reference_round_to_integer(a)) {
      mismatches.add("round_to_integer", show(a), a.round_to_integer(), "want",
                     reference_round_to_integer(a));
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

TYPED_TEST(FixedPointProperty, FromDoubleMatchesReference) {
  using Fx = TypeParam;
  RawSource<Fx> source(TestFixture::kSeed);
  Mismatches mismatches;
  for (int i = 0; i < TestFixture::kCases; ++i) {
    const double value = source.next_double();
    const Fx got = Fx::from_double(value);
    const Fx want = reference_from_double<Fx>(value);
    if (got != want) {
      std::ostringstream exact;
      exact.precision(std::numeric_limits<double>::max_digits10);
      exact << value;
      mismatches.add("from_double", exact.str(), "=", show(got), "want", show(want));
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

// The portable 128-bit limb type against the compiler's unsigned __int128.
TEST(FixedPointWideArithmetic, LimbTypeMatchesInt128) {
  RawSource<Q40_24> source(0x128);
  Mismatches mismatches;
  const auto to_builtin = [](const detail::Uint128& value) {
    return (static_cast<Uint128>(value.high) << 64U) | value.low;
  };
  for (int i = 0; i < 100'000; ++i) {
    const std::uint64_t a = source.bits() >> (source.bits() % 64U);
    const std::uint64_t b = source.bits() >> (source.bits() % 64U);
    const Uint128 product = static_cast<Uint128>(a) * b;
    if (to_builtin(detail::multiply_wide(a, b)) != product) mismatches.add("multiply", a, b);
    const auto shift = static_cast<int>(source.bits() % 128U);
    const detail::Uint128 wide{a, b};
    const Uint128 builtin = to_builtin(wide);
    if (to_builtin(wide << shift) != builtin << static_cast<unsigned>(shift)) {
      mismatches.add("<<", a, b, shift);
    }
    if (to_builtin(wide >> shift) != builtin >> static_cast<unsigned>(shift)) {
      mismatches.add(">>", a, b, shift);
    }
    if (b != 0) {
      // Numerator below b * 2^64, so that the quotient fits 64 bits.
      const detail::Uint128 numerator{a % b, source.bits()};
      const Uint128 n = to_builtin(numerator);
      const detail::Quotient quotient =
          detail::divide_rounded(numerator, b, std::numeric_limits<std::uint64_t>::max() - 1);
      Uint128 want = n / b;
      if (2 * (n % b) >= b) ++want;
      const bool want_overflow = want > std::numeric_limits<std::uint64_t>::max() - 1;
      if (quotient.overflow != want_overflow ||
          (!want_overflow && quotient.value != static_cast<std::uint64_t>(want))) {
        mismatches.add("divide", a % b, b);
      }
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

// ---- Eigen: fixed-size products and inverses against double ------------------------------

template <typename Fx>
class FixedPointEigen : public ::testing::Test {
 protected:
  static constexpr int kMatrices = 2000;
  // Half a raw step: the largest error of one rounded * or /.
  static inline const double kHalfStep = 0.5 * Fx::epsilon().to_double();
  // Tolerance for what double itself rounds in the reference (values are below ~1e3).
  static constexpr double kDoubleSlack = 1e-10;

  // Entries in [-4, 4] on the format's grid.
  template <int N>
  Eigen::Matrix<Fx, N, N> random_matrix() {
    Eigen::Matrix<Fx, N, N> matrix;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        const double unit = std::ldexp(static_cast<double>(engine_() >> 11U), -53);
        matrix(i, j) = Fx::from_double(8.0 * unit - 4.0);
      }
    }
    return matrix;
  }

  std::mt19937_64 engine_{0xE16E};
};
using FirmwareFormats = ::testing::Types<Q16_16, Q40_24>;
TYPED_TEST_SUITE(FixedPointEigen, FirmwareFormats);

template <typename Fx, int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> to_double(const Eigen::Matrix<Fx, Rows, Cols>& matrix) {
  return matrix.unaryExpr([](Fx value) { return value.to_double(); });
}

TYPED_TEST(FixedPointEigen, NumTraits) {
  using Fx = TypeParam;
  using Traits = Eigen::NumTraits<Fx>;
  EXPECT_EQ(Traits::epsilon(), Fx::epsilon());
  EXPECT_EQ(Traits::highest(), Fx::highest());
  EXPECT_EQ(Traits::lowest(), Fx::lowest());
  EXPECT_EQ(Traits::dummy_precision().raw(),
            std::int64_t{1} << (Fx::fraction_bits - Fx::fraction_bits / 2));
  EXPECT_EQ(Traits::IsInteger, 0);
  EXPECT_EQ((Eigen::Matrix<Fx, 3, 3>::Identity()(1, 1)), Fx{1});
  EXPECT_EQ((Eigen::Matrix<Fx, 3, 3>::Zero()(2, 1)), Fx{});
}

// Each entry of a product of N x N matrices is N rounded products summed exactly: within
// N/2 raw steps of the exact value, and equal to that sum formed coefficient by coefficient.
TYPED_TEST(FixedPointEigen, ProductsAreWithinNHalfStepsOfDouble) {
  using Fx = TypeParam;
  const auto check = [this]<int N>(std::integral_constant<int, N> /*size*/) {
    Mismatches mismatches;
    double worst_steps = 0.0;
    for (int m = 0; m < TestFixture::kMatrices; ++m) {
      const Eigen::Matrix<Fx, N, N> a = this->template random_matrix<N>();
      const Eigen::Matrix<Fx, N, N> b = this->template random_matrix<N>();
      const Eigen::Matrix<Fx, N, N> product = a * b;
      const Eigen::Matrix<double, N, N> exact = to_double(a) * to_double(b);
      const Eigen::Matrix<Fx, N, 1> column = a * b.col(0);
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < N; ++j) {
          Fx by_hand{};
          for (int k = 0; k < N; ++k)
            by_hand += a(i, k) * b(k, j);
          const double error = std::abs(product(i, j).to_double() - exact(i, j));
          worst_steps = std::max(worst_steps, error / (2.0 * TestFixture::kHalfStep));
          if (product(i, j) != by_hand ||
              error > N * TestFixture::kHalfStep + TestFixture::kDoubleSlack) {
            mismatches.add(N, "x", N, "product entry", i, j, show(product(i, j)), "exact",
                           exact(i, j));
          }
        }
        if (column(i) != product(i, 0)) mismatches.add("matrix * vector", i);
      }
    }
    EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
    // The bound is reached in practice, so it is the tight one: rounding really happens.
    EXPECT_GT(worst_steps, 0.5);
  };
  check(std::integral_constant<int, 2>{});
  check(std::integral_constant<int, 3>{});
}

// Eigen inverts 2x2 and 3x3 by cofactors: each cofactor (exact for 2x2, two rounded
// products for 3x3) times one rounded 1/det. With u half a raw step:
//   |det~ - det|  <= e_det     (2u for 2x2; sum over k of |m_k0| 2u + u for 3x3)
//   |inv~ - 1/det| <= e_inv = u + e_det / (|det| (|det| - e_det))
//   |c~ inv~ - c/det| <= u + |c~ - c| (1/|det| + e_inv) + |c| e_inv
// Matrices with |det| < 1 are skipped (entries are at most 4, so cofactors at most 32).
TYPED_TEST(FixedPointEigen, InversesAreWithinTheRoundingBoundOfDouble) {
  using Fx = TypeParam;
  const auto check = [this]<int N>(std::integral_constant<int, N> /*size*/) {
    const double u = TestFixture::kHalfStep;
    Mismatches mismatches;
    int inverted = 0;
    for (int m = 0; m < TestFixture::kMatrices; ++m) {
      const Eigen::Matrix<Fx, N, N> matrix = this->template random_matrix<N>();
      const Eigen::Matrix<double, N, N> exact_matrix = to_double(matrix);
      const double det = exact_matrix.determinant();
      if (std::abs(det) < 1.0) continue;
      ++inverted;
      const Eigen::Matrix<Fx, N, N> inverse = matrix.inverse();
      const Eigen::Matrix<double, N, N> exact = exact_matrix.inverse();
      const double cofactor_error = N == 2 ? 0.0 : 2.0 * u;
      double det_error = 2.0 * u;
      if constexpr (N == 3) {
        det_error = 0.0;
        for (int k = 0; k < 3; ++k)
          det_error += std::abs(exact_matrix(k, 0)) * 2.0 * u + u;
      }
      const double inv_error = u + det_error / (std::abs(det) * (std::abs(det) - det_error));
      for (int i = 0; i < N; ++i) {
        for (int j = 0; j < N; ++j) {
          const double cofactor = std::abs(exact(i, j) * det);
          const double bound = u + cofactor_error * (1.0 / std::abs(det) + inv_error) +
                               cofactor * inv_error + TestFixture::kDoubleSlack;
          const double error = std::abs(inverse(i, j).to_double() - exact(i, j));
          if (error > bound) {
            mismatches.add(N, "x", N, "inverse entry", i, j, show(inverse(i, j)), "exact",
                           exact(i, j), "bound", bound);
          }
        }
      }
    }
    EXPECT_GT(inverted, TestFixture::kMatrices / 4);
    EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
  };
  check(std::integral_constant<int, 2>{});
  check(std::integral_constant<int, 3>{});
}

TYPED_TEST(FixedPointEigen, KnownInverse) {
  using Fx = TypeParam;
  Eigen::Matrix<Fx, 2, 2> matrix;
  matrix << Fx{4}, Fx{7}, Fx{2}, Fx{6};  // det 10, inverse [0.6 -0.7; -0.2 0.4]
  const Eigen::Matrix<Fx, 2, 2> inverse = matrix.inverse();
  // One rounding of 1/10, then one of each cofactor times it.
  const Fx tenth = Fx{1} / Fx{10};
  EXPECT_EQ(inverse(0, 0), Fx{6} * tenth);
  EXPECT_EQ(inverse(0, 1), Fx{-7} * tenth);
  EXPECT_EQ(inverse(1, 0), Fx{-2} * tenth);
  EXPECT_EQ(inverse(1, 1), Fx{4} * tenth);
  EXPECT_NEAR(inverse(0, 1).to_double(), -0.7, 8.0 * TestFixture::kHalfStep);
  EXPECT_EQ(matrix.determinant(), Fx{10});
}

// ---- CAN: the generated codecs with the fixed-point scalar -------------------------------

// ECU_EngineData has factors of 0.25: a fixed-point value encodes to the same bytes as the
// same value in double, and decodes to exactly the double's value. The codec forms the raw
// count (value - offset) / factor in the scalar type, so Q16_16 reaches raw counts up to
// 32767 only (8191.75 rpm here; see fixed_point_can.hpp), Q40_24 the whole signal.
template <typename Fx>
void expect_engine_data_like_double(double speed_high_rpm) {
  using can::ECU_EngineData;
  std::mt19937_64 engine(0xCA4);
  const auto uniform = [&engine](double low, double high) {
    return low + (high - low) * std::ldexp(static_cast<double>(engine() >> 11U), -53);
  };
  Mismatches mismatches;
  int saturated = 0;
  for (int i = 0; i < 20'000; ++i) {
    ECU_EngineData::Physical<Fx> fixed;
    fixed.EngineRunning = true;
    fixed.AliveCounter = static_cast<std::uint8_t>(i % 16);
    // Beyond the signals' ranges too (saturation), and on the 1/8 grid (ties) for one.
    fixed.EngineSpeed_rpm = Fx::from_double(uniform(-100.0, speed_high_rpm));
    fixed.EngineTorqueActual_Nm = Fx::from_double(uniform(-600.0, 600.0));
    fixed.EngineTorqueDriverDemand_Nm =
        Fx::from_double(std::round(uniform(-520.0, 520.0) * 8.0) / 8.0);
    ECU_EngineData::Physical<double> floating;
    floating.EngineRunning = fixed.EngineRunning;
    floating.AliveCounter = fixed.AliveCounter;
    floating.EngineSpeed_rpm = fixed.EngineSpeed_rpm.to_double();
    floating.EngineTorqueActual_Nm = fixed.EngineTorqueActual_Nm.to_double();
    floating.EngineTorqueDriverDemand_Nm = fixed.EngineTorqueDriverDemand_Nm.to_double();

    std::array<std::uint8_t, ECU_EngineData::kLengthBytes> fixed_payload{};
    std::array<std::uint8_t, ECU_EngineData::kLengthBytes> floating_payload{};
    const can::CodecResult fixed_packed = ECU_EngineData::pack(fixed, fixed_payload);
    const can::CodecResult floating_packed = ECU_EngineData::pack(floating, floating_payload);
    if (fixed_packed.status == can::CodecStatus::saturated) ++saturated;
    if (fixed_payload != floating_payload || fixed_packed.status != floating_packed.status ||
        fixed_packed.signal_mask != floating_packed.signal_mask) {
      mismatches.add("pack", i, show(fixed.EngineSpeed_rpm), show(fixed.EngineTorqueActual_Nm));
    }
    ECU_EngineData::Physical<Fx> fixed_back;
    ECU_EngineData::Physical<double> floating_back;
    if (!ECU_EngineData::unpack(fixed_payload, fixed_back).ok() ||
        !ECU_EngineData::unpack(floating_payload, floating_back).ok()) {
      mismatches.add("unpack status", i);
    }
    if (fixed_back.EngineSpeed_rpm.to_double() != floating_back.EngineSpeed_rpm ||
        fixed_back.EngineTorqueActual_Nm.to_double() != floating_back.EngineTorqueActual_Nm ||
        fixed_back.EngineTorqueDriverDemand_Nm.to_double() !=
            floating_back.EngineTorqueDriverDemand_Nm ||
        fixed_back.AliveCounter != fixed.AliveCounter || !fixed_back.EngineRunning) {
      mismatches.add("unpack", i, show(fixed_back.EngineSpeed_rpm), floating_back.EngineSpeed_rpm);
    }
    // Within range the round trip loses at most half a raw step of the signal.
    if (floating.EngineSpeed_rpm >= 0.0 && floating.EngineSpeed_rpm <= 16'383.75 &&
        std::abs(fixed_back.EngineSpeed_rpm.to_double() - floating.EngineSpeed_rpm) > 0.125) {
      mismatches.add("round trip", i, show(fixed.EngineSpeed_rpm),
                     show(fixed_back.EngineSpeed_rpm));
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
  EXPECT_GT(saturated, 1000);  // the torques beyond +-512 N.m
}

TEST(FixedPointCan, EngineDataInQ16_16LikeDouble) {
  expect_engine_data_like_double<Q16_16>(8191.75);
}

TEST(FixedPointCan, EngineDataInQ40_24LikeDouble) {
  expect_engine_data_like_double<Q40_24>(17'000.0);
}

// The documented limit of Q16_16 at the CAN boundary: 15000 rpm is 60000 raw counts, which
// the codec's (value - offset) / factor cannot hold in Q16_16; it saturates to 32768 counts
// (8192 rpm) without a flag. Should the codec form raw counts in int64 one day, this test
// fails and fixed_point_can.hpp's note goes.
TEST(FixedPointCan, Q16_16CannotCarryRawCountsAbove32767) {
  can::ECU_EngineData::Physical<Q16_16> physical;
  physical.EngineSpeed_rpm = Q16_16{15'000};
  can::ECU_EngineData::Raw raw;
  static_cast<void>(can::ECU_EngineData::encode(physical, raw));
  EXPECT_EQ(raw.EngineSpeed_rpm, 32768U);
  can::ECU_EngineData::Physical<Q40_24> wide;
  wide.EngineSpeed_rpm = Q40_24{15'000};
  static_cast<void>(can::ECU_EngineData::encode(wide, raw));
  EXPECT_EQ(raw.EngineSpeed_rpm, 60000U);
}

TEST(FixedPointCan, TiesAndSaturationLikeFloatingPoint) {
  using can::ECU_EngineData;
  ECU_EngineData::Physical<Q16_16> physical;
  physical.EngineTorqueActual_Nm = Q16_16::from_double(-0.125);       // -0.5 raw -> -1
  physical.EngineTorqueDriverDemand_Nm = Q16_16::from_double(600.0);  // max 511.75
  physical.EngineSpeed_rpm = Q16_16::from_double(0.375);              // 1.5 raw -> 2
  ECU_EngineData::Raw raw;
  const can::CodecResult result = ECU_EngineData::encode(physical, raw);
  EXPECT_EQ(raw.EngineTorqueActual_Nm, -1);
  EXPECT_EQ(raw.EngineSpeed_rpm, 2U);
  EXPECT_EQ(raw.EngineTorqueDriverDemand_Nm, 2047);
  EXPECT_EQ(result.status, can::CodecStatus::saturated);
  EXPECT_EQ(result.signal_mask,
            ECU_EngineData::signal_bit(ECU_EngineData::SignalIndex::EngineTorqueDriverDemand_Nm));
  EXPECT_EQ(can::ScalarTraits<Q16_16>::from_int64(std::int64_t{1} << 40), Q16_16::highest());
  EXPECT_EQ(can::ScalarTraits<Q16_16>::from_int64(-(std::int64_t{1} << 40)), Q16_16::lowest());
  EXPECT_EQ(can::ScalarTraits<Q40_24>::from_double(-2.5), Q40_24::from_double(-2.5));
  EXPECT_EQ(can::ScalarTraits<Q40_24>::round_to_int64(Q40_24::from_double(-2.5)), -3);
  EXPECT_TRUE(can::ScalarTraits<Q40_24>::is_finite(Q40_24::highest()));
}

// TCU_Estimates1 has factors 0.5, 0.01 and 0.1, which Q40_24 rounds (0.01 by -9.5e-7
// relative): every raw value still survives unpack + pack, and the decoded values stay
// within 1e-5 (relative) of double's.
TEST(FixedPointCan, EstimatesRawRoundTripInQ40_24) {
  using can::TCU_Estimates1;
  Mismatches mismatches;
  for (std::uint32_t k = 0; k <= 0xFFFFU; ++k) {
    TCU_Estimates1::Raw raw;
    raw.FlywheelSpeedEstimate_rpm = static_cast<std::int16_t>(static_cast<std::uint16_t>(k));
    raw.FlywheelEnergy_kJ = static_cast<std::uint16_t>(k);
    raw.RoadLoadTorque_Nm = static_cast<std::int16_t>(static_cast<std::uint16_t>(k ^ 0x8000U));
    raw.RoadGrade_pct = static_cast<std::int16_t>(static_cast<std::uint16_t>(k * 7U));
    std::array<std::uint8_t, TCU_Estimates1::kLengthBytes> payload{};
    ASSERT_TRUE(TCU_Estimates1::pack(raw, payload).ok());
    TCU_Estimates1::Physical<Q40_24> fixed;
    TCU_Estimates1::Physical<double> floating;
    static_cast<void>(TCU_Estimates1::unpack(payload, fixed));
    static_cast<void>(TCU_Estimates1::unpack(payload, floating));
    std::array<std::uint8_t, TCU_Estimates1::kLengthBytes> repacked{};
    static_cast<void>(TCU_Estimates1::pack(fixed, repacked));
    if (repacked != payload) mismatches.add("repack", k);
    const auto close = [](Q40_24 value, double reference) {
      return std::abs(value.to_double() - reference) <=
             1e-5 * std::abs(reference) + Q40_24::epsilon().to_double();
    };
    if (!close(fixed.FlywheelSpeedEstimate_rpm, floating.FlywheelSpeedEstimate_rpm) ||
        !close(fixed.FlywheelEnergy_kJ, floating.FlywheelEnergy_kJ) ||
        !close(fixed.RoadLoadTorque_Nm, floating.RoadLoadTorque_Nm) ||
        !close(fixed.RoadGrade_pct, floating.RoadGrade_pct)) {
      mismatches.add("decode", k, show(fixed.FlywheelEnergy_kJ), floating.FlywheelEnergy_kJ);
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

// The header's precision note, as a number: 0.01 in Q16_16 is 655/65536, so 100.00 km/h
// (raw 10000) decodes 0.055 % low. Q16_16 is for power-of-two factors.
TEST(FixedPointCan, Q16_16RoundsNonBinaryFactors) {
  can::TCU_Estimates1::Raw raw;
  raw.FlywheelEnergy_kJ = 10000U;
  std::array<std::uint8_t, can::TCU_Estimates1::kLengthBytes> payload{};
  ASSERT_TRUE(can::TCU_Estimates1::pack(raw, payload).ok());
  can::TCU_Estimates1::Physical<Q16_16> physical;
  ASSERT_TRUE(can::TCU_Estimates1::unpack(payload, physical).ok());
  EXPECT_EQ(physical.FlywheelEnergy_kJ, Q16_16{10000} * Q16_16::from_raw(655));
  EXPECT_NEAR(physical.FlywheelEnergy_kJ.to_double(), 10000.0 * 655.0 / 65536.0, 1e-4);
}

// ---- The same code compiled under the firmware's flags ----------------------------------

TEST(FixedPointFirmwareFlags, SolveMatchesThisTranslationUnitAndDouble) {
  std::mt19937_64 engine(0xF1A6);
  const auto uniform = [&engine] {
    return 8.0 * std::ldexp(static_cast<double>(engine() >> 11U), -53) - 4.0;
  };
  Mismatches mismatches;
  int solved = 0;
  const auto check = [&]<typename Fx>(Fx /*format*/) {
    Eigen::Matrix<Fx, 2, 2> matrix;
    Eigen::Matrix<Fx, 2, 1> rhs;
    matrix << Fx::from_double(uniform()), Fx::from_double(uniform()), Fx::from_double(uniform()),
        Fx::from_double(uniform());
    rhs << Fx::from_double(uniform()), Fx::from_double(uniform());
    const Eigen::Matrix2d exact_matrix = to_double(matrix);
    if (std::abs(exact_matrix.determinant()) < 1.0) return;
    ++solved;
    const Eigen::Matrix<Fx, 2, 1> here = matrix.inverse() * rhs;
    const Eigen::Matrix<Fx, 2, 1> there = test::firmware_flags_solve(matrix, rhs);
    const Eigen::Vector2d exact = exact_matrix.inverse() * to_double(rhs);
    // Inverse entries are within 8.5 u (|c| <= 4, |det| >= 1: u + 4 (u + 2u(1 + small)));
    // two products with |rhs| <= 4 and their rounding add 2 (4 * 8.5u + u).
    const double tolerance = 70.0 * 0.5 * Fx::epsilon().to_double();
    if (here != there || std::abs(there(0).to_double() - exact(0)) > tolerance ||
        std::abs(there(1).to_double() - exact(1)) > tolerance) {
      mismatches.add("solve", show(there(0)), show(here(0)), exact(0));
    }
  };
  for (int i = 0; i < 5000; ++i) {
    check(Q16_16{});
    check(Q40_24{});
  }
  EXPECT_GT(solved, 2000);
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
}

TEST(FixedPointFirmwareFlags, RoundingAndSqrtMatchReference) {
  RawSource<Q16_16> narrow(0xF1A7);
  RawSource<Q40_24> wide(0xF1A8);
  Mismatches mismatches;
  for (int i = 0; i < 20'000; ++i) {
    const Q16_16 a = narrow.next();
    const std::int64_t rounded = test::firmware_flags_can_round(a);
    if (rounded != can::ScalarTraits<Q16_16>::round_to_int64(a) ||
        rounded != reference_round_to_integer(a)) {
      mismatches.add("round", show(a), rounded);
    }
    const Q40_24 b = wide.next();
    const Q40_24 root = test::firmware_flags_sqrt(b);
    if (root != sqrt(b) || root != reference_sqrt(b)) {
      mismatches.add("sqrt", show(b), show(root));
    }
  }
  EXPECT_EQ(mismatches.count(), 0) << mismatches.text();
  EXPECT_EQ(test::firmware_flags_can_round(Q16_16::from_double(-2.5)), -3);
  EXPECT_EQ(test::firmware_flags_sqrt(Q40_24{2}).raw(), 23726566);  // sqrt(2) 2^24 = 23726566.41
}

}  // namespace
}  // namespace flyshift::firmware
