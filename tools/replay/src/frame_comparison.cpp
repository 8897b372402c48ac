#include "flyshift/replay/frame_comparison.hpp"

#include <array>
#include <cmath>
#include <cstdio>

#include "flyshift/dbc/signal_codec.hpp"

namespace flyshift::replay {

namespace {

bool fits(const dbc::Signal& signal, std::size_t length_bytes) {
  // The highest bit the signal touches, for either byte order, must lie in the payload.
  if (signal.byte_order == dbc::ByteOrder::little_endian) {
    return signal.start_bit + signal.bit_length <= length_bytes * 8U;
  }
  const std::uint32_t start_byte = signal.start_bit / 8U;
  const std::uint32_t bits_in_first = (signal.start_bit % 8U) + 1U;
  const std::uint32_t rest =
      signal.bit_length > bits_in_first ? signal.bit_length - bits_in_first : 0U;
  const std::uint32_t last_byte = start_byte + (rest + 7U) / 8U;
  return last_byte < length_bytes;
}

int decimals_of(double factor) {
  int decimals = 0;
  double f = std::fabs(factor);
  while (decimals < 9 && f > 0.0 && std::fabs(f - std::round(f)) > 1e-9) {
    f *= 10.0;
    ++decimals;
  }
  return decimals;
}

}  // namespace

std::string payload_hex(const hal::CanFrame& frame) {
  std::string text;
  std::array<char, 4> byte{};
  for (const std::uint8_t b : frame.payload()) {
    std::snprintf(byte.data(), byte.size(), "%02X", static_cast<unsigned>(b));
    if (!text.empty()) text += ' ';
    text += byte.data();
  }
  return text.empty() ? "(no data)" : text;
}

std::string format_signal_value(const dbc::Signal& signal, double physical) {
  std::array<char, 64> text{};
  std::snprintf(text.data(), text.size(), "%.*f", decimals_of(signal.factor), physical);
  std::string value = text.data();
  if (!signal.unit.empty()) value += " " + signal.unit;
  return value;
}

bool is_e2e_checksum(const dbc::Signal& signal) {
  return signal.name.find("CRC") != std::string::npos;
}

bool is_alive_counter(const dbc::Signal& signal) {
  return signal.name.find("AliveCounter") != std::string::npos;
}

bool FrameComparator::matches(const dbc::Message& message, const hal::CanFrame& expected,
                              const hal::CanFrame& got, FrameDifference& difference) const {
  if (mode_ == CompareMode::kBits && expected.same_content(got)) return true;
  if (expected.length != got.length || expected.flags != got.flags) {
    difference = {"", std::to_string(expected.length) + " bytes: " + payload_hex(expected),
                  std::to_string(got.length) + " bytes: " + payload_hex(got)};
    return false;
  }
  const auto expected_payload = expected.payload();
  const auto got_payload = got.payload();
  // Two passes: the signals that carry values first, so that a difference is reported where
  // it is and not at the checksum it changes; the CRC itself only when nothing else differs.
  for (const bool checksums : {false, true}) {
    for (const dbc::Signal& signal : message.signals) {
      if (is_e2e_checksum(signal) != checksums || !fits(signal, expected_payload.size())) continue;
      const std::uint64_t e = dbc::extract_raw_bits(expected_payload, signal);
      const std::uint64_t g = dbc::extract_raw_bits(got_payload, signal);
      if (e == g) continue;
      const double e_physical = dbc::raw_bits_to_physical(signal, e);
      const double g_physical = dbc::raw_bits_to_physical(signal, g);
      if (mode_ == CompareMode::kSignals) {
        if (checksums) continue;
        if (!is_alive_counter(signal)) {
          // Half an LSB more, so that N LSB apart is inside whatever the rounding of factor.
          const double allowed = (tolerance_lsb_ + 0.5) * std::fabs(signal.factor);
          if (std::fabs(e_physical - g_physical) < allowed) continue;
        }
      }
      difference = {signal.name, format_signal_value(signal, e_physical),
                    format_signal_value(signal, g_physical)};
      return false;
    }
  }
  if (mode_ == CompareMode::kSignals) return true;
  // Bits outside every signal differ (padding): report the bytes.
  difference = {"(bytes outside the signals)", payload_hex(expected), payload_hex(got)};
  return false;
}

}  // namespace flyshift::replay
