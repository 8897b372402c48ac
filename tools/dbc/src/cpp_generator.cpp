#include "flyshift/dbc/cpp_generator.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

#include "flyshift/dbc/signal_codec.hpp"

namespace flyshift::dbc {
namespace {

// A DBC bound as an int64, saturated: a [min|max] beyond int64 bounds nothing an int64
// raw value can hold, and casting it would be undefined (fuzz find: max 4.3e29); NaN is no
// bound.
std::int64_t saturated_int64(double value, std::int64_t if_nan) {
  constexpr double kTwoTo63 = 9223372036854775808.0;
  if (std::isnan(value)) return if_nan;
  if (value >= kTwoTo63) return std::numeric_limits<std::int64_t>::max();
  if (value < -kTwoTo63) return std::numeric_limits<std::int64_t>::min();
  return static_cast<std::int64_t>(value);
}

constexpr std::array<std::string_view, 97> kCppKeywords = {"alignas",
                                                           "alignof",
                                                           "and",
                                                           "and_eq",
                                                           "asm",
                                                           "auto",
                                                           "bitand",
                                                           "bitor",
                                                           "bool",
                                                           "break",
                                                           "case",
                                                           "catch",
                                                           "char",
                                                           "char8_t",
                                                           "char16_t",
                                                           "char32_t",
                                                           "class",
                                                           "compl",
                                                           "concept",
                                                           "const",
                                                           "consteval",
                                                           "constexpr",
                                                           "constinit",
                                                           "const_cast",
                                                           "continue",
                                                           "co_await",
                                                           "co_return",
                                                           "co_yield",
                                                           "decltype",
                                                           "default",
                                                           "delete",
                                                           "do",
                                                           "double",
                                                           "dynamic_cast",
                                                           "else",
                                                           "enum",
                                                           "explicit",
                                                           "export",
                                                           "extern",
                                                           "false",
                                                           "float",
                                                           "for",
                                                           "friend",
                                                           "goto",
                                                           "if",
                                                           "inline",
                                                           "int",
                                                           "long",
                                                           "mutable",
                                                           "namespace",
                                                           "new",
                                                           "noexcept",
                                                           "not",
                                                           "not_eq",
                                                           "nullptr",
                                                           "operator",
                                                           "or",
                                                           "or_eq",
                                                           "private",
                                                           "protected",
                                                           "public",
                                                           "register",
                                                           "reinterpret_cast",
                                                           "requires",
                                                           "return",
                                                           "short",
                                                           "signed",
                                                           "sizeof",
                                                           "static",
                                                           "static_assert",
                                                           "static_cast",
                                                           "struct",
                                                           "switch",
                                                           "template",
                                                           "this",
                                                           "thread_local",
                                                           "throw",
                                                           "true",
                                                           "try",
                                                           "typedef",
                                                           "typeid",
                                                           "typename",
                                                           "union",
                                                           "unsigned",
                                                           "using",
                                                           "virtual",
                                                           "void",
                                                           "volatile",
                                                           "wchar_t",
                                                           "while",
                                                           "xor",
                                                           "xor_eq",
                                                           "Raw",
                                                           "Physical",
                                                           "SignalIndex",
                                                           "NULL",
                                                           "EOF"};

// A C++ identifier for a DBC name or label: invalid characters become '_', a leading digit
// gets a prefix, keywords and reserved forms get a trailing '_'.
std::string identifier(std::string_view name, std::string_view prefix_for_digit = "v") {
  std::string out;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    out.push_back(ok ? c : '_');
  }
  if (out.empty()) out = "unnamed";
  if (out.front() >= '0' && out.front() <= '9') out = std::string(prefix_for_digit) + "_" + out;
  while (out.size() > 1 && out.front() == '_')
    out.erase(out.begin());  // _X and __ are reserved
  if (out == "_") out = "unnamed";
  std::string collapsed;
  for (const char c : out) {
    if (c == '_' && !collapsed.empty() && collapsed.back() == '_') continue;
    collapsed.push_back(c);
  }
  if (std::find(kCppKeywords.begin(), kCppKeywords.end(), collapsed) != kCppKeywords.end()) {
    collapsed += "_";
  }
  return collapsed;
}

std::string double_literal(double value) {
  std::array<char, 64> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.17g", value);
  std::string text(buffer.data());
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

std::string int_literal(std::int64_t value) {
  if (value == std::numeric_limits<std::int64_t>::min()) {
    return "(-9223372036854775807LL - 1)";
  }
  return std::to_string(value) + "LL";
}

std::string hex_literal(std::uint64_t value) {
  std::array<char, 32> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "0x%llXU", static_cast<unsigned long long>(value));
  return buffer.data();
}

enum class MemberKind : std::uint8_t { scaled, ieee, integer, boolean, enumeration };

struct SignalPlan {
  const Signal* signal = nullptr;
  std::size_t index = 0;
  std::string member;
  std::string enum_type;
  MemberKind kind = MemberKind::integer;
  std::string raw_type;
  std::int64_t start_raw = 0;
  double start_value = 0.0;  // GenSigStartValue as written (IEEE signals: the raw float)
  bool is_multiplexor = false;
};

std::string raw_integer_type(const Signal& signal) {
  if (signal.value_type == ValueType::ieee_float) return "std::uint32_t";
  if (signal.value_type == ValueType::ieee_double) return "std::uint64_t";
  const std::uint32_t bits = signal.bit_length;
  const std::uint32_t width = bits <= 8 ? 8 : bits <= 16 ? 16 : bits <= 32 ? 32 : 64;
  return std::string(signal.is_signed ? "std::int" : "std::uint") + std::to_string(width) + "_t";
}

// The bit pattern of `value` as the signal's IEEE type (float or double).
std::uint64_t ieee_bits(const Signal& signal, double value) {
  if (signal.value_type == ValueType::ieee_float) {
    const auto limit = static_cast<double>(std::numeric_limits<float>::max());
    return std::bit_cast<std::uint32_t>(static_cast<float>(std::clamp(value, -limit, limit)));
  }
  return std::bit_cast<std::uint64_t>(value);
}

// Unsigned 64-bit raw values do not all fit the int64 the other integer paths use.
bool is_unsigned64(const Signal& signal) {
  return !signal.is_signed && signal.bit_length == 64 && signal.value_type == ValueType::integer;
}

bool is_integer_valued(const Signal& signal) {
  return signal.value_type == ValueType::integer && signal.factor == 1.0 && signal.offset == 0.0;
}

// One contiguous piece of a signal within one byte.
struct BitChunk {
  std::uint32_t byte = 0;
  std::uint32_t shift_in_byte = 0;
  std::uint32_t width = 0;
  std::uint32_t shift_in_value = 0;
};

std::vector<BitChunk> chunks_of(const Signal& signal) {
  std::vector<BitChunk> chunks;
  std::uint32_t remaining = signal.bit_length;
  if (signal.byte_order == ByteOrder::little_endian) {
    std::uint32_t position = signal.start_bit;
    std::uint32_t value_shift = 0;
    while (remaining > 0) {
      const std::uint32_t bit = position % 8;
      const std::uint32_t take = std::min(8 - bit, remaining);
      chunks.push_back({position / 8, bit, take, value_shift});
      value_shift += take;
      position += take;
      remaining -= take;
    }
    return chunks;
  }
  std::uint32_t byte = signal.start_bit / 8;
  std::uint32_t top_bit = signal.start_bit % 8;
  while (remaining > 0) {
    const std::uint32_t take = std::min(top_bit + 1, remaining);
    chunks.push_back({byte, top_bit + 1 - take, take, remaining - take});
    remaining -= take;
    ++byte;
    top_bit = 7;
  }
  return chunks;
}

class Generator {
 public:
  Generator(const Database& database, const GeneratorOptions& options)
      : database_(database), options_(options) {}

