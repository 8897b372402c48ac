// The output guard: the last stage before the bus. It turns the sequencer's wishes into the
// commands the actuators and the ECU get, and nothing leaves it that the car should not do:
//  - only Init, SafeState or an active mode: Init holds the clutch (the car's state is not
//    known yet); SafeState opens it, holds the gear and asks nothing of the engine;
//  - LimpHome in Drive holds the clutch command it had when LimpHome began (the launch logic
//    needs the feedback LimpHome has lost). Latched: re-reading the sequencer's output every
//    step, while the sequencer keeps running, made the clutch follow the launch logic a step
//    late instead of holding;
//  - the gear moves only against an open clutch, commanded and reported (the interlock);
//  - every value is finite, the engine request within the ECU's intervention limits.
#pragma once

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/engine_handshake.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/tcu/shift_machine_stage.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"

namespace flyshift::firmware {

// TCU_ClutchCommand's ClutchControlMode, as the DBC numbers it (checked in tcu.cpp).
enum class ClutchControl : std::uint8_t { open = 0, position = 2, hold = 3 };

template <typename Scalar>
struct ClutchCommand {
  ClutchControl control = ClutchControl::hold;
  Scalar capacity_nm{};
};

struct GearCommand {
  GearRequest request = GearRequest::hold;
  int target = 0;  // the engaged gear while holding
};

template <typename Scalar>
struct EngineCommand {
  InterventionMode mode = InterventionMode::none;
  Scalar torque_nm{};
  bool fast_path = false;
  bool tcu_ready = false;  // an active mode: the TCU drives the car
  bool shift_in_progress = false;
};

// The clutch position for a capacity, through the calibrated clutch curve (what a position-
// controlled actuator is sent beside the capacity).
template <typename Scalar>
[[nodiscard]] constexpr Scalar clutch_position_pct(Scalar capacity_nm,
                                                   const Calibration<Scalar>& calibration) {
  return interpolate(calibration.clutch_curve_capacity_nm, calibration.clutch_curve_position_pct,
                     capacity_nm);
}

// run() once a step, after the shift machine: the mode and the LimpHome hold. The commands are
// pure functions of that state and the step's sequencer outputs and signals, evaluated for the
// messages due (the gear and engine messages go every 5 and 10 ms: evaluating them every
// step cost a Cortex-M4F some 40 instructions a step).
template <typename Scalar>
class OutputGuard {
 public:
  void run(OperatingMode mode, const ShiftStep<Scalar>& shift, const SequencerOutputs<Scalar>& q) {
    mode_ = mode;
    if (!shift.sequencer_ran) return;
    if (mode == OperatingMode::limp_home && shift.in_drive_before) {
      if (!limp_hold_) clutch_capacity_nm_ = shift.clutch_capacity_before_nm;
      limp_hold_ = true;
    } else {
      limp_hold_ = false;
      clutch_capacity_nm_ = q.clutch_capacity_nm;
    }
  }

  // Init and SafeState are not active: nothing but Hold (Init) or Open (SafeState) leaves.
  [[nodiscard]] bool active() const {
    return mode_ != OperatingMode::init && mode_ != OperatingMode::safe_state;
  }

  [[nodiscard]] ClutchCommand<Scalar> clutch() const {
    ClutchCommand<Scalar> command{};
    // Finite and not negative: a negative capacity left as Open with that value (the codec
    // saturated it to 0).
    command.capacity_nm =
        active() ? max_of(finite_or_zero(clutch_capacity_nm_), Scalar{}) : Scalar{};
    if (mode_ == OperatingMode::init) {
      command.control = ClutchControl::hold;  // the car's state is not known yet
    } else if (!active() || !(Scalar{} < command.capacity_nm)) {
      command.control = ClutchControl::open;
    } else {
      command.control = ClutchControl::position;
    }
    return command;
  }

  // The interlock: the gear moves only against an open clutch, commanded and reported.
  [[nodiscard]] GearCommand gear(const SequencerOutputs<Scalar>& q, const VehicleSignals<Scalar>& s,
                                 const Calibration<Scalar>& calibration) const {
    const Scalar capacity = clutch().capacity_nm;
    GearCommand command{};
    command.request = active() ? q.gear_request : GearRequest::hold;
    const bool clutch_open = !(calibration.clutch_open_threshold_nm < capacity) &&
                             s.clutch_capacity_nm < calibration.clutch_open_threshold_nm;
    if (!clutch_open) command.request = GearRequest::hold;
    command.target = command.request == GearRequest::hold ? s.engaged_gear : q.gear_target;
    return command;
  }

  // An intervention only during a shift in an active mode, finite, within the ECU's limits.
  [[nodiscard]] EngineCommand<Scalar> engine(const SequencerOutputs<Scalar>& q,
                                             const Calibration<Scalar>& calibration) const {
    EngineCommand<Scalar> command{};
    const bool request = active() && q.engine.mode != InterventionMode::none && q.shift_in_progress;
    command.mode = request ? q.engine.mode : InterventionMode::none;
    command.torque_nm =
        request ? clamp_of(finite_or_zero(q.engine.torque_nm), calibration.engine_request_min_nm,
                           calibration.engine_request_max_nm)
                : Scalar{};
    command.fast_path = request && q.engine.fast_path;
    command.tcu_ready = active();
    command.shift_in_progress = q.shift_in_progress;
    return command;
  }

  // LimpHome in Drive: the clutch command is held.
  [[nodiscard]] bool limp_hold() const { return limp_hold_; }

 private:
  Scalar clutch_capacity_nm_{};  // the sequencer's command as let out (held in LimpHome)
  OperatingMode mode_ = OperatingMode::init;
  bool limp_hold_ = false;
};

}  // namespace flyshift::firmware
