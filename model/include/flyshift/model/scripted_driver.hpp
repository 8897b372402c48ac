// The paper's driver (§4): shifts up at 5000 rpm and down at 1500 rpm, with the same clutch
// profile for both cars; the manual-transmission driver also lifts the pedal during the
// shift, the flywheel-assisted one keeps it where it is. About 2 s per shift.
#pragma once

#include "flyshift/model/configuration.hpp"

namespace flyshift::model {

struct ScriptedDriverParameters {
  double tvo = 0.7;             // pedal held outside shifts
  double upshift_rpm = 5000.0;  // paper §4
  double downshift_rpm = 1500.0;
  int min_gear = 1;
  int max_gear = kGearCount;
  bool lift_pedal_during_shift = false;  // the manual driver's habit
  double clutch_closed_capacity_nm = 400.0;
  // Clutch profile: release ramp, held open (gear change), engagement ramp: 2 s in all.
  double clutch_release_s = 0.3;
  double clutch_open_s = 0.5;
  double clutch_engage_s = 1.2;
  // No new shift decision for this long after one ends (the driver's reaction time).
  double shift_dwell_s = 1.0;
};

struct DriverCommand {
  double tvo = 0.0;
  double clutch_capacity_command_nm = 0.0;
  int gear_command = 0;
  bool shifting = false;
};

class ScriptedDriver {
 public:
  explicit ScriptedDriver(const ScriptedDriverParameters& parameters);

  void reset(int gear);
  // One decision from the time and the engine speed the driver sees on the tachometer.
  [[nodiscard]] DriverCommand step(double t_s, double engine_rpm);

  [[nodiscard]] int shift_count() const { return shift_count_; }

 private:
  ScriptedDriverParameters parameters_;
  int gear_ = 1;
  int target_gear_ = 1;
  bool shifting_ = false;
  double shift_start_s_ = 0.0;
  double last_shift_end_s_ = -1e9;
  int shift_count_ = 0;
};

}  // namespace flyshift::model
