// The plant: the car around the TCU. One fixed-rate step advances engine + ECU, clutch and
// gear actuators and the driveline, and returns what the sensors report apart from the
// ground truth, so that a controller can be judged against the truth.
//
// Plant::step allocates nothing and is deterministic: the same inputs give the same outputs
// bit for bit. SIL, HIL and replay drive this same class.
#pragma once

#include "flyshift/model/actuators.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/model/driveline.hpp"
#include "flyshift/model/engine.hpp"

namespace flyshift::model {

struct PlantInputs {
  double tvo = 0.0;                         // throttle (pedal) 0..1
  double clutch_capacity_command_nm = 0.0;  // to the clutch actuator
  int gear_command = 0;                     // 0 neutral, 1..5
  TorqueIntervention intervention{};        // from the TCU to the ECU
  double brake_pressure_bar = 0.0;          // the driver's service brakes
};

// What the ECU, the actuators and the speed sensors report. Ideal sensors for now; the
// noise, delay and fault models of later work act here and never on the truth.
struct PlantSensors {
  double engine_speed_rad_s = 0.0;
  double primary_speed_rad_s = 0.0;
  double output_speed_rad_s = 0.0;
  double flywheel_speed_rad_s = 0.0;
  double engine_torque_nm = 0.0;
  double driver_demand_torque_nm = 0.0;
  bool intervention_active = false;
  double tvo = 0.0;
  double clutch_capacity_nm = 0.0;
  int engaged_gear = 0;  // 0 while in neutral or moving
  GearPhase gear_phase = GearPhase::neutral;
};

struct PlantTruth {
  double t_s = 0.0;
  DrivelineSpeeds speeds{};
  double w_f_rad_s = 0.0;
  double v_m_s = 0.0;
  double a_m_s2 = 0.0;
  int mechanical_gear = 0;  // gear whose dogs are in (0: none)
  GearPhase gear_phase = GearPhase::neutral;
  ClutchState clutch_state = ClutchState::open;
  double T_e_nm = 0.0;
  double T_cl_nm = 0.0;
  double T_l_nm = 0.0;
  double clutch_capacity_nm = 0.0;
  double E_f_j = 0.0;  // flywheel kinetic energy
  double kinetic_energy_j = 0.0;
  DrivelineEnergy energy{};
  bool fuel_cut = false;
  bool engine_stalled = false;
};

struct PlantOutput {
  PlantSensors sensors{};
  PlantTruth truth{};
};

struct InitialCondition {
  double v_kmh = 0.0;
  int gear = 1;  // 0 neutral (engine then idles)
  double tvo = 0.0;
  double clutch_capacity_nm = 0.0;  // above the open threshold: clutch starts locked
};

class Plant {
 public:
  // The configuration must be valid (see validate()).
  explicit Plant(const PlantConfiguration& configuration);

  void reset(const InitialCondition& initial);
  const PlantOutput& step(const PlantInputs& inputs);

  [[nodiscard]] const PlantOutput& output() const { return output_; }
  [[nodiscard]] const PlantConfiguration& configuration() const { return configuration_; }
  [[nodiscard]] const Driveline& driveline() const { return driveline_; }
  [[nodiscard]] double gear_ratio(int gear) const;
  // The road's slope (rise/run) from the next step on; configuration().slope is the first.
  void set_slope(double slope) { driveline_.set_slope(slope); }

 private:
  void publish();

  PlantConfiguration configuration_;
  EngineEcu engine_;
  ClutchActuator clutch_;
  GearActuator gear_;
  Driveline driveline_;
  long long step_count_ = 0;  // time is step_count_ * step_s: no drift from summing steps
  double tvo_ = 0.0;
  PlantOutput output_{};
};

}  // namespace flyshift::model