  GeneratedHeader run() {
    banner();
    for (const Message& message : database_.messages) {
      if (message.name == "VECTOR__INDEPENDENT_SIG_MSG") continue;  // a container, not a frame
      message_struct(message);
    }
    message_table();
    out_ << "}  // namespace " << options_.namespace_name << "\n";
    GeneratedHeader header;
    header.text = out_.str();
    header.diagnostics = std::move(diagnostics_);
    header.ok = !has_errors(header.diagnostics);
    return header;
  }

 private:
  void error(const SourceLocation& location, const std::string& message) {
    diagnostics_.push_back({Severity::error, location, "generate", message});
  }

  void banner() {
    out_ << "// Generated by flyshift-dbc from " << options_.source_name
         << ". Do not edit: CMake regenerates it.\n"
         << "// Policy (rounding, saturation, lengths, E2E): flyshift/can/codec_support.hpp.\n"
         << "// NOLINTBEGIN(readability-identifier-naming): names follow the DBC.\n"
         << "#pragma once\n\n"
         << "#include <array>\n#include <bit>\n#include <cstddef>\n#include <cstdint>\n"
         << "#include <span>\n#include <string_view>\n\n"
         << "#include \"flyshift/can/codec_support.hpp\"\n\n"
         << "namespace " << options_.namespace_name << " {\n\n";
  }

