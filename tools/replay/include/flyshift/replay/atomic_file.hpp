// An output file written under a temporary name and renamed into place by commit(), so that
// a run that fails (bad input, an interrupted replay) leaves no partial file behind and
// destroys no earlier output of the same name.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace flyshift::replay {

class AtomicFile {
 public:
  AtomicFile() = default;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) = delete;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile();  // an uncommitted file is removed

  // Creates PATH.tmp-PID beside `path`; false with `error` set when it cannot.
  [[nodiscard]] bool open(const std::string& path, std::string& error);
  void write(std::string_view text);
  // Flushes, closes and renames; false (and the temporary removed) when writing failed.
  [[nodiscard]] bool commit(std::string& error);
  [[nodiscard]] bool is_open() const { return file_ != nullptr; }

 private:
  std::string path_;
  std::string temporary_path_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
};

}  // namespace flyshift::replay
