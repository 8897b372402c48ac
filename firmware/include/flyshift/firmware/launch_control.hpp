// Launch and stall control in Drive: a unit of the shift sequencer (its drive phase,
// shift_transitions.hpp). Below lock-up the clutch follows the engine speed,
//   capacity = launch_capacity_per_rpm (rpm - launch_engage_rpm),
// so the engine can neither stall nor race (a stop-and-go car); once synchronous above the
// stall-protection speed the clutch counts as locked; a locked clutch opens again when the
// engine falls to stall_protect_rpm or the slip shows that it broke away.
#pragma once

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
class LaunchControl {
 public:
  void configure(const Calibration<Scalar>& c) {
    engage_rpm_ = c.launch_engage_rpm;
    capacity_per_rpm_ = c.launch_capacity_per_rpm;
    stall_protect_rpm_ = c.stall_protect_rpm;
    lockup_slip_rad_s_ = c.lockup_slip_rpm * from_double<Scalar>(kRadSPerRpm);
    locked_ = false;
  }
  void set_locked(bool locked) { locked_ = locked; }
  [[nodiscard]] bool locked() const { return locked_; }

  // Locked: whether it stays so at this engine speed and slip (|w_e - tau w_l|); a breakaway
  // (four times the lock-up slip) or stall protection unlocks it.
  [[nodiscard]] bool stays_locked(Scalar engine_rpm, Scalar slip_rad_s) {
    if (engine_rpm < stall_protect_rpm_ ||
        from_double<Scalar>(4.0) * lockup_slip_rad_s_ < slip_rad_s) {
      locked_ = false;
    }
    return locked_;
  }
  // Not locked: the capacity the launch logic wants at this engine speed.
  [[nodiscard]] Scalar capacity_nm(Scalar engine_rpm) const {
    return capacity_per_rpm_ * (engine_rpm - engage_rpm_);
  }
  // Not locked: whether the clutch locks now (synchronous, above stall protection).
  [[nodiscard]] bool locks(Scalar engine_rpm, Scalar slip_rad_s) {
    if (slip_rad_s < lockup_slip_rad_s_ && stall_protect_rpm_ < engine_rpm) locked_ = true;
    return locked_;
  }

 private:
  Scalar engage_rpm_{};
  Scalar capacity_per_rpm_{};
  Scalar stall_protect_rpm_{};
  Scalar lockup_slip_rad_s_{};
  bool locked_ = false;
};

}  // namespace flyshift::firmware
