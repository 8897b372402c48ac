#include "flyshift/dbc/parser.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>

#include "lexer.hpp"

namespace flyshift::dbc {
namespace {

using detail::Token;
using detail::TokenKind;

// Statements whose content is accepted and skipped: they do not affect decoding.
constexpr std::array<std::string_view, 17> kSkippedKeywords = {"EV_",
                                                               "ENVVAR_DATA_",
                                                               "SGTYPE_",
                                                               "SGTYPE_VAL_",
                                                               "SIG_TYPE_REF_",
                                                               "SIGTYPE_VALTYPE_",
                                                               "BA_DEF_SGTYPE_",
                                                               "BA_SGTYPE_",
                                                               "CAT_DEF_",
                                                               "CAT_",
                                                               "FILTER",
                                                               "EV_DATA_",
                                                               "BU_SG_REL_",
                                                               "BU_EV_REL_",
                                                               "BU_BO_REL_",
                                                               "NS_DESC_",
                                                               "SG_MUL_VAL_DEF_"};

constexpr std::array<std::string_view, 20> kStatementKeywords = {"VERSION",
                                                                 "NS_",
                                                                 "BS_",
                                                                 "BU_",
                                                                 "VAL_TABLE_",
                                                                 "BO_",
                                                                 "SG_",
                                                                 "BO_TX_BU_",
                                                                 "CM_",
                                                                 "BA_DEF_",
                                                                 "BA_DEF_REL_",
                                                                 "BA_DEF_DEF_",
                                                                 "BA_DEF_DEF_REL_",
                                                                 "BA_",
                                                                 "BA_REL_",
                                                                 "VAL_",
                                                                 "SIG_VALTYPE_",
                                                                 "SIG_GROUP_",
                                                                 "SG_MUL_VAL_",
                                                                 "VAL_TABLE_"};

bool is_skipped_keyword(std::string_view word) {
  return std::find(kSkippedKeywords.begin(), kSkippedKeywords.end(), word) !=
         kSkippedKeywords.end();
}

bool is_keyword(std::string_view word) {
  return is_skipped_keyword(word) || std::find(kStatementKeywords.begin(), kStatementKeywords.end(),
                                               word) != kStatementKeywords.end();
}

constexpr std::uint32_t kExtendedFlag = 0x80000000U;
constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFFU;

// Thrown inside the parser only, to unwind out of a statement that does not parse; never
// crosses the library boundary.
struct StatementError {};

class Parser {
 public:
  Parser(std::string_view text, ParseMode mode) : mode_(mode), lexed_(detail::tokenize(text)) {
    for (const auto& error : lexed_.errors) {
      report_at(error.line, error.column, "lexical", error.message);
    }
  }

  ParseResult run() {
    while (peek().kind != TokenKind::end) {
      const std::size_t statement_start = index_;
      try {
        statement();
      } catch (const StatementError&) {
        recover(statement_start);
      }
    }
    resolve();
    ParseResult result;
    result.database = std::move(database_);
    result.diagnostics = std::move(diagnostics_);
    result.ok = !has_errors(result.diagnostics);
    return result;
  }

 private:
  // ---- diagnostics -------------------------------------------------------------------

  // A finding about the input: an error in strict mode, a warning in tolerant mode.
  void report_at(std::uint32_t line, std::uint32_t column, std::string code, std::string message) {
    const Severity severity = mode_ == ParseMode::strict ? Severity::error : Severity::warning;
    diagnostics_.push_back({severity, {line, column}, std::move(code), std::move(message)});
  }
  void report(const Token& token, std::string code, std::string message) {
    report_at(token.line, token.column, std::move(code), std::move(message));
  }
  void report(const SourceLocation& location, std::string code, std::string message) {
    report_at(location.line, location.column, std::move(code), std::move(message));
  }

  [[noreturn]] void fail(const Token& token, const std::string& expected) {
    std::string found;
    switch (token.kind) {
      case TokenKind::end:
        found = "end of file";
        break;
      case TokenKind::string:
        found = "a string";
        break;
      default:
        found = "'" + std::string(token.text) + "'";
    }
    report(token, "syntax", "expected " + expected + ", found " + found);
    throw StatementError{};
  }

  // Skip to the next line that starts with a statement keyword.
  void recover(std::size_t statement_start) {
    if (index_ == statement_start) ++index_;
    while (peek().kind != TokenKind::end) {
      const Token& token = peek();
      if (token.first_on_line && token.kind == TokenKind::identifier && is_keyword(token.text)) {
        return;
      }
      ++index_;
    }
  }

