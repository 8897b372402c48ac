// SIL's safety invariants (sim::SafetyInvariants) checked by the HIL plant, which sees the
// TCU only through its frames. The firmware's diagnostics the checks read are rebuilt from
// the wire:
//   mode                      TCU_Status.TcuOperatingMode. TCU_Status comes every 20 ms, so
//                             the steps between two status frames are buffered until the
//                             second has come, and checked with the more severe of the two
//                             modes (the wire cannot say when in between the mode changed;
//                             Init, which satisfies every rule, counts as most severe): a
//                             loss must show in the next status frame, not within the step
//                             as SIL checks from the inside. A loss that ended before the
//                             next status frame (a tester's frames late for a few ms) left
//                             no trace the wire can show: such steps are checked as Init
//                             (no mode demanded) and counted (format_wire_view).
//   signals.clutch_capacity   the capacity of the last CLU_ClutchStatus with a good CRC the
//                             plant sent (what the TCU was told).
//   sequencer.lockup_commanded  not on the wire: false, so lockup_with_slip is not checked
//                             here. Lockstep HIL sends the TCU frames of SIL bit for bit
//                             (tests/hil), where the rule is checked from the inside.
// Every frame on the bus counts as delivered to the TCU: the plant's own frames (unless the
// fault injection drops them, which the adapter does before they reach the bus) and those of
// any other node (a tester playing the driver).
//
// tx_timing (a TCU message later than its cycle time plus one step) is judged in lockstep
// only. In real time the plant sees the TCU's frames at its own steps, through two
// schedulers' jitter (under User-Mode Linux, milliseconds), so the rule would judge the host:
// there, a TCU message that is due and has not come is stood in for by a copy of its last
// frame that no other rule can object to (a gear command's request set to Hold), and its
// real lateness is counted and reported instead (format_tx_timing).
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/sim/safety_invariants.hpp"

namespace flyshift::plant::hil {

class WireInvariants {
 public:
  WireInvariants(sim::InvariantLimits limits, bool judge_tx_timing)
      : invariants_(limits, sim::InvariantView::wire), judge_tx_timing_(judge_tx_timing) {}

  // One control step: the frames delivered to the TCU, the TCU frames of the step, the
  // plant after it, and whether a good TCU_Status (mode `reported_mode`) was among them.
  void step(std::int64_t now_ns, std::span<const hal::CanFrame> delivered,
            std::span<const hal::CanFrame> tcu_frames, const model::PlantOutput& plant,
            bool status_seen, int reported_mode);
  // Checks the steps still waiting for a status, with the last mode reported.
  void finish();

  [[nodiscard]] const sim::SafetyReport& report() const { return invariants_.report(); }
  // What the wire view could not judge: in real time how often each TCU message came later
  // than its cycle plus one step, and the losses that ended between two status frames.
  [[nodiscard]] std::string format_wire_view() const;

 private:
  struct Pending {
    std::int64_t now_ns = 0;
    std::vector<hal::CanFrame> delivered;
    std::vector<hal::CanFrame> sent;
    model::PlantOutput plant;
    double reported_clutch_nm = 0.0;
  };
  void flush(int mode);
  void stand_in_for_late_messages(std::int64_t now_ns, std::vector<hal::CanFrame>& sent);

  struct TxTiming {
    std::uint32_t frame_id = 0;
    std::int64_t cycle_ns = 0;
    bool seen = false;
    std::int64_t last_real_ns = 0;  // when the last real frame came
    std::int64_t last_ns = 0;       // ... or its last stand-in
    hal::CanFrame last{};
    std::uint64_t late = 0;  // real frames later than cycle + one step
    std::int64_t worst_late_ns = 0;
  };

  sim::SafetyInvariants invariants_;
  bool judge_tx_timing_;
  std::vector<TxTiming> tx_timing_;
  std::deque<Pending> pending_;
  std::vector<Pending> spare_;                                   // recycled buffers
  std::vector<std::pair<std::uint32_t, std::int64_t>> rx_last_;  // id, last delivered
  std::vector<std::int64_t> rx_cycle_ns_;
  bool rx_started_ = false;
  std::int64_t rx_start_ns_ = 0;
  std::uint64_t transient_losses_ = 0;
  double reported_clutch_nm_ = 0.0;
  int last_mode_ = 0;  // of the last TCU_Status (Init before the first)
  firmware::TcuDiagnostics<double> diagnostics_{};
};

}  // namespace flyshift::plant::hil