  std::vector<SignalPlan> plan(const Message& message) {
    std::vector<SignalPlan> plans;
    std::set<std::string> used;
    for (std::size_t k = 0; k < message.signals.size(); ++k) {
      const Signal& signal = message.signals[k];
      SignalPlan p;
      p.signal = &signal;
      p.index = k;
      p.member = identifier(signal.name);
      while (!used.insert(p.member).second)
        p.member += "_";
      p.raw_type = raw_integer_type(signal);
      p.is_multiplexor = signal.multiplex_role == MultiplexRole::multiplexor;
      if (signal.value_type != ValueType::integer) {
        p.kind = MemberKind::ieee;
      } else if (!is_integer_valued(signal)) {
        p.kind = MemberKind::scaled;
      } else if (!signal.value_descriptions.empty()) {
        p.kind = MemberKind::enumeration;
        p.enum_type = p.member + "Value";
      } else if (signal.bit_length == 1 && !signal.is_signed) {
        p.kind = MemberKind::boolean;
      } else {
        p.kind = MemberKind::integer;
      }
      if (const auto start = database_.signal_attribute_number(signal, "GenSigStartValue")) {
        p.start_value = *start;
        p.start_raw = static_cast<std::int64_t>(std::llround(*start));
      }
      const auto low = static_cast<std::int64_t>(raw_minimum(signal));
      const auto high = signal.bit_length >= 63 ? std::numeric_limits<std::int64_t>::max()
                                                : static_cast<std::int64_t>(raw_maximum(signal));
      if (p.kind != MemberKind::ieee) p.start_raw = std::clamp(p.start_raw, low, high);
      plans.push_back(std::move(p));
    }
    return plans;
  }

  [[nodiscard]] std::string physical_type(const SignalPlan& p) const {
    switch (p.kind) {
      case MemberKind::scaled:
      case MemberKind::ieee:
        return "Scalar";
      case MemberKind::enumeration:
        return p.enum_type;
      case MemberKind::boolean:
        return "bool";
      case MemberKind::integer:
        return p.raw_type;
    }
    return "Scalar";
  }

  void message_struct(const Message& message) {
    for (const Signal& signal : message.signals) {
      if (!signal.extended_multiplexing.empty() ||
          signal.multiplex_role == MultiplexRole::multiplexed_multiplexor) {
        error(signal.location,
              "message '" + message.name +
                  "' uses extended multiplexing, which the generator does not support");
        return;
      }
      if (signal_required_bytes(signal) > message.length_bytes) {
        error(signal.location,
              "signal '" + message.name + "." + signal.name + "' does not fit its message");
        return;
      }
      if ((signal.value_type == ValueType::ieee_float && signal.bit_length != 32) ||
          (signal.value_type == ValueType::ieee_double && signal.bit_length != 64)) {
        error(signal.location, "IEEE signal '" + signal.name + "' has the wrong length");
        return;
      }
    }
    const std::string name = identifier(message.name);
    const auto plans = plan(message);
    const auto cycle = database_.message_attribute_number(message, "GenMsgCycleTime");
    const auto profile = database_.message_attribute_text(message, "E2EProfile");
    const bool has_e2e = profile && *profile != "None";

    if (!message.comment.empty()) out_ << "// " << one_line(message.comment) << "\n";
    out_ << "struct " << name << " {\n";
    // The support types by name, whatever namespace the header is generated into.
    out_ << "  using CodecResult = ::flyshift::can::CodecResult;\n"
         << "  using CodecStatus = ::flyshift::can::CodecStatus;\n"
         << "  template <typename S>\n  using ScalarTraits = ::flyshift::can::ScalarTraits<S>;\n";
    out_ << "  static constexpr std::string_view kName = \"" << message.name << "\";\n";
    out_ << "  static constexpr std::uint32_t kFrameId = " << hex_literal(message.id) << ";\n";
    out_ << "  static constexpr bool kIsExtended = " << (message.is_extended ? "true" : "false")
         << ";\n";
    out_ << "  static constexpr bool kIsFd = " << (database_.is_fd(message) ? "true" : "false")
         << ";\n";
    out_ << "  static constexpr std::size_t kLengthBytes = " << message.length_bytes << "U;\n";
    out_ << "  // 0: the DBC gives no cycle time (event-driven).\n";
    out_ << "  static constexpr std::uint32_t kCycleTime_ms = "
         << (cycle ? static_cast<std::uint64_t>(std::llround(*cycle)) : 0U) << "U;\n";
    out_ << "  static constexpr std::size_t kSignalCount = " << plans.size() << "U;\n";

    out_ << "\n  enum class SignalIndex : std::uint16_t {";
    for (const auto& p : plans)
      out_ << (p.index == 0 ? " " : ", ") << p.member << " = " << p.index;
    out_ << " };\n";
    out_ << "  static constexpr std::uint64_t signal_bit(SignalIndex index) noexcept {\n"
         << "    return ::flyshift::can::detail::signal_bit(static_cast<std::size_t>(index));\n"
         << "  }\n";

    for (const auto& p : plans) {
      if (p.kind == MemberKind::enumeration) enum_type(p);
    }

    out_ << "\n  struct Raw {\n";
    for (const auto& p : plans) {
      out_ << "    " << p.raw_type << " " << p.member << " = " << raw_start_literal(p) << ";";
      if (!p.signal->unit.empty()) out_ << "  // " << p.signal->unit << " (physical)";
      out_ << "\n";
    }
    out_ << "  };\n";

    out_ << "\n  template <typename Scalar = double>\n  struct Physical {\n";
    for (const auto& p : plans) {
      out_ << "    " << physical_type(p) << " " << p.member << " = " << physical_start(p) << ";";
      if (!p.signal->unit.empty()) out_ << "  // " << p.signal->unit;
      out_ << "\n";
    }
    out_ << "  };\n";

    pack_raw(message, plans);
    unpack_raw(message, plans);
    encode(plans);
    decode(plans);
    out_ << "\n  template <typename Scalar>\n"
         << "  [[nodiscard]] static constexpr CodecResult pack(const Physical<Scalar>& physical,\n"
         << "                                                  std::span<std::uint8_t> payload) "
            "noexcept {\n"
         << "    if (payload.size() != kLengthBytes) return {CodecStatus::wrong_length, 0U};\n"
         << "    Raw raw{};\n"
         << "    CodecResult result = encode(physical, raw);\n"
         << "    result.merge(pack(raw, payload));\n"
         << "    return result;\n  }\n";
    out_ << "\n  template <typename Scalar>\n"
         << "  [[nodiscard]] static constexpr CodecResult unpack(std::span<const std::uint8_t> "
            "payload,\n"
         << "                                                    Physical<Scalar>& physical) "
            "noexcept {\n"
         << "    Raw raw{};\n"
         << "    CodecResult result = unpack(payload, raw);\n"
         << "    if (!result.frame_done()) return result;\n"
         << "    result.merge(decode(raw, physical));\n"
         << "    return result;\n  }\n";
    if (has_e2e) e2e(message, plans);
    out_ << "};\n\n";
  }

