#include "flyshift/dbc/database.hpp"

#include <algorithm>

namespace flyshift::dbc {
namespace {

std::optional<double> as_number(const AttributeValue& value) {
  if (const auto* integer = std::get_if<std::int64_t>(&value)) return static_cast<double>(*integer);
  if (const auto* real = std::get_if<double>(&value)) return *real;
  return std::nullopt;
}

std::optional<AttributeValue> lookup(const std::map<std::string, AttributeValue>& own,
                                     const AttributeDefinition* definition,
                                     const std::string& name) {
  if (const auto found = own.find(name); found != own.end()) return found->second;
  if (definition != nullptr && definition->default_value) return definition->default_value;
  return std::nullopt;
}

// ENUM attributes hold an index in BA_ but usually a label in BA_DEF_DEF_; unify to index.
std::optional<double> enum_aware_number(const AttributeDefinition* definition,
                                        const std::optional<AttributeValue>& value) {
  if (!value) return std::nullopt;
  if (definition != nullptr && definition->value_type == AttributeValueType::enumeration) {
    if (const auto* label = std::get_if<std::string>(&*value)) {
      const auto& labels = definition->enum_values;
      const auto position = std::find(labels.begin(), labels.end(), *label);
      if (position == labels.end()) return std::nullopt;
      return static_cast<double>(position - labels.begin());
    }
  }
  return as_number(*value);
}

std::optional<std::string> enum_aware_text(const AttributeDefinition* definition,
                                           const std::optional<AttributeValue>& value) {
  if (!value) return std::nullopt;
  if (const auto* text = std::get_if<std::string>(&*value)) return *text;
  if (definition != nullptr && definition->value_type == AttributeValueType::enumeration) {
    const auto index = as_number(*value);
    if (index && *index >= 0 && *index < static_cast<double>(definition->enum_values.size())) {
      return definition->enum_values[static_cast<std::size_t>(*index)];
    }
  }
  return std::nullopt;
}

}  // namespace

const Signal* Message::find_signal(const std::string& signal_name) const {
  const auto found = std::find_if(signals.begin(), signals.end(),
                                  [&](const Signal& s) { return s.name == signal_name; });
  return found == signals.end() ? nullptr : &*found;
}

Signal* Message::find_signal(const std::string& signal_name) {
  const auto found = std::find_if(signals.begin(), signals.end(),
                                  [&](const Signal& s) { return s.name == signal_name; });
  return found == signals.end() ? nullptr : &*found;
}

const Message* Database::find_message(std::uint32_t id, bool is_extended) const {
  const auto found = std::find_if(messages.begin(), messages.end(), [&](const Message& m) {
    return m.id == id && m.is_extended == is_extended;
  });
  return found == messages.end() ? nullptr : &*found;
}

const Message* Database::find_message(const std::string& message_name) const {
  const auto found = std::find_if(messages.begin(), messages.end(),
                                  [&](const Message& m) { return m.name == message_name; });
  return found == messages.end() ? nullptr : &*found;
}

const AttributeDefinition* Database::find_attribute_definition(const std::string& name) const {
  const auto found = std::find_if(attribute_definitions.begin(), attribute_definitions.end(),
                                  [&](const AttributeDefinition& d) { return d.name == name; });
  return found == attribute_definitions.end() ? nullptr : &*found;
}

std::optional<AttributeValue> Database::message_attribute(const Message& message,
                                                          const std::string& name) const {
  return lookup(message.attributes, find_attribute_definition(name), name);
}

std::optional<AttributeValue> Database::signal_attribute(const Signal& signal,
                                                         const std::string& name) const {
  return lookup(signal.attributes, find_attribute_definition(name), name);
}

std::optional<double> Database::message_attribute_number(const Message& message,
                                                         const std::string& name) const {
  return enum_aware_number(find_attribute_definition(name), message_attribute(message, name));
}

std::optional<double> Database::signal_attribute_number(const Signal& signal,
                                                        const std::string& name) const {
  return enum_aware_number(find_attribute_definition(name), signal_attribute(signal, name));
}

std::optional<std::string> Database::message_attribute_text(const Message& message,
                                                            const std::string& name) const {
  return enum_aware_text(find_attribute_definition(name), message_attribute(message, name));
}

std::optional<std::string> Database::signal_attribute_text(const Signal& signal,
                                                           const std::string& name) const {
  return enum_aware_text(find_attribute_definition(name), signal_attribute(signal, name));
}

bool Database::is_fd(const Message& message) const {
  if (const auto format = message_attribute_text(message, "VFrameFormat")) {
    if (format->find("FD") != std::string::npos) return true;
  }
  return message.length_bytes > 8;
}

}  // namespace flyshift::dbc
