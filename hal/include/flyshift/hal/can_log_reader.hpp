// Any CAN log the HAL reads, by file name: candump (-L / -l, every variant of
// candump_log.hpp) or Vector ASC (asc_log.hpp), plain or gzip-compressed, told apart by
// their content (the first non-blank line), so that a renamed or compressed file still
// reads. Streamed through one buffer: constant memory for any size.
//
//     CanLogReader log("drive.asc.gz");
//     if (!log.ok()) fail(log.open_error());
//     CandumpRecord record;
//     while (log.next(record)) use(record);
//     if (log.io_failed()) fail(log.io_error());   // e.g. a truncated gzip stream
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/hal/asc_log.hpp"
#include "flyshift/hal/byte_source.hpp"
#include "flyshift/hal/candump_log.hpp"

namespace flyshift::hal {

enum class CanLogFormat : std::uint8_t { kAuto, kCandump, kAsc };

// "candump", "asc", "auto"; nullopt for anything else.
[[nodiscard]] std::optional<CanLogFormat> parse_can_log_format(std::string_view name);
[[nodiscard]] std::string_view can_log_format_name(CanLogFormat format);

// The format of a log that starts with `head` (its first bytes, decompressed): candump
// when the first non-blank line starts with '(' or "DROPCOUNT", ASC when it is an ASC
// header line or starts with a timestamp; kAuto when it is neither (binary data, an empty
// file, another format).
[[nodiscard]] CanLogFormat detect_can_log_format(std::string_view head);

class CanLogReader {
 public:
  // Opens `path` ("-": standard input). kAuto detects the format from the content.
  explicit CanLogReader(const std::string& path, CanLogFormat format = CanLogFormat::kAuto,
                        std::size_t buffer_bytes = LineReader::kDefaultBufferBytes);
  ~CanLogReader();
  CanLogReader(const CanLogReader&) = delete;
  CanLogReader& operator=(const CanLogReader&) = delete;
  CanLogReader(CanLogReader&&) = delete;
  CanLogReader& operator=(CanLogReader&&) = delete;

  // False when the file could not be opened or its format not recognised (open_error()).
  [[nodiscard]] bool ok() const { return open_error_.empty(); }
  [[nodiscard]] const std::string& open_error() const { return open_error_; }
  [[nodiscard]] CanLogFormat format() const { return format_; }
  [[nodiscard]] bool compressed() const { return compressed_; }

  [[nodiscard]] bool next(CandumpRecord& record);

  void set_error_handler(std::function<void(const LogLineError&)> handler);
  [[nodiscard]] const std::vector<LogLineError>& errors() const;
  [[nodiscard]] std::uint64_t error_count() const;
  [[nodiscard]] std::uint64_t lines_read() const;
  [[nodiscard]] std::uint64_t frames_read() const;
  // Bytes of (decompressed) text consumed so far, for progress.
  [[nodiscard]] std::uint64_t bytes_read() const;
  // Size of the file on disk (compressed size for gzip); 0 when unknown (a pipe).
  [[nodiscard]] std::uint64_t file_bytes() const { return file_bytes_; }
  [[nodiscard]] bool io_failed() const;
  [[nodiscard]] const std::string& io_error() const;

 private:
  class PrefixedSource;
  std::unique_ptr<ByteSource> source_;
  std::unique_ptr<CandumpReader> candump_;
  std::unique_ptr<AscReader> asc_;
  CanLogFormat format_ = CanLogFormat::kAuto;
  bool compressed_ = false;
  std::uint64_t file_bytes_ = 0;
  std::string open_error_;
  std::vector<LogLineError> no_errors_;
  std::string no_error_;
};

}  // namespace flyshift::hal
