// libFuzzer target: the Vector ASC reader on arbitrary bytes. The first byte picks the
// streaming reader's buffer size (small, so that refills and over-long lines happen).
// Properties: every line the line parser takes as a frame is written back by the formatter
// and parses, in a fresh context (hex, absolute times), to the same frame, channel and
// direction (an error frame's excepted: the format has none for it), its time within the
// formatter's microsecond; the streaming reader meets the
// same frames as the line parser when no line exceeds its buffer; every error names a line
// and a column inside it and gives a reason.
#include <array>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>

#include "flyshift/hal/asc_log.hpp"
#include "flyshift/hal/byte_source.hpp"
#include "fuzz_check.hpp"
#include "log_fuzz_input.hpp"

namespace {

namespace hal = flyshift::hal;
using hal::AscLineKind;

// Parses one line in `context` (the header lines change it) and checks the format/parse
// round trip; true when it is a frame.
bool round_trip(std::string_view line, hal::AscContext& context) {
  hal::CanFrame frame{};
  hal::AscLineInfo info;
  hal::CandumpLineError error;
  const AscLineKind kind = hal::parse_asc_line(line, context, frame, info, error);
  if (kind == AscLineKind::kError) {
    FLYSHIFT_FUZZ_CHECK(error.column >= 1 && error.column <= line.size() + 1);
    FLYSHIFT_FUZZ_CHECK(error.reason != nullptr && error.reason[0] != '\0');
  }
  if (kind != AscLineKind::kFrame) return false;
  FLYSHIFT_FUZZ_CHECK(frame.timestamp_ns >= 0);
  if (info.channel.size() > 256) return true;  // the buffer below bounds the channel name
  std::array<char, hal::kAscMaxLineLengthWithoutChannel + 256> out{};
  const std::size_t written = hal::format_asc_line(frame, info.channel, info.direction, out);
  FLYSHIFT_FUZZ_CHECK(written > 1 && out[written - 1] == '\n');
  hal::AscContext fresh;
  hal::CanFrame again{};
  hal::AscLineInfo again_info;
  const AscLineKind again_kind = hal::parse_asc_line(std::string_view(out.data(), written - 1),
                                                     fresh, again, again_info, error);
  FLYSHIFT_FUZZ_CHECK(again_kind == AscLineKind::kFrame);
  FLYSHIFT_FUZZ_CHECK(again.same_content(frame));
  const std::int64_t drift_ns = again.timestamp_ns - frame.timestamp_ns;
  FLYSHIFT_FUZZ_CHECK(drift_ns > -1000 && drift_ns < 1000);
  FLYSHIFT_FUZZ_CHECK(again_info.channel == info.channel);
  // The writer's error-frame line (`TIME CH ErrorFrame`, as python-can writes it) has no
  // direction field: only an error frame read from a CANFD line had one to lose.
  if (!frame.is_error()) FLYSHIFT_FUZZ_CHECK(again_info.direction == info.direction);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const flyshift::fuzz::LogInput in = flyshift::fuzz::log_input(data, size);
  hal::AscContext context;
  std::uint64_t frames = 0;
  const std::size_t longest_line =
      flyshift::fuzz::for_each_line(in.text, [&frames, &context](std::string_view line) {
        frames += round_trip(line, context) ? 1U : 0U;
      });
  std::istringstream input{std::string(in.text)};
  hal::StreamByteSource source(input);
  hal::AscReader reader(source, in.buffer_bytes);
  flyshift::fuzz::check_reader(reader, frames, longest_line, in.buffer_bytes);
  return 0;
}
