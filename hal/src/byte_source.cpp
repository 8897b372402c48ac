#include "flyshift/hal/byte_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <istream>

namespace flyshift::hal {

FileByteSource::FileByteSource(const std::string& path) : path_(path) {
  if (path == "-") {
    fd_ = STDIN_FILENO;
    return;
  }
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    set_error(path + ": cannot open: " + std::strerror(errno));
    return;
  }
  owns_fd_ = true;
  struct stat info {};
  if (::fstat(fd_, &info) == 0 && S_ISDIR(info.st_mode)) {
    set_error(path + ": is a directory, not a log file");
    return;
  }
  // The whole file is read once, front to back: let the kernel read ahead generously.
  (void)::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
}

FileByteSource::~FileByteSource() {
  if (owns_fd_) ::close(fd_);
}

std::size_t FileByteSource::peek(std::span<char> out) {
  if (failed()) return 0;
  // A regular file: pread leaves the offset alone. A pipe: keep what was read for read().
  const ssize_t got = ::pread(fd_, out.data(), out.size(), 0);
  if (got >= 0) return static_cast<std::size_t>(got);
  if (errno != ESPIPE) {
    set_error(path_ + ": read failed: " + std::strerror(errno));
    return 0;
  }
  while (peeked_.size() < out.size()) {
    std::array<char, 4096> chunk{};
    const std::size_t want = std::min(chunk.size(), out.size() - peeked_.size());
    const ssize_t n = ::read(fd_, chunk.data(), want);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      set_error(path_ + ": read failed: " + std::strerror(errno));
      return 0;
    }
    if (n == 0) break;
    peeked_.append(chunk.data(), static_cast<std::size_t>(n));
  }
  std::copy(peeked_.begin(), peeked_.end(), out.begin());
  return peeked_.size();
}

std::size_t FileByteSource::read(std::span<char> out) {
  if (failed() || out.empty()) return 0;
  if (peeked_used_ < peeked_.size()) {
    const std::size_t n = std::min(out.size(), peeked_.size() - peeked_used_);
    std::memcpy(out.data(), peeked_.data() + peeked_used_, n);
    peeked_used_ += n;
    return n;
  }
  for (;;) {
    const ssize_t got = ::read(fd_, out.data(), out.size());
    if (got >= 0) return static_cast<std::size_t>(got);
    if (errno == EINTR) continue;
    set_error(path_ + ": read failed: " + std::strerror(errno));
    return 0;
  }
}

std::size_t StreamByteSource::read(std::span<char> out) {
  if (failed() || out.empty() || !*input_) return 0;
  input_->read(out.data(), static_cast<std::streamsize>(out.size()));
  const auto got = static_cast<std::size_t>(input_->gcount());
  if (input_->bad()) set_error(name_ + ": read failed");
  return got;
}

std::unique_ptr<ByteSource> open_byte_source(const std::string& path) {
  auto file = std::make_unique<FileByteSource>(path);
  if (file->failed()) return file;
  std::array<char, 2> magic{};
  const std::size_t n = file->peek(magic);
  if (n == 2 && static_cast<unsigned char>(magic[0]) == 0x1FU &&
      static_cast<unsigned char>(magic[1]) == 0x8BU) {
    return std::make_unique<GzipByteSource>(std::move(file), path);
  }
  return file;
}

}  // namespace flyshift::hal
