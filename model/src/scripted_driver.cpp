#include "flyshift/model/scripted_driver.hpp"

#include <algorithm>

namespace flyshift::model {

ScriptedDriver::ScriptedDriver(const ScriptedDriverParameters& parameters)
    : parameters_(parameters) {}

void ScriptedDriver::reset(int gear) {
  gear_ = gear;
  target_gear_ = gear;
  shifting_ = false;
  shift_start_s_ = 0.0;
  last_shift_end_s_ = -1e9;
  shift_count_ = 0;
}

DriverCommand ScriptedDriver::step(double t_s, double engine_rpm) {
  const ScriptedDriverParameters& p = parameters_;
  if (!shifting_ && gear_ > 0 && t_s - last_shift_end_s_ >= p.shift_dwell_s) {
    if (engine_rpm >= p.upshift_rpm && gear_ < p.max_gear) target_gear_ = gear_ + 1;
    if (engine_rpm <= p.downshift_rpm && gear_ > p.min_gear) target_gear_ = gear_ - 1;
    if (target_gear_ != gear_) {
      shifting_ = true;
      shift_start_s_ = t_s;
      ++shift_count_;
    }
  }
  DriverCommand command;
  command.tvo = p.tvo;
  command.clutch_capacity_command_nm = p.clutch_closed_capacity_nm;
  command.gear_command = gear_;
  if (!shifting_) return command;

  command.shifting = true;
  const double t = t_s - shift_start_s_;
  const double engage_start = p.clutch_release_s + p.clutch_open_s;
  // Fraction of the clutch (and, for the manual driver, the pedal) that is applied.
  double applied = 1.0;
  if (t < p.clutch_release_s) {
    applied = 1.0 - t / p.clutch_release_s;
  } else if (t < engage_start) {
    applied = 0.0;
  } else {
    applied = std::min(1.0, (t - engage_start) / p.clutch_engage_s);
  }
  command.clutch_capacity_command_nm = applied * p.clutch_closed_capacity_nm;
  if (p.lift_pedal_during_shift) command.tvo = applied * p.tvo;
  // The lever moves once the clutch is fully released.
  command.gear_command = t >= p.clutch_release_s ? target_gear_ : gear_;
  if (t >= engage_start + p.clutch_engage_s) {
    shifting_ = false;
    gear_ = target_gear_;
    last_shift_end_s_ = t_s;
    command.shifting = false;
    command.gear_command = gear_;
  }
  return command;
}

}  // namespace flyshift::model
