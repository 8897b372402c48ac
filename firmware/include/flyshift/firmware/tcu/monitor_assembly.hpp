// The safety monitor's inputs (safety_monitor.hpp), assembled from what the other stages and
// units report in a step: each received message usable or not (bus-off counts every message
// as lost), the signals' own validity bits, the speed plausibility verdict, the actuators'
// faults, the sequencer's aborts, the observer and the step's timing. Keeps one latch: a gear
// actuator that did not leave or reach a gear in time stays faulty until the TCU restarts.
#pragma once

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "flyshift/firmware/tcu/receive_stage.hpp"
#include "flyshift/firmware/tcu/vehicle_speed.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"

namespace flyshift::firmware {

// What the other units report this step, beyond the received signals.
struct MonitorEvidence {
  bool calibration_valid = true;
  bool sequencer_safe_state = false;
  AbortCause last_abort = AbortCause::none;  // the sequencer's last shift
  bool clutch_tracking_fault = false;        // clutch_tracking.hpp: stuck or slow actuator
  bool observer_diverged = false;
  bool step_timing_fault = false;        // StepClock::timing_fault()
  bool engine_e2e_error_recent = false;  // ECU_EngineData's supervisor, recent_e2e_error
};

template <typename Scalar>
class MonitorAssembly {
 public:
  // By value: evaluate_safety, inlined after it, then packs the conditions into its bit word
  // without a store and a load of each (a stored MonitorInputs cost the step ~100 instructions
  // on a Cortex-M4F).
  [[nodiscard]] MonitorInputs run(const VehicleSignals<Scalar>& s, const Reception& reception,
                                  const SpeedPlausibilityVerdict& speeds,
                                  const MonitorEvidence& evidence,
                                  const Calibration<Scalar>& calibration) {
    MonitorInputs monitor{};
    monitor.calibration_valid = evidence.calibration_valid;
    monitor.sequencer_safe_state = evidence.sequencer_safe_state;
    monitor.shift_aborted = evidence.last_abort != AbortCause::none;
    monitor.all_received_once = reception.required_received_once;
    monitor.engine_data_ok = reception.usable(RxMessage::engine_data) && s.engine_speed_valid;
    monitor.engine_status_ok = reception.usable(RxMessage::engine_status);
    // EngineFaultState 2..6: Degraded or worse; 7 is "not available".
    monitor.engine_degraded = s.engine_fault_state >= 2U && s.engine_fault_state != 7U;
    monitor.clutch_status_ok = reception.usable(RxMessage::clutch_status);
    monitor.gear_status_ok = reception.usable(RxMessage::gear_status) && s.gear_report_valid;
    monitor.output_speed_ok = reception.usable(RxMessage::output_speed) && s.output_speed_valid;
    monitor.primary_speed_ok = reception.usable(RxMessage::primary_speed) && s.primary_speed_valid;
    monitor.flywheel_speed_ok =
        !calibration.has_planetary ||
        (reception.usable(RxMessage::flywheel_speed) && s.flywheel_speed_valid);
    monitor.speeds_plausible =
        !speeds.primary_implausible && !speeds.flywheel_implausible && !speeds.unattributed;
    monitor.output_speed_plausible = !speeds.output_implausible;
    monitor.driver_controls_ok = reception.usable(RxMessage::driver_controls);
    // A gear that was not left (neutral timeout) or not reached (engage timeout) with the
    // clutch open: the gear actuator does not do what it is told.
    if (evidence.last_abort == AbortCause::neutral_timeout ||
        evidence.last_abort == AbortCause::gear_engage_timeout) {
      gear_actuator_timeout_ = true;
    }
    monitor.clutch_fault = s.clutch_fault || evidence.clutch_tracking_fault;
    monitor.gear_fault = s.gear_fault || gear_actuator_timeout_;
    monitor.gear_engage_timeout = gear_actuator_timeout_;
    monitor.observer_fault = evidence.observer_diverged;
    monitor.step_timing_fault = evidence.step_timing_fault;
    // An E2E error names the cause of a lost ECU_EngineData only while the message is lost.
    monitor.ecu_e2e_errors =
        !reception.ok(RxMessage::engine_data) && evidence.engine_e2e_error_recent;
    // The selector: an undefined value, or Park or Reverse at speed, is not obeyed.
    v_kmh_ = vehicle_speed_kmh(s.w_l_rad_s, calibration);
    const bool parking_or_reversing =
        s.selector == Selector::park || s.selector == Selector::reverse;
    monitor.selector_plausible =
        !monitor.driver_controls_ok ||
        (s.selector != Selector::unknown &&
         !(parking_or_reversing && calibration.selector_plausible_kmh < abs_of(v_kmh_)));
    selector_plausible_ = monitor.selector_plausible;
    return monitor;
  }

  // The last step's verdict on the selector.
  [[nodiscard]] bool selector_plausible() const { return selector_plausible_; }
  // The vehicle speed the selector was judged at (this step's, from the output speed).
  [[nodiscard]] Scalar v_kmh() const { return v_kmh_; }
  [[nodiscard]] bool gear_actuator_timeout() const { return gear_actuator_timeout_; }

 private:
  Scalar v_kmh_{};
  bool gear_actuator_timeout_ = false;
  bool selector_plausible_ = true;
};

}  // namespace flyshift::firmware