  static std::string one_line(const std::string& text) {
    std::string out;
    for (const char c : text)
      out.push_back(c == '\n' || c == '\r' ? ' ' : c);
    return out;
  }

  void enum_type(const SignalPlan& p) {
    out_ << "\n  enum class " << p.enum_type << " : " << p.raw_type << " {\n";
    std::set<std::string> used;
    std::vector<ValueDescription> sorted = p.signal->value_descriptions;
    std::stable_sort(
        sorted.begin(), sorted.end(),
        [](const ValueDescription& a, const ValueDescription& b) { return a.value < b.value; });
    std::set<std::int64_t> seen_values;
    for (const auto& entry : sorted) {
      if (!seen_values.insert(entry.value).second) continue;
      if (static_cast<double>(entry.value) < raw_minimum(*p.signal) ||
          static_cast<double>(entry.value) > raw_maximum(*p.signal)) {
        continue;  // cannot be sent; the linter reports it
      }
      std::string enumerator = identifier(entry.label);
      while (!used.insert(enumerator).second)
        enumerator += "_";
      out_ << "    " << enumerator << " = " << entry.value << ",\n";
    }
    out_ << "  };\n";
  }

  static std::string raw_start_literal(const SignalPlan& p) {
    if (p.kind == MemberKind::ieee) return hex_literal(ieee_bits(*p.signal, p.start_value));
    if (p.signal->is_signed) return std::to_string(p.start_raw);
    return std::to_string(p.start_raw) + "U";
  }

  static std::string physical_start(const SignalPlan& p) {
    const Signal& s = *p.signal;
    switch (p.kind) {
      case MemberKind::scaled:
        return "ScalarTraits<Scalar>::from_double(" +
               double_literal(static_cast<double>(p.start_raw) * s.factor + s.offset) + ")";
      case MemberKind::ieee:
        return "ScalarTraits<Scalar>::from_double(" +
               double_literal(p.start_value * s.factor + s.offset) + ")";
      case MemberKind::enumeration:
        return "static_cast<" + p.enum_type + ">(" + raw_start_literal(p) + ")";
      case MemberKind::boolean:
        return p.start_raw != 0 ? "true" : "false";
      case MemberKind::integer:
        return raw_start_literal(p);
    }
    return "{}";
  }

  // The raw integer range of the signal, narrowed to the DBC's [min, max] for integer kinds.
  static std::pair<std::int64_t, std::int64_t> integer_limits(const SignalPlan& p) {
    const Signal& s = *p.signal;
    auto low = static_cast<std::int64_t>(raw_minimum(s));
    auto high = s.bit_length >= 63 ? std::numeric_limits<std::int64_t>::max()
                                   : static_cast<std::int64_t>(raw_maximum(s));
    if (p.kind == MemberKind::integer && s.has_physical_range()) {
      low = std::max(low, saturated_int64(std::ceil(s.minimum), low));
      high = std::min(high, saturated_int64(std::floor(s.maximum), high));
      if (high < low) high = low;
    }
    return {low, high};
  }

