// The TCU's safety invariants, checked from outside the firmware after every control step
// of every SIL run, against what it sent and against the plant's truth (issue: "safety
// invariants checked at every step"): those of OutputInvariants (gear_with_clutch_closed,
// engine_request, lost_message_mode, tx_timing, tx_frame, mode_transition; see
// output_invariants.hpp), and against the plant's truth:
//   gear_with_clutch_closed  the plant's gear moving while its true clutch capacity is above
//                            the open threshold
//   lockup_with_slip         lock-up commanded while the true slip is above the threshold
#pragma once

#include <span>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/sim/output_invariants.hpp"
#include "flyshift/sim/safety_report.hpp"

namespace flyshift::sim {

class SafetyInvariants {
 public:
  explicit SafetyInvariants(InvariantLimits limits, InvariantView view = InvariantView::tcu)
      : limits_(limits), outputs_(limits, view) {}

  // A frame the TCU received at now_ns.
  void delivered(const hal::CanFrame& frame, std::int64_t now_ns) {
    outputs_.delivered(frame, now_ns);
  }
  // The TCU was restarted (power cycle) at now_ns: its TX schedule starts again from there.
  void restarted(std::int64_t now_ns) { outputs_.restarted(now_ns); }
  // After the TCU's step at now_ns, with what it sent in that step.
  void check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
             const firmware::TcuDiagnostics<double>& diagnostics, const model::PlantOutput& plant);

  [[nodiscard]] const SafetyReport& report() const { return report_; }

 private:
  InvariantLimits limits_;
  OutputInvariants outputs_;
  SafetyReport report_;
};

}  // namespace flyshift::sim
