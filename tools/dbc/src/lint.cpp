#include "flyshift/dbc/lint.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>
#include <vector>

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

bool is_multiplexed(const Signal& signal) {
  return signal.multiplex_role == MultiplexRole::multiplexed ||
         signal.multiplex_role == MultiplexRole::multiplexed_multiplexor;
}

// A necessary condition for a signal to be present: `multiplexor` has a value in `ranges`.
struct PresenceCondition {
  std::string multiplexor;
  std::vector<MultiplexRange> ranges;
};

// Every condition a signal's presence implies, along the whole multiplexor cascade (the
// conditions of its multiplexors, of theirs, ...), with the rules signal_is_present()
// decodes by: SG_MUL_VAL_ when given, else the message's plain multiplexor (M).
void collect_conditions(const Message& message, const Signal& signal,
                        std::set<std::string>& visited, std::vector<PresenceCondition>& out) {
  if (!visited.insert(signal.name).second) return;  // a cycle in someone else's file
  std::vector<PresenceCondition> own;
  if (!signal.extended_multiplexing.empty()) {
    for (const auto& entry : signal.extended_multiplexing)
      own.push_back({entry.multiplexor, entry.ranges});
  } else if (is_multiplexed(signal)) {
    const auto found = std::find_if(
        message.signals.begin(), message.signals.end(),
        [](const Signal& s) { return s.multiplex_role == MultiplexRole::multiplexor; });
    if (found != message.signals.end()) {
      own.push_back({found->name, {{signal.multiplex_value, signal.multiplex_value}}});
    }
  }
  for (const auto& condition : own) {
    if (const Signal* multiplexor = message.find_signal(condition.multiplexor)) {
      collect_conditions(message, *multiplexor, visited, out);
    }
    out.push_back(condition);
  }
}

std::vector<PresenceCondition> presence_conditions(const Message& message, const Signal& signal) {
  std::set<std::string> visited;
  std::vector<PresenceCondition> out;
  collect_conditions(message, signal, visited, out);
  return out;
}

bool ranges_overlap(const std::vector<MultiplexRange>& a, const std::vector<MultiplexRange>& b) {
  return std::any_of(a.begin(), a.end(), [&](const MultiplexRange& ra) {
    return std::any_of(b.begin(), b.end(), [&](const MultiplexRange& rb) {
      return ra.low <= rb.high && rb.low <= ra.high;
    });
  });
}

// Two signals can appear in the same frame unless some multiplexor on their cascades must
// take disjoint values for them (S5 under S0 = 1 excludes S2 under S1 = 0 when S1 itself
// needs S0 = 0).
bool can_coexist(const std::vector<PresenceCondition>& a, const std::vector<PresenceCondition>& b) {
  for (const auto& condition_a : a) {
    for (const auto& condition_b : b) {
      if (condition_a.multiplexor == condition_b.multiplexor &&
          !ranges_overlap(condition_a.ranges, condition_b.ranges)) {
        return false;
      }
    }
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
    std::vector<std::vector<PresenceCondition>> conditions;
    conditions.reserve(message.signals.size());
    for (const Signal& signal : message.signals)
      conditions.push_back(presence_conditions(message, signal));
    for (std::size_t i = 0; i < message.signals.size(); ++i) {
      const Signal& a = message.signals[i];
      if (signal_required_bytes(a) > message.length_bytes) continue;
      const auto bits_a = signal_bit_positions(a);
      const std::set<std::uint32_t> set_a(bits_a.begin(), bits_a.end());
      for (std::size_t j = i + 1; j < message.signals.size(); ++j) {
        const Signal& b = message.signals[j];
        if (signal_required_bytes(b) > message.length_bytes ||
            !can_coexist(conditions[i], conditions[j])) {
          continue;
        }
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
