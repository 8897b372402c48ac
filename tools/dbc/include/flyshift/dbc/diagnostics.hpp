// Findings of the parser and the linter, located in the input file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"

namespace flyshift::dbc {

enum class Severity : std::uint8_t { note, warning, error };

struct Diagnostic {
  Severity severity = Severity::error;
  SourceLocation location;
  std::string code;  // short, stable identifier of the kind of finding ("unknown-keyword")
  std::string message;
};

// "file:line:column: error: message [code]", the form compilers use, so editors can jump.
[[nodiscard]] std::string format_diagnostic(const std::string& file_name,
                                            const Diagnostic& diagnostic);

[[nodiscard]] bool has_errors(const std::vector<Diagnostic>& diagnostics);

}  // namespace flyshift::dbc
