// libFuzzer target: the candump log reader on arbitrary bytes. The first byte picks the
// streaming reader's buffer size (small, so that refills and over-long lines happen).
// Properties: every line the line parser takes as a frame is written back by the formatter
// (nanosecond timestamps) and parses to the same frame, interface and direction; the
// streaming reader meets the same frames as the line parser when no line exceeds its
// buffer; every error it reports has a line number and a reason.
#include <array>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>

#include "flyshift/hal/candump_log.hpp"
#include "fuzz_check.hpp"

namespace {

using flyshift::hal::CandumpLineKind;

// Parses one line and checks the format/parse round trip; true when it is a frame.
bool round_trip(std::string_view line) {
  flyshift::hal::CanFrame frame{};
  flyshift::hal::CandumpLineInfo info;
  flyshift::hal::CandumpLineError error;
  const CandumpLineKind kind = flyshift::hal::parse_candump_line(line, frame, info, error);
  if (kind == CandumpLineKind::kError) {
    FLYSHIFT_FUZZ_CHECK(error.column >= 1 && error.column <= line.size() + 1);
    FLYSHIFT_FUZZ_CHECK(error.reason != nullptr && error.reason[0] != '\0');
  }
  if (kind != CandumpLineKind::kFrame) return false;
  FLYSHIFT_FUZZ_CHECK(frame.timestamp_ns >= 0);
  std::array<char, flyshift::hal::kCandumpMaxLineLengthWithoutInterface + 256> out{};
  if (info.interface.size() > 256) return true;  // the formatter's buffer bounds the name
  const std::size_t written = flyshift::hal::format_candump_line(
      frame, info.interface, out, flyshift::hal::CandumpTimestampDigits::kNanoseconds,
      info.direction);
  FLYSHIFT_FUZZ_CHECK(written > 1 && out[written - 1] == '\n');
  flyshift::hal::CanFrame again{};
  flyshift::hal::CandumpLineInfo again_info;
  const CandumpLineKind again_kind = flyshift::hal::parse_candump_line(
      std::string_view(out.data(), written - 1), again, again_info, error);
  FLYSHIFT_FUZZ_CHECK(again_kind == CandumpLineKind::kFrame);
  FLYSHIFT_FUZZ_CHECK(again.same_content(frame));
  FLYSHIFT_FUZZ_CHECK(again.timestamp_ns == frame.timestamp_ns);
  FLYSHIFT_FUZZ_CHECK(again_info.interface == info.interface);
  FLYSHIFT_FUZZ_CHECK(again_info.direction == info.direction);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t buffer_bytes = 16 + static_cast<std::size_t>(data[0]) * 4;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);

  std::uint64_t frames = 0;
  std::size_t longest_line = 0;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(begin, end - begin);
    longest_line = line.size() > longest_line ? line.size() : longest_line;
    frames += round_trip(line) ? 1U : 0U;
    begin = end + 1;
  }

  std::istringstream input{std::string(text)};
  flyshift::hal::CandumpReader reader(input, buffer_bytes);
  flyshift::hal::CandumpRecord record;
  std::uint64_t read = 0;
  while (reader.next(record)) {
    FLYSHIFT_FUZZ_CHECK(record.line_number >= 1 && record.line_number <= reader.lines_read());
    ++read;
  }
  FLYSHIFT_FUZZ_CHECK(read == reader.frames_read());
  for (const flyshift::hal::CandumpError& error : reader.errors()) {
    FLYSHIFT_FUZZ_CHECK(error.line_number >= 1 && !error.reason.empty());
  }
  if (longest_line + 1 < buffer_bytes) FLYSHIFT_FUZZ_CHECK(read == frames);
  return 0;
}
