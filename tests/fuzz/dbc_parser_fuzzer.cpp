// libFuzzer target: the DBC parser (strict and tolerant) on arbitrary bytes, then everything
// that consumes its Database: the linter, the bus-load calculation, the frame decoder and
// the C++ generator. Properties: every diagnostic points inside the text; strict success
// implies tolerant success with the same messages; a database that parsed without errors
// lints, decodes and generates without crashing.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "flyshift/dbc/bus_load.hpp"
#include "flyshift/dbc/cpp_generator.hpp"
#include "flyshift/dbc/frame_decoder.hpp"
#include "flyshift/dbc/lint.hpp"
#include "flyshift/dbc/parser.hpp"
#include "fuzz_check.hpp"

namespace {

using flyshift::dbc::ParseMode;
using flyshift::dbc::ParseResult;

void check_locations(const ParseResult& result, std::size_t lines) {
  for (const flyshift::dbc::Diagnostic& diagnostic : result.diagnostics) {
    FLYSHIFT_FUZZ_CHECK(diagnostic.location.line <= lines + 1);
    FLYSHIFT_FUZZ_CHECK(!diagnostic.message.empty());
  }
}

void consume(const ParseResult& result, std::span<const std::uint8_t> payload) {
  static_cast<void>(flyshift::dbc::lint_database(result.database));
  static_cast<void>(flyshift::dbc::compute_bus_load(result.database, 500'000.0));
  const flyshift::dbc::FrameDecoder decoder(result.database);
  std::vector<flyshift::dbc::DecodedSignal> decoded;
  for (const flyshift::dbc::Message& message : result.database.messages) {
    FLYSHIFT_FUZZ_CHECK(decoder.find(message.id, message.is_extended) != nullptr);
    static_cast<void>(decoder.decode(message, payload, decoded));
  }
  if (result.ok) {
    static_cast<void>(
        flyshift::dbc::generate_cpp_header(result.database, {"fuzz::ns", "fuzz.dbc"}));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t lines = 1;
  for (const char c : text)
    lines += c == '\n' ? 1U : 0U;
  // The first 64 bytes double as a payload for the decoder.
  const std::span<const std::uint8_t> payload(data, size < 64 ? size : 64);

  const ParseResult strict = flyshift::dbc::parse_dbc(text, ParseMode::strict);
  check_locations(strict, lines);
  FLYSHIFT_FUZZ_CHECK(!strict.ok || !flyshift::dbc::has_errors(strict.diagnostics));
  const ParseResult tolerant = flyshift::dbc::parse_dbc(text, ParseMode::tolerant);
  check_locations(tolerant, lines);
  FLYSHIFT_FUZZ_CHECK(tolerant.ok);
  if (strict.ok) {
    FLYSHIFT_FUZZ_CHECK(tolerant.database.messages.size() == strict.database.messages.size());
  }
  consume(tolerant, payload);
  return 0;
}