  // ---- token access ------------------------------------------------------------------

  [[nodiscard]] const Token& peek(std::size_t ahead = 0) const {
    const std::size_t at = std::min(index_ + ahead, lexed_.tokens.size() - 1);
    return lexed_.tokens[at];
  }
  const Token& next() {
    const Token& token = peek();
    if (index_ < lexed_.tokens.size() - 1) ++index_;
    return token;
  }
  [[nodiscard]] bool peek_punctuation(char c) const {
    return peek().kind == TokenKind::punctuation && peek().text.size() == 1 && peek().text[0] == c;
  }
  void expect_punctuation(char c) {
    if (!peek_punctuation(c)) fail(peek(), std::string("'") + c + "'");
    next();
  }
  bool accept_punctuation(char c) {
    if (!peek_punctuation(c)) return false;
    next();
    return true;
  }
  std::string expect_identifier(const std::string& what) {
    if (peek().kind != TokenKind::identifier) fail(peek(), what);
    return std::string(next().text);
  }
  std::string expect_string(const std::string& what) {
    if (peek().kind != TokenKind::string) fail(peek(), what);
    return next().string_value;
  }
  double expect_number(const std::string& what) {
    const Token& token = peek();
    if (token.kind != TokenKind::number) fail(token, what);
    next();
    return to_double(token);
  }
  std::int64_t expect_integer(const std::string& what) {
    const Token& token = peek();
    if (token.kind != TokenKind::number) fail(token, what);
    next();
    const auto value = to_integer(token);
    if (!value) fail(token, what);
    return *value;
  }
  std::uint32_t expect_unsigned32(const std::string& what) {
    const Token& token = peek();
    const std::int64_t value = expect_integer(what);
    if (value < 0 || value > std::numeric_limits<std::uint32_t>::max()) {
      report(token, "range", what + " out of range: " + std::string(token.text));
      throw StatementError{};
    }
    return static_cast<std::uint32_t>(value);
  }
  void expect_semicolon() {
    if (!accept_punctuation(';')) {
      // Several writers omit the final ';' on the last statement of a kind; note it only.
      if (mode_ == ParseMode::strict || !peek().first_on_line) fail(peek(), "';'");
      report(peek(), "missing-semicolon", "missing ';' before this token");
    }
  }

  static double to_double(const Token& token) {
    std::string_view text = token.text;
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    if (const auto integer = to_integer(token)) return static_cast<double>(*integer);
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc{} || end != text.data() + text.size()) return 0.0;
    return value;
  }

