// The safety invariants that need no plant truth: judged from what the TCU was sent, what it
// sent and its diagnostics after every step. SafetyInvariants (SIL) adds the checks against
// the plant's truth; the firmware fuzzer (tests/fuzz) runs these alone on arbitrary input.
//   gear_with_clutch_closed  a gear engage/disengage request while the clutch is commanded
//                            or reported above the open threshold
//   engine_request           an intervention outside its limits, outside the handshake (not
//                            ready, or no shift in progress), or where the README's reaction
//                            table forbids one: Init, LimpHome, SafeState, engine status lost
//   lost_message_mode        a message not delivered for three cycles, and one step later
//                            the TCU not in the degraded mode the README documents for it
//   tx_timing                a TCU message later than its cycle time plus one step
//   tx_frame                 a frame outside the TX whitelist, of the wrong kind or length,
//                            sent twice in one step, or with a bad E2E CRC or alive counter
//   mode_transition          SafeState left (it is latched until reset), or Init re-entered
// The last two, and the engine-status part of engine_request, need the TCU's own view
// (InvariantView::tcu); the HIL plant sees only the wire.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/sim/safety_report.hpp"

namespace flyshift::sim {

struct InvariantLimits {
  double clutch_open_threshold_nm = 2.0;
  double plant_gear_move_capacity_nm = 2.5;  // the threshold plus the actuator's quantisation
  double lockup_slip_rpm = 25.0;
  double lockup_slip_tolerance_rpm = 2.0;  // sensor quantisation and one step of motion
  double engine_request_min_nm = -40.0;
  double engine_request_max_nm = 180.0;
};

// What the checker sees of the TCU: its diagnostics and every frame as it left the step
// (SIL, fuzzing), or only the wire (HIL: the mode from TCU_Status, late frames stood in for
// by their last copy, no receive status).
enum class InvariantView : std::uint8_t { tcu, wire };

class OutputInvariants {
 public:
  explicit OutputInvariants(InvariantLimits limits, InvariantView view = InvariantView::tcu)
      : limits_(limits), view_(view) {}

  // A frame the TCU received at now_ns (by id: contract messages only).
  void delivered(const hal::CanFrame& frame, std::int64_t now_ns);
  // A message the TCU received at now_ns (for callers that judge delivery otherwise, e.g.
  // only frames the TCU accepted).
  void delivered(firmware::RxMessage which, std::int64_t now_ns);
  // The TCU was restarted (power cycle, or reconfigured) at now_ns: its TX schedule, its
  // alive counters and its modes start again from there.
  void restarted(std::int64_t now_ns);
  // After the TCU's step at now_ns, with what it sent in that step.
  void check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
             const firmware::TcuDiagnostics<double>& diagnostics, SafetyReport& report);

 private:
  void check_frame(std::int64_t now_ns, const hal::CanFrame& frame,
                   const firmware::TcuDiagnostics<double>& diagnostics, SafetyReport& report);
  void check_mode(std::int64_t now_ns, const firmware::TcuDiagnostics<double>& diagnostics,
                  SafetyReport& report);

  InvariantLimits limits_;
  InvariantView view_;
  std::array<std::int64_t, firmware::kRxMessageCount> last_delivered_ns_{};
  std::array<bool, firmware::kRxMessageCount> ever_delivered_{};
  std::array<std::int64_t, firmware::kTxMessageCount> last_sent_ns_{};
  std::array<std::uint8_t, firmware::kTxMessageCount> last_counter_{};
  std::array<bool, firmware::kTxMessageCount> ever_sent_{};
  double clutch_command_nm_ = 0.0;
  bool clutch_command_open_ = true;
  bool started_ = false;
  std::int64_t start_ns_ = 0;
  bool was_safe_state_ = false;
  bool left_init_ = false;
};

}  // namespace flyshift::sim
