// The engine and its ECU: torque map, idle governor, fuel cut and the response to a
// gearbox torque intervention (none / limit / set), as an engine ECU answers a TCU.
#pragma once

#include <cstdint>

#include "flyshift/model/configuration.hpp"

namespace flyshift::model {

enum class InterventionMode : std::uint8_t { none, limit, set };

struct TorqueIntervention {
  InterventionMode mode = InterventionMode::none;
  double torque_nm = 0.0;
  // Ask for the spark-retard path: reductions then follow the fast time constant.
  bool fast_path = false;
};

// Full-load torque at a speed: linear 110 -> 180 N m from 800 to 1500 rpm, then
// min(180, P_max / w) (DESIGN.md). Below 800 rpm it falls linearly to zero at standstill.
[[nodiscard]] double full_load_torque_nm(const EngineParameters& engine, double w_e_rad_s);
// Closed-throttle drag, -(8 + 0.004 rpm) N m, fading to zero near standstill.
[[nodiscard]] double drag_torque_nm(const EngineParameters& engine, double w_e_rad_s);
// Steady-state torque at a throttle opening: T_drag + TVO (T_max - T_drag).
[[nodiscard]] double map_torque_nm(const EngineParameters& engine, double w_e_rad_s, double tvo);

struct EngineState {
  double torque_nm = 0.0;         // actual indicated-minus-friction torque at the crank
  double demand_torque_nm = 0.0;  // driver demand (after idle governor), before intervention
  bool fuel_cut = false;
  bool stalled = false;
  bool intervention_active = false;
};

class EngineEcu {
 public:
  EngineEcu(const EngineParameters& parameters, double step_s, bool ideal);

  // Starts in steady state at the given speed and throttle.
  void reset(double w_e_rad_s, double tvo);
  // Advances the ECU by one step at the engine speed of the step's start.
  void step(double w_e_rad_s, double tvo, const TorqueIntervention& intervention);

  [[nodiscard]] const EngineState& state() const { return state_; }

 private:
  [[nodiscard]] double governed_throttle(double w_e_rad_s, double tvo) const;

  EngineParameters parameters_;
  double slow_blend_ = 1.0;  // 1 - exp(-dt / tau): exact discretisation of the lag
  double fast_blend_ = 1.0;
  bool ideal_ = false;
  EngineState state_{};
};

}  // namespace flyshift::model
