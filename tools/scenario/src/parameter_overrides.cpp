// Named plant parameters that a scenario may override ([parameters] table), for sweeps and
// what-if runs. Ranges are checked by model::validate() afterwards.
#include <array>
#include <string_view>

#include "flyshift/scenario/scenario.hpp"

namespace flyshift::scenario {

namespace {

using Accessor = double& (*)(model::PlantConfiguration&);
struct Named {
  std::string_view name;
  Accessor field;
};

// clang-format off
constexpr std::array kParameters = {
  Named{"vehicle.mass_kg", [](model::PlantConfiguration& c) -> double& { return c.vehicle.mass_kg; }},
  Named{"vehicle.wheel_radius_m", [](model::PlantConfiguration& c) -> double& { return c.vehicle.wheel_radius_m; }},
  Named{"vehicle.wheel_inertia_kg_m2", [](model::PlantConfiguration& c) -> double& { return c.vehicle.wheel_inertia_kg_m2; }},
  Named{"vehicle.final_drive_ratio", [](model::PlantConfiguration& c) -> double& { return c.vehicle.final_drive_ratio; }},
  Named{"vehicle.coastdown_f0_n", [](model::PlantConfiguration& c) -> double& { return c.vehicle.coastdown_f0_n; }},
  Named{"vehicle.brake_force_per_bar_n", [](model::PlantConfiguration& c) -> double& { return c.vehicle.brake_force_per_bar_n; }},
  Named{"vehicle.coastdown_f2_n_s2_m2", [](model::PlantConfiguration& c) -> double& { return c.vehicle.coastdown_f2_n_s2_m2; }},
  Named{"driveline.i1", [](model::PlantConfiguration& c) -> double& { return c.driveline.planetary.i1; }},
  Named{"driveline.i2", [](model::PlantConfiguration& c) -> double& { return c.driveline.planetary.i2; }},
  Named{"driveline.sigma", [](model::PlantConfiguration& c) -> double& { return c.driveline.planetary.sigma; }},
  Named{"driveline.J_1_kg_m2", [](model::PlantConfiguration& c) -> double& { return c.driveline.J_1_kg_m2; }},
  Named{"driveline.J_f_kg_m2", [](model::PlantConfiguration& c) -> double& { return c.driveline.J_f_kg_m2; }},
  Named{"driveline.J_p_kg_m2", [](model::PlantConfiguration& c) -> double& { return c.driveline.J_p_kg_m2; }},
  Named{"driveline.k_f_n_m_s2", [](model::PlantConfiguration& c) -> double& { return c.driveline.k_f_n_m_s2; }},
  Named{"engine.torque_time_constant_s", [](model::PlantConfiguration& c) -> double& { return c.engine.torque_time_constant_s; }},
  Named{"clutch.max_capacity_nm", [](model::PlantConfiguration& c) -> double& { return c.clutch.max_capacity_nm; }},
  Named{"clutch.capacity_time_constant_s", [](model::PlantConfiguration& c) -> double& { return c.clutch.capacity_time_constant_s; }},
  Named{"gear.synchroniser_torque_nm", [](model::PlantConfiguration& c) -> double& { return c.gear.synchroniser_torque_nm; }},
};
// clang-format on

}  // namespace

bool apply_parameter(model::PlantConfiguration& configuration, const std::string& name,
                     double value) {
  for (const Named& parameter : kParameters) {
    if (parameter.name == name) {
      parameter.field(configuration) = value;
      return true;
    }
  }
  return false;
}

std::vector<std::string> parameter_names() {
  std::vector<std::string> names;
  names.reserve(kParameters.size());
  for (const Named& parameter : kParameters)
    names.emplace_back(parameter.name);
  return names;
}

Result<model::PlantConfiguration> build_configuration(const Scenario& scenario) {
  model::PlantConfiguration configuration =
      scenario.config == "mt" ? model::mt_configuration() : model::fat_configuration();
  configuration.step_s = scenario.dt_s;
  configuration.slope = scenario.slope;
  configuration.ideal_actuators = scenario.ideal_actuators;
  for (const ParameterOverride& parameter : scenario.parameters) {
    if (!apply_parameter(configuration, parameter.name, parameter.value)) {
      return InputError{scenario.source_file, parameter.line, 0, "parameters." + parameter.name,
                        "unknown parameter"};
    }
  }
  if (const model::ConfigurationError problem = model::validate(configuration);
      problem != model::ConfigurationError::none) {
    return InputError{scenario.source_file, 0, 0, "parameters",
                      std::string(model::describe(problem))};
  }
  return configuration;
}

}  // namespace flyshift::scenario
