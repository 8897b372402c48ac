#include "flyshift/hal/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace flyshift::hal {

bool AtomicFile::open(const std::string& path, std::string& error) {
  discard();
  path_ = path;
  // The process id keeps two runs writing the same output from sharing a temporary.
  temporary_path_ = path + ".tmp-" + std::to_string(::getpid());
  write_errno_ = 0;
  file_ = std::fopen(temporary_path_.c_str(), "wb");
  if (file_ == nullptr) {
    error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  return true;
}

void AtomicFile::write(std::string_view text) {
  if (file_ == nullptr || text.empty() || write_errno_ != 0) return;
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    write_errno_ = errno != 0 ? errno : EIO;
  }
}

bool AtomicFile::commit(std::string& error) {
  if (file_ == nullptr) {
    error = path_ + ": not open";
    return false;
  }
  int failure = write_errno_;
  if (failure == 0 && std::fflush(file_) != 0) failure = errno;
  const bool closed = std::fclose(file_) == 0;
  if (failure == 0 && !closed) failure = errno;
  file_ = nullptr;
  if (failure != 0) {
    error = path_ + ": writing failed: " + std::strerror(failure);
    static_cast<void>(std::remove(temporary_path_.c_str()));
    return false;
  }
  if (std::rename(temporary_path_.c_str(), path_.c_str()) != 0) {
    error = path_ + ": cannot rename the finished file into place: " + std::strerror(errno);
    static_cast<void>(std::remove(temporary_path_.c_str()));
    return false;
  }
  return true;
}

void AtomicFile::discard() {
  if (file_ == nullptr) return;
  static_cast<void>(std::fclose(file_));
  file_ = nullptr;
  static_cast<void>(std::remove(temporary_path_.c_str()));
}

}  // namespace flyshift::hal
