#include "flyshift/model/plant.hpp"

#include <algorithm>

#include "flyshift/model/units.hpp"

namespace flyshift::model {

namespace {
PlantConfiguration with_ideal_parts(PlantConfiguration configuration) {
  if (configuration.ideal_actuators) configuration.gear.ideal_synchroniser = true;
  return configuration;
}
}  // namespace

Plant::Plant(const PlantConfiguration& configuration)
    : configuration_(with_ideal_parts(configuration)),
      engine_(configuration_.engine, configuration_.step_s, configuration_.ideal_actuators),
      clutch_(configuration_.clutch, configuration_.step_s, configuration_.ideal_actuators),
      gear_(configuration_.gear, configuration_.step_s, configuration_.ideal_actuators),
      driveline_(configuration_) {}

double Plant::gear_ratio(int gear) const {
  if (gear < 1 || gear > kGearCount) return 0.0;
  return configuration_.driveline.gear_ratios[static_cast<std::size_t>(gear - 1)];
}

void Plant::reset(const InitialCondition& initial) {
  step_count_ = 0;
  tvo_ = initial.tvo;
  const double w_l = kmh_to_m_s(initial.v_kmh) * configuration_.vehicle.final_drive_ratio /
                     configuration_.vehicle.wheel_radius_m;
  const double tau = gear_ratio(initial.gear);
  const bool clutch_closed = initial.clutch_capacity_nm >= configuration_.clutch.open_threshold_nm;
  DrivelineSpeeds speeds;
  speeds.w_l_rad_s = w_l;
  if (tau > 0.0 && clutch_closed) {
    speeds.w_e_rad_s = tau * w_l;
    speeds.w_p_rad_s = tau * w_l;
  } else {
    speeds.w_e_rad_s = rpm_to_rad_s(configuration_.engine.idle_target_rpm);
    speeds.w_p_rad_s = tau > 0.0 ? tau * w_l : (clutch_closed ? speeds.w_e_rad_s : 0.0);
  }
  const ClutchState clutch =
      !clutch_closed
          ? ClutchState::open
          : (speeds.w_e_rad_s == speeds.w_p_rad_s ? ClutchState::locked : ClutchState::slipping);
  gear_.reset(tau > 0.0 ? initial.gear : 0);
  clutch_.reset(initial.clutch_capacity_nm);
  engine_.reset(speeds.w_e_rad_s, initial.tvo);
  driveline_.reset(speeds, tau, clutch);
  publish();
}

const PlantOutput& Plant::step(const PlantInputs& inputs) {
  tvo_ = inputs.tvo;
  gear_.step(inputs.gear_command, driveline_.synchronised());
  driveline_.set_gear_mesh(gear_ratio(gear_.mechanical_gear()),
                           gear_ratio(gear_.synchronising_gear()));
  clutch_.step(inputs.clutch_capacity_command_nm);
  engine_.step(driveline_.speeds().w_e_rad_s, inputs.tvo, inputs.intervention);
  driveline_.step(
      {engine_.state().torque_nm, clutch_.capacity_nm(),
       configuration_.vehicle.brake_force_per_bar_n * std::max(inputs.brake_pressure_bar, 0.0)},
      configuration_.step_s);
  ++step_count_;
  publish();
  return output_;
}

void Plant::publish() {
  PlantTruth& truth = output_.truth;
  truth.t_s = static_cast<double>(step_count_) * configuration_.step_s;
  truth.speeds = driveline_.speeds();
  truth.w_f_rad_s = driveline_.flywheel_speed_rad_s();
  truth.v_m_s = driveline_.road_load().vehicle_speed_m_s(truth.speeds.w_l_rad_s);
  truth.a_m_s2 = driveline_.road_load().vehicle_speed_m_s(driveline_.w_l_dot_rad_s2());
  truth.mechanical_gear = gear_.mechanical_gear();
  truth.gear_phase = gear_.phase();
  truth.clutch_state = driveline_.clutch_state();
  truth.T_e_nm = engine_.state().torque_nm;
  truth.T_cl_nm = driveline_.clutch_torque_nm();
  truth.T_l_nm = driveline_.road_load_torque_nm();
  truth.clutch_capacity_nm = clutch_.capacity_nm();
  truth.E_f_j = driveline_.flywheel_energy_j();
  truth.kinetic_energy_j = driveline_.kinetic_energy_j();
  truth.energy = driveline_.energy();
  truth.fuel_cut = engine_.state().fuel_cut;
  truth.engine_stalled = engine_.state().stalled;

  PlantSensors& sensors = output_.sensors;
  sensors.engine_speed_rad_s = truth.speeds.w_e_rad_s;
  sensors.primary_speed_rad_s = truth.speeds.w_p_rad_s;
  sensors.output_speed_rad_s = truth.speeds.w_l_rad_s;
  sensors.flywheel_speed_rad_s = truth.w_f_rad_s;
  sensors.engine_torque_nm = truth.T_e_nm;
  sensors.driver_demand_torque_nm = engine_.state().demand_torque_nm;
  sensors.intervention_active = engine_.state().intervention_active;
  sensors.tvo = tvo_;
  sensors.clutch_capacity_nm = truth.clutch_capacity_nm;
  sensors.engaged_gear = gear_.engaged_gear();
  sensors.gear_phase = gear_.phase();
}

}  // namespace flyshift::model
