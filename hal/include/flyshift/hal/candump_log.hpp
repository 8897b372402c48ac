// candump log files (`candump -L` / `candump -l`, canplayer, python-can's CanutilsLogWriter):
// a zero-allocation line parser, a line formatter, and a streaming reader and writer.
//
// Line format (one frame a line):
//     (1436509052.249713) vcan0 123#11223344            classic, 11-bit id (3 hex digits)
//     (1436509052.249713) vcan0 12345678#1122           classic, 29-bit id (8 hex digits)
//     (1436509052.249713) vcan0 123#R   123#R5           remote frame, optional DLC 0..8
//     (1436509052.249713) vcan0 123##1AABBCC             CAN FD: '##', one flags nibble
//                                                        (0x1 BRS, 0x2 ESI, 0x4 FDF), data
//     (1436509052.249713) vcan0 20000080#0000000000000000 error frame: CAN_ERR_FLAG
//                                                        (0x20000000) in an 8-digit id
// Also read: 1 to 9 fraction digits in the timestamp (candump writes 6, some tools 9);
// '.' between data bytes; a classic 8-byte frame's `_<dlc>` suffix (DLC 9..F, dropped);
// python-can's trailing direction field ` R` (received) / ` T` (transmitted); any flags
// nibble (unknown bits are ignored: new kernels set FDF 0x4 on every FD frame); lines
// `DROPCOUNT: dropped N CAN frame(s) on '...' socket (total drops M)`; blank lines.
//
// Usage, host side (flyshift-dbc decode, replay):
//     std::ifstream file(path, std::ios::binary);
//     flyshift::hal::CandumpReader reader(file);
//     flyshift::hal::CandumpRecord record;
//     while (reader.next(record)) use(record.frame, record.interface);
//     for (const auto& e : reader.errors()) report(e.line_number, e.column, e.reason);
// A malformed line is skipped and reported (line number, column, reason); reading goes
// on. The reader fills a large buffer before it parses, which suits files; a live pipe is
// parsed a buffer at a time. Memory stays constant: the reader keeps one buffer and the first
// kMaxKeptErrors errors (set_error_handler() sees every one).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/hal/byte_source.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/hal/line_reader.hpp"

namespace flyshift::hal {

enum class CandumpLineKind : std::uint8_t {
  kFrame,      // `frame` and `info.interface`, `info.direction` are set
  kDropCount,  // a DROPCOUNT line; `info.dropped_frames` is set
  kBlank,      // empty or white space only
  kError,      // malformed; `error` says where and why
};

enum class CandumpDirection : std::uint8_t { kUnknown, kRx, kTx };

struct CandumpLineInfo {
  std::string_view interface;  // a view into the parsed line
  CandumpDirection direction = CandumpDirection::kUnknown;
  std::uint64_t dropped_frames = 0;
};

struct CandumpLineError {
  std::size_t column = 0;   // 1-based column of the offending character
  const char* reason = "";  // static text, no allocation
};

// Parses one line (without its '\n'; a trailing '\r' is ignored). Allocates nothing; on
// kFrame `frame` is fully overwritten (bytes beyond its length are not cleared).
[[nodiscard]] CandumpLineKind parse_candump_line(std::string_view line, CanFrame& frame,
                                                 CandumpLineInfo& info, CandumpLineError& error);

enum class CandumpTimestampDigits : std::uint8_t { kMicroseconds = 6, kNanoseconds = 9 };

// Longest line format_candump_line() writes, not counting the interface name.
inline constexpr std::size_t kCandumpMaxLineLengthWithoutInterface = 200;

// Writes `frame` as a candump -L line, with '\n', into `out`; returns the number of chars
// written, 0 if `out` is too small. Negative timestamps are written as 0.
[[nodiscard]] std::size_t format_candump_line(
    const CanFrame& frame, std::string_view interface, std::span<char> out,
    CandumpTimestampDigits digits = CandumpTimestampDigits::kMicroseconds,
    CandumpDirection direction = CandumpDirection::kUnknown);

struct CandumpRecord {
  CanFrame frame;
  std::string_view interface;  // valid until the next call of CandumpReader::next()
  CandumpDirection direction = CandumpDirection::kUnknown;
  std::uint64_t line_number = 0;  // 1-based
};

using CandumpError = LogLineError;

class CandumpReader {
 public:
  static constexpr std::size_t kDefaultBufferBytes = LineReader::kDefaultBufferBytes;
  static constexpr std::size_t kMaxKeptErrors = LogErrorList::kMaxKept;

  // Reads from `input`, which must outlive the reader. Lines longer than the buffer are
  // reported as errors and skipped.
  explicit CandumpReader(std::istream& input, std::size_t buffer_bytes = kDefaultBufferBytes);
  // Reads from a byte source (a file, a gzip stream: byte_source.hpp), which must outlive
  // the reader. The fast path: no iostreams.
  explicit CandumpReader(ByteSource& source, std::size_t buffer_bytes = kDefaultBufferBytes);

  // Next frame, skipping blank, DROPCOUNT and malformed lines. False at the end of input
  // (or when the input fails; see io_failed()).
  [[nodiscard]] bool next(CandumpRecord& record);

  // Called for every malformed line as it is met (in addition to errors()).
  void set_error_handler(std::function<void(const CandumpError&)> handler) {
    errors_.set_handler(std::move(handler));
  }
  [[nodiscard]] const std::vector<CandumpError>& errors() const { return errors_.kept(); }
  [[nodiscard]] std::uint64_t error_count() const { return errors_.count(); }
  [[nodiscard]] std::uint64_t lines_read() const { return lines_.line_number(); }
  [[nodiscard]] std::uint64_t frames_read() const { return frames_read_; }
  [[nodiscard]] std::uint64_t bytes_read() const { return lines_.bytes_consumed(); }
  // Sum of the counts of every DROPCOUNT line: frames the recorder lost.
  [[nodiscard]] std::uint64_t dropped_frames() const { return dropped_frames_; }
  [[nodiscard]] bool io_failed() const { return lines_.source_failed(); }
  [[nodiscard]] const std::string& io_error() const { return lines_.source_error(); }

 private:
  std::unique_ptr<ByteSource> owned_source_;  // the istream adapter, when given a stream
  LineReader lines_;
  std::uint64_t frames_read_ = 0;
  std::uint64_t dropped_frames_ = 0;
  LogErrorList errors_;
};

class CandumpWriter {
 public:
  explicit CandumpWriter(std::ostream& output,
                         CandumpTimestampDigits digits = CandumpTimestampDigits::kMicroseconds)
      : output_(&output), digits_(digits) {}

  // False when the stream has failed.
  [[nodiscard]] bool write(const CanFrame& frame, std::string_view interface,
                           CandumpDirection direction = CandumpDirection::kUnknown);

  // A DROPCOUNT line as candump writes it, so that a recording says where it lost frames
  // (feed it the growth of BusCounters::rx_dropped): "DROPCOUNT: dropped 3 CAN frames on
  // 'vcan0' socket (total drops 7)".
  [[nodiscard]] bool write_drop_count(std::uint64_t dropped, std::string_view interface,
                                      std::uint64_t total_dropped);

 private:
  std::ostream* output_;
  CandumpTimestampDigits digits_;
  std::string line_;
};

}  // namespace flyshift::hal
