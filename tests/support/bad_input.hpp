// What the bad-input catalogues of the tools' tests feed them (issue 8): binary garbage, a
// text re-encoded as UTF-16, and a file read whole.
#pragma once

#include <cstddef>
#include <fstream>
#include <sstream>
#include <string>

namespace flyshift::test_support {

// `bytes` bytes of every value, NUL included, in no order a text format would take.
inline std::string binary_garbage(std::size_t bytes = 4096) {
  std::string garbage(bytes, '\0');
  for (std::size_t i = 0; i < garbage.size(); ++i)
    garbage[i] = static_cast<char>(i * 131 + 7);
  return garbage;
}

// `text` (ASCII) as UTF-16LE with its byte-order mark: the file a Windows editor may save.
inline std::string utf16_le(const std::string& text) {
  std::string wide = "\xff\xfe";
  for (const char c : text) {
    wide += c;
    wide += '\0';
  }
  return wide;
}

// The whole file ("" when unreadable). Through rdbuf, not istreambuf_iterator: GCC 12 at
// -O3 warns of a null dereference in the latter (-Wnull-dereference, a false positive that
// -Werror makes an error).
inline std::string read_file(const std::string& path) {
  std::ostringstream text;
  text << std::ifstream(path, std::ios::binary).rdbuf();
  return text.str();
}

}  // namespace flyshift::test_support
