// What the two log-reader targets (candump_reader, asc_reader) share: their input layout
// and the check of a streaming reader against the line parser.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "flyshift/hal/candump_log.hpp"
#include "fuzz_check.hpp"

namespace flyshift::fuzz {

// The first byte picks the streaming reader's buffer size (small, so that refills and
// over-long lines happen); the rest is the log. `size` > 0.
struct LogInput {
  std::size_t buffer_bytes;
  std::string_view text;
};
inline LogInput log_input(const std::uint8_t* data, std::size_t size) {
  return {16 + static_cast<std::size_t>(data[0]) * 4,
          std::string_view(reinterpret_cast<const char*>(data + 1), size - 1)};
}

// Calls on_line(line) for every '\n'-separated line of `text`; returns the longest length.
template <typename OnLine>
std::size_t for_each_line(std::string_view text, OnLine on_line) {
  std::size_t longest = 0;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(begin, end - begin);
    longest = line.size() > longest ? line.size() : longest;
    on_line(line);
    begin = end + 1;
  }
  return longest;
}

// The streaming reader meets the line parser's `frames` when no line exceeded its buffer;
// each record and each error names a line (and an error a column and a reason).
template <typename Reader>
void check_reader(Reader& reader, std::uint64_t frames, std::size_t longest_line,
                  std::size_t buffer_bytes) {
  hal::CandumpRecord record;
  std::uint64_t read = 0;
  while (reader.next(record)) {
    FLYSHIFT_FUZZ_CHECK(record.line_number >= 1 && record.line_number <= reader.lines_read());
    ++read;
  }
  FLYSHIFT_FUZZ_CHECK(read == reader.frames_read());
  for (const hal::LogLineError& error : reader.errors()) {
    FLYSHIFT_FUZZ_CHECK(error.line_number >= 1 && error.column >= 1 && !error.reason.empty());
  }
  if (longest_line + 1 < buffer_bytes) FLYSHIFT_FUZZ_CHECK(read == frames);
}

}  // namespace flyshift::fuzz
