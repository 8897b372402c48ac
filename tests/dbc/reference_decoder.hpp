// A naive bit-by-bit reference decoder, written from the DBC definition of bit numbering
// only (no code shared with tools/dbc), for the tests that check the library's signal codec
// and the generated codecs against it.
#pragma once

#include <cstdint>
#include <span>

#include "flyshift/dbc/database.hpp"

namespace flyshift::dbc::reference {

inline int payload_bit(std::span<const std::uint8_t> payload, std::uint32_t byte,
                       std::uint32_t bit) {
  return (payload[byte] >> bit) & 1;
}

// Intel: bit k of the value sits at DBC bit start + k (byte = n / 8, bit = n % 8).
// Motorola: number the bits of the frame big-endian, 0 = MSB of byte 0; the start bit's
// big-endian index is 8 * (start / 8) + 7 - start % 8, and the value's bits follow it in
// that order, most significant first.
inline std::uint64_t raw_bits(std::span<const std::uint8_t> payload, const Signal& signal) {
  std::uint64_t value = 0;
  if (signal.byte_order == ByteOrder::little_endian) {
    for (std::uint32_t k = 0; k < signal.bit_length; ++k) {
      const std::uint32_t n = signal.start_bit + k;
      value |= static_cast<std::uint64_t>(payload_bit(payload, n / 8, n % 8)) << k;
    }
    return value;
  }
  const std::uint32_t first = 8 * (signal.start_bit / 8) + 7 - signal.start_bit % 8;
  for (std::uint32_t k = 0; k < signal.bit_length; ++k) {
    const std::uint32_t n = first + k;
    value = (value << 1U) | static_cast<std::uint64_t>(payload_bit(payload, n / 8, 7 - n % 8));
  }
  return value;
}

// Whether payload bit `byte * 8 + bit` belongs to the signal (same numbering as raw_bits).
inline bool covers(const Signal& signal, std::uint32_t byte, std::uint32_t bit) {
  if (signal.byte_order == ByteOrder::little_endian) {
    const std::uint32_t n = byte * 8 + bit;
    return n >= signal.start_bit && n < signal.start_bit + signal.bit_length;
  }
  const std::uint32_t first = 8 * (signal.start_bit / 8) + 7 - signal.start_bit % 8;
  const std::uint32_t n = byte * 8 + (7 - bit);
  return n >= first && n < first + signal.bit_length;
}

}  // namespace flyshift::dbc::reference
