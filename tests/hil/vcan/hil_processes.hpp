// The programs of a HIL test run as child processes (flyshift-tcu, flyshift-plant,
// flyshift-sim, candump, the python-can driver tester), their candump logs read back, and
// the figures of their reports.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::hil_test {

struct Output {
  int status = -1;
  std::string text;  // stdout and stderr
};

// Runs `argv` to its end (at most `give_up_ms` without output).
[[nodiscard]] Output run(const std::vector<std::string>& argv, int give_up_ms = 600'000);

// A program in the background whose output is drained into a string by a thread (so that it
// never blocks on a full pipe), or into a file.
class Background {
 public:
  explicit Background(const std::vector<std::string>& argv, std::string output_file = {});
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;
  Background(Background&&) = delete;
  Background& operator=(Background&&) = delete;
  ~Background();

  [[nodiscard]] bool started() const { return child_.started(); }
  // Waits until the output holds `words` (true) or `timeout_ms` passed or the program ended.
  [[nodiscard]] bool wait_for(const std::string& words, int timeout_ms);
  // SIGTERM, then its exit status and output.
  Output stop();
  // Waits for it to end.
  Output finish();
  [[nodiscard]] std::string output_so_far();
  // Lines of output so far (all of them, also when they go to a file).
  [[nodiscard]] std::size_t lines();

 private:
  void drain();

  vcan_test::ChildProcess child_;
  std::string output_file_;
  std::thread reader_;
  std::string output_;
  std::size_t lines_ = 0;
  bool ended_ = false;
  std::mutex mutex_;
};

// A fresh directory for one test's files.
[[nodiscard]] std::string scratch_dir(const std::string& name);

struct LoggedFrame {
  std::int64_t timestamp_ns = 0;
  hal::CanFrame frame;
};
// Every frame of a candump -L log; `errors` gets the malformed lines.
[[nodiscard]] std::vector<LoggedFrame> read_candump(const std::string& path,
                                                    std::vector<std::string>& errors);

[[nodiscard]] bool is_tcu_id(std::uint32_t id);
[[nodiscard]] bool is_hil_id(std::uint32_t id);
[[nodiscard]] std::string frame_text(const hal::CanFrame& frame);  // "080#903000803E"

// A lockstep log cut into steps by its HIL_Tick frames (or, for SIL's log, by timestamp):
// the frames of each step, keyed by step number, HIL frames left out.
[[nodiscard]] std::map<std::int64_t, std::vector<hal::CanFrame>> steps_by_tick(
    const std::vector<LoggedFrame>& log);
[[nodiscard]] std::map<std::int64_t, std::vector<hal::CanFrame>> steps_by_timestamp(
    const std::vector<LoggedFrame>& log, std::int64_t step_ns);

// The figures of a flyshift-sim / flyshift-plant report (sim::format_summary).
struct ShiftFigures {
  int from = 0;
  int to = 0;
  double start_s = 0.0;
  double duration_s = 0.0;
};
struct ReportFigures {
  std::optional<double> time_10_100_s;
  std::vector<ShiftFigures> shifts;
  std::optional<std::uint64_t> violations;
};
[[nodiscard]] ReportFigures report_figures(const std::string& report);

// The lines of a report from "time 10 -> 100" to the clutch energy line (the summary).
[[nodiscard]] std::string summary_lines(const std::string& report);

}  // namespace flyshift::hil_test
