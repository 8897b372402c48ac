// Mode arbitration: the safety monitor's verdict on this step's inputs (the operating mode and
// the fault report) and what the mode lets the shift machine do. The selector is obeyed only
// while it is plausible: the last plausible position stays (an undefined value, or Park or
// Reverse at speed, changes nothing).
#pragma once

#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"

namespace flyshift::firmware {

struct Arbitration {
  MonitorOutputs verdict{};
  Selector selector = Selector::unknown;  // the selector obeyed
  bool drive_selected = false;            // D or M
  bool shifts_allowed = false;            // the mode allows starting a shift (Normal, Degraded)
  // Speeds and actuator feedback usable: everything LimpHome stands for but a gear actuator
  // that timed out (then the abort recovers: the clutch closes on the gear the box has).
  bool feedback_ok = true;
};

class ModeArbitration {
 public:
  // `gear_fault_reported`: the gear actuator's own fault bit (not the TCU's timeout).
  // Inlined where it is called, with evaluate_safety: see MonitorAssembly::run.
  [[gnu::always_inline]] const Arbitration& run(const MonitorInputs& monitor,
                                                Selector reported_selector,
                                                bool gear_fault_reported) {
    Arbitration& a = arbitration_;
    a.verdict = evaluate_safety(monitor);
    const OperatingMode mode = a.verdict.mode;
    if (monitor.driver_controls_ok && monitor.selector_plausible) selector_ = reported_selector;
    a.selector = selector_;
    a.drive_selected = selector_ == Selector::drive || selector_ == Selector::manual;
    a.shifts_allowed = mode == OperatingMode::normal || mode == OperatingMode::degraded;
    a.feedback_ok = mode != OperatingMode::limp_home ||
                    (monitor.engine_data_ok && monitor.clutch_status_ok && monitor.gear_status_ok &&
                     monitor.output_speed_ok && monitor.output_speed_plausible &&
                     !monitor.clutch_fault && !gear_fault_reported);
    return a;
  }

  [[nodiscard]] const Arbitration& arbitration() const { return arbitration_; }

 private:
  Arbitration arbitration_{};
  Selector selector_ = Selector::unknown;
};

}  // namespace flyshift::firmware
