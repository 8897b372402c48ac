#include "flyshift/model/actuators.hpp"

#include <algorithm>
#include <cmath>

namespace flyshift::model {

ClutchActuator::ClutchActuator(const ClutchActuatorParameters& parameters, double step_s,
                               bool ideal)
    : parameters_(parameters),
      step_s_(step_s),
      blend_(1.0 - std::exp(-step_s / parameters.capacity_time_constant_s)),
      ideal_(ideal) {}

void ClutchActuator::reset(double capacity_nm) {
  setpoint_nm_ = std::clamp(capacity_nm, 0.0, parameters_.max_capacity_nm);
  capacity_nm_ = setpoint_nm_;
}

void ClutchActuator::step(double capacity_command_nm) {
  const double command = std::clamp(capacity_command_nm, 0.0, parameters_.max_capacity_nm);
  if (ideal_) {
    setpoint_nm_ = command;
    capacity_nm_ = command;
    return;
  }
  const double max_change = parameters_.capacity_rate_limit_nm_s * step_s_;
  setpoint_nm_ += std::clamp(command - setpoint_nm_, -max_change, max_change);
  capacity_nm_ += blend_ * (setpoint_nm_ - capacity_nm_);
}

GearActuator::GearActuator(const GearActuatorParameters& parameters, double step_s, bool ideal)
    : parameters_(parameters), step_s_(step_s), ideal_(ideal) {}

void GearActuator::reset(int engaged_gear) {
  gear_ = std::clamp(engaged_gear, 0, kGearCount);
  target_gear_ = gear_;
  phase_ = gear_ == 0 ? GearPhase::neutral : GearPhase::engaged;
  phase_time_s_ = 0.0;
}

int GearActuator::mechanical_gear() const {
  switch (phase_) {
    case GearPhase::engaged:
    case GearPhase::disengaging:
      return gear_;
    case GearPhase::engaging:
      return target_gear_;
    case GearPhase::neutral:
    case GearPhase::synchronising:
      return 0;
  }
  return 0;
}

void GearActuator::step(int gear_command, bool synchronised) {
  const int command = std::clamp(gear_command, 0, kGearCount);
  phase_time_s_ += step_s_;
  // Phases with no duration fall through within the same step (the ideal actuator).
  for (int transitions = 0; transitions < 5; ++transitions) {
    const GearPhase before = phase_;
    switch (phase_) {
      case GearPhase::engaged:
        if (command != gear_) {
          target_gear_ = command;
          phase_ = GearPhase::disengaging;
          phase_time_s_ = 0.0;
        }
        break;
      case GearPhase::disengaging:
        target_gear_ = command;
        if (ideal_ || phase_time_s_ >= parameters_.disengage_time_s) {
          phase_ = GearPhase::neutral;
          gear_ = 0;
          phase_time_s_ = 0.0;
        }
        break;
      case GearPhase::neutral:
        target_gear_ = command;
        if (command != 0) {
          phase_ = GearPhase::synchronising;
          phase_time_s_ = 0.0;
        }
        break;
      case GearPhase::synchronising:
        if (command != target_gear_) {
          // Re-targeted while synchronising: the sleeve goes back to neutral first.
          target_gear_ = command;
          phase_ = GearPhase::neutral;
          phase_time_s_ = 0.0;
        } else if (synchronised || ideal_ || parameters_.ideal_synchroniser) {
          phase_ = GearPhase::engaging;
          phase_time_s_ = 0.0;
        }
        break;
      case GearPhase::engaging:
        if (ideal_ || phase_time_s_ >= parameters_.engage_time_s) {
          gear_ = target_gear_;
          phase_ = GearPhase::engaged;
          phase_time_s_ = 0.0;
        }
        break;
    }
    if (phase_ == before) break;
  }
}

}  // namespace flyshift::model
