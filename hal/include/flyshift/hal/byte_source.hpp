// Byte sources for the log readers: a file (plain POSIX reads, large blocks, no iostreams),
// a gzip stream over another source, and an adapter for a std::istream (pipes, tests).
//
// The readers pull bytes a large block at a time into their own buffer, so one read()
// call per megabyte is all a source must do fast. A source never throws: read() returns 0
// at the end of input and on failure; failed() and error() tell the two apart.
//
// Host side (hal_log): allocates at open, not while reading.
#pragma once

#include <cstddef>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>

namespace flyshift::hal {

class ByteSource {
 public:
  ByteSource() = default;
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;
  ByteSource(ByteSource&&) = delete;
  ByteSource& operator=(ByteSource&&) = delete;
  virtual ~ByteSource() = default;

  // Up to out.size() bytes; 0 at the end of input or on failure.
  [[nodiscard]] virtual std::size_t read(std::span<char> out) = 0;

  [[nodiscard]] bool failed() const { return !error_.empty(); }
  // Why reading failed ("" while it has not): the file name and the cause.
  [[nodiscard]] const std::string& error() const { return error_; }

 protected:
  void set_error(std::string error) {
    if (error_.empty()) error_ = std::move(error);
  }

 private:
  std::string error_;
};

// A file read with read(2); "-" is standard input.
class FileByteSource final : public ByteSource {
 public:
  // Check failed() after construction: a missing or unreadable file (or a directory) fails
  // at once, with the name and strerror in error().
  explicit FileByteSource(const std::string& path);
  ~FileByteSource() override;
  FileByteSource(const FileByteSource&) = delete;
  FileByteSource& operator=(const FileByteSource&) = delete;
  FileByteSource(FileByteSource&&) = delete;
  FileByteSource& operator=(FileByteSource&&) = delete;

  [[nodiscard]] std::size_t read(std::span<char> out) override;
  // Reads without consuming: the first bytes of the file, for format detection (at most
  // out.size(); fewer for a short file). Only before the first read().
  [[nodiscard]] std::size_t peek(std::span<char> out);

 private:
  std::string path_;
  int fd_ = -1;
  bool owns_fd_ = false;
  std::string peeked_;  // bytes peek() took from a pipe, handed out first by read()
  std::size_t peeked_used_ = 0;
};

// Decompresses a gzip stream (RFC 1952; concatenated members, as `cat a.gz b.gz` makes,
// are read one after another). A corrupt or truncated stream fails with zlib's reason.
class GzipByteSource final : public ByteSource {
 public:
  GzipByteSource(std::unique_ptr<ByteSource> compressed, std::string name);
  ~GzipByteSource() override;
  GzipByteSource(const GzipByteSource&) = delete;
  GzipByteSource& operator=(const GzipByteSource&) = delete;
  GzipByteSource(GzipByteSource&&) = delete;
  GzipByteSource& operator=(GzipByteSource&&) = delete;

  [[nodiscard]] std::size_t read(std::span<char> out) override;

 private:
  struct State;
  std::unique_ptr<ByteSource> compressed_;
  std::string name_;
  std::unique_ptr<State> state_;
};

// A std::istream (which must outlive the source).
class StreamByteSource final : public ByteSource {
 public:
  explicit StreamByteSource(std::istream& input, std::string name = "input")
      : input_(&input), name_(std::move(name)) {}
  [[nodiscard]] std::size_t read(std::span<char> out) override;

 private:
  std::istream* input_;
  std::string name_;
};

// The file at `path` ("-": standard input), decompressed when it starts with the gzip
// magic bytes (whatever its name). On failure returns a source whose failed() is true.
[[nodiscard]] std::unique_ptr<ByteSource> open_byte_source(const std::string& path);

}  // namespace flyshift::hal