  static std::optional<std::int64_t> to_integer(const Token& token) {
    std::string_view text = token.text;
    bool negative = false;
    if (!text.empty() && (text.front() == '+' || text.front() == '-')) {
      negative = text.front() == '-';
      text.remove_prefix(1);
    }
    int base = 10;
    if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
      base = 16;
      text.remove_prefix(2);
    }
    std::uint64_t magnitude = 0;
    const auto [end, error] =
        std::from_chars(text.data(), text.data() + text.size(), magnitude, base);
    if (error != std::errc{} || end != text.data() + text.size()) {
      // "3.0" is an integer written as a decimal; accept when exact.
      double value = 0.0;
      const auto [end_d, error_d] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (error_d != std::errc{} || end_d != text.data() + text.size()) return std::nullopt;
      // The sign is already off: a magnitude of 2^63 or more (or "inf", "nan", which
      // from_chars also reads) has no int64 value, and casting it would be undefined.
      constexpr double kTwoToThe63 = 9223372036854775808.0;
      if (!(value >= 0.0 && value < kTwoToThe63)) return std::nullopt;
      if (value != static_cast<double>(static_cast<std::int64_t>(value))) return std::nullopt;
      return negative ? -static_cast<std::int64_t>(value) : static_cast<std::int64_t>(value);
    }
    if (negative) {
      if (magnitude > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) + 1U) {
        return std::nullopt;
      }
      return static_cast<std::int64_t>(0U - magnitude);
    }
    if (magnitude > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      return std::nullopt;
    }
    return static_cast<std::int64_t>(magnitude);
  }

  // ---- statements --------------------------------------------------------------------

  void statement() {
    const Token& keyword = peek();
    if (keyword.kind != TokenKind::identifier) fail(keyword, "a keyword");
    const std::string_view word = keyword.text;
    if (word == "VERSION") {
      next();
      database_.version = expect_string("a version string");
    } else if (word == "NS_") {
      new_symbols();
    } else if (word == "BS_") {
      bit_timing();
    } else if (word == "BU_") {
      nodes();
    } else if (word == "VAL_TABLE_") {
      value_table();
    } else if (word == "BO_") {
      message();
    } else if (word == "SG_") {
      signal();
    } else if (word == "BO_TX_BU_") {
      message_transmitters();
    } else if (word == "CM_") {
      comment();
    } else if (word == "BA_DEF_" || word == "BA_DEF_REL_") {
      attribute_definition();
    } else if (word == "BA_DEF_DEF_" || word == "BA_DEF_DEF_REL_") {
      attribute_default();
    } else if (word == "BA_") {
      attribute_value();
    } else if (word == "BA_REL_") {
      relation_attribute_value();
    } else if (word == "VAL_") {
      value_descriptions();
    } else if (word == "SIG_VALTYPE_") {
      signal_value_type();
    } else if (word == "SIG_GROUP_") {
      signal_group();
    } else if (word == "SG_MUL_VAL_") {
      extended_multiplexing();
    } else if (is_skipped_keyword(word)) {
      skipped_statement();
    } else {
      report(keyword, "unknown-keyword", "unknown statement '" + std::string(word) + "'");
      throw StatementError{};
    }
  }

  void new_symbols() {
    const Token& keyword = next();
    expect_punctuation(':');
    // Entries are indented below NS_ (or on its line); the next statement starts a line.
    while (peek().kind == TokenKind::identifier &&
           (peek().line == keyword.line || peek().column > 1)) {
      database_.new_symbols.emplace_back(next().text);
    }
  }

  void bit_timing() {
    next();
    expect_punctuation(':');
    if (peek().kind == TokenKind::number && !peek().first_on_line) {
      expect_number("a baud rate");
      if (accept_punctuation(':')) {
        expect_number("BTR1");
        expect_punctuation(',');
        expect_number("BTR2");
      }
    }
    accept_punctuation(';');
  }

  void nodes() {
    const Token& keyword = next();
    expect_punctuation(':');
    std::uint32_t last_line = keyword.line;
    while (peek().kind == TokenKind::identifier &&
           !(peek().first_on_line && is_keyword(peek().text))) {
      // Node lists sometimes continue on an indented next line.
      if (peek().line != last_line && peek().column == 1) break;
      last_line = peek().line;
      const Token& name = next();
      if (find_node(std::string(name.text)) != nullptr) {
        report(name, "duplicate-node", "node '" + std::string(name.text) + "' defined twice");
        continue;
      }
      database_.nodes.push_back({std::string(name.text), {}, {}});
    }
    accept_punctuation(';');
  }

  std::vector<ValueDescription> value_pairs() {
    std::vector<ValueDescription> pairs;
    while (peek().kind == TokenKind::number) {
      const std::int64_t value = expect_integer("an integer value");
      pairs.push_back({value, expect_string("a value description string")});
    }
    return pairs;
  }

  void value_table() {
    next();
    const Token& name_token = peek();
    ValueTable table;
    table.name = expect_identifier("a value table name");
    table.value_descriptions = value_pairs();
    expect_semicolon();
    if (std::any_of(database_.value_tables.begin(), database_.value_tables.end(),
                    [&](const ValueTable& t) { return t.name == table.name; })) {
      report(name_token, "duplicate-value-table", "value table '" + table.name + "' defined twice");
      return;
    }
    database_.value_tables.push_back(std::move(table));
  }

  void message() {
    const Token& keyword = next();
    Message message;
    message.location = {keyword.line, keyword.column};
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    message.file_id = file_id;
    message.is_extended = (file_id & kExtendedFlag) != 0;
    message.id = message.is_extended ? (file_id & kExtendedIdMask) : file_id;
    if (!message.is_extended && message.id > 0x7FFU) {
      // Some writers (opendbc) leave bit 31 out of extended ids; read them as extended.
      report(id_token, "message-id",
             "message id " + std::to_string(message.id) +
                 " exceeds 0x7FF without bit 31; read as extended");
      message.is_extended = true;
      message.id &= kExtendedIdMask;
    }
    message.name = expect_identifier("a message name");
    expect_punctuation(':');
    message.length_bytes = expect_unsigned32("a message length");
    if (peek().kind == TokenKind::identifier && peek().line == keyword.line) {
      message.transmitter = std::string(next().text);
    } else {
      report(peek(), "syntax", "message '" + message.name + "' has no transmitter");
    }
    if (message_index_.contains(file_id)) {
      report(id_token, "duplicate-message",
             "message id " + std::to_string(file_id) + " defined twice ('" + message.name + "')");
      current_message_ = std::nullopt;  // its signals go nowhere
      skip_signals_ = true;
      return;
    }
    skip_signals_ = false;
    message_index_[file_id] = database_.messages.size();
    current_message_ = database_.messages.size();
    database_.messages.push_back(std::move(message));
  }

  void parse_multiplex_indicator(const Token& token, Signal& signal) {
    const std::string_view text = token.text;
    if (text == "M") {
      signal.multiplex_role = MultiplexRole::multiplexor;
      return;
    }
    if (text == "m") {  // seen in the wild (vw_pq.dbc) where "M" was meant
      report(token, "multiplexer", "multiplexer indicator 'm' without a value read as 'M'");
      signal.multiplex_role = MultiplexRole::multiplexor;
      return;
    }
    std::string_view digits = text.substr(1);
    bool is_also_multiplexor = false;
    if (!digits.empty() && digits.back() == 'M') {
      is_also_multiplexor = true;
      digits.remove_suffix(1);
    }
    std::uint64_t value = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (text.front() != 'm' || digits.empty() || error != std::errc{} ||
        end != digits.data() + digits.size()) {
      fail(token, "a multiplexer indicator (M, mN or mNM) or ':'");
    }
    signal.multiplex_role =
        is_also_multiplexor ? MultiplexRole::multiplexed_multiplexor : MultiplexRole::multiplexed;
    signal.multiplex_value = value;
  }

  void signal() {
    const Token& keyword = next();
    Signal signal;
    signal.location = {keyword.line, keyword.column};
    signal.name = expect_identifier("a signal name");
    if (peek().kind == TokenKind::identifier) {
      const Token& indicator = next();
      parse_multiplex_indicator(indicator, signal);
    }
    expect_punctuation(':');
    signal.start_bit = expect_unsigned32("a start bit");
    expect_punctuation('|');
    const Token& length_token = peek();
    signal.bit_length = expect_unsigned32("a bit length");
    expect_punctuation('@');
    const Token& order_token = peek();
    const std::int64_t order = expect_integer("a byte order (0 or 1)");
    if (order != 0 && order != 1) fail(order_token, "a byte order (0 or 1)");
    signal.byte_order = order == 1 ? ByteOrder::little_endian : ByteOrder::big_endian;
    if (accept_punctuation('+')) {
      signal.is_signed = false;
    } else if (accept_punctuation('-')) {
      signal.is_signed = true;
    } else {
      fail(peek(), "'+' or '-'");
    }
    expect_punctuation('(');
    signal.factor = expect_number("a factor");
    expect_punctuation(',');
    signal.offset = expect_number("an offset");
    expect_punctuation(')');
    expect_punctuation('[');
    signal.minimum = expect_number("a minimum");
    expect_punctuation('|');
    signal.maximum = expect_number("a maximum");
    expect_punctuation(']');
    signal.unit = expect_string("a unit string");
    // Receivers end with the line (SG_ has no terminator).
    const std::uint32_t unit_line = lexed_.tokens[index_ - 1].end_line;
    while (peek().line == unit_line &&
           (peek().kind == TokenKind::identifier || peek_punctuation(','))) {
      const Token& token = next();
      if (token.kind == TokenKind::identifier) signal.receivers.emplace_back(token.text);
    }
    if (signal.bit_length == 0 || signal.bit_length > 64) {
      report(length_token, "signal-length",
             "signal '" + signal.name + "' has length " + std::to_string(signal.bit_length) +
                 " (must be 1..64)");
      return;
    }
    if (signal.factor == 0.0) {
      report(signal.location, "signal-factor", "signal '" + signal.name + "' has factor 0");
    }
    if (skip_signals_) return;
    if (!current_message_) {
      report(keyword, "orphan-signal", "signal '" + signal.name + "' outside a message");
      return;
    }
    Message& owner = database_.messages[*current_message_];
    if (owner.find_signal(signal.name) != nullptr) {
      report(signal.location, "duplicate-signal",
             "signal '" + signal.name + "' defined twice in message '" + owner.name + "'");
      return;
    }
    owner.signals.push_back(std::move(signal));
  }

  Message* message_by_file_id(const Token& token, std::uint32_t file_id) {
    const auto found = message_index_.find(file_id);
    if (found == message_index_.end()) {
      report(token, "unknown-message", "no message with id " + std::to_string(file_id));
      return nullptr;
    }
    return &database_.messages[found->second];
  }

  Signal* signal_by_name(const Token& token, Message* message, const std::string& name) {
    if (message == nullptr) return nullptr;
    Signal* signal = message->find_signal(name);
    if (signal == nullptr) {
      report(token, "unknown-signal",
             "message '" + message->name + "' has no signal '" + name + "'");
    }
    return signal;
  }

  Node* find_node(const std::string& name) {
    const auto found = std::find_if(database_.nodes.begin(), database_.nodes.end(),
                                    [&](const Node& n) { return n.name == name; });
    return found == database_.nodes.end() ? nullptr : &*found;
  }

  Node* node_by_name(const Token& token, const std::string& name) {
    Node* node = find_node(name);
    if (node == nullptr) report(token, "unknown-node", "no node named '" + name + "'");
    return node;
  }

  void message_transmitters() {
    next();
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    expect_punctuation(':');
    std::vector<std::string> transmitters;
    while (peek().kind == TokenKind::identifier || peek_punctuation(',')) {
      const Token& token = next();
      if (token.kind == TokenKind::identifier) transmitters.emplace_back(token.text);
    }
    expect_semicolon();
    if (Message* message = message_by_file_id(id_token, file_id)) {
      message->additional_transmitters = std::move(transmitters);
    }
  }

  void comment() {
    next();
    if (peek().kind == TokenKind::string) {
      database_.comment = next().string_value;
      expect_semicolon();
      return;
    }
    const Token& kind = peek();
    const std::string object = expect_identifier("BU_, BO_, SG_, EV_ or a comment string");
    if (object == "BU_") {
      const Token& name_token = peek();
      const std::string name = expect_identifier("a node name");
      const std::string text = expect_string("a comment string");
      expect_semicolon();
      if (Node* node = node_by_name(name_token, name)) node->comment = text;
    } else if (object == "BO_") {
      const Token& id_token = peek();
      const std::uint32_t file_id = expect_unsigned32("a message id");
      const std::string text = expect_string("a comment string");
      expect_semicolon();
      if (Message* message = message_by_file_id(id_token, file_id)) message->comment = text;
    } else if (object == "SG_") {
      const Token& id_token = peek();
      const std::uint32_t file_id = expect_unsigned32("a message id");
      const Token& name_token = peek();
      const std::string name = expect_identifier("a signal name");
      const std::string text = expect_string("a comment string");
      expect_semicolon();
      if (Signal* signal =
              signal_by_name(name_token, message_by_file_id(id_token, file_id), name)) {
        signal->comment = text;
      }
    } else if (object == "EV_") {
      expect_identifier("an environment variable name");
      expect_string("a comment string");
      expect_semicolon();
    } else {
      fail(kind, "BU_, BO_, SG_, EV_ or a comment string");
    }
  }

  void attribute_definition() {
    const Token& keyword = next();
    const bool is_relation = keyword.text == "BA_DEF_REL_";
    AttributeDefinition definition;
    definition.location = {keyword.line, keyword.column};
    definition.object_type = AttributeObjectType::network;
    if (peek().kind == TokenKind::identifier) {
      const Token& object_token = next();
      const std::string_view object = object_token.text;
      if (!is_relation && object == "BU_") {
        definition.object_type = AttributeObjectType::node;
      } else if (!is_relation && object == "BO_") {
        definition.object_type = AttributeObjectType::message;
      } else if (!is_relation && object == "SG_") {
        definition.object_type = AttributeObjectType::signal;
      } else if (!is_relation && object == "EV_") {
        definition.object_type = AttributeObjectType::environment_variable;
      } else if (is_relation && object == "BU_SG_REL_") {
        definition.object_type = AttributeObjectType::node_signal_relation;
      } else if (is_relation && object == "BU_BO_REL_") {
        definition.object_type = AttributeObjectType::node_message_relation;
      } else if (is_relation && object == "BU_EV_REL_") {
        definition.object_type = AttributeObjectType::node_env_relation;
      } else {
        fail(object_token, "an attribute object type");
      }
    }
    definition.name = expect_string("an attribute name string");
    const Token& type_token = peek();
    const std::string type = expect_identifier("an attribute type (INT, HEX, FLOAT, STRING, ENUM)");
    if (type == "INT" || type == "HEX" || type == "FLOAT") {
      definition.value_type = type == "INT"   ? AttributeValueType::integer
                              : type == "HEX" ? AttributeValueType::hex
                                              : AttributeValueType::floating;
      // Some writers leave the range out.
      if (peek().kind == TokenKind::number) {
        definition.minimum = expect_number("a minimum");
        definition.maximum = expect_number("a maximum");
      }
    } else if (type == "STRING") {
      definition.value_type = AttributeValueType::string;
    } else if (type == "ENUM") {
      definition.value_type = AttributeValueType::enumeration;
      while (peek().kind == TokenKind::string) {
        definition.enum_values.push_back(next().string_value);
        if (!accept_punctuation(',')) break;
      }
    } else {
      fail(type_token, "an attribute type (INT, HEX, FLOAT, STRING, ENUM)");
    }
    expect_semicolon();
    if (database_.find_attribute_definition(definition.name) != nullptr) {
      // Some files define an attribute for BO_ and SG_ under the same name; keep the first.
      report(definition.location, "duplicate-attribute",
             "attribute '" + definition.name + "' defined twice");
      return;
    }
    database_.attribute_definitions.push_back(std::move(definition));
  }

  AttributeValue attribute_literal() {
    const Token& token = peek();
    if (token.kind == TokenKind::string) return next().string_value;
    if (token.kind == TokenKind::number) {
      next();
      if (const auto integer = to_integer(token)) return *integer;
      return to_double(token);
    }
    fail(token, "an attribute value");
  }

  void attribute_default() {
    next();
    const Token& name_token = peek();
    const std::string name = expect_string("an attribute name string");
    AttributeValue value = attribute_literal();
    expect_semicolon();
    pending_defaults_.push_back({name, std::move(value), {name_token.line, name_token.column}});
  }

  const AttributeDefinition* definition_for(const Token& token, const std::string& name) {
    const AttributeDefinition* definition = database_.find_attribute_definition(name);
    if (definition == nullptr) {
      report(token, "undefined-attribute", "attribute '" + name + "' has no BA_DEF_");
    }
    return definition;
  }

  void attribute_value() {
    next();
    const Token& name_token = peek();
    const std::string name = expect_string("an attribute name string");
    definition_for(name_token, name);
    if (peek().kind != TokenKind::identifier) {
      database_.network_attributes[name] = attribute_literal();
      expect_semicolon();
      return;
    }
    const Token& object_token = next();
    const std::string_view object = object_token.text;
    if (object == "BU_") {
      const Token& node_token = peek();
      const std::string node_name = expect_identifier("a node name");
      AttributeValue value = attribute_literal();
      expect_semicolon();
      if (Node* node = node_by_name(node_token, node_name))
        node->attributes[name] = std::move(value);
    } else if (object == "BO_") {
      const Token& id_token = peek();
      const std::uint32_t file_id = expect_unsigned32("a message id");
      AttributeValue value = attribute_literal();
      expect_semicolon();
      if (Message* message = message_by_file_id(id_token, file_id)) {
        message->attributes[name] = std::move(value);
      }
    } else if (object == "SG_") {
      const Token& id_token = peek();
      const std::uint32_t file_id = expect_unsigned32("a message id");
      const Token& signal_token = peek();
      const std::string signal_name = expect_identifier("a signal name");
      AttributeValue value = attribute_literal();
      expect_semicolon();
      if (Signal* signal =
              signal_by_name(signal_token, message_by_file_id(id_token, file_id), signal_name)) {
        signal->attributes[name] = std::move(value);
      }
    } else if (object == "EV_") {
      expect_identifier("an environment variable name");
      attribute_literal();
      expect_semicolon();
    } else {
      fail(object_token, "BU_, BO_, SG_, EV_ or a value");
    }
  }

  void relation_attribute_value() {
    next();
    RelationAttribute relation;
    const Token& name_token = peek();
    relation.name = expect_string("an attribute name string");
    definition_for(name_token, relation.name);
    const Token& kind = peek();
    const std::string kind_text = expect_identifier("BU_SG_REL_, BU_BO_REL_ or BU_EV_REL_");
    relation.node = expect_identifier("a node name");
    if (kind_text == "BU_SG_REL_") {
      relation.relation = AttributeObjectType::node_signal_relation;
      const Token& sg = peek();
      if (expect_identifier("SG_") != "SG_") fail(sg, "SG_");
      relation.message_id = expect_unsigned32("a message id");
      relation.signal = expect_identifier("a signal name");
    } else if (kind_text == "BU_BO_REL_") {
      relation.relation = AttributeObjectType::node_message_relation;
      relation.message_id = expect_unsigned32("a message id");
    } else if (kind_text == "BU_EV_REL_") {
      relation.relation = AttributeObjectType::node_env_relation;
      relation.env_var = expect_identifier("an environment variable name");
    } else {
      fail(kind, "BU_SG_REL_, BU_BO_REL_ or BU_EV_REL_");
    }
    relation.value = attribute_literal();
    expect_semicolon();
    database_.relation_attributes.push_back(std::move(relation));
  }

  void value_descriptions() {
    next();
    if (peek().kind == TokenKind::identifier) {  // environment variable value descriptions
      expect_identifier("an environment variable name");
      value_pairs();
      expect_semicolon();
      return;
    }
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    const Token& signal_token = peek();
    const std::string signal_name = expect_identifier("a signal name");
    std::vector<ValueDescription> pairs = value_pairs();
    expect_semicolon();
    if (Signal* signal =
            signal_by_name(signal_token, message_by_file_id(id_token, file_id), signal_name)) {
      signal->value_descriptions = std::move(pairs);
    }
  }

  void signal_value_type() {
    next();
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    const Token& signal_token = peek();
    const std::string signal_name = expect_identifier("a signal name");
    accept_punctuation(':');
    const Token& type_token = peek();
    const std::int64_t type = expect_integer("a value type (0, 1 or 2)");
    expect_semicolon();
    if (type < 0 || type > 2) {
      report(type_token, "value-type", "SIG_VALTYPE_ must be 0, 1 or 2");
      return;
    }
    if (Signal* signal =
            signal_by_name(signal_token, message_by_file_id(id_token, file_id), signal_name)) {
      signal->value_type = type == 0   ? ValueType::integer
                           : type == 1 ? ValueType::ieee_float
                                       : ValueType::ieee_double;
    }
  }

  void signal_group() {
    next();
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    SignalGroup group;
    group.name = expect_identifier("a signal group name");
    group.repetitions = expect_unsigned32("a repetition count");
    expect_punctuation(':');
    while (peek().kind == TokenKind::identifier || peek_punctuation(',')) {
      const Token& token = next();
      if (token.kind == TokenKind::identifier) group.signal_names.emplace_back(token.text);
    }
    expect_semicolon();
    if (Message* message = message_by_file_id(id_token, file_id)) {
      message->signal_groups.push_back(std::move(group));
    }
  }

  // SG_MUL_VAL_ id signal multiplexor 3-3, 5-10 ; — the lexer reads "3-3" as 3 and -3.
  void extended_multiplexing() {
    next();
    const Token& id_token = peek();
    const std::uint32_t file_id = expect_unsigned32("a message id");
    const Token& signal_token = peek();
    const std::string signal_name = expect_identifier("a signal name");
    ExtendedMultiplexing entry;
    entry.multiplexor = expect_identifier("a multiplexor signal name");
    while (peek().kind == TokenKind::number) {
      const Token& low_token = peek();
      const std::int64_t low = expect_integer("a range start");
      std::int64_t high = 0;
      if (peek().kind == TokenKind::number && peek().text.front() == '-') {
        high = -expect_integer("a range end");
      } else {
        expect_punctuation('-');
        high = expect_integer("a range end");
      }
      if (low < 0 || high < low) {
        report(low_token, "mux-range", "bad multiplexer range");
        throw StatementError{};
      }
      entry.ranges.push_back({static_cast<std::uint64_t>(low), static_cast<std::uint64_t>(high)});
      if (!accept_punctuation(',')) break;
    }
    expect_semicolon();
    if (Signal* signal =
            signal_by_name(signal_token, message_by_file_id(id_token, file_id), signal_name)) {
      signal->extended_multiplexing.push_back(std::move(entry));
    }
  }

  void skipped_statement() {
    const Token& keyword = next();
    if (keyword.text == "EV_" && peek().kind == TokenKind::identifier) {
      database_.environment_variables.emplace_back(peek().text);
    }
    while (peek().kind != TokenKind::end && !peek_punctuation(';')) {
      if (peek().first_on_line && peek().kind == TokenKind::identifier && is_keyword(peek().text)) {
        report(peek(), "missing-semicolon",
               "'" + std::string(keyword.text) + "' statement not closed by ';'");
        return;
      }
      next();
    }
    accept_punctuation(';');
  }

  // ---- after the last statement ------------------------------------------------------

  struct PendingDefault {
    std::string name;
    AttributeValue value;
    SourceLocation location;
  };

  // Names longer than 32 characters are cut in the SG_/BO_/BU_ lines and given in full by
  // the System*LongSymbol attributes (Vector's convention); references are resolved by then.
  static void apply_long_name(std::string& name, std::map<std::string, AttributeValue>& attributes,
                              const char* attribute) {
    const auto found = attributes.find(attribute);
    if (found == attributes.end()) return;
    if (const auto* text = std::get_if<std::string>(&found->second);
        text != nullptr && !text->empty()) {
      name = *text;
    }
  }

  void resolve() {
    for (Message& message : database_.messages) {
      apply_long_name(message.name, message.attributes, "SystemMessageLongSymbol");
      std::map<std::string, std::string> renamed;
      for (Signal& signal : message.signals) {
        const std::string short_name = signal.name;
        apply_long_name(signal.name, signal.attributes, "SystemSignalLongSymbol");
        if (signal.name != short_name) renamed[short_name] = signal.name;
      }
      if (renamed.empty()) continue;
      const auto rename = [&](std::string& name) {
        if (const auto found = renamed.find(name); found != renamed.end()) name = found->second;
      };
      for (Signal& signal : message.signals) {
        for (auto& entry : signal.extended_multiplexing)
          rename(entry.multiplexor);
      }
      for (auto& group : message.signal_groups) {
        for (auto& name : group.signal_names)
          rename(name);
      }
    }
    for (auto& pending : pending_defaults_) {
      auto& definitions = database_.attribute_definitions;
      const auto found =
          std::find_if(definitions.begin(), definitions.end(),
                       [&](const AttributeDefinition& d) { return d.name == pending.name; });
      if (found == definitions.end()) {
        report(pending.location, "undefined-attribute",
               "default for attribute '" + pending.name + "' that has no BA_DEF_");
        continue;
      }
      found->default_value = std::move(pending.value);
    }
    for (const Message& message : database_.messages) {
      if (message.transmitter != "Vector__XXX" && !message.transmitter.empty() &&
          find_node(message.transmitter) == nullptr) {
        report(
            message.location, "unknown-node",
            "message '" + message.name + "' sent by undefined node '" + message.transmitter + "'");
      }
      for (const Signal& signal : message.signals) {
        for (const std::string& receiver : signal.receivers) {
          if (receiver != "Vector__XXX" && find_node(receiver) == nullptr) {
            report(signal.location, "unknown-node",
                   "signal '" + signal.name + "' received by undefined node '" + receiver + "'");
          }
        }
      }
    }
  }

  ParseMode mode_;
  detail::LexResult lexed_;
  std::size_t index_ = 0;
  Database database_;
  std::vector<Diagnostic> diagnostics_;
  std::unordered_map<std::uint32_t, std::size_t> message_index_;
  std::optional<std::size_t> current_message_;
  bool skip_signals_ = false;
  std::vector<PendingDefault> pending_defaults_;
};

}  // namespace

