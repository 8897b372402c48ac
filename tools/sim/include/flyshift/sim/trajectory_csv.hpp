// Trajectory CSV, written to a temporary file beside the target and renamed into place only
// when the run succeeds: a failed run leaves no partial file and destroys no earlier one.
#pragma once

#include <string>

#include "flyshift/hal/atomic_file.hpp"
#include "flyshift/model/plant.hpp"

namespace flyshift::sim {

class TrajectoryCsv {
 public:
  // An uncommitted file is discarded when the TrajectoryCsv goes (hal::AtomicFile).
  // Opens the temporary file and writes the header; false (with `error`) on failure.
  // `extra_columns` (closed loop: the TCU's view) are appended to the header, and each
  // row's `extra` to its row; both without a leading comma.
  [[nodiscard]] bool open(const std::string& path, std::string& error,
                          const std::string& extra_columns = {});
  void write(const model::PlantOutput& output, const model::PlantInputs& inputs,
             const std::string& extra = {});
  // Flushes and renames into place; false (with `error`) on failure. Not opened: true.
  [[nodiscard]] bool commit(std::string& error);
  void discard() { file_.discard(); }

  static const char* header();

 private:
  hal::AtomicFile file_;
  std::string row_;
};

}  // namespace flyshift::sim
