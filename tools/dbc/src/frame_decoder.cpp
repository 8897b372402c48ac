#include "flyshift/dbc/frame_decoder.hpp"

#include "flyshift/dbc/signal_codec.hpp"

namespace flyshift::dbc {

FrameDecoder::FrameDecoder(const Database& database) {
  for (const Message& message : database.messages) {
    by_id_.emplace(key(message.id, message.is_extended), &message);  // first definition wins
  }
}

const Message* FrameDecoder::find(std::uint32_t id, bool is_extended) const {
  const auto found = by_id_.find(key(id, is_extended));
  return found == by_id_.end() ? nullptr : found->second;
}

std::size_t FrameDecoder::decode(const Message& message, std::span<const std::uint8_t> payload,
                                 std::vector<DecodedSignal>& out) const {
  out.clear();
  std::size_t missing = 0;
  for (const Signal& signal : message.signals) {
    if (signal_required_bytes(signal) > payload.size()) {
      ++missing;
      continue;
    }
    if (!signal_is_present(message, signal, payload)) continue;
    DecodedSignal decoded;
    decoded.signal = &signal;
    decoded.raw_bits = extract_raw_bits(payload, signal);
    decoded.physical = raw_bits_to_physical(signal, decoded.raw_bits);
    if (!signal.value_descriptions.empty()) {
      const std::int64_t value = raw_bits_to_integer(signal, decoded.raw_bits);
      for (const auto& entry : signal.value_descriptions) {
        if (entry.value == value) {
          decoded.label = entry.label;
          break;
        }
      }
    }
    out.push_back(decoded);
  }
  return missing;
}

}  // namespace flyshift::dbc
