// Trajectory CSV, written to a temporary file beside the target and renamed into place only
// when the run succeeds: a failed run leaves no partial file and destroys no earlier one.
#pragma once

#include <cstdio>
#include <string>

#include "flyshift/model/plant.hpp"

namespace flyshift::sim {

class TrajectoryCsv {
 public:
  TrajectoryCsv() = default;
  TrajectoryCsv(const TrajectoryCsv&) = delete;
  TrajectoryCsv& operator=(const TrajectoryCsv&) = delete;
  TrajectoryCsv(TrajectoryCsv&&) = delete;
  TrajectoryCsv& operator=(TrajectoryCsv&&) = delete;
  ~TrajectoryCsv();  // discards an uncommitted file

  // Opens the temporary file and writes the header; false (with `error`) on failure.
  // `extra_columns` (closed loop: the TCU's view) are appended to the header, and each
  // row's `extra` to its row; both without a leading comma.
  [[nodiscard]] bool open(const std::string& path, std::string& error,
                          const std::string& extra_columns = {});
  void write(const model::PlantOutput& output, const model::PlantInputs& inputs,
             const std::string& extra = {});
  // Flushes and renames into place; false (with `error`) on failure.
  [[nodiscard]] bool commit(std::string& error);
  void discard();

  static const char* header();

 private:
  std::string path_;
  std::string temporary_path_;
  std::FILE* file_ = nullptr;
};

}  // namespace flyshift::sim
