// Support for the codecs generated from can_dbc/*.dbc: the result type of pack/unpack,
// rounding and saturation of physical values, and the E2E CRC and alive counter.
// Firmware-clean: no heap, no exceptions, no RTTI, no OS headers.
//
// Out-of-range policy (one rule for every generated message):
// - encode: a physical value below the signal's minimum or above its maximum is saturated
//   to that limit, the frame is still produced, and the result says `saturated` with the
//   signal's bit set in `signal_mask`. A value that is not finite (NaN, infinity) encodes
//   the signal's start value (GenSigStartValue) and says `not_finite`. Scaling rounds to the
//   nearest raw integer, halves away from zero (never truncation). IEEE float/double
//   signals follow the same rules (saturated also when a value exceeds what the IEEE type
//   holds). A scaled signal of 64 unsigned bits encodes raw values up to 2^63 - 1 only
//   (saturated above); it decodes its whole range, and unscaled 64-bit values go both ways.
// - decode: raw values are converted as they are; a result outside [min, max] is delivered
//   unchanged and flagged `out_of_range`, so the receiver decides (plausibility checks).
// - pack/unpack: the byte span must be exactly the message's length, else `wrong_length`
//   and nothing is written or read.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

namespace flyshift::can {

// Ordered by severity: a result keeps the worst status it met.
enum class CodecStatus : std::uint8_t {
  ok = 0,
  out_of_range = 1,  // decode: a received value outside the signal's [min, max]
  saturated = 2,     // encode: a value clamped to the signal's [min, max] or raw range
  not_finite = 3,    // encode: NaN or infinity; the signal's start value was sent
  wrong_length = 4,  // the span's size is not the message length; nothing done
};

struct [[nodiscard]] CodecResult {
  CodecStatus status = CodecStatus::ok;
  // Bit k: signal k of the message (declaration order, see the message's SignalIndex)
  // caused the status. Signals from index 64 on are not represented.
  std::uint64_t signal_mask = 0;

  [[nodiscard]] constexpr bool ok() const noexcept { return status == CodecStatus::ok; }
  // The frame was written / read (possibly with saturated or flagged values).
  [[nodiscard]] constexpr bool frame_done() const noexcept {
    return status != CodecStatus::wrong_length;
  }
  constexpr void flag(CodecStatus what, std::uint64_t signal_bit) noexcept {
    if (what > status) status = what;
    signal_mask |= signal_bit;
  }
  constexpr void merge(const CodecResult& other) noexcept {
    if (other.status > status) status = other.status;
    signal_mask |= other.signal_mask;
  }
};

// How the generated code computes with a physical scalar. Floating-point types work as
// they are; a fixed-point type plugs in by specialising this template (from_double is only
// ever evaluated at compile time, for the DBC's constants).
template <typename Scalar>
struct ScalarTraits;

template <std::floating_point Scalar>
struct ScalarTraits<Scalar> {
  static constexpr Scalar from_double(double value) noexcept { return static_cast<Scalar>(value); }
  // Through int32 where the value fits: the same number rounded the same way, and on a
  // 32-bit target one FPU instruction instead of a library call (__aeabi_l2f).
  static constexpr Scalar from_int64(std::int64_t value) noexcept {
    if (value >= std::numeric_limits<std::int32_t>::min() &&
        value <= std::numeric_limits<std::int32_t>::max()) {
      return static_cast<Scalar>(static_cast<std::int32_t>(value));
    }
    return static_cast<Scalar>(value);
  }
  // Nearest integer, halves away from zero. x - trunc(x) is exact in binary floating point,
  // so the tie test is exact too (adding 0.5 first would misround 0.49999997f).
  static constexpr std::int64_t round_to_int64(Scalar value) noexcept {
    // Saturates beyond int64 (a converted 2^63 - 1 rounds up to 2^63, which no cast takes).
    constexpr auto kTwoTo63 = static_cast<Scalar>(9223372036854775808.0);  // exact in float too
    if (value >= kTwoTo63) return std::numeric_limits<std::int64_t>::max();
    if (value < -kTwoTo63) return std::numeric_limits<std::int64_t>::min();
    // Truncated through int32 where it fits (the same value; __aeabi_f2lz spared, as above).
    constexpr auto kTwoTo31 = static_cast<Scalar>(2147483648.0);
    std::int64_t truncated = value > -kTwoTo31 && value < kTwoTo31
                                 ? std::int64_t{static_cast<std::int32_t>(value)}
                                 : static_cast<std::int64_t>(value);
    const Scalar fraction = value - from_int64(truncated);
    if (fraction >= static_cast<Scalar>(0.5)) {
      ++truncated;
    } else if (fraction <= static_cast<Scalar>(-0.5)) {
      --truncated;
    }
    return truncated;
  }
  // NaN fails x == x; infinity fails x - x == 0.
  static constexpr bool is_finite(Scalar value) noexcept {
    return value == value && value - value == static_cast<Scalar>(0);
  }
};

namespace detail {

constexpr std::uint64_t signal_bit(std::size_t index) noexcept {
  return index < 64 ? (std::uint64_t{1} << index) : 0U;
}

// A scaled signal's constants, in the physical scalar type, evaluated at compile time.
template <typename Scalar>
struct ScaledSignal {
  Scalar minimum;
  Scalar maximum;
  Scalar factor;
  Scalar offset;
  std::int64_t raw_minimum;
  std::int64_t raw_maximum;
  std::int64_t start_raw;

