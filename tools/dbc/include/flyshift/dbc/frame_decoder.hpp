// Decodes frame payloads against a Database: id lookup, multiplexing, raw and physical
// values. Used by `flyshift-dbc decode` and by the cross-checks against canmatrix.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "flyshift/dbc/database.hpp"

namespace flyshift::dbc {

struct DecodedSignal {
  const Signal* signal = nullptr;
  std::uint64_t raw_bits = 0;
  double physical = 0.0;
  std::string_view label;  // the value table's text for the raw value, empty when none
};

class FrameDecoder {
 public:
  // `database` must outlive the decoder.
  explicit FrameDecoder(const Database& database);

  [[nodiscard]] const Message* find(std::uint32_t id, bool is_extended) const;

  // Appends the present signals that fit in `payload` to `out` (cleared first). Returns the
  // number of the message's present signals that did not fit (a short frame).
  std::size_t decode(const Message& message, std::span<const std::uint8_t> payload,
                     std::vector<DecodedSignal>& out) const;

 private:
  static std::uint64_t key(std::uint32_t id, bool is_extended) {
    return (static_cast<std::uint64_t>(is_extended) << 32U) | id;
  }
  std::unordered_map<std::uint64_t, const Message*> by_id_;
};

}  // namespace flyshift::dbc