  // integer_limits() for unsigned 64-bit signals, whose raw values reach 2^64 - 1.
  static std::pair<std::uint64_t, std::uint64_t> unsigned64_limits(const SignalPlan& p) {
    const Signal& s = *p.signal;
    std::uint64_t low = 0;
    std::uint64_t high = std::numeric_limits<std::uint64_t>::max();
    if (p.kind == MemberKind::integer && s.has_physical_range()) {
      constexpr double kTwoTo64 = 18446744073709551616.0;
      const double minimum = std::ceil(s.minimum);
      const double maximum = std::floor(s.maximum);
      if (minimum > 0.0) low = minimum >= kTwoTo64 ? high : static_cast<std::uint64_t>(minimum);
      if (maximum < kTwoTo64) high = maximum <= 0.0 ? 0U : static_cast<std::uint64_t>(maximum);
      if (high < low) high = low;
    }
    return {low, high};
  }

  // Multiplexed signals are packed and unpacked only when the multiplexor selects them.
  static std::string mux_condition(const std::vector<SignalPlan>& plans, const SignalPlan& p,
                                   const std::string& raw_name) {
    if (p.signal->multiplex_role != MultiplexRole::multiplexed) return {};
    const auto mux = std::find_if(plans.begin(), plans.end(),
                                  [](const SignalPlan& q) { return q.is_multiplexor; });
    if (mux == plans.end()) return "false";
    return "static_cast<std::uint64_t>(" + raw_name + "." + mux->member +
           ") == " + std::to_string(p.signal->multiplex_value) + "U";
  }

  void pack_raw(const Message& message, const std::vector<SignalPlan>& plans) {
    (void)message;
    out_ << "\n  // Writes every byte of the payload (unused bits 0).\n"
         << "  [[nodiscard]] static constexpr CodecResult pack(const Raw& raw,\n"
         << "                                                  std::span<std::uint8_t> payload) "
            "noexcept {\n"
         << "    if (payload.size() != kLengthBytes) return {CodecStatus::wrong_length, 0U};\n"
         << "    for (auto& byte : payload) byte = 0U;\n";
    for (const auto& p : plans) {
      const std::string condition = mux_condition(plans, p, "raw");
      const std::string indent = condition.empty() ? "    " : "      ";
      if (!condition.empty()) out_ << "    if (" << condition << ") {\n";
      const std::uint64_t mask = p.signal->bit_length >= 64
                                     ? ~std::uint64_t{0}
                                     : (std::uint64_t{1} << p.signal->bit_length) - 1U;
      out_ << indent << "{\n";
      if (p.signal->is_signed && p.kind != MemberKind::ieee) {
        out_ << indent
             << "  const std::uint64_t bits = "
                "static_cast<std::uint64_t>(static_cast<std::int64_t>(raw."
             << p.member << ")) & " << hex_literal(mask) << "LL;\n";
      } else {
        out_ << indent << "  const std::uint64_t bits = static_cast<std::uint64_t>(raw." << p.member
             << ") & " << hex_literal(mask) << "LL;\n";
      }
      for (const auto& c : chunks_of(*p.signal)) {
        out_ << indent << "  payload[" << c.byte << "U] = static_cast<std::uint8_t>(payload["
             << c.byte << "U] | ((bits >> " << c.shift_in_value << "U) & "
             << hex_literal((1U << c.width) - 1U) << ") << " << c.shift_in_byte << "U);\n";
      }
      out_ << indent << "}\n";
      if (!condition.empty()) out_ << "    }\n";
    }
    out_ << "    return {};\n  }\n";
  }

  void unpack_raw(const Message& message, const std::vector<SignalPlan>& plans) {
    (void)message;
    out_ << "\n  // Signals the multiplexor does not select keep their start values.\n"
         << "  [[nodiscard]] static constexpr CodecResult unpack(std::span<const std::uint8_t> "
            "payload,\n"
         << "                                                    Raw& raw) noexcept {\n"
         << "    if (payload.size() != kLengthBytes) return {CodecStatus::wrong_length, 0U};\n"
         << "    raw = Raw{};\n";
    // The multiplexor first, so conditions can read it.
    std::vector<const SignalPlan*> order;
    for (const auto& p : plans) {
      if (p.is_multiplexor) order.push_back(&p);
    }
    for (const auto& p : plans) {
      if (!p.is_multiplexor) order.push_back(&p);
    }
    for (const SignalPlan* pp : order) {
      const SignalPlan& p = *pp;
      const std::string condition = mux_condition(plans, p, "raw");
      const std::string indent = condition.empty() ? "    " : "      ";
      if (!condition.empty()) out_ << "    if (" << condition << ") {\n";
      out_ << indent << "{\n" << indent << "  std::uint64_t bits = 0U;\n";
      for (const auto& c : chunks_of(*p.signal)) {
        out_ << indent << "  bits |= ((static_cast<std::uint64_t>(payload[" << c.byte << "U]) >> "
             << c.shift_in_byte << "U) & " << hex_literal((1U << c.width) - 1U) << ") << "
             << c.shift_in_value << "U;\n";
      }
      if (p.signal->is_signed && p.kind != MemberKind::ieee) {
        out_ << indent << "  raw." << p.member << " = static_cast<" << p.raw_type
             << ">(static_cast<std::int64_t>(::flyshift::can::detail::sign_extend(bits, "
             << p.signal->bit_length << "U)));\n";
      } else {
        out_ << indent << "  raw." << p.member << " = static_cast<" << p.raw_type << ">(bits);\n";
      }
      out_ << indent << "}\n";
      if (!condition.empty()) out_ << "    }\n";
    }
    out_ << "    return {};\n  }\n";
  }

