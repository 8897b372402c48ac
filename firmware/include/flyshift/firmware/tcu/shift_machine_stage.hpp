// The shift machine stage: the scheduler chooses the gear, the sequencer (the shift state
// machine, sequencer.hpp) runs the shift, as the operating mode allows. Out of Init (power-up,
// a reset) it first takes over the car as the actuators report it. Its own state is the
// paddles' last positions (the scheduler sees rising edges) and whether it has taken over.
#pragma once

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/driveline_model.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/scheduler.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/tcu/mode_arbitration.hpp"
#include "flyshift/firmware/tcu/signal_conditioning.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"

namespace flyshift::firmware {

// What the step did, for the output guard: the scheduler's gear and, when the sequencer ran,
// its clutch command and phase from before this step (the LimpHome hold keeps that command).
template <typename Scalar>
struct ShiftStep {
  int target_gear = 0;
  bool sequencer_ran = false;
  Scalar clutch_capacity_before_nm{};
  bool in_drive_before = false;
};

template <typename Scalar>
class ShiftMachineStage {
 public:
  void configure(const Calibration<Scalar>& calibration) {
    scheduler_.configure(calibration);
    sequencer_.configure(calibration);
    state_ = State{};
  }

  // `v_kmh`: the vehicle speed (vehicle_speed.hpp); `grade_pct`: the observer's.
  const ShiftStep<Scalar>& run(std::int64_t now_ns, const Arbitration& arbitration,
                               const MonitorInputs& monitor, const VehicleSignals<Scalar>& s,
                               const ConditionedSignals<Scalar>& conditioned, Scalar v_kmh,
                               Scalar grade_pct, const DrivelineModel<Scalar>& model,
                               const Calibration<Scalar>& calibration) {
    const OperatingMode mode = arbitration.verdict.mode;
    SchedulerInputs<Scalar> sched{};
    sched.gear = s.engaged_gear;
    sched.v_kmh = v_kmh;
    sched.pedal = s.pedal;
    sched.engine_rpm = rad_s_to_rpm(s.w_e_rad_s);
    sched.grade_pct = grade_pct;
    sched.brake_bar = s.brake_bar;
    sched.time_since_last_shift_s = sequencer_.time_since_last_shift_s();
    sched.manual = arbitration.selector == Selector::manual;
    sched.paddle_up = s.paddle_up && !state_.paddle_up_before;
    sched.paddle_down = s.paddle_down && !state_.paddle_down_before;
    state_.paddle_up_before = s.paddle_up;
    state_.paddle_down_before = s.paddle_down;
    sched.kickdown = s.kickdown;
    sched.shifts_allowed = arbitration.shifts_allowed && monitor.driver_controls_ok;
    step_.target_gear = scheduler_.target(sched);
    step_.sequencer_ran = false;

    if (mode == OperatingMode::safe_state) {
      sequencer_.enter_safe_state();
    } else if (mode != OperatingMode::init) {
      if (!state_.resumed) resume(s, conditioned, model, calibration);
      SequencerInputs<Scalar> seq{};
      seq.now_ns = now_ns;
      seq.target_gear = step_.target_gear;
      seq.engaged_gear = s.engaged_gear;
      seq.neutral = s.gear_neutral;
      seq.w_e_rad_s = conditioned.w_e_rad_s;
      seq.w_l_rad_s = conditioned.w_l_rad_s;
      seq.clutch_capacity_nm = s.clutch_capacity_nm;
      seq.T_driver_nm = s.T_driver_nm;
      seq.T_e_nm = s.T_e_nm;
      seq.intervention_acknowledged = s.intervention_active;
      seq.engine_available = monitor.engine_status_ok && !monitor.engine_degraded;
      seq.allow_shift = arbitration.shifts_allowed;
      seq.feedback_ok = arbitration.feedback_ok;
      seq.drive_selected = arbitration.drive_selected;
      step_.clutch_capacity_before_nm = sequencer_.outputs().clutch_capacity_nm;
      step_.in_drive_before = sequencer_.outputs().phase == ShiftPhase::drive;
      step_.sequencer_ran = true;
      sequencer_.step(seq, model);
    }
    return step_;
  }

  [[nodiscard]] const ShiftSequencer<Scalar>& sequencer() const { return sequencer_; }
  [[nodiscard]] ShiftSequencer<Scalar>& sequencer() { return sequencer_; }
  [[nodiscard]] const ShiftScheduler<Scalar>& scheduler() const { return scheduler_; }
  [[nodiscard]] const ShiftStep<Scalar>& last_step() const { return step_; }
  [[nodiscard]] bool resumed() const { return state_.resumed; }

 private:
  // Locked: a gear, the clutch closed (above the open threshold) and the engine turning at
  // the gear's input speed tau w_l (slip below the lock-up slip).
  void resume(const VehicleSignals<Scalar>& s, const ConditionedSignals<Scalar>& conditioned,
              const DrivelineModel<Scalar>& model, const Calibration<Scalar>& calibration) {
    const int gear = s.engaged_gear;
    const Scalar slip =
        gear >= 1 ? abs_of(conditioned.w_e_rad_s - model.gear_ratio(gear) * conditioned.w_l_rad_s)
                  : Scalar{};
    const bool locked = gear >= 1 && slip < rpm_to_rad_s(calibration.lockup_slip_rpm) &&
                        calibration.clutch_open_threshold_nm < s.clutch_capacity_nm;
    sequencer_.resume(gear, s.clutch_capacity_nm, locked);
    state_.resumed = true;
  }

  struct State {
    bool paddle_up_before = false;
    bool paddle_down_before = false;
    bool resumed = false;  // the sequencer has taken over the car as reported
  };
  State state_{};
  ShiftStep<Scalar> step_{};
  ShiftScheduler<Scalar> scheduler_{};
  ShiftSequencer<Scalar> sequencer_{};
};

}  // namespace flyshift::firmware
