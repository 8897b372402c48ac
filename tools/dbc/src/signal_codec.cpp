#include "flyshift/dbc/signal_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace flyshift::dbc {
namespace {

constexpr std::uint64_t low_mask(std::uint32_t bits) {
  return bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1U;
}

}  // namespace

std::vector<std::uint32_t> signal_bit_positions(const Signal& signal) {
  std::vector<std::uint32_t> positions;
  positions.reserve(signal.bit_length);
  if (signal.byte_order == ByteOrder::little_endian) {
    for (std::uint32_t k = signal.bit_length; k-- > 0;)
      positions.push_back(signal.start_bit + k);
    return positions;
  }
  // Motorola: the start bit is the MSB; walk down within a byte, then to the next byte's MSB.
  std::uint32_t position = signal.start_bit;
  for (std::uint32_t k = 0; k < signal.bit_length; ++k) {
    positions.push_back(position);
    if (position % 8 == 0) {
      position += 15;
    } else {
      --position;
    }
  }
  return positions;
}

std::uint32_t signal_required_bytes(const Signal& signal) {
  if (signal.bit_length == 0) return 0;
  if (signal.byte_order == ByteOrder::little_endian) {
    return (signal.start_bit + signal.bit_length - 1) / 8 + 1;
  }
  const std::uint32_t msb_byte = signal.start_bit / 8;
  const std::uint32_t bits_in_first_byte = signal.start_bit % 8 + 1;
  if (signal.bit_length <= bits_in_first_byte) return msb_byte + 1;
  return msb_byte + 1 + (signal.bit_length - bits_in_first_byte + 7) / 8;
}

std::uint64_t extract_raw_bits(std::span<const std::uint8_t> payload, const Signal& signal) {
  std::uint64_t raw = 0;
  std::uint32_t remaining = signal.bit_length;
  if (signal.byte_order == ByteOrder::little_endian) {
    std::uint32_t position = signal.start_bit;
    std::uint32_t shift = 0;
    while (remaining > 0) {
      const std::uint32_t bit = position % 8;
      const std::uint32_t take = std::min(8 - bit, remaining);
      const std::uint64_t chunk =
          (static_cast<std::uint64_t>(payload[position / 8]) >> bit) & low_mask(take);
      raw |= chunk << shift;
      shift += take;
      position += take;
      remaining -= take;
    }
    return raw;
  }
  std::uint32_t byte = signal.start_bit / 8;
  std::uint32_t top_bit = signal.start_bit % 8;  // highest bit still to read in this byte
  while (remaining > 0) {
    const std::uint32_t take = std::min(top_bit + 1, remaining);
    const std::uint64_t chunk =
        (static_cast<std::uint64_t>(payload[byte]) >> (top_bit + 1 - take)) & low_mask(take);
    raw = (raw << take) | chunk;
    remaining -= take;
    ++byte;
    top_bit = 7;
  }
  return raw;
}

void insert_raw_bits(std::span<std::uint8_t> payload, const Signal& signal,
                     std::uint64_t raw_bits) {
  std::uint32_t remaining = signal.bit_length;
  raw_bits &= low_mask(signal.bit_length);
  if (signal.byte_order == ByteOrder::little_endian) {
    std::uint32_t position = signal.start_bit;
    while (remaining > 0) {
      const std::uint32_t bit = position % 8;
      const std::uint32_t take = std::min(8 - bit, remaining);
      const auto mask = static_cast<std::uint8_t>(low_mask(take) << bit);
      const auto bits = static_cast<std::uint8_t>((raw_bits & low_mask(take)) << bit);
      auto& target = payload[position / 8];
      target = static_cast<std::uint8_t>((target & ~mask) | bits);
      raw_bits = take >= 64 ? 0 : raw_bits >> take;
      position += take;
      remaining -= take;
    }
    return;
  }
  std::uint32_t byte = signal.start_bit / 8;
  std::uint32_t top_bit = signal.start_bit % 8;
  while (remaining > 0) {
    const std::uint32_t take = std::min(top_bit + 1, remaining);
    const std::uint32_t shift = top_bit + 1 - take;
    const std::uint64_t chunk = (raw_bits >> (remaining - take)) & low_mask(take);
    const auto mask = static_cast<std::uint8_t>(low_mask(take) << shift);
    auto& target = payload[byte];
    target =
        static_cast<std::uint8_t>((target & ~mask) | static_cast<std::uint8_t>(chunk << shift));
    remaining -= take;
    ++byte;
    top_bit = 7;
  }
}