  void scaled_constants(const SignalPlan& p) {
    const Signal& s = *p.signal;
    double low = raw_minimum(s) * s.factor + s.offset;
    double high = raw_maximum(s) * s.factor + s.offset;
    if (low > high) std::swap(low, high);
    if (s.has_physical_range()) {
      low = std::max(low, s.minimum);
      high = std::min(high, s.maximum);
    }
    const auto raw_low = static_cast<std::int64_t>(raw_minimum(s));
    const auto raw_high = s.bit_length >= 63 ? std::numeric_limits<std::int64_t>::max()
                                             : static_cast<std::int64_t>(raw_maximum(s));
    out_ << "      constexpr ::flyshift::can::detail::ScaledSignal<Scalar> kLimits{"
         << "Traits::from_double(" << double_literal(low) << "), Traits::from_double("
         << double_literal(high) << "), Traits::from_double(" << double_literal(s.factor)
         << "), Traits::from_double(" << double_literal(s.offset) << "), " << int_literal(raw_low)
         << ", " << int_literal(raw_high) << ", " << int_literal(p.start_raw) << "};\n";
  }

  // IEEE signals under the same policy as the others: not finite -> the start value;
  // beyond [min, max] (when the DBC gives one) or beyond the IEEE type -> saturated.
  void ieee_encode(const SignalPlan& p) {
    const Signal& s = *p.signal;
    const bool single = s.value_type == ValueType::ieee_float;
    const std::string ieee = single ? "float" : "double";
    const double limit = single ? static_cast<double>(std::numeric_limits<float>::max())
                                : std::numeric_limits<double>::max();
    out_ << "      Scalar value = physical." << p.member << ";\n"
         << "      if (!Traits::is_finite(value)) {\n"
         << "        result.flag(CodecStatus::not_finite, kBit);\n"
         << "        raw." << p.member << " = " << raw_start_literal(p) << ";\n"
         << "      } else {\n";
    if (s.has_physical_range()) {
      out_ << "        if (value < Traits::from_double(" << double_literal(s.minimum) << ")) {\n"
           << "          value = Traits::from_double(" << double_literal(s.minimum) << ");\n"
           << "          result.flag(CodecStatus::saturated, kBit);\n"
           << "        } else if (value > Traits::from_double(" << double_literal(s.maximum)
           << ")) {\n"
           << "          value = Traits::from_double(" << double_literal(s.maximum) << ");\n"
           << "          result.flag(CodecStatus::saturated, kBit);\n        }\n";
    }
    out_ << "        double scaled = static_cast<double>((value - Traits::from_double("
         << double_literal(s.offset) << ")) / Traits::from_double(" << double_literal(s.factor)
         << "));\n"
         << "        if (scaled < -" << double_literal(limit) << ") {\n"
         << "          scaled = -" << double_literal(limit) << ";\n"
         << "          result.flag(CodecStatus::saturated, kBit);\n"
         << "        } else if (scaled > " << double_literal(limit) << ") {\n"
         << "          scaled = " << double_literal(limit) << ";\n"
         << "          result.flag(CodecStatus::saturated, kBit);\n        }\n"
         << "        raw." << p.member << " = std::bit_cast<" << p.raw_type << ">(static_cast<"
         << ieee << ">(scaled));\n      }\n";
  }

