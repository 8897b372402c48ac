// The clutch and gear actuators of the AMT, as the plant sees them.
#pragma once

#include <cstdint>

#include "flyshift/model/configuration.hpp"

namespace flyshift::model {

// Clutch capacity command -> capacity: a rate limit (actuator stroke speed) followed by a
// first-order lag (pressure build-up). Ideal: the capacity is the command.
class ClutchActuator {
 public:
  ClutchActuator(const ClutchActuatorParameters& parameters, double step_s, bool ideal);

  void reset(double capacity_nm);
  void step(double capacity_command_nm);

  [[nodiscard]] double capacity_nm() const { return capacity_nm_; }
  [[nodiscard]] double setpoint_nm() const { return setpoint_nm_; }

 private:
  ClutchActuatorParameters parameters_;
  double step_s_ = 0.0;
  double blend_ = 1.0;
  bool ideal_ = false;
  double setpoint_nm_ = 0.0;  // after the rate limit
  double capacity_nm_ = 0.0;  // after the lag
};

enum class GearPhase : std::uint8_t {
  engaged,        // dog teeth in: w_p = tau w_l
  disengaging,    // sleeve moving out; still engaged mechanically
  neutral,        // primary shaft free
  synchronising,  // synchroniser cone brings w_p to tau_new w_l
  engaging,       // synchronised, sleeve moving through; kinematically engaged
};

// Gear actuator: gear command 0 (neutral) or 1..5. It sequences disengage, synchronise and
// engage; the driveline reports when the synchroniser has matched the speeds.
class GearActuator {
 public:
  GearActuator(const GearActuatorParameters& parameters, double step_s, bool ideal);

  void reset(int engaged_gear);
  // Advances the sequence by one step. `synchronised` is the driveline's report that the
  // primary shaft runs at the target gear's speed.
  void step(int gear_command, bool synchronised);

  [[nodiscard]] GearPhase phase() const { return phase_; }
  // Gear whose dogs constrain the primary shaft (0: none).
  [[nodiscard]] int mechanical_gear() const;
  // Gear the synchroniser is working on (0: none).
  [[nodiscard]] int synchronising_gear() const {
    return phase_ == GearPhase::synchronising ? target_gear_ : 0;
  }
  // Gear reported engaged by the actuator's position sensor (0: neutral or moving).
  [[nodiscard]] int engaged_gear() const { return phase_ == GearPhase::engaged ? gear_ : 0; }
  [[nodiscard]] int target_gear() const { return target_gear_; }
  [[nodiscard]] bool ideal() const { return ideal_; }

 private:
  GearActuatorParameters parameters_;
  double step_s_ = 0.0;
  bool ideal_ = false;
  GearPhase phase_ = GearPhase::neutral;
  int gear_ = 0;         // engaged (or being left) gear
  int target_gear_ = 0;  // gear being selected
  double phase_time_s_ = 0.0;
};

}  // namespace flyshift::model
