// Every physical parameter of the simulated car, with its default and where it comes from.
//
// Values marked "Table 1" are the paper's (Galvagno, Velardocchia, Vigliani, Appendix A).
// Everything the paper leaves open is a named default here, with the reason for its value;
// nothing else in model/ holds a physical number.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace flyshift::model {

inline constexpr int kGearCount = 5;
inline constexpr double kGravity_m_s2 = 9.81;

// Eq. 1: the vehicle as an equivalent inertia and load torque on the secondary shaft.
struct VehicleParameters {
  double mass_kg = 1200.0;             // Table 1 (m)
  double wheel_radius_m = 0.3;         // Table 1 (R)
  double wheel_inertia_kg_m2 = 0.8;    // J_w per wheel: not in the paper; DESIGN.md's choice
                                       // (a 15-16 inch steel wheel with tyre and brake disc)
  int wheel_count = 4;                 // eq. 1 counts 4 J_w
  double final_drive_ratio = 3.5;      // Table 1 (tau_f)
  double coastdown_f0_n = 114.0;       // Table 1 (F_0), rolling resistance
  double coastdown_f2_n_s2_m2 = 0.45;  // Table 1 (F_2), aerodynamic drag
  // Below this speed the rolling resistance F_0 fades linearly to zero, so that a car at
  // rest is not pushed backwards by it; static tyre friction is not modelled.
  double rolling_resistance_fade_m_s = 0.05;
  // Service brakes (not in the paper): force at the wheels per bar of brake pressure; 100 N/bar
  // gives 0.8 g at about 95 bar for the 1200-kg car. Fades in near standstill like the
  // rolling resistance.
  double brake_force_per_bar_n = 100.0;
};

// Planetary gear set geometry (eqs. 2-7): the source of truth for alpha_p, alpha_s, i_star.
struct PlanetaryGeometry {
  double i1 = 3.5;     // Table 1: |w_e / w_r|, engine to ring
  double i2 = 0.4;     // Table 1: |w_c / w_l|, carrier to secondary shaft
  double sigma = 4.0;  // Table 1: R_r / R_s
};

struct DrivelineParameters {
  bool has_planetary = true;  // false: the manual/AMT baseline, no planetary, no flywheel
  PlanetaryGeometry planetary{};
  double J_1_kg_m2 = 0.25;   // Table 1: engine-side inertia (crank, flywheel, clutch cover)
  double J_f_kg_m2 = 0.5;    // Table 1: flywheel on the sun
  double k_f_n_m_s2 = 3e-4;  // Table 1: flywheel spin loss, T = k_f w_f |w_f| (eq. 14)
  // Primary shaft, clutch disc and the gears turning with them, reflected to the primary
  // shaft. Not in the paper (it has no neutral state); 0.015 kg m^2 is typical of a
  // passenger-car clutch disc (~0.005) plus input shaft and gear cluster (~0.01).
  double J_p_kg_m2 = 0.015;
  std::array<double, kGearCount> gear_ratios{3.9, 2.2, 1.4, 1.0, 0.7};  // Table 1 (tau)
};

// Engine map (DESIGN.md default) and the ECU's torque control.
struct EngineParameters {
  double full_load_low_rpm = 800.0;        // full-load curve starts here ...
  double full_load_low_torque_nm = 110.0;  // ... at this torque,
  double full_load_knee_rpm = 1500.0;      // rising linearly to the knee,
  double max_torque_nm = 180.0;            // Table 1: T_e,max
  double max_power_w = 51000.0;            // Table 1: P_e,max; T_max = min(180, P/w)
  double drag_constant_nm = 8.0;           // closed-throttle drag -(8 + 0.004 rpm) N m
  double drag_per_rpm_nm = 0.004;
  // Near standstill the drag fades to zero over this speed (a stopped engine does not
  // turn backwards; its static friction is not modelled).
  double drag_fade_rpm = 50.0;
  double idle_target_rpm = 800.0;  // idle governor set point
  // Proportional idle governor: full throttle this far below the set point. With the
  // default map it settles about 20 rpm under the set point at no load.
  double idle_governor_band_rpm = 200.0;
  double fuel_cut_rpm = 6000.0;     // fuel cut above this speed ...
  double fuel_resume_rpm = 5900.0;  // ... until the engine falls below this one
  double stall_rpm = 300.0;         // below this the engine dies (no restart modelled)
  // Torque response: air-path (manifold filling) time constant of a port-injected SI
  // engine, and the spark-retard path used for fast torque reductions.
  double torque_time_constant_s = 0.1;
  double fast_torque_time_constant_s = 0.015;
};

struct ClutchActuatorParameters {
  double max_capacity_nm = 400.0;  // Table 1: T_cl
  // An electro-hydraulic dry-clutch actuator: full stroke in about 0.1 s (rate limit),
  // then a first-order lag of the hydraulic pressure build-up.
  double capacity_rate_limit_nm_s = 4000.0;
  double capacity_time_constant_s = 0.02;
  // Below this capacity the plates are separated: no torque, clutch state "open".
  double open_threshold_nm = 1.0;
};

struct GearActuatorParameters {
  // Electro-mechanical AMT shift actuator, typical of production units.
  double disengage_time_s = 0.06;  // sleeve out of the old gear
  double engage_time_s = 0.04;     // sleeve through the synchroniser into the dog teeth
  // Synchroniser cone torque, referred to the primary shaft. With J_p = 0.015 kg m^2 it
  // changes the primary speed by ~1000 rpm in about 0.1 s, as production synchronisers do.
  double synchroniser_torque_nm = 15.0;
  // Match the speeds instantly instead (the paper neglects synchronisation, §2.3).
  bool ideal_synchroniser = false;
};

struct PlantConfiguration {
  std::string_view name = "fat";
  VehicleParameters vehicle{};
  DrivelineParameters driveline{};
  EngineParameters engine{};
  ClutchActuatorParameters clutch{};
  GearActuatorParameters gear{};
  double step_s = 1e-4;  // fixed integration step (0.1 ms)
  double slope = 0.0;    // road slope delta, rise/run (0.2 = 20 %)
  // Engine torque, clutch capacity and gear follow their commands instantly, with an ideal
  // synchroniser: the paper's assumptions (§2.3).
  bool ideal_actuators = false;
};

// Paper Table 1 with the flywheel-assisted transmission.
[[nodiscard]] PlantConfiguration fat_configuration();
// The same car with the planetary and the flywheel removed: the manual/AMT baseline.
[[nodiscard]] PlantConfiguration mt_configuration();

enum class ConfigurationError : std::uint8_t {
  none,
  non_positive_step,
  non_positive_inertia,
  non_positive_geometry,
  bad_gear_ratios,
  bad_engine_map,
  bad_actuator,
  bad_vehicle,
};

// Checks a configuration before a plant is built from it; names the first problem found.
[[nodiscard]] ConfigurationError validate(const PlantConfiguration& configuration);
[[nodiscard]] std::string_view describe(ConfigurationError error);

}  // namespace flyshift::model