  void encode(const std::vector<SignalPlan>& plans) {
    out_
        << "\n  // Physical -> raw: rounds to nearest, saturates to [min, max] and reports it.\n"
        << "  template <typename Scalar>\n"
        << "  [[nodiscard]] static constexpr CodecResult encode(const Physical<Scalar>& physical,\n"
        << "                                                    Raw& raw) noexcept {\n"
        << "    using Traits = ScalarTraits<Scalar>;\n"
        << "    static_cast<void>(sizeof(Traits));\n"
        << "    CodecResult result{};\n";
    for (const auto& p : plans) {
      const Signal& s = *p.signal;
      out_ << "    {\n      constexpr std::uint64_t kBit = signal_bit(SignalIndex::" << p.member
           << ");\n";
      switch (p.kind) {
        case MemberKind::scaled:
          scaled_constants(p);
          out_ << "      raw." << p.member << " = static_cast<" << p.raw_type
               << ">(kLimits.encode(physical." << p.member << ", kBit, result));\n";
          break;
        case MemberKind::ieee:
          ieee_encode(p);
          break;
        case MemberKind::enumeration:
        case MemberKind::boolean:
        case MemberKind::integer: {
          if (is_unsigned64(s)) {
            const auto [low, high] = unsigned64_limits(p);
            out_ << "      constexpr ::flyshift::can::detail::UnsignedSignal kLimits{"
                 << std::to_string(low) << "ULL, " << std::to_string(high) << "ULL};\n";
            out_ << "      raw." << p.member
                 << " = kLimits.encode(static_cast<std::uint64_t>(physical." << p.member
                 << "), kBit, result);\n";
            break;
          }
          const auto [low, high] = integer_limits(p);
          out_ << "      constexpr ::flyshift::can::detail::IntegerSignal kLimits{"
               << int_literal(low) << ", " << int_literal(high) << "};\n";
          out_ << "      raw." << p.member << " = static_cast<" << p.raw_type
               << ">(kLimits.encode(static_cast<std::int64_t>(physical." << p.member
               << "), kBit, result));\n";
          break;
        }
      }
      out_ << "    }\n";
    }
    out_ << "    return result;\n  }\n";
  }

  void decode(const std::vector<SignalPlan>& plans) {
    out_ << "\n  // Raw -> physical; values outside [min, max] are kept and flagged out_of_range.\n"
         << "  template <typename Scalar>\n"
         << "  [[nodiscard]] static constexpr CodecResult decode(const Raw& raw,\n"
         << "                                                    Physical<Scalar>& physical) "
            "noexcept {\n"
         << "    using Traits = ScalarTraits<Scalar>;\n"
         << "    static_cast<void>(sizeof(Traits));\n"
         << "    CodecResult result{};\n";
    for (const auto& p : plans) {
      const Signal& s = *p.signal;
      out_ << "    {\n      constexpr std::uint64_t kBit = signal_bit(SignalIndex::" << p.member
           << ");\n";
      switch (p.kind) {
        case MemberKind::scaled:
          scaled_constants(p);
          if (is_unsigned64(s)) {
            out_ << "      physical." << p.member << " = kLimits.decode_unsigned64(raw." << p.member
                 << ", kBit, result);\n";
          } else {
            out_ << "      physical." << p.member
                 << " = kLimits.decode(static_cast<std::int64_t>(raw." << p.member
                 << "), kBit, result);\n";
          }
          break;
        case MemberKind::ieee: {
          const std::string ieee = s.value_type == ValueType::ieee_float ? "float" : "double";
          out_ << "      physical." << p.member << " = static_cast<Scalar>(std::bit_cast<" << ieee
               << ">(raw." << p.member << ")) * Traits::from_double(" << double_literal(s.factor)
               << ") + Traits::from_double(" << double_literal(s.offset) << ");\n";
          if (s.has_physical_range()) {
            out_ << "      if (!Traits::is_finite(physical." << p.member << ") || physical."
                 << p.member << " < Traits::from_double(" << double_literal(s.minimum)
                 << ") || physical." << p.member << " > Traits::from_double("
                 << double_literal(s.maximum) << ")) {\n"
                 << "        result.flag(CodecStatus::out_of_range, kBit);\n      }\n";
          } else {
            out_ << "      static_cast<void>(kBit);\n";
          }
          break;
        }
        case MemberKind::enumeration:
        case MemberKind::boolean:
        case MemberKind::integer: {
          if (is_unsigned64(s)) {
            const auto [low, high] = unsigned64_limits(p);
            out_ << "      constexpr ::flyshift::can::detail::UnsignedSignal kLimits{"
                 << std::to_string(low) << "ULL, " << std::to_string(high) << "ULL};\n"
                 << "      kLimits.check(raw." << p.member << ", kBit, result);\n";
          } else {
            const auto [low, high] = integer_limits(p);
            out_ << "      constexpr ::flyshift::can::detail::IntegerSignal kLimits{"
                 << int_literal(low) << ", " << int_literal(high) << "};\n"
                 << "      kLimits.check(static_cast<std::int64_t>(raw." << p.member
                 << "), kBit, result);\n";
          }
          if (p.kind == MemberKind::boolean) {
            out_ << "      physical." << p.member << " = raw." << p.member << " != 0U;\n";
          } else if (p.kind == MemberKind::enumeration) {
            out_ << "      physical." << p.member << " = static_cast<" << p.enum_type << ">(raw."
                 << p.member << ");\n";
          } else {
            out_ << "      physical." << p.member << " = raw." << p.member << ";\n";
          }
          break;
        }
      }
      out_ << "    }\n";
    }
    out_ << "    return result;\n  }\n";
  }

