// Splits DBC text into tokens. Internal to the parser.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace flyshift::dbc::detail {

enum class TokenKind : std::uint8_t { identifier, number, string, punctuation, end };

struct Token {
  TokenKind kind = TokenKind::end;
  std::string_view text;     // as written (strings: including the quotes)
  std::string string_value;  // strings only: the contents, escapes resolved
  std::uint32_t line = 0;
  std::uint32_t column = 0;
  std::uint32_t end_line = 0;  // line of the token's last character (strings can span lines)
  bool first_on_line = false;
};

struct LexError {
  std::uint32_t line = 0;
  std::uint32_t column = 0;
  std::string message;
};

struct LexResult {
  std::vector<Token> tokens;  // always ends with an `end` token
  std::vector<LexError> errors;
};

// `text` must outlive the tokens (they view into it).
[[nodiscard]] LexResult tokenize(std::string_view text);

}  // namespace flyshift::dbc::detail
