// Validation replay: a recorded drive re-run through the firmware (DESIGN.md §4, Replay).
//
// The frames of a log are fed in order. Those addressed to the TCU (every frame that is not
// the TCU's own, not of the HIL contract and not an error frame: what the TCU's socket
// received) go into firmware::Tcu<double>::step with the log's timestamps as its clock:
// steps run on the grid T_n = T_start + n * step_s (T_start: the log's first frame plus
// `tcu_start_ns`), each with the frames stamped in (T_{n-1}, T_n], stamped T_n as the Linux
// target stamps them. The frames the TCU sent and the log recorded in [T_n, T_n+1) are the
// outputs of step n; they are compared with what the replayed step sent, message by message.
//
// Alignment this needs (checked, and reported as "cannot be validated" when it fails):
// - The log begins with the TCU: its first step is `tcu_start_ns` after the first frame
//   (0 for `flyshift-sim closed-loop --candump` and lockstep HIL logs, whose every frame is
//   stamped with its step's time). A log that starts mid-run is recognised by the recorded
//   TCU's first E2E alive counters (a starting TCU sends 0 first); one whose TCU started later
//   by its first frames coming at other times than the replay's.
// - Real-time recordings (kernel timestamps) replay too, but their TCU stepped on its own
//   clock: expect divergences of a step here and there, and compare them per signal.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/replay/frame_comparison.hpp"

namespace flyshift::replay {

struct ReplayConfig {
  firmware::Calibration<double> calibration{};
  CompareMode compare = CompareMode::kBits;
  double tolerance_lsb = 1.0;
  std::int64_t tcu_start_ns = 0;  // the TCU's first step, after the log's first frame
  // Comparison window, relative to the log's first frame. The firmware still runs from the
  // TCU's start (its state needs the history); the replay ends after `window_to_ns`.
  std::int64_t window_from_ns = 0;
  std::optional<std::int64_t> window_to_ns;
  // A jump forward in the log's time beyond this is reported: the log is not one recording.
  std::int64_t max_gap_ns = 60'000'000'000;
};

struct Divergence {
  std::int64_t time_ns = 0;       // relative to the log's first frame
  std::uint64_t line_number = 0;  // of the recorded frame; 0 when the log has none
  std::string message;
  std::string signal;
  std::string expected;
  std::string got;
};

struct MessageReport {
  std::string name;
  std::uint32_t id = 0;
  std::uint64_t recorded = 0;  // frames in the log (in the window)
  std::uint64_t replayed = 0;  // frames the replay sent (in the window)
  std::uint64_t matched = 0;
  std::uint64_t differing = 0;
  std::uint64_t not_replayed = 0;  // recorded, but the replay sent none in that step
  std::uint64_t not_recorded = 0;  // the replay sent one, the log has none
  std::optional<Divergence> first;

  // matched over every comparison made; 1 when there was nothing to compare.
  [[nodiscard]] double match_rate() const {
    const std::uint64_t total = matched + differing + not_replayed + not_recorded;
    return total == 0 ? 1.0 : static_cast<double>(matched) / static_cast<double>(total);
  }
};

struct ReplayReport {
  std::uint64_t frames = 0;
  std::uint64_t input_frames = 0;  // given to the firmware
  std::uint64_t tcu_frames = 0;    // recorded TCU frames
  std::uint64_t hil_frames = 0;    // HIL contract (ticks, scenario control): not inputs
  std::uint64_t error_frames = 0;
  std::uint64_t before_tcu_start = 0;  // frames before the TCU's first step: not inputs
  std::uint64_t out_of_order = 0;      // frames stamped before the one before them
  std::uint64_t steps = 0;
  std::uint64_t compared_steps = 0;
  std::int64_t log_start_ns = 0;  // the first frame's timestamp as in the log
  std::int64_t duration_ns = 0;   // last frame - first frame
  std::vector<MessageReport> messages;
  std::optional<Divergence> first_divergence;
  std::vector<Divergence> divergences;  // the first max_kept_divergences
  std::uint64_t divergence_count = 0;
  // Non-empty: why this log cannot be validated (the replay still ran).
  std::string not_validatable;

  [[nodiscard]] bool all_matched() const { return divergence_count == 0; }
};

// What a step saw and did, for CSV output and progress.
struct StepView {
  std::int64_t now_ns = 0;  // log time (absolute, as in the log)
  std::span<const hal::CanFrame> inputs;
  std::span<const hal::CanFrame> recorded;  // the log's TCU frames of this step
  std::span<const hal::CanFrame> replayed;  // what the replayed firmware sent
  const firmware::TcuDiagnostics<double>* diagnostics = nullptr;
};

class Replayer {
 public:
  static constexpr std::size_t kMaxKeptDivergences = 100;

  // `database` (the contract: which messages the TCU sends, their signals) must outlive this.
  Replayer(const dbc::Database& database, const ReplayConfig& config);

  void set_step_sink(std::function<void(const StepView&)> sink) { sink_ = std::move(sink); }

  // One frame of the log (with its line, for the report). False once the window has ended:
  // the rest of the log is not needed.
  [[nodiscard]] bool feed(const hal::CanFrame& frame, std::uint64_t line_number);
  // Runs the last steps and completes the report.
  void finish();

  [[nodiscard]] const ReplayReport& report() const { return report_; }
  [[nodiscard]] const firmware::CalibrationCheck& calibration_check() const { return check_; }

 private:
  struct Recorded {
    hal::CanFrame frame;
    std::uint64_t line_number = 0;
    std::size_t slot = 0;  // index in tx_
  };
  struct TxSlot {
    const dbc::Message* message = nullptr;
    std::size_t report_index = 0;
    bool seen_recorded = false;
    bool seen_replayed = false;
    std::int64_t first_recorded_ns = 0;
    std::int64_t first_replayed_ns = 0;
  };

  void run_steps_before(std::int64_t timestamp_ns);
  void run_step(std::int64_t now_ns);
  void compare(std::int64_t now_ns, std::span<const hal::CanFrame> replayed);
  void diverge(TxSlot& slot, Divergence divergence);
  void check_start(TxSlot& slot, const Recorded& recorded);
  [[nodiscard]] bool in_window(std::int64_t now_ns) const;
  [[nodiscard]] TxSlot* tx_slot(const hal::CanFrame& frame);

  const dbc::Database& database_;
  ReplayConfig config_;
  FrameComparator comparator_;
  firmware::Tcu<double> tcu_{};
  firmware::CalibrationCheck check_{};
  std::int64_t period_ns_ = 1'000'000;
  std::array<std::int16_t, hal::kStandardIdMask + 1> tx_index_{};  // -1: not a TCU message
  std::vector<TxSlot> tx_;
  bool started_ = false;
  bool ended_ = false;
  std::int64_t first_ns_ = 0;
  std::int64_t last_ns_ = 0;
  std::int64_t next_step_ns_ = 0;
  std::vector<hal::CanFrame> pending_inputs_;
  std::vector<hal::CanFrame> step_inputs_;
  std::vector<Recorded> pending_recorded_;
  std::vector<Recorded> step_records_;
  std::vector<hal::CanFrame> step_recorded_;
  std::array<hal::CanFrame, firmware::kMaxTxFramesPerStep> replayed_{};
  std::function<void(const StepView&)> sink_;
  ReplayReport report_;
};

}  // namespace flyshift::replay
