#include "flyshift/dbc/diagnostics.hpp"

#include <algorithm>

namespace flyshift::dbc {

std::string format_diagnostic(const std::string& file_name, const Diagnostic& diagnostic) {
  std::string text = file_name;
  if (diagnostic.location.line != 0) {
    text += ':' + std::to_string(diagnostic.location.line) + ':' +
            std::to_string(diagnostic.location.column);
  }
  switch (diagnostic.severity) {
    case Severity::note:
      text += ": note: ";
      break;
    case Severity::warning:
      text += ": warning: ";
      break;
    case Severity::error:
      text += ": error: ";
      break;
  }
  text += diagnostic.message;
  if (!diagnostic.code.empty()) text += " [" + diagnostic.code + "]";
  return text;
}

bool has_errors(const std::vector<Diagnostic>& diagnostics) {
  return std::any_of(diagnostics.begin(), diagnostics.end(),
                     [](const Diagnostic& d) { return d.severity == Severity::error; });
}

}  // namespace flyshift::dbc
