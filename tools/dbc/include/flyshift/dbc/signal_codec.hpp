// Reading and writing one signal's bits in a frame payload, and its raw <-> physical
// conversion. The run-time counterpart of the generated code: used by the decoder, the
// linter and the tests.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "flyshift/dbc/database.hpp"

namespace flyshift::dbc {

// Bit positions a signal occupies, numbered byte * 8 + bit-in-byte (bit 0 = LSB of byte 0),
// from the signal's most significant bit to its least significant bit.
[[nodiscard]] std::vector<std::uint32_t> signal_bit_positions(const Signal& signal);

// The number of payload bytes the signal needs (its highest byte + 1).
[[nodiscard]] std::uint32_t signal_required_bytes(const Signal& signal);

// The raw bits, right-aligned, not sign-extended. Precondition: the payload is long enough
// (signal_required_bytes(signal) <= payload.size()).
[[nodiscard]] std::uint64_t extract_raw_bits(std::span<const std::uint8_t> payload,
                                             const Signal& signal);

// Writes the low bit_length bits of `raw_bits`, leaving the other bits of the payload alone.
void insert_raw_bits(std::span<std::uint8_t> payload, const Signal& signal, std::uint64_t raw_bits);

// Sign-extends when the signal is signed.
[[nodiscard]] std::int64_t raw_bits_to_integer(const Signal& signal, std::uint64_t raw_bits);

// Integer signals: raw * factor + offset. IEEE signals: the float or double itself, scaled.
[[nodiscard]] double raw_bits_to_physical(const Signal& signal, std::uint64_t raw_bits);

// Smallest and largest raw integer the signal's bits can hold (as doubles: 64-bit fields).
[[nodiscard]] double raw_minimum(const Signal& signal);
[[nodiscard]] double raw_maximum(const Signal& signal);

// Whether the signal is present in a frame, given the payload (multiplexing, simple and
// extended). Signals that are not multiplexed are always present.
[[nodiscard]] bool signal_is_present(const Message& message, const Signal& signal,
                                     std::span<const std::uint8_t> payload);

}  // namespace flyshift::dbc
