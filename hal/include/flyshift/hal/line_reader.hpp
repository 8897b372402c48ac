// Lines of a log file, a large buffer at a time, with their numbers: what the candump and
// ASC readers share. Also the record of malformed lines that both keep.
//
// The reader refills one buffer (1 MiB by default) from a ByteSource and hands out views
// of whole lines in it, so a line costs one memchr and no copy or allocation. A line longer
// than the buffer is handed out cut, with too_long() set, and the rest of it is skipped.
// Memory stays constant whatever the size of the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/hal/byte_source.hpp"

namespace flyshift::hal {

// What separates the fields of a candump or ASC line: a space or a tab.
[[nodiscard]] constexpr bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

class LineReader {
 public:
  static constexpr std::size_t kDefaultBufferBytes = std::size_t{1} << 20U;

  // `source` must outlive the reader.
  explicit LineReader(ByteSource& source, std::size_t buffer_bytes = kDefaultBufferBytes);

  // The next line without its '\n' (a '\r' before it stays); false at the end of input
  // or when the source failed (see source_failed()). The view is valid until the next call.
  [[nodiscard]] bool next(std::string_view& line);

  // The last line was longer than the buffer: `line` holds its beginning only.
  [[nodiscard]] bool too_long() const { return too_long_; }
  [[nodiscard]] std::uint64_t line_number() const { return line_number_; }
  [[nodiscard]] std::uint64_t bytes_consumed() const { return bytes_consumed_; }
  [[nodiscard]] bool source_failed() const { return source_->failed(); }
  [[nodiscard]] const std::string& source_error() const { return source_->error(); }

 private:
  [[nodiscard]] bool refill();
  void skip_rest_of_line();

  ByteSource* source_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0;  // first unconsumed byte in buffer_
  std::size_t end_ = 0;    // one past the last valid byte
  bool eof_ = false;
  bool too_long_ = false;
  std::uint64_t line_number_ = 0;
  std::uint64_t bytes_consumed_ = 0;
  std::string cut_line_;  // the start of a line longer than the buffer
};

// A malformed line of a log: where and why.
struct LogLineError {
  std::uint64_t line_number = 0;  // 1-based
  std::size_t column = 0;         // 1-based
  std::string reason;
  std::string line;  // the offending line, cut at kExcerptChars
};

// Counts every malformed line, keeps the first kMaxKept (memory stays constant) and hands
// each to a handler as it is met.
class LogErrorList {
 public:
  static constexpr std::size_t kMaxKept = 100;
  static constexpr std::size_t kExcerptChars = 200;

  void set_handler(std::function<void(const LogLineError&)> handler) {
    handler_ = std::move(handler);
  }
  void report(std::uint64_t line_number, std::string_view line, std::size_t column,
              std::string_view reason);

  [[nodiscard]] const std::vector<LogLineError>& kept() const { return kept_; }
  [[nodiscard]] std::uint64_t count() const { return count_; }

 private:
  std::vector<LogLineError> kept_;
  std::uint64_t count_ = 0;
  std::function<void(const LogLineError&)> handler_;
};

}  // namespace flyshift::hal