ParseResult parse_dbc(std::string_view file_bytes, ParseMode mode) {
  const DecodedText decoded = decode_dbc_bytes(file_bytes);
  ParseResult result = Parser(decoded.utf8, mode).run();
  result.encoding = decoded.detected;
  if (decoded.detected != SourceEncoding::utf8) {
    const Severity severity = mode == ParseMode::strict ? Severity::error : Severity::note;
    result.diagnostics.insert(
        result.diagnostics.begin(),
        Diagnostic{severity, {}, "encoding", "input is not UTF-8; read as Windows-1252"});
    if (mode == ParseMode::strict) result.ok = false;
  }
  // Inputs that are no DBC at all say so, instead of a syntax error or an empty database.
  const Severity severity = mode == ParseMode::strict ? Severity::error : Severity::warning;
  if (const std::size_t nul = file_bytes.find('\0'); nul != std::string_view::npos) {
    const std::string_view before = file_bytes.substr(0, nul);
    const auto line =
        static_cast<std::uint32_t>(1 + std::count(before.begin(), before.end(), '\n'));
    const std::size_t line_start = before.rfind('\n');
    const auto column = static_cast<std::uint32_t>(
        line_start == std::string_view::npos ? nul + 1 : nul - line_start);
    result.diagnostics.insert(result.diagnostics.begin(),
                              Diagnostic{severity,
                                         {line, column},
                                         "encoding",
                                         "NUL byte: a binary or UTF-16 file, not DBC text"});
    if (mode == ParseMode::strict) result.ok = false;
  } else if (file_bytes.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    result.diagnostics.insert(result.diagnostics.begin(),
                              Diagnostic{severity, {}, "empty", "the file is empty"});
    if (mode == ParseMode::strict) result.ok = false;
  }
  return result;
}

ParseResult parse_dbc_file(const std::string& path, ParseMode mode) {
  std::ifstream input(path, std::ios::binary);
  if (!input) {
    ParseResult result;
    result.diagnostics.push_back({Severity::error, {}, "io", "cannot open file"});
    result.ok = false;
    return result;
  }
  std::ostringstream contents;
  contents << input.rdbuf();
  return parse_dbc(contents.str(), mode);
}

}  // namespace flyshift::dbc
