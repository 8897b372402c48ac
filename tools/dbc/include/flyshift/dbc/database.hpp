// The contents of a DBC file as plain data: what the parser produces and what the linter,
// the bus-load calculator, the decoder and the code generator consume.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace flyshift::dbc {

// Where something was written, so that later checks can point at it.
struct SourceLocation {
  std::uint32_t line = 0;    // 1-based; 0 when unknown
  std::uint32_t column = 0;  // 1-based, counted in bytes of the UTF-8 text
};

enum class ByteOrder : std::uint8_t {
  little_endian /* Intel, @1 */,
  big_endian /* Motorola, @0 */
};

// SIG_VALTYPE_: 0 integer, 1 IEEE single, 2 IEEE double.
enum class ValueType : std::uint8_t { integer, ieee_float, ieee_double };

enum class MultiplexRole : std::uint8_t {
  none,
  multiplexor,             // "M"
  multiplexed,             // "m3"
  multiplexed_multiplexor  // "m3M": extended multiplexing, a multiplexor that is itself muxed
};

struct MultiplexRange {
  std::uint64_t low = 0;
  std::uint64_t high = 0;
};

// SG_MUL_VAL_: the signal is present when `multiplexor` has a value in one of the ranges.
struct ExtendedMultiplexing {
  std::string multiplexor;
  std::vector<MultiplexRange> ranges;
};

using AttributeValue = std::variant<std::int64_t, double, std::string>;

struct ValueDescription {
  std::int64_t value = 0;
  std::string label;
};

struct Signal {
  std::string name;
  MultiplexRole multiplex_role = MultiplexRole::none;
  std::uint64_t multiplex_value = 0;  // meaningful for multiplexed roles only
  std::uint32_t start_bit = 0;
  std::uint32_t bit_length = 0;
  ByteOrder byte_order = ByteOrder::little_endian;
  bool is_signed = false;
  ValueType value_type = ValueType::integer;
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;
  double maximum = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  std::string comment;
  std::vector<ValueDescription> value_descriptions;  // VAL_, in file order
  std::vector<ExtendedMultiplexing> extended_multiplexing;
  std::map<std::string, AttributeValue> attributes;
  SourceLocation location;

  // Min and max are "unspecified" when both are zero (a common DBC convention).
  [[nodiscard]] bool has_physical_range() const { return minimum != 0.0 || maximum != 0.0; }
};

struct SignalGroup {
  std::string name;
  std::uint32_t repetitions = 1;
  std::vector<std::string> signal_names;
};

struct Message {
  std::uint32_t id = 0;  // without the extended-frame flag (bit 31 in the file)
  bool is_extended = false;
  std::uint32_t file_id = 0;  // the id as written in BO_, which CM_, BA_ and VAL_ refer to
  std::string name;
  std::uint32_t length_bytes = 0;
  std::string transmitter;                           // "Vector__XXX" when none
  std::vector<std::string> additional_transmitters;  // BO_TX_BU_
  std::vector<Signal> signals;
  std::vector<SignalGroup> signal_groups;
  std::string comment;
  std::map<std::string, AttributeValue> attributes;
  SourceLocation location;

  [[nodiscard]] const Signal* find_signal(const std::string& signal_name) const;
  [[nodiscard]] Signal* find_signal(const std::string& signal_name);
};

enum class AttributeObjectType : std::uint8_t {
  network,
  node,
  message,
  signal,
  environment_variable,
  node_signal_relation,   // BU_SG_REL_
  node_message_relation,  // BU_BO_REL_
  node_env_relation       // BU_EV_REL_
};

enum class AttributeValueType : std::uint8_t { integer, hex, floating, string, enumeration };

struct AttributeDefinition {
  std::string name;
  AttributeObjectType object_type = AttributeObjectType::network;
  AttributeValueType value_type = AttributeValueType::integer;
  double minimum = 0.0;
  double maximum = 0.0;
  std::vector<std::string> enum_values;
  std::optional<AttributeValue> default_value;
  SourceLocation location;
};

// BA_REL_ values: attached to a (node, message[, signal]) pair.
struct RelationAttribute {
  std::string name;
  AttributeObjectType relation = AttributeObjectType::node_message_relation;
  std::string node;
  std::uint32_t message_id = 0;  // raw file id, extended flag included
  std::string signal;
  std::string env_var;
  AttributeValue value;
};

struct Node {
  std::string name;
  std::string comment;
  std::map<std::string, AttributeValue> attributes;
};

struct ValueTable {
  std::string name;
  std::vector<ValueDescription> value_descriptions;
};

struct Database {
  std::string version;
  std::vector<std::string> new_symbols;  // NS_
  std::vector<Node> nodes;
  std::vector<ValueTable> value_tables;
  std::vector<Message> messages;
  std::vector<AttributeDefinition> attribute_definitions;
  std::vector<RelationAttribute> relation_attributes;
  std::map<std::string, AttributeValue> network_attributes;
  std::string comment;
  std::vector<std::string> environment_variables;  // names only; EV_ is tolerated, not modelled

  [[nodiscard]] const Message* find_message(std::uint32_t id, bool is_extended) const;
  [[nodiscard]] const Message* find_message(const std::string& message_name) const;
  [[nodiscard]] const AttributeDefinition* find_attribute_definition(const std::string& name) const;

  // The message's own value, else the definition's default, else nothing.
  [[nodiscard]] std::optional<AttributeValue> message_attribute(const Message& message,
                                                                const std::string& name) const;
  [[nodiscard]] std::optional<AttributeValue> signal_attribute(const Signal& signal,
                                                               const std::string& name) const;
  // Numeric view of an attribute (an ENUM value gives its index); nothing when absent or text.
  [[nodiscard]] std::optional<double> message_attribute_number(const Message& message,
                                                               const std::string& name) const;
  [[nodiscard]] std::optional<double> signal_attribute_number(const Signal& signal,
                                                              const std::string& name) const;
  // Text view: strings as they are, ENUM values resolved to their label.
  [[nodiscard]] std::optional<std::string> message_attribute_text(const Message& message,
                                                                  const std::string& name) const;
  [[nodiscard]] std::optional<std::string> signal_attribute_text(const Signal& signal,
                                                                 const std::string& name) const;

  // CAN FD when VFrameFormat says so, or when the length only fits an FD frame.
  [[nodiscard]] bool is_fd(const Message& message) const;
};

}  // namespace flyshift::dbc
