// DBC files come as UTF-8 or as Windows-1252 (Vector's tools on Windows); the parser works
// on UTF-8 only, so other encodings are converted first.
#pragma once

#include <string>
#include <string_view>

namespace flyshift::dbc {

enum class SourceEncoding : unsigned char { utf8, cp1252 };

struct DecodedText {
  std::string utf8;
  SourceEncoding detected = SourceEncoding::utf8;
};

[[nodiscard]] bool is_valid_utf8(std::string_view bytes);

// UTF-8 (a leading byte-order mark is dropped) when the bytes are valid UTF-8, otherwise
// read as Windows-1252 and converted. Every byte sequence converts: the five bytes that
// cp1252 leaves undefined (0x81, 0x8D, 0x8F, 0x90, 0x9D) map to the C1 control characters of
// the same value, so nothing is lost.
[[nodiscard]] DecodedText decode_dbc_bytes(std::string_view bytes);

}  // namespace flyshift::dbc
