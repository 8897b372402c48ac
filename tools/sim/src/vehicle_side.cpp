#include "flyshift/sim/vehicle_side.hpp"

#include <algorithm>
#include <cmath>

#include "flyshift/model/coefficients.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::sim {

namespace {

plant::Selector selector_of(const std::string& name) {
  if (name == "P") return plant::Selector::park;
  if (name == "R") return plant::Selector::reverse;
  if (name == "N") return plant::Selector::neutral;
  if (name == "M") return plant::Selector::manual;
  return plant::Selector::drive;
}

}  // namespace

plant::DriverControls driver_at(const scenario::Scenario& scenario, double t_s) {
  plant::DriverControls driver{};
  if (scenario.driver_inputs.empty()) {
    driver.tvo = scenario.driver ? scenario.driver->tvo : 0.0;
    return driver;
  }
  const auto& rows = scenario.driver_inputs;
  std::size_t k = 0;
  while (k + 1 < rows.size() && rows[k + 1].t_s <= t_s)
    ++k;
  const scenario::DriverInputSample& row = rows[k];
  driver.tvo = row.tvo;
  if (k + 1 < rows.size() && t_s > row.t_s) {
    const scenario::DriverInputSample& next = rows[k + 1];
    driver.tvo += (next.tvo - row.tvo) * (t_s - row.t_s) / (next.t_s - row.t_s);
  }
  driver.selector = selector_of(row.selector);
  driver.kickdown = row.kickdown;
  driver.brake_pressure_bar = row.brake_bar;
  driver.brake_switch = row.brake_bar > 0.0;
  driver.paddle_up = row.paddle_up;
  driver.paddle_down = row.paddle_down;
  return driver;
}

namespace {
model::InitialCondition initial_condition(const scenario::Scenario& scenario,
                                          const model::PlantConfiguration& configuration) {
  // Moving in gear: the clutch starts locked. At a standstill it starts open, the engine
  // idling, as a car waiting in Drive.
  const bool moving_in_gear = scenario.gear0 != 0 && scenario.v0_kmh >= 1.0;
  return {scenario.v0_kmh, scenario.gear0, driver_at(scenario, 0.0).tvo,
          moving_in_gear ? configuration.clutch.max_capacity_nm : 0.0};
}
plant::VehicleCanOptions adapter_options(const model::PlantConfiguration& configuration) {
  plant::VehicleCanOptions options{};
  options.engine = configuration.engine;
  return options;
}
}  // namespace

VehicleSide::VehicleSide(const scenario::Scenario& scenario,
                         const model::PlantConfiguration& configuration, double control_step_s)
    : scenario_(scenario),
      configuration_(configuration),
      plant_(configuration),
      adapter_(adapter_options(configuration), initial_condition(scenario, configuration)),
      recorder_(OutputShaft{
          model::design_coefficients(configuration.driveline, configuration.vehicle).J_l,
          configuration.vehicle.wheel_radius_m / configuration.vehicle.final_drive_ratio}),
      driver_(driver_at(scenario, 0.0)),
      step_ns_(static_cast<std::int64_t>(std::llround(control_step_s * 1e9))),
      substeps_(std::max(
          1LL, static_cast<long long>(std::llround(control_step_s / configuration.step_s)))),
      step_count_(static_cast<long long>(std::llround(scenario.t_end_s / control_step_s))) {
  const model::InitialCondition initial = initial_condition(scenario, configuration);
  plant_.reset(initial);
  inputs_.tvo = initial.tvo;
  inputs_.clutch_capacity_command_nm = initial.clutch_capacity_nm;
  inputs_.gear_command = initial.gear;
  recorder_.observe(plant_.output(), inputs_);
}

void VehicleSide::transmit(std::int64_t now_ns, std::vector<hal::CanFrame>& out) {
  driver_ = driver_at(scenario_, static_cast<double>(now_ns) * 1e-9);
  adapter_.transmit(now_ns, plant_.output(), driver_, out);
}

void VehicleSide::receive(std::int64_t now_ns, const hal::CanFrame& frame) {
  adapter_.receive(now_ns, frame);
}

double VehicleSide::slope_at(double t_s) const {
  double slope = scenario_.slope;
  for (const scenario::Scenario::SlopeChange& change : scenario_.slope_profile) {
    if (change.t_s <= t_s) slope = change.slope;
  }
  return slope;
}

bool VehicleSide::advance(std::int64_t now_ns) {
  inputs_ = adapter_.plant_inputs(now_ns, driver_);
  plant_.set_slope(slope_at(static_cast<double>(now_ns) * 1e-9));
  for (long long s = 0; s < substeps_; ++s)
    recorder_.observe(plant_.step(inputs_), inputs_);
  return !(scenario_.stop_at_kmh &&
           model::m_s_to_kmh(plant_.output().truth.v_m_s) >= *scenario_.stop_at_kmh);
}

}  // namespace flyshift::sim