  [[nodiscard]] constexpr std::int64_t encode(Scalar value, std::uint64_t bit,
                                              CodecResult& result) const noexcept {
    using Traits = ScalarTraits<Scalar>;
    if (!Traits::is_finite(value)) {
      result.flag(CodecStatus::not_finite, bit);
      return start_raw;
    }
    // Clamped to [minimum, maximum]; reported as saturated only beyond half a raw step, the
    // tolerance decode applies (outside_range): the raw limit decodes a rounding above the
    // DBC's maximum (32767 x 0.1 = 3276.7000000000003), and sending that value back is no
    // saturation (fuzz find, codec_unpack).
    if (value < minimum) {
      if (outside_range(value)) result.flag(CodecStatus::saturated, bit);
      value = minimum;
    } else if (value > maximum) {
      if (outside_range(value)) result.flag(CodecStatus::saturated, bit);
      value = maximum;
    }
    // Clamp in the scalar domain before converting, so that no cast can overflow.
    Scalar scaled = (value - offset) / factor;
    const Scalar low = Traits::from_int64(raw_minimum);
    const Scalar high = Traits::from_int64(raw_maximum);
    if (scaled < low) {
      scaled = low;
      result.flag(CodecStatus::saturated, bit);
    } else if (scaled > high) {
      scaled = high;
      result.flag(CodecStatus::saturated, bit);
    }
    std::int64_t raw = Traits::round_to_int64(scaled);
    if (raw < raw_minimum) raw = raw_minimum;  // rounding of a clamped float near the edge
    if (raw > raw_maximum) raw = raw_maximum;
    return raw;
  }

  [[nodiscard]] constexpr Scalar decode(std::int64_t raw, std::uint64_t bit,
                                        CodecResult& result) const noexcept {
    const Scalar value = ScalarTraits<Scalar>::from_int64(raw) * factor + offset;
    if (outside_range(value)) result.flag(CodecStatus::out_of_range, bit);
    return value;
  }

  // An unsigned 64-bit raw value, which from_int64 cannot take whole: its upper 63 bits
  // and its lowest bit separately.
  [[nodiscard]] constexpr Scalar decode_unsigned64(std::uint64_t raw, std::uint64_t bit,
                                                   CodecResult& result) const noexcept {
    using Traits = ScalarTraits<Scalar>;
    const Scalar whole =
        Traits::from_int64(static_cast<std::int64_t>(raw >> 1U)) * Traits::from_int64(2) +
        Traits::from_int64(static_cast<std::int64_t>(raw & 1U));
    const Scalar value = whole * factor + offset;
    if (outside_range(value)) result.flag(CodecStatus::out_of_range, bit);
    return value;
  }

  // Beyond [minimum, maximum] by more than half a raw step: a raw value at the limit stays
  // in range in every scalar type (in fixed point raw x factor rounds, e.g. 4000 x 0.025
  // comes out a few 1e-5 above 100), one step beyond is out of it.
  [[nodiscard]] constexpr bool outside_range(Scalar value) const noexcept {
    const Scalar half_step = (factor < Scalar{} ? Scalar{} - factor : factor) *
                             ScalarTraits<Scalar>::from_int64(1) /
                             ScalarTraits<Scalar>::from_int64(2);
    return value < minimum - half_step || value > maximum + half_step;
  }
};

// Integer-valued signals (factor 1, offset 0), enums and flags.
struct IntegerSignal {
  std::int64_t minimum;
  std::int64_t maximum;

  [[nodiscard]] constexpr std::int64_t encode(std::int64_t value, std::uint64_t bit,
                                              CodecResult& result) const noexcept {
    if (value < minimum) {
      result.flag(CodecStatus::saturated, bit);
      return minimum;
    }
    if (value > maximum) {
      result.flag(CodecStatus::saturated, bit);
      return maximum;
    }
    return value;
  }
  constexpr void check(std::int64_t value, std::uint64_t bit, CodecResult& result) const noexcept {
    if (value < minimum || value > maximum) result.flag(CodecStatus::out_of_range, bit);
  }
};

// Unsigned 64-bit integer signals, whose values do not all fit IntegerSignal's int64.
struct UnsignedSignal {
  std::uint64_t minimum;
  std::uint64_t maximum;