std::int64_t raw_bits_to_integer(const Signal& signal, std::uint64_t raw_bits) {
  if (!signal.is_signed || signal.bit_length >= 64) return static_cast<std::int64_t>(raw_bits);
  const std::uint64_t sign_bit = std::uint64_t{1} << (signal.bit_length - 1);
  if ((raw_bits & sign_bit) != 0) raw_bits |= ~low_mask(signal.bit_length);
  return static_cast<std::int64_t>(raw_bits);
}

double raw_bits_to_physical(const Signal& signal, std::uint64_t raw_bits) {
  double value = 0.0;
  if (signal.value_type == ValueType::ieee_float && signal.bit_length == 32) {
    value = static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw_bits)));
  } else if (signal.value_type == ValueType::ieee_double && signal.bit_length == 64) {
    value = std::bit_cast<double>(raw_bits);
  } else if (signal.is_signed) {
    value = static_cast<double>(raw_bits_to_integer(signal, raw_bits));
  } else {
    value = static_cast<double>(raw_bits);
  }
  return value * signal.factor + signal.offset;
}

double raw_minimum(const Signal& signal) {
  if (!signal.is_signed) return 0.0;
  return -std::ldexp(1.0, static_cast<int>(signal.bit_length) - 1);
}

double raw_maximum(const Signal& signal) {
  if (signal.is_signed) return std::ldexp(1.0, static_cast<int>(signal.bit_length) - 1) - 1.0;
  return std::ldexp(1.0, static_cast<int>(signal.bit_length)) - 1.0;
}

namespace {

// `depth`: multiplexors followed so far. A cascade cannot be longer than the message has
// signals; a longer one is a cycle (SG_MUL_VAL_ A B and B A in a broken file), and a signal
// on a cycle is taken as absent instead of recursing without end.
bool is_present_at_depth(const Message& message, const Signal& signal,
                         std::span<const std::uint8_t> payload, std::size_t depth) {
  // SG_MUL_VAL_ decides when given, whatever the SG_ line's indicator says (files written
  // by some tools mark a cascaded multiplexor plain "M").
  if (signal.extended_multiplexing.empty() && signal.multiplex_role != MultiplexRole::multiplexed &&
      signal.multiplex_role != MultiplexRole::multiplexed_multiplexor) {
    return true;
  }
  if (depth > message.signals.size()) return false;
  // Reads a multiplexor, and requires it present itself (cascaded multiplexing).
  const auto multiplexor_value = [&](const Signal& multiplexor, std::uint64_t& value) {
    if (signal_required_bytes(multiplexor) > payload.size()) return false;
    if (!is_present_at_depth(message, multiplexor, payload, depth + 1)) return false;
    value = extract_raw_bits(payload, multiplexor);
    return true;
  };
  if (!signal.extended_multiplexing.empty()) {
    for (const auto& entry : signal.extended_multiplexing) {
      const Signal* multiplexor = message.find_signal(entry.multiplexor);
      std::uint64_t value = 0;
      if (multiplexor == nullptr || multiplexor == &signal ||
          !multiplexor_value(*multiplexor, value)) {
        return false;
      }
      const bool in_range =
          std::any_of(entry.ranges.begin(), entry.ranges.end(),
                      [&](const MultiplexRange& r) { return value >= r.low && value <= r.high; });
      if (!in_range) return false;
    }
    return true;
  }
  // Simple multiplexing: the one signal marked M (not itself multiplexed).
  const auto found =
      std::find_if(message.signals.begin(), message.signals.end(),
                   [](const Signal& s) { return s.multiplex_role == MultiplexRole::multiplexor; });
  if (found == message.signals.end()) return false;
  std::uint64_t value = 0;
  return multiplexor_value(*found, value) && value == signal.multiplex_value;
}

}  // namespace

bool signal_is_present(const Message& message, const Signal& signal,
                       std::span<const std::uint8_t> payload) {
  return is_present_at_depth(message, signal, payload, 0);
}

}  // namespace flyshift::dbc
