// Vector ASC logs (CANoe/CANalyzer "ASCII logging"): a zero-allocation line parser, a line
// formatter and a streaming reader.
//
// What is read (one event a line, white-space separated; TIME in seconds with 1..9 fraction
// digits, relative to the start of the measurement; CH the channel number; ids in the
// header's base, extended ids with a trailing 'x'):
//     TIME CH ID Rx|Tx d DLC B0 B1 ...  [Length = ... BitCount = ... ID = ...]   classic data
//     TIME CH ID Rx|Tx r [DLC] [...]                                             classic remote
//     TIME CH ErrorFrame [...]                                                   error frame
//     TIME CANFD CH Rx|Tx ID [NAME] BRS ESI DLC LEN B0 ... [DURATION BITS FLAGS ...]  CAN FD
//     TIME CANFD CH Rx|Tx ErrorFrame [...]                                       FD error frame
// A CANFD line with LEN 0 and the remote bit (0x10) in FLAGS is a classic remote frame
// logged in FD form. Header lines: `date ...`, `base hex|dec [timestamps absolute|relative]`
// (relative: each time is the distance to the event before), `[no] internal events logged`,
// `Begin Triggerblock ...`, `End TriggerBlock`, `// comments`. Other timed events (Start of
// measurement, Statistic, chip status, J1939TP, ...) are skipped, as python-can's ASCReader
// skips them. A classic frame's DLC above 8 (9..15, and up to 64 as some writers put the
// length there) carries 8 bytes, as python-can reads it.
//
// An error frame in ASC carries no error class: it is read as CanFlag::kError, id 0,
// length 0. Channels keep their ASC number as the interface name ("1", "2").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "flyshift/hal/byte_source.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "flyshift/hal/line_reader.hpp"

namespace flyshift::hal {

enum class AscLineKind : std::uint8_t {
  kFrame,   // `frame`, `info` set
  kHeader,  // a header or comment line (may change the context)
  kEvent,   // a timed event that is not a frame (skipped)
  kBlank,
  kError,  // malformed; `error` says where and why
};

// What the header says about the lines after it.
struct AscContext {
  bool decimal = false;              // base dec: ids, DLCs and data in decimal
  bool relative_timestamps = false;  // timestamps relative to the previous event
  std::int64_t last_timestamp_ns = 0;
};

struct AscLineInfo {
  std::string_view channel;  // a view into the line
  CandumpDirection direction = CandumpDirection::kUnknown;
};

// Parses one line (without '\n'; a trailing '\r' is ignored). Allocates nothing.
[[nodiscard]] AscLineKind parse_asc_line(std::string_view line, AscContext& context,
                                         CanFrame& frame, AscLineInfo& info,
                                         CandumpLineError& error);

// The header a writer puts first (base hex, absolute timestamps, a Begin Triggerblock).
[[nodiscard]] std::string asc_header();
inline constexpr std::string_view kAscFooter = "End TriggerBlock\n";

// Longest line format_asc_line() writes, not counting the channel.
inline constexpr std::size_t kAscMaxLineLengthWithoutChannel = 320;

// Writes `frame` as an ASC line (with '\n') on `channel` into `out`; returns the number of
// chars, 0 if `out` is too small. Timestamps in seconds with 6 decimals (microseconds).
[[nodiscard]] std::size_t format_asc_line(const CanFrame& frame, std::string_view channel,
                                          CandumpDirection direction, std::span<char> out);

class AscReader {
 public:
  // `source` must outlive the reader.
  explicit AscReader(ByteSource& source,
                     std::size_t buffer_bytes = LineReader::kDefaultBufferBytes);

  // Next frame, skipping header, event, blank and malformed lines; false at the end.
  [[nodiscard]] bool next(CandumpRecord& record);

  void set_error_handler(std::function<void(const LogLineError&)> handler) {
    errors_.set_handler(std::move(handler));
  }
  [[nodiscard]] const std::vector<LogLineError>& errors() const { return errors_.kept(); }
  [[nodiscard]] std::uint64_t error_count() const { return errors_.count(); }
  [[nodiscard]] std::uint64_t lines_read() const { return lines_.line_number(); }
  [[nodiscard]] std::uint64_t frames_read() const { return frames_read_; }
  [[nodiscard]] std::uint64_t events_skipped() const { return events_skipped_; }
  [[nodiscard]] std::uint64_t bytes_read() const { return lines_.bytes_consumed(); }
  [[nodiscard]] bool io_failed() const { return lines_.source_failed(); }
  [[nodiscard]] const std::string& io_error() const { return lines_.source_error(); }

 private:
  LineReader lines_;
  AscContext context_;
  std::uint64_t frames_read_ = 0;
  std::uint64_t events_skipped_ = 0;
  LogErrorList errors_;
};

}  // namespace flyshift::hal
