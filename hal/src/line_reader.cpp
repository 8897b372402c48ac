#include "flyshift/hal/line_reader.hpp"

#include <algorithm>
#include <cstring>

namespace flyshift::hal {

LineReader::LineReader(ByteSource& source, std::size_t buffer_bytes)
    : source_(&source), buffer_(std::max<std::size_t>(buffer_bytes, 256)) {}

bool LineReader::refill() {
  if (eof_) return false;
  // Keep the partial line at the front, fill the rest.
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buffer_.size()) return false;
  const std::size_t got = source_->read({buffer_.data() + end_, buffer_.size() - end_});
  if (got == 0) {
    eof_ = true;
    return false;
  }
  end_ += got;
  return true;
}

void LineReader::skip_rest_of_line() {
  begin_ = end_;
  while (refill()) {
    const auto* newline = static_cast<const char*>(std::memchr(buffer_.data(), '\n', end_));
    if (newline != nullptr) {
      begin_ = static_cast<std::size_t>(newline - buffer_.data()) + 1;
      bytes_consumed_ += begin_;
      return;
    }
    bytes_consumed_ += end_;
    begin_ = end_;
  }
}

bool LineReader::next(std::string_view& line) {
  too_long_ = false;
  for (;;) {
    const char* start = buffer_.data() + begin_;
    const auto* newline = static_cast<const char*>(std::memchr(start, '\n', end_ - begin_));
    if (newline != nullptr) {
      const auto length = static_cast<std::size_t>(newline - start);
      line = {start, length};
      begin_ += length + 1;
      bytes_consumed_ += length + 1;
      ++line_number_;
      return true;
    }
    if (end_ - begin_ == buffer_.size()) {
      // Longer than the whole buffer: hand out a copy of its start (the buffer is about to
      // be reused), then drop bytes up to its end.
      ++line_number_;
      too_long_ = true;
      cut_line_.assign(start, std::min<std::size_t>(end_ - begin_, LogErrorList::kExcerptChars));
      bytes_consumed_ += end_ - begin_;
      skip_rest_of_line();
      line = cut_line_;
      return true;
    }
    if (!refill()) {
      // A failed source (a truncated gzip stream) ends mid-line: that part is not a line.
      if (begin_ == end_ || source_->failed()) return false;
      line = {buffer_.data() + begin_, end_ - begin_};  // the last line, without '\n'
      bytes_consumed_ += end_ - begin_;
      begin_ = end_;
      ++line_number_;
      return true;
    }
  }
}

void LogErrorList::report(std::uint64_t line_number, std::string_view line, std::size_t column,
                          std::string_view reason) {
  ++count_;
  if (!handler_ && kept_.size() >= kMaxKept) return;
  LogLineError error{line_number, column, std::string(reason),
                     std::string(line.substr(0, kExcerptChars))};
  if (handler_) handler_(error);
  if (kept_.size() < kMaxKept) kept_.push_back(std::move(error));
}

}  // namespace flyshift::hal
