#include "lexer.hpp"

#include <cctype>

namespace flyshift::dbc::detail {
namespace {

bool is_identifier_start(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}
bool is_identifier_char(char c) {
  return is_identifier_start(c) || (c >= '0' && c <= '9');
}
bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  LexResult run() {
    LexResult result;
    // Real files run 3.5 to 6 bytes a token: one allocation instead of a dozen doublings,
    // each moving every token (with its string) to fresh memory; under ASan that was a
    // quarter of the fuzz target's time on an 8 KiB file.
    result.tokens.reserve(text_.size() / 3 + 1);
    bool line_has_token = false;
    while (position_ < text_.size()) {
      const char c = text_[position_];
      if (c == '\n') {
        advance();
        line_has_token = false;
        continue;
      }
      if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        advance();
        continue;
      }
      // Vector's format has no comments, but some hand-written files use C++ line comments.
      if (c == '/' && peek(1) == '/') {
        while (position_ < text_.size() && text_[position_] != '\n')
          advance();
        continue;
      }
      Token token;
      token.line = line_;
      token.column = column_;
      token.first_on_line = !line_has_token;
      line_has_token = true;
      const std::size_t start = position_;
      if (c == '"') {
        if (!lex_string(token)) {
          result.errors.push_back({token.line, token.column, "unterminated string"});
          token.kind = TokenKind::string;
        }
      } else if (is_identifier_start(c)) {
        while (position_ < text_.size() && is_identifier_char(text_[position_]))
          advance();
        token.kind = TokenKind::identifier;
      } else if (starts_number()) {
        lex_number();
        token.kind = TokenKind::number;
        // Real files have names that start with a digit ("2017_5", "64_BIT_LE"); a number
        // glued to identifier characters is such a name.
        if (position_ < text_.size() && is_identifier_char(text_[position_]) &&
            is_digit(text_[start])) {
          while (position_ < text_.size() && is_identifier_char(text_[position_]))
            advance();
          token.kind = TokenKind::identifier;
        }
      } else {
        advance();
        token.kind = TokenKind::punctuation;
      }
      token.text = text_.substr(start, position_ - start);
      token.end_line = line_;
      result.tokens.push_back(std::move(token));
    }
    Token end;
    end.kind = TokenKind::end;
    end.line = line_;
    end.column = column_;
    end.end_line = line_;
    end.first_on_line = true;
    result.tokens.push_back(end);
    return result;
  }

 private:
  [[nodiscard]] char peek(std::size_t ahead) const {
    return position_ + ahead < text_.size() ? text_[position_ + ahead] : '\0';
  }

  void advance() {
    if (text_[position_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++position_;
  }

  [[nodiscard]] bool starts_number() const {
    const char c = peek(0);
    if (is_digit(c)) return true;
    if (c == '.' && is_digit(peek(1))) return true;
    if (c == '-' || c == '+') {
      return is_digit(peek(1)) || (peek(1) == '.' && is_digit(peek(2)));
    }
    return false;
  }

  void lex_number() {
    if (peek(0) == '-' || peek(0) == '+') advance();
    if (peek(0) == '0' && (peek(1) == 'x' || peek(1) == 'X')) {
      advance();
      advance();
      while (std::isxdigit(static_cast<unsigned char>(peek(0))) != 0)
        advance();
      return;
    }
    while (is_digit(peek(0)))
      advance();
    if (peek(0) == '.') {
      advance();
      while (is_digit(peek(0)))
        advance();
    }
    if ((peek(0) == 'e' || peek(0) == 'E') &&
        (is_digit(peek(1)) || ((peek(1) == '-' || peek(1) == '+') && is_digit(peek(2))))) {
      advance();
      advance();
      while (is_digit(peek(0)))
        advance();
    }
  }

  // DBC strings have no escapes in Vector's grammar; cantools and others write \" and \\,
  // so those two are understood.
  bool lex_string(Token& token) {
    token.kind = TokenKind::string;
    advance();  // opening quote
    while (position_ < text_.size()) {
      const char c = text_[position_];
      if (c == '\\' && (peek(1) == '"' || peek(1) == '\\')) {
        token.string_value.push_back(peek(1));
        advance();
        advance();
        continue;
      }
      if (c == '"') {
        advance();
        return true;
      }
      if (c != '\r') token.string_value.push_back(c);
      advance();
    }
    return false;
  }

  std::string_view text_;
  std::size_t position_ = 0;
  std::uint32_t line_ = 1;
  std::uint32_t column_ = 1;
};

}  // namespace

LexResult tokenize(std::string_view text) {
  return Lexer(text).run();
}

}  // namespace flyshift::dbc::detail
