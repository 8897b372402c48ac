#include "flyshift/dbc/text_encoding.hpp"

#include <array>
#include <cstdint>

namespace flyshift::dbc {
namespace {

// Windows-1252 code points for bytes 0x80..0x9F; the rest of 0xA0..0xFF equals Latin-1.
constexpr std::array<std::uint16_t, 32> kCp1252High = {
    0x20AC, 0x0081, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
    0x2039, 0x0152, 0x008D, 0x017D, 0x008F, 0x0090, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
    0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0x009D, 0x017E, 0x0178};

void append_utf8(std::string& out, std::uint32_t code_point) {
  if (code_point < 0x80U) {
    out.push_back(static_cast<char>(code_point));
  } else if (code_point < 0x800U) {
    out.push_back(static_cast<char>(0xC0U | (code_point >> 6U)));
    out.push_back(static_cast<char>(0x80U | (code_point & 0x3FU)));
  } else {
    out.push_back(static_cast<char>(0xE0U | (code_point >> 12U)));
    out.push_back(static_cast<char>(0x80U | ((code_point >> 6U) & 0x3FU)));
    out.push_back(static_cast<char>(0x80U | (code_point & 0x3FU)));
  }
}

}  // namespace

bool is_valid_utf8(std::string_view bytes) {
  std::size_t index = 0;
  while (index < bytes.size()) {
    const auto lead = static_cast<std::uint8_t>(bytes[index]);
    std::size_t continuation_count = 0;
    std::uint32_t code_point = 0;
    if (lead < 0x80U) {
      ++index;
      continue;
    }
    if ((lead & 0xE0U) == 0xC0U) {
      continuation_count = 1;
      code_point = lead & 0x1FU;
    } else if ((lead & 0xF0U) == 0xE0U) {
      continuation_count = 2;
      code_point = lead & 0x0FU;
    } else if ((lead & 0xF8U) == 0xF0U) {
      continuation_count = 3;
      code_point = lead & 0x07U;
    } else {
      return false;
    }
    if (index + continuation_count >= bytes.size()) return false;
    for (std::size_t k = 1; k <= continuation_count; ++k) {
      const auto next = static_cast<std::uint8_t>(bytes[index + k]);
      if ((next & 0xC0U) != 0x80U) return false;
      code_point = (code_point << 6U) | (next & 0x3FU);
    }
    // Overlong forms and surrogates are not UTF-8.
    constexpr std::array<std::uint32_t, 4> kMinimumForLength = {0, 0x80, 0x800, 0x10000};
    if (code_point < kMinimumForLength[continuation_count] || code_point > 0x10FFFFU ||
        (code_point >= 0xD800U && code_point <= 0xDFFFU)) {
      return false;
    }
    index += continuation_count + 1;
  }
  return true;
}

DecodedText decode_dbc_bytes(std::string_view bytes) {
  constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
  if (is_valid_utf8(bytes)) {
    if (bytes.substr(0, kByteOrderMark.size()) == kByteOrderMark) {
      bytes.remove_prefix(kByteOrderMark.size());
    }
    return {std::string(bytes), SourceEncoding::utf8};
  }
  DecodedText decoded{{}, SourceEncoding::cp1252};
  decoded.utf8.reserve(bytes.size() + bytes.size() / 8);
  for (const char byte_char : bytes) {
    const auto byte = static_cast<std::uint8_t>(byte_char);
    if (byte >= 0x80U && byte < 0xA0U) {
      append_utf8(decoded.utf8, kCp1252High[byte - 0x80U]);
    } else {
      append_utf8(decoded.utf8, byte);
    }
  }
  return decoded;
}

}  // namespace flyshift::dbc
