// An output file written under a temporary name beside its path and renamed into place by
// commit(), so that a run that fails (bad input, a write error, an interrupted replay) leaves
// no partial file behind and destroys no earlier output of the same name: the rename is
// atomic on one file system. Host side (the tools, the PIL harness), like the log readers.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace flyshift::hal {

class AtomicFile {
 public:
  AtomicFile() = default;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) = delete;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile() { discard(); }

  // Creates PATH.tmp-PID beside `path`; false with `error` ("PATH: cannot create: why").
  [[nodiscard]] bool open(const std::string& path, std::string& error);
  // Appends `text`; a failure is remembered and reported by commit().
  void write(std::string_view text);
  // Flushes, closes and renames into place; false with `error` (the temporary removed) when
  // writing, closing or renaming failed.
  [[nodiscard]] bool commit(std::string& error);
  // Closes and removes the temporary: the path keeps what it had.
  void discard();
  [[nodiscard]] bool is_open() const { return file_ != nullptr; }

 private:
  std::string path_;
  std::string temporary_path_;
  std::FILE* file_ = nullptr;
  int write_errno_ = 0;  // the first failed write's errno (0: none failed)
};

}  // namespace flyshift::hal
