// DBC parser: text in, a Database and located diagnostics out.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/dbc/diagnostics.hpp"
#include "flyshift/dbc/text_encoding.hpp"

namespace flyshift::dbc {

// strict: for our own contract. Anything the parser does not understand, any reference to
// an undefined node, message, signal or attribute, and any non-UTF-8 input is an error.
// tolerant: for other people's files. The same findings are warnings; a statement that
// cannot be parsed is skipped up to the next statement and parsing goes on.
enum class ParseMode : std::uint8_t { strict, tolerant };

struct ParseResult {
  Database database;
  std::vector<Diagnostic> diagnostics;
  SourceEncoding encoding = SourceEncoding::utf8;
  // False when an error was found: in strict mode any error, in tolerant mode only an error
  // that leaves no usable database (none at present; tolerant always yields one).
  bool ok = false;
};

// Parses raw file bytes (UTF-8 or cp1252).
[[nodiscard]] ParseResult parse_dbc(std::string_view file_bytes, ParseMode mode);

// Reads and parses a file. A file that cannot be read gives ok == false and one error.
[[nodiscard]] ParseResult parse_dbc_file(const std::string& path, ParseMode mode);

}  // namespace flyshift::dbc
