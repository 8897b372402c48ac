// Generates the firmware's C++ codec header from a Database (see can_dbc/include/flyshift/
// can/codec_support.hpp for the policy the generated code follows).
#pragma once

#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/dbc/diagnostics.hpp"

namespace flyshift::dbc {

struct GeneratorOptions {
  std::string namespace_name = "flyshift::can";
  std::string source_name;  // shown in the header's banner, e.g. "can_dbc/flyshift.dbc"
};

struct GeneratedHeader {
  std::string text;
  std::vector<Diagnostic> diagnostics;  // errors: the header must not be used
  bool ok = false;
};

[[nodiscard]] GeneratedHeader generate_cpp_header(const Database& database,
                                                  const GeneratorOptions& options);

}  // namespace flyshift::dbc
