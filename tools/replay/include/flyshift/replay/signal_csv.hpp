// Selected signals of a replay as CSV: one row per control step in which one of them got a
// new value, the time (s from the log's first frame) and every selected signal's latest
// value (empty until its first frame). A signal of a message the TCU sends has two columns,
// the log's (`TCU_Status.GearTarget`) and the replay's (`TCU_Status.GearTarget@replay`), so a
// what-if calibration can be plotted against the recording.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/hal/atomic_file.hpp"
#include "flyshift/replay/replayer.hpp"

namespace flyshift::replay {

class SignalCsv {
 public:
  // `specs`: "Message.Signal" each, or "Message" for all its signals. False with `error`
  // naming the bad spec when a message or signal is not in `database`.
  [[nodiscard]] bool select(const dbc::Database& database, const std::vector<std::string>& specs,
                            std::string& error);
  [[nodiscard]] bool open(const std::string& path, std::string& error);
  void step(const StepView& view, std::int64_t log_start_ns);
  [[nodiscard]] bool commit(std::string& error);

 private:
  struct Column {
    const dbc::Message* message = nullptr;
    const dbc::Signal* signal = nullptr;
    bool replayed = false;  // the replay's value, not the log's
    std::optional<double> value;
  };
  void take(const hal::CanFrame& frame, bool replayed, bool& changed);

  std::vector<Column> columns_;
  hal::AtomicFile file_;
  std::string row_;
};

}  // namespace flyshift::replay
