#include "flyshift/model/engine.hpp"

#include <algorithm>
#include <cmath>

#include "flyshift/model/units.hpp"

namespace flyshift::model {

double full_load_torque_nm(const EngineParameters& engine, double w_e_rad_s) {
  const double rpm = rad_s_to_rpm(w_e_rad_s);
  if (rpm <= 0.0) return 0.0;
  if (rpm < engine.full_load_low_rpm)
    return engine.full_load_low_torque_nm * rpm / engine.full_load_low_rpm;
  if (rpm < engine.full_load_knee_rpm) {
    const double fraction =
        (rpm - engine.full_load_low_rpm) / (engine.full_load_knee_rpm - engine.full_load_low_rpm);
    return engine.full_load_low_torque_nm +
           fraction * (engine.max_torque_nm - engine.full_load_low_torque_nm);
  }
  return std::min(engine.max_torque_nm, engine.max_power_w / w_e_rad_s);
}

double drag_torque_nm(const EngineParameters& engine, double w_e_rad_s) {
  const double rpm = std::max(0.0, rad_s_to_rpm(w_e_rad_s));
  const double fade = std::min(1.0, rpm / engine.drag_fade_rpm);
  return -(engine.drag_constant_nm + engine.drag_per_rpm_nm * rpm) * fade;
}

double map_torque_nm(const EngineParameters& engine, double w_e_rad_s, double tvo) {
  const double drag = drag_torque_nm(engine, w_e_rad_s);
  return drag + std::clamp(tvo, 0.0, 1.0) * (full_load_torque_nm(engine, w_e_rad_s) - drag);
}

EngineEcu::EngineEcu(const EngineParameters& parameters, double step_s, bool ideal)
    : parameters_(parameters),
      slow_blend_(1.0 - std::exp(-step_s / parameters.torque_time_constant_s)),
      fast_blend_(1.0 - std::exp(-step_s / parameters.fast_torque_time_constant_s)),
      ideal_(ideal) {}

double EngineEcu::governed_throttle(double w_e_rad_s, double tvo) const {
  // Proportional idle governor: opens the throttle as the speed falls below its set point.
  const double shortfall_rpm = parameters_.idle_target_rpm - rad_s_to_rpm(w_e_rad_s);
  const double governor = std::clamp(shortfall_rpm / parameters_.idle_governor_band_rpm, 0.0, 1.0);
  return std::max(std::clamp(tvo, 0.0, 1.0), governor);
}

void EngineEcu::reset(double w_e_rad_s, double tvo) {
  state_ = EngineState{};
  state_.demand_torque_nm =
      map_torque_nm(parameters_, w_e_rad_s, governed_throttle(w_e_rad_s, tvo));
  state_.torque_nm = state_.demand_torque_nm;
}

void EngineEcu::step(double w_e_rad_s, double tvo, const TorqueIntervention& intervention) {
  const double rpm = rad_s_to_rpm(w_e_rad_s);
  if (rpm < parameters_.stall_rpm) state_.stalled = true;
  if (rpm > parameters_.fuel_cut_rpm) state_.fuel_cut = true;
  if (rpm < parameters_.fuel_resume_rpm) state_.fuel_cut = false;

  const double drag = drag_torque_nm(parameters_, w_e_rad_s);
  const double full_load = full_load_torque_nm(parameters_, w_e_rad_s);
  state_.demand_torque_nm =
      map_torque_nm(parameters_, w_e_rad_s, governed_throttle(w_e_rad_s, tvo));

  double target = state_.demand_torque_nm;
  state_.intervention_active = false;
  switch (intervention.mode) {
    case InterventionMode::none:
      break;
    case InterventionMode::limit:
      state_.intervention_active = true;
      target = std::min(target, intervention.torque_nm);
      break;
    case InterventionMode::set:
      state_.intervention_active = true;
      target = intervention.torque_nm;
      break;
  }
  // The engine can give no more than its full load and brake no more than its drag.
  target = std::clamp(target, drag, full_load);
  // Cutting the fuel takes the combustion torque away within a cycle: no lag.
  if (ideal_ || state_.fuel_cut || state_.stalled) {
    state_.torque_nm = (state_.fuel_cut || state_.stalled) ? drag : target;
    return;
  }
  const bool fast =
      intervention.fast_path && state_.intervention_active && target < state_.torque_nm;
  state_.torque_nm += (fast ? fast_blend_ : slow_blend_) * (target - state_.torque_nm);
}

}  // namespace flyshift::model