  [[nodiscard]] constexpr std::uint64_t encode(std::uint64_t value, std::uint64_t bit,
                                               CodecResult& result) const noexcept {
    if (value < minimum) {
      result.flag(CodecStatus::saturated, bit);
      return minimum;
    }
    if (value > maximum) {
      result.flag(CodecStatus::saturated, bit);
      return maximum;
    }
    return value;
  }
  constexpr void check(std::uint64_t value, std::uint64_t bit, CodecResult& result) const noexcept {
    if (value < minimum || value > maximum) result.flag(CodecStatus::out_of_range, bit);
  }
};

constexpr std::uint64_t sign_extend(std::uint64_t bits, unsigned length) noexcept {
  if (length >= 64) return bits;
  const std::uint64_t sign = std::uint64_t{1} << (length - 1U);
  return (bits & sign) != 0 ? (bits | ~((std::uint64_t{1} << length) - 1U)) : bits;
}

}  // namespace detail

// ---- E2E ------------------------------------------------------------------------------

// CRC-8 SAE J1850: polynomial 0x1D, MSB first, no reflection. With initial value 0xFF and
// final XOR 0xFF (AUTOSAR Crc_CalculateCRC8) the check value of "123456789" is 0x4B.
namespace detail {
// The eight bit steps of the CRC applied to `value`.
constexpr std::uint8_t crc8_sae_j1850_bits(std::uint8_t value) noexcept {
  for (int bit = 0; bit < 8; ++bit) {
    const unsigned shifted = static_cast<unsigned>(value) << 1U;
    value = static_cast<std::uint8_t>((value & 0x80U) != 0 ? (shifted ^ 0x1DU) : shifted);
  }
  return value;
}
// ... for every value, computed at compile time: a byte costs one lookup instead of eight
// steps (on a Cortex-M4F the bitwise form was a fifth of the TCU's step).
inline constexpr std::array<std::uint8_t, 256> kCrc8SaeJ1850Table = [] {
  std::array<std::uint8_t, 256> table{};
  for (unsigned value = 0; value < table.size(); ++value) {
    table[value] = crc8_sae_j1850_bits(static_cast<std::uint8_t>(value));
  }
  return table;
}();
}  // namespace detail

constexpr std::uint8_t crc8_sae_j1850_update(std::uint8_t crc, std::uint8_t byte) noexcept {
  return detail::kCrc8SaeJ1850Table[static_cast<std::uint8_t>(crc ^ byte)];
}

constexpr std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> data,
                                      std::uint8_t initial_value = 0xFFU,
                                      std::uint8_t final_xor = 0xFFU) noexcept {
  std::uint8_t crc = initial_value;
  for (const std::uint8_t byte : data)
    crc = crc8_sae_j1850_update(crc, byte);
  return static_cast<std::uint8_t>(crc ^ final_xor);
}

// E2E profile 1 style CRC (DataIDMode BOTH): over the data ID's low byte, its high byte,
// then every payload byte except the CRC byte, with initial value 0xFF and final XOR 0xFF.
constexpr std::uint8_t e2e_profile1_crc(std::uint16_t data_id,
                                        std::span<const std::uint8_t> payload,
                                        std::size_t crc_byte_index) noexcept {
  std::uint8_t crc = 0xFFU;
  crc = crc8_sae_j1850_update(crc, static_cast<std::uint8_t>(data_id & 0xFFU));
  crc = crc8_sae_j1850_update(crc, static_cast<std::uint8_t>(data_id >> 8U));
  for (std::size_t index = 0; index < payload.size(); ++index) {
    if (index != crc_byte_index) crc = crc8_sae_j1850_update(crc, payload[index]);
  }
  return static_cast<std::uint8_t>(crc ^ 0xFFU);
}

// The 4-bit alive counter runs 0..15 and wraps (all 16 values valid, as in profile 2;
// profile 1 proper would skip 15).
constexpr std::uint8_t next_alive_counter(std::uint8_t counter) noexcept {
  return static_cast<std::uint8_t>((counter + 1U) & 0x0FU);
}

// How far the counter advanced from `previous` to `current` (0: repeated frame, 1: in
// sequence, >1: frames lost).
constexpr std::uint8_t alive_counter_delta(std::uint8_t previous, std::uint8_t current) noexcept {
  return static_cast<std::uint8_t>((current - previous) & 0x0FU);
}

// The generated messages as a type list (the generated `MessageTypes`), to visit each
// message's codec at compile time: `[]<typename... M>(MessageList<M...>) { (f<M>(), ...); }`.
template <typename... Messages>
struct MessageList {
  static constexpr std::size_t kSize = sizeof...(Messages);
};

// Static facts about a message, for dispatch tables.
struct MessageInfo {
  std::uint32_t frame_id;
  bool is_extended;
  std::size_t length_bytes;
  std::uint32_t cycle_time_ms;
};

}  // namespace flyshift::can
