#include "flyshift/model/configuration.hpp"

#include <cmath>

namespace flyshift::model {

PlantConfiguration fat_configuration() {
  return PlantConfiguration{};
}

PlantConfiguration mt_configuration() {
  PlantConfiguration configuration;
  configuration.name = "mt";
  configuration.driveline.has_planetary = false;
  configuration.driveline.J_f_kg_m2 = 0.0;
  configuration.driveline.k_f_n_m_s2 = 0.0;
  return configuration;
}

namespace {
bool positive(double value) {
  return std::isfinite(value) && value > 0.0;
}
bool non_negative(double value) {
  return std::isfinite(value) && value >= 0.0;
}
}  // namespace

ConfigurationError validate(const PlantConfiguration& configuration) {
  const auto& v = configuration.vehicle;
  const auto& d = configuration.driveline;
  const auto& e = configuration.engine;
  const auto& c = configuration.clutch;
  const auto& g = configuration.gear;
  if (!positive(configuration.step_s) || configuration.step_s > 0.01) {
    return ConfigurationError::non_positive_step;
  }
  if (!positive(v.mass_kg) || !positive(v.wheel_radius_m) || !non_negative(v.wheel_inertia_kg_m2) ||
      v.wheel_count < 0 || !positive(v.final_drive_ratio) || !non_negative(v.coastdown_f0_n) ||
      !non_negative(v.coastdown_f2_n_s2_m2) || !positive(v.rolling_resistance_fade_m_s) ||
      !non_negative(v.brake_force_per_bar_n) || !std::isfinite(configuration.slope)) {
    return ConfigurationError::bad_vehicle;
  }
  if (!positive(d.J_1_kg_m2) || !positive(d.J_p_kg_m2) || !non_negative(d.J_f_kg_m2) ||
      !non_negative(d.k_f_n_m_s2)) {
    return ConfigurationError::non_positive_inertia;
  }
  if (d.has_planetary &&
      (!positive(d.planetary.i1) || !positive(d.planetary.i2) || !positive(d.planetary.sigma))) {
    return ConfigurationError::non_positive_geometry;
  }
  for (double ratio : d.gear_ratios) {
    if (!positive(ratio)) return ConfigurationError::bad_gear_ratios;
  }
  if (!positive(e.full_load_low_rpm) || e.full_load_knee_rpm <= e.full_load_low_rpm ||
      !positive(e.max_torque_nm) || !positive(e.max_power_w) || !non_negative(e.drag_constant_nm) ||
      !non_negative(e.drag_per_rpm_nm) || !positive(e.drag_fade_rpm) ||
      !positive(e.idle_target_rpm) || !positive(e.idle_governor_band_rpm) ||
      e.fuel_resume_rpm >= e.fuel_cut_rpm || e.stall_rpm >= e.idle_target_rpm ||
      !positive(e.torque_time_constant_s) || !positive(e.fast_torque_time_constant_s)) {
    return ConfigurationError::bad_engine_map;
  }
  if (!positive(c.max_capacity_nm) || !positive(c.capacity_rate_limit_nm_s) ||
      !positive(c.capacity_time_constant_s) || !non_negative(c.open_threshold_nm) ||
      !non_negative(g.disengage_time_s) || !non_negative(g.engage_time_s) ||
      !positive(g.synchroniser_torque_nm)) {
    return ConfigurationError::bad_actuator;
  }
  return ConfigurationError::none;
}

std::string_view describe(ConfigurationError error) {
  switch (error) {
    case ConfigurationError::none:
      return "valid";
    case ConfigurationError::non_positive_step:
      return "integration step must be in (0, 0.01] s";
    case ConfigurationError::non_positive_inertia:
      return "inertias must be positive (J_f and k_f may be zero)";
    case ConfigurationError::non_positive_geometry:
      return "planetary i1, i2, sigma must be positive";
    case ConfigurationError::bad_gear_ratios:
      return "gear ratios must be positive";
    case ConfigurationError::bad_engine_map:
      return "engine map or ECU parameters inconsistent";
    case ConfigurationError::bad_actuator:
      return "actuator parameters out of range";
    case ConfigurationError::bad_vehicle:
      return "vehicle parameters out of range";
  }
  return "unknown error";
}

}  // namespace flyshift::model
