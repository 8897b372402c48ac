#include "flyshift/replay/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace flyshift::replay {

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) {
    static_cast<void>(std::fclose(file_));
    static_cast<void>(std::remove(temporary_path_.c_str()));
  }
}

bool AtomicFile::open(const std::string& path, std::string& error) {
  path_ = path;
  temporary_path_ = path + ".tmp-" + std::to_string(::getpid());
  file_ = std::fopen(temporary_path_.c_str(), "wb");
  if (file_ == nullptr) {
    error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  return true;
}

void AtomicFile::write(std::string_view text) {
  if (file_ == nullptr || text.empty()) return;
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) failed_ = true;
}

bool AtomicFile::commit(std::string& error) {
  if (file_ == nullptr) {
    error = path_ + ": not open";
    return false;
  }
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (failed_ || !closed) {
    error = path_ + ": writing failed: " + std::strerror(errno);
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

}  // namespace flyshift::replay
