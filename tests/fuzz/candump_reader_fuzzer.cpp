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
#include "log_fuzz_input.hpp"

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
  const flyshift::fuzz::LogInput in = flyshift::fuzz::log_input(data, size);
  std::uint64_t frames = 0;
  const std::size_t longest_line = flyshift::fuzz::for_each_line(
      in.text, [&frames](std::string_view line) { frames += round_trip(line) ? 1U : 0U; });
  std::istringstream input{std::string(in.text)};
  flyshift::hal::CandumpReader reader(input, in.buffer_bytes);
  flyshift::fuzz::check_reader(reader, frames, longest_line, in.buffer_bytes);
  return 0;
}
