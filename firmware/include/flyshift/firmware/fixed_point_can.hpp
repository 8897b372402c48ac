// flyshift::can::ScalarTraits for flyshift::firmware::Fixed: the generated CAN codecs pack
// and unpack fixed-point physical values with the same rules as float (codec_support.hpp):
// raw values round to nearest, halves away from zero; values are always finite.
//
// Precision note: the codec scales by `(value - offset) / factor` and `raw * factor +
// offset` in the scalar type, so a DBC factor that is not a power of two is itself rounded
// to the format's resolution (0.01 in Q16_16 is 655/65536, -0.055 %). Q40_24 keeps that
// error below 1e-5 for factors down to 0.01; Q16_16 suits factors of 2^-k or >= 1.
// from_int64 saturates raw values beyond the format's integer range.
//
// Range note: the codec also holds the raw count (value - offset) / factor in the scalar
// type, so a signal's raw values must lie in the format's integer range. Q16_16 reaches
// counts of +-32767 only: ECU_EngineData's EngineSpeed_rpm (0.25 rpm, 16 bits unsigned)
// works up to 8191.75 rpm, and above that encodes 32768 counts (8192 rpm) and decodes any
// count above 32767 as 8192 rpm, with no codec flag (the signal's raw limit saturates the
// same way). Use Q40_24 for unsigned 16-bit and wider signals.
#pragma once

#include <cstdint>

#include "flyshift/can/codec_support.hpp"
#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::can {

template <int FractionBits, typename Storage>
struct ScalarTraits<firmware::Fixed<FractionBits, Storage>> {
  using Fixed = firmware::Fixed<FractionBits, Storage>;

  static constexpr Fixed from_double(double value) noexcept { return Fixed::from_double(value); }
  static constexpr Fixed from_int64(std::int64_t value) noexcept { return Fixed{value}; }
  static constexpr std::int64_t round_to_int64(Fixed value) noexcept {
    return value.round_to_integer();
  }
  static constexpr bool is_finite(Fixed /*value*/) noexcept { return true; }
};

}  // namespace flyshift::can
