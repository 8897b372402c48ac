#include "flyshift/dbc/lint.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>

#include "flyshift/dbc/signal_codec.hpp"

namespace flyshift::dbc {
namespace {

void add(std::vector<Diagnostic>& out, Severity severity, const SourceLocation& location,
         std::string code, std::string message) {
  out.push_back({severity, location, std::move(code), std::move(message)});
}

std::string quoted(const Message& message, const Signal& signal) {
  return "'" + message.name + "." + signal.name + "'";
}

// Two signals can appear in the same frame unless simple multiplexing separates them.
bool can_coexist(const Signal& a, const Signal& b) {
  const auto is_muxed = [](const Signal& s) {
    return s.multiplex_role == MultiplexRole::multiplexed ||
           s.multiplex_role == MultiplexRole::multiplexed_multiplexor;
  };
  if (!is_muxed(a) || !is_muxed(b)) return true;
  if (a.extended_multiplexing.empty() && b.extended_multiplexing.empty()) {
    return a.multiplex_value == b.multiplex_value;
  }
  // Extended: exclusive when both hang off one multiplexor with disjoint ranges.
  for (const auto& entry_a : a.extended_multiplexing) {
    for (const auto& entry_b : b.extended_multiplexing) {
      if (entry_a.multiplexor != entry_b.multiplexor) continue;
      const bool overlapping =
          std::any_of(entry_a.ranges.begin(), entry_a.ranges.end(), [&](const MultiplexRange& ra) {
            return std::any_of(
                entry_b.ranges.begin(), entry_b.ranges.end(),
                [&](const MultiplexRange& rb) { return ra.low <= rb.high && rb.low <= ra.high; });
          });
      if (!overlapping) return false;
    }
  }
  if (a.extended_multiplexing.empty() || b.extended_multiplexing.empty()) {
    return a.multiplex_value == b.multiplex_value;
  }
  return true;
}

bool is_valid_frame_length(std::uint32_t length, bool is_fd) {
  if (length <= 8) return true;
  constexpr std::array<std::uint32_t, 7> kFdLengths = {12, 16, 20, 24, 32, 48, 64};
  return is_fd && std::find(kFdLengths.begin(), kFdLengths.end(), length) != kFdLengths.end();
}

void lint_signal(const Database& database, const Message& message, const Signal& signal,
                 std::vector<Diagnostic>& out) {
  if (signal_required_bytes(signal) > message.length_bytes) {
    add(out, Severity::error, signal.location, "signal-beyond-length",
        "signal " + quoted(message, signal) + " needs " +
            std::to_string(signal_required_bytes(signal)) + " bytes; the message has " +
            std::to_string(message.length_bytes));
  }
  if ((signal.value_type == ValueType::ieee_float && signal.bit_length != 32) ||
      (signal.value_type == ValueType::ieee_double && signal.bit_length != 64)) {
    add(out, Severity::error, signal.location, "float-length",
        "IEEE signal " + quoted(message, signal) + " is " + std::to_string(signal.bit_length) +
            " bits long");
  }
  if (signal.value_type == ValueType::integer && signal.has_physical_range()) {
    const double a = raw_minimum(signal) * signal.factor + signal.offset;
    const double b = raw_maximum(signal) * signal.factor + signal.offset;
    const double low = std::min(a, b);
    const double high = std::max(a, b);
    // Half a resolution step of slack: min/max are often written rounded.
    const double slack = std::abs(signal.factor) * 0.5;
    if (signal.minimum < low - slack || signal.maximum > high + slack) {
      add(out, Severity::warning, signal.location, "range-beyond-raw",
          "signal " + quoted(message, signal) + " range [" + std::to_string(signal.minimum) + ", " +
              std::to_string(signal.maximum) + "] exceeds what its raw bits express [" +
              std::to_string(low) + ", " + std::to_string(high) + "]");
    }
  }
  for (const auto& entry : signal.value_descriptions) {
    if (static_cast<double>(entry.value) < raw_minimum(signal) ||
        static_cast<double>(entry.value) > raw_maximum(signal)) {
      add(out, Severity::warning, signal.location, "value-outside-raw",
          "value " + std::to_string(entry.value) + " (\"" + entry.label + "\") of signal " +
              quoted(message, signal) + " does not fit its " + std::to_string(signal.bit_length) +
              " bits");
    }
  }
  const auto role = database.signal_attribute_text(signal, "E2ESignalRole");
  const bool has_e2e_role = role && *role != "None";
  if (signal.value_descriptions.empty() && signal.value_type == ValueType::integer &&
      signal.bit_length >= 2 && signal.bit_length <= 8 && signal.factor == 1.0 &&
      signal.offset == 0.0 && signal.unit.empty() && !has_e2e_role &&
      signal.multiplex_role != MultiplexRole::multiplexor) {
    add(out, Severity::warning, signal.location, "enum-without-values",
        "signal " + quoted(message, signal) +
            " looks like an enumeration (small, unitless, unscaled) but has no value table");
  }
}

}  // namespace

std::vector<Diagnostic> lint_database(const Database& database) {
  std::vector<Diagnostic> out;
  std::set<std::string> message_names;
  for (const Message& message : database.messages) {
    if (!message_names.insert(message.name).second) {
      add(out, Severity::error, message.location, "duplicate-message-name",
          "message name '" + message.name + "' used twice");
    }
    if (!is_valid_frame_length(message.length_bytes, database.is_fd(message))) {
      add(out, Severity::error, message.location, "fd-length",
          "message '" + message.name + "' has length " + std::to_string(message.length_bytes) +
              ", which no CAN frame can have");
    }
    if (message.signals.empty()) {
      add(out, Severity::note, message.location, "message-without-signals",
          "message '" + message.name + "' has no signals");
    }
    const auto cycle = database.message_attribute_number(message, "GenMsgCycleTime");
    if (!cycle || *cycle <= 0.0) {
      add(out, Severity::warning, message.location, "missing-cycle-time",
          "message '" + message.name + "' has no GenMsgCycleTime");
    }
    const bool has_multiplexor =
        std::any_of(message.signals.begin(), message.signals.end(), [](const Signal& s) {
          return s.multiplex_role == MultiplexRole::multiplexor ||
                 s.multiplex_role == MultiplexRole::multiplexed_multiplexor;
        });
    for (const Signal& signal : message.signals) {
      lint_signal(database, message, signal, out);
      if ((signal.multiplex_role == MultiplexRole::multiplexed ||
           signal.multiplex_role == MultiplexRole::multiplexed_multiplexor) &&
          !has_multiplexor) {
        add(out, Severity::error, signal.location, "mux-without-multiplexor",
            "signal " + quoted(message, signal) +
                " is multiplexed but the message has no multiplexor");
      }
    }
    // Overlap, limited to signals that fit (the others are already reported).
    for (std::size_t i = 0; i < message.signals.size(); ++i) {
      const Signal& a = message.signals[i];
      if (signal_required_bytes(a) > message.length_bytes) continue;
      const auto bits_a = signal_bit_positions(a);
      const std::set<std::uint32_t> set_a(bits_a.begin(), bits_a.end());
      for (std::size_t j = i + 1; j < message.signals.size(); ++j) {
        const Signal& b = message.signals[j];
        if (signal_required_bytes(b) > message.length_bytes || !can_coexist(a, b)) continue;
        const auto bits_b = signal_bit_positions(b);
        if (std::any_of(bits_b.begin(), bits_b.end(),
                        [&](std::uint32_t bit) { return set_a.contains(bit); })) {
          add(out, Severity::error, b.location, "signal-overlap",
              "signal " + quoted(message, b) + " overlaps " + quoted(message, a));
        }
      }
    }
    const auto profile = database.message_attribute_text(message, "E2EProfile");
    if (profile && *profile != "None") {
      bool has_counter = false;
      bool has_crc = false;
      for (const Signal& signal : message.signals) {
        const auto role = database.signal_attribute_text(signal, "E2ESignalRole");
        has_counter = has_counter || (role && *role == "AliveCounter");
        has_crc = has_crc || (role && *role == "CRC");
      }
      const auto data_id = database.message_attribute_number(message, "E2EDataID");
      if (!has_counter || !has_crc || !data_id || *data_id <= 0.0) {
        add(out, Severity::error, message.location, "e2e-signals",
            "message '" + message.name + "' is E2E protected (" + *profile +
                ") but lacks an AliveCounter or CRC role signal or an E2EDataID");
      }
    }
  }
  return out;
}

}  // namespace flyshift::dbc