  void e2e(const Message& message, const std::vector<SignalPlan>& plans) {
    const SignalPlan* counter = nullptr;
    const SignalPlan* crc = nullptr;
    for (const auto& p : plans) {
      const auto role = database_.signal_attribute_text(*p.signal, "E2ESignalRole");
      if (role && *role == "AliveCounter") counter = &p;
      if (role && *role == "CRC") crc = &p;
    }
    const auto data_id = database_.message_attribute_number(message, "E2EDataID");
    if (counter == nullptr || crc == nullptr || !data_id) {
      error(message.location,
            "message '" + message.name +
                "' is E2E protected but lacks AliveCounter/CRC signals or E2EDataID");
      return;
    }
    const Signal& c = *crc->signal;
    if (c.bit_length != 8 ||
        c.start_bit % 8 != (c.byte_order == ByteOrder::little_endian ? 0U : 7U)) {
      error(c.location, "E2E CRC signal of '" + message.name + "' must fill one byte");
      return;
    }
    if (counter->signal->bit_length != 4) {
      error(counter->signal->location,
            "E2E alive counter of '" + message.name + "' must be 4 bits");
      return;
    }
    const std::uint32_t crc_byte = c.start_bit / 8;
    out_ << "\n  // E2E profile 1 style (codec_support.hpp): data ID "
         << hex_literal(static_cast<std::uint64_t>(*data_id)) << ", CRC in byte " << crc_byte
         << ".\n"
         << "  static constexpr std::uint16_t kE2eDataId = "
         << hex_literal(static_cast<std::uint64_t>(*data_id)) << ";\n"
         << "  static constexpr std::size_t kE2eCrcByte = " << crc_byte << "U;\n"
         << "  [[nodiscard]] static constexpr std::uint8_t e2e_crc(std::span<const std::uint8_t> "
            "payload) noexcept {\n"
         << "    return ::flyshift::can::e2e_profile1_crc(kE2eDataId, payload, kE2eCrcByte);\n  }\n"
         << "  // Sets the alive counter and the CRC of a packed payload.\n"
         << "  [[nodiscard]] static constexpr CodecResult e2e_protect(std::span<std::uint8_t> "
            "payload,\n"
         << "                                                         std::uint8_t alive_counter) "
            "noexcept {\n"
         << "    if (payload.size() != kLengthBytes) return {CodecStatus::wrong_length, 0U};\n";
    for (const auto& ch : chunks_of(*counter->signal)) {
      const unsigned mask = ((1U << ch.width) - 1U) << ch.shift_in_byte;
      out_ << "    payload[" << ch.byte << "U] = static_cast<std::uint8_t>((payload[" << ch.byte
           << "U] & " << hex_literal(~mask & 0xFFU)
           << ") | (((static_cast<unsigned>(alive_counter) >> " << ch.shift_in_value << "U) & "
           << hex_literal((1U << ch.width) - 1U) << ") << " << ch.shift_in_byte << "U));\n";
    }
    out_ << "    payload[kE2eCrcByte] = e2e_crc(payload);\n"
         << "    return {};\n  }\n"
         << "  // True when the payload has the message's length and a matching CRC.\n"
         << "  [[nodiscard]] static constexpr bool e2e_crc_ok(std::span<const std::uint8_t> "
            "payload) noexcept {\n"
         << "    return payload.size() == kLengthBytes && payload[kE2eCrcByte] == "
            "e2e_crc(payload);\n  }\n";
  }

  void message_table() {
    out_ << "// Every message of the file, for dispatch and supervision tables.\n"
         << "inline constexpr std::array<::flyshift::can::MessageInfo, " << count_messages()
         << "U> kMessages = {{\n";
    for (const Message& message : database_.messages) {
      if (message.name == "VECTOR__INDEPENDENT_SIG_MSG") continue;
      const std::string name = identifier(message.name);
      out_ << "    {" << name << "::kFrameId, " << name << "::kIsExtended, " << name
           << "::kLengthBytes, " << name << "::kCycleTime_ms},\n";
    }
    out_ << "}};\n";
    // The same messages as types, so that code can visit each one's codec (fuzzers, tests).
    out_ << "using MessageTypes = ::flyshift::can::MessageList<";
    bool first = true;
    for (const Message& message : database_.messages) {
      if (message.name == "VECTOR__INDEPENDENT_SIG_MSG") continue;
      out_ << (first ? "" : ", ") << identifier(message.name);
      first = false;
    }
    out_ << ">;\n// NOLINTEND(readability-identifier-naming)\n\n";
  }

  [[nodiscard]] std::size_t count_messages() const {
    return static_cast<std::size_t>(
        std::count_if(database_.messages.begin(), database_.messages.end(),
                      [](const Message& m) { return m.name != "VECTOR__INDEPENDENT_SIG_MSG"; }));
  }

  const Database& database_;
  const GeneratorOptions& options_;
  std::ostringstream out_;
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace

GeneratedHeader generate_cpp_header(const Database& database, const GeneratorOptions& options) {
  return Generator(database, options).run();
}

}  // namespace flyshift::dbc
