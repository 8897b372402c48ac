// Every scalar calibration parameter with its unit, limits and documentation: the one place
// a reviewer checks a value against, and what validate() enforces.
#pragma once

#include <array>
#include <string_view>

#include "flyshift/firmware/calibration.hpp"

namespace flyshift::firmware {

template <typename Scalar>
struct CalibrationParameter {
  std::string_view name;
  std::string_view unit;
  double minimum = 0.0;
  double maximum = 0.0;
  std::string_view doc;
  Scalar Calibration<Scalar>::*member;
};

template <typename Scalar>
using P = CalibrationParameter<Scalar>;

// clang-format off
template <typename Scalar>
// constexpr, hence constant-initialised: clang-tidy 14 flags every variable template here.
// std::to_array, not `std::array kCalibrationParameters = {...}`: GCC 12 places a constant
// whose type comes from class template argument deduction in .data, which cost the
// Cortex-M4F image 2.5 KiB of RAM; with the type spelled out it stays in flash (.rodata).
// NOLINTNEXTLINE(bugprone-dynamic-static-initializers)
inline constexpr auto kCalibrationParameters = std::to_array<P<Scalar>>({
  P<Scalar>{"J_1_kg_m2", "kg m^2", 0.01, 5.0, "engine-side inertia (Table 1)", &Calibration<Scalar>::J_1_kg_m2},
  P<Scalar>{"J_f_kg_m2", "kg m^2", 0.0, 50.0, "flywheel inertia on the sun (Table 1)", &Calibration<Scalar>::J_f_kg_m2},
  P<Scalar>{"J_p_kg_m2", "kg m^2", 0.0, 1.0, "primary shaft and clutch disc", &Calibration<Scalar>::J_p_kg_m2},
  P<Scalar>{"J_l_kg_m2", "kg m^2", 0.5, 100.0, "vehicle inertia on the secondary shaft (eq. 1)", &Calibration<Scalar>::J_l_kg_m2},
  P<Scalar>{"k_f_n_m_s2", "N m s^2", 0.0, 0.01, "flywheel spin loss (eq. 14)", &Calibration<Scalar>::k_f_n_m_s2},
  P<Scalar>{"alpha_p", "-", 0.0, 10.0, "eq. 7: sigma / i1", &Calibration<Scalar>::alpha_p},
  P<Scalar>{"alpha_s", "-", 0.0, 20.0, "eq. 7: i2 (1 + sigma)", &Calibration<Scalar>::alpha_s},
  P<Scalar>{"mass_kg", "kg", 300.0, 5000.0, "vehicle mass (Table 1)", &Calibration<Scalar>::mass_kg},
  P<Scalar>{"wheel_radius_m", "m", 0.15, 0.6, "wheel radius (Table 1)", &Calibration<Scalar>::wheel_radius_m},
  P<Scalar>{"final_drive_ratio", "-", 1.0, 10.0, "final drive tau_f (Table 1)", &Calibration<Scalar>::final_drive_ratio},
  P<Scalar>{"coastdown_f0_n", "N", 0.0, 2000.0, "rolling resistance F_0 (Table 1)", &Calibration<Scalar>::coastdown_f0_n},
  P<Scalar>{"coastdown_f2_n_s2_m2", "N s^2/m^2", 0.0, 5.0, "air drag F_2 (Table 1)", &Calibration<Scalar>::coastdown_f2_n_s2_m2},
  P<Scalar>{"observer_grade_bandwidth_rad_s", "rad/s", 0.5, 50.0, "road-load estimate pole", &Calibration<Scalar>::observer_grade_bandwidth_rad_s},
  P<Scalar>{"observer_clutch_bandwidth_rad_s", "rad/s", 2.0, 200.0, "clutch-torque estimate pole", &Calibration<Scalar>::observer_clutch_bandwidth_rad_s},
  P<Scalar>{"observer_engine_bias_bandwidth_rad_s", "rad/s", 0.1, 50.0, "engine-torque bias pole", &Calibration<Scalar>::observer_engine_bias_bandwidth_rad_s},
  P<Scalar>{"upshift_rpm", "rpm", 1500.0, 7000.0, "rpm rule: shift up here (paper §4: 5000)", &Calibration<Scalar>::upshift_rpm},
  P<Scalar>{"downshift_rpm", "rpm", 700.0, 4000.0, "rpm rule: shift down here (paper §4: 1500)", &Calibration<Scalar>::downshift_rpm},
  P<Scalar>{"min_hysteresis_kmh", "km/h", 0.5, 50.0, "least gap between up and down maps", &Calibration<Scalar>::min_hysteresis_kmh},
  P<Scalar>{"max_engine_rpm", "rpm", 3000.0, 7500.0, "over-rev protection", &Calibration<Scalar>::max_engine_rpm},
  P<Scalar>{"lugging_rpm", "rpm", 700.0, 2500.0, "lugging protection", &Calibration<Scalar>::lugging_rpm},
  P<Scalar>{"grade_hold_pct", "%", 1.0, 40.0, "grade above which up shifts wait", &Calibration<Scalar>::grade_hold_pct},
  P<Scalar>{"hard_braking_bar", "bar", 1.0, 200.0, "brake pressure that inhibits shifts", &Calibration<Scalar>::hard_braking_bar},
  P<Scalar>{"min_time_between_shifts_s", "s", 0.0, 10.0, "dwell after a shift", &Calibration<Scalar>::min_time_between_shifts_s},
  P<Scalar>{"clutch_hold_capacity_nm", "N m", 50.0, 800.0, "capacity held in Drive (Table 1: 400)", &Calibration<Scalar>::clutch_hold_capacity_nm},
  P<Scalar>{"clutch_release_rate_nm_s", "N m/s", 50.0, 20000.0, "release ramp", &Calibration<Scalar>::clutch_release_rate_nm_s},
  P<Scalar>{"clutch_apply_rate_nm_s", "N m/s", 50.0, 20000.0, "ramp to hold after lock-up", &Calibration<Scalar>::clutch_apply_rate_nm_s},
  P<Scalar>{"clutch_open_threshold_nm", "N m", 0.5, 20.0, "gear may move only below this capacity", &Calibration<Scalar>::clutch_open_threshold_nm},
  P<Scalar>{"clutch_actuator_rate_nm_s", "N m/s", 100.0, 100000.0, "clutch actuator slew rate (data sheet)", &Calibration<Scalar>::clutch_actuator_rate_nm_s},
  P<Scalar>{"clutch_actuator_time_constant_s", "s", 0.0, 0.5, "clutch actuator lag (data sheet)", &Calibration<Scalar>::clutch_actuator_time_constant_s},
  P<Scalar>{"engage_time_s", "s", 0.05, 3.0, "slip-to-zero profile duration", &Calibration<Scalar>::engage_time_s},
  P<Scalar>{"lockup_slip_rpm", "rpm", 1.0, 200.0, "lock-up commanded only below this slip", &Calibration<Scalar>::lockup_slip_rpm},
  P<Scalar>{"lockup_margin", "-", 1.0, 3.0, "capacity over lock torque at lock-up", &Calibration<Scalar>::lockup_margin},
  P<Scalar>{"lockup_slip_rate_rpm_s", "rpm/s", 5.0, 5000.0, "slip rate at which the clutch locks (lurch)", &Calibration<Scalar>::lockup_slip_rate_rpm_s},
  P<Scalar>{"synchronised_slip_rpm", "rpm", 0.25, 50.0, "slip taken as synchronism (sensor resolution)", &Calibration<Scalar>::synchronised_slip_rpm},
  P<Scalar>{"release_timeout_s", "s", 0.05, 5.0, "phase timeout: clutch release", &Calibration<Scalar>::release_timeout_s},
  P<Scalar>{"neutral_timeout_s", "s", 0.05, 5.0, "phase timeout: to neutral", &Calibration<Scalar>::neutral_timeout_s},
  P<Scalar>{"gear_engage_timeout_s", "s", 0.05, 5.0, "phase timeout: gear engage", &Calibration<Scalar>::gear_engage_timeout_s},
  P<Scalar>{"ratio_change_timeout_s", "s", 0.05, 5.0, "phase timeout: ratio change", &Calibration<Scalar>::ratio_change_timeout_s},
  P<Scalar>{"ratio_change_time_s", "s", 0.02, 5.0, "ratio change's planned end: the clutch closes the rest", &Calibration<Scalar>::ratio_change_time_s},
  P<Scalar>{"clutch_engage_timeout_s", "s", 0.1, 10.0, "phase timeout: clutch engagement", &Calibration<Scalar>::clutch_engage_timeout_s},
  P<Scalar>{"torque_restore_time_s", "s", 0.01, 5.0, "torque ramp back in", &Calibration<Scalar>::torque_restore_time_s},
  P<Scalar>{"shift_timeout_s", "s", 0.5, 20.0, "overall shift timer", &Calibration<Scalar>::shift_timeout_s},
  P<Scalar>{"abort_timeout_s", "s", 0.2, 30.0, "abort: recovered by then, or the safe state", &Calibration<Scalar>::abort_timeout_s},
  P<Scalar>{"feedback_hold_s", "s", 0.0, 0.5, "clutch engagement held without feedback before it aborts", &Calibration<Scalar>::feedback_hold_s},
  P<Scalar>{"torque_cut_time_s", "s", 0.01, 2.0, "baseline torque ramp out", &Calibration<Scalar>::torque_cut_time_s},
  P<Scalar>{"engine_speed_gain_1_s", "1/s", 0.5, 100.0, "ratio-change engine speed loop", &Calibration<Scalar>::engine_speed_gain_1_s},
  P<Scalar>{"slip_gain_1_s", "1/s", 0.5, 100.0, "clutch slip tracking loop", &Calibration<Scalar>::slip_gain_1_s},
  P<Scalar>{"min_slip_exit_rpm", "rpm", 10.0, 2000.0, "min_slip: slip at which the clutch closes", &Calibration<Scalar>::min_slip_exit_rpm},
  P<Scalar>{"ack_timeout_s", "s", 0.01, 1.0, "ECU acknowledgement deadline", &Calibration<Scalar>::ack_timeout_s},
  P<Scalar>{"engine_request_min_nm", "N m", -200.0, 0.0, "lowest torque request", &Calibration<Scalar>::engine_request_min_nm},
  P<Scalar>{"engine_request_max_nm", "N m", 10.0, 1000.0, "highest torque request", &Calibration<Scalar>::engine_request_max_nm},
  P<Scalar>{"comfort_engage_time_s", "s", 0.05, 5.0, "comfort: slip-to-zero duration", &Calibration<Scalar>::comfort_engage_time_s},
  P<Scalar>{"comfort_capacity_rate_nm_s", "N m/s", 50.0, 20000.0, "comfort: clutch command rate limit (jerk)", &Calibration<Scalar>::comfort_capacity_rate_nm_s},
  P<Scalar>{"comfort_torque_rate_nm_s", "N m/s", 20.0, 20000.0, "comfort: engine request rate limit (jerk)", &Calibration<Scalar>::comfort_torque_rate_nm_s},
  P<Scalar>{"upshift_fill_fraction", "-", 0.0, 1.5, "max_power up shift: share of the acceleration kept (0: driver's torque)", &Calibration<Scalar>::upshift_fill_fraction},
  P<Scalar>{"upshift_torque_lead_s", "s", 0.01, 1.0, "max_power up shift: engine torque handed back this long before lock-up", &Calibration<Scalar>::upshift_torque_lead_s},
  P<Scalar>{"engage_capacity_fraction", "-", 0.2, 1.0, "engagement: capacity its steepest slip rate may take", &Calibration<Scalar>::engage_capacity_fraction},
  P<Scalar>{"launch_engage_rpm", "rpm", 600.0, 3000.0, "launch: the clutch starts to bite here", &Calibration<Scalar>::launch_engage_rpm},
  P<Scalar>{"launch_capacity_per_rpm", "N m/rpm", 0.01, 5.0, "launch: capacity per rpm above the bite", &Calibration<Scalar>::launch_capacity_per_rpm},
  P<Scalar>{"stall_protect_rpm", "rpm", 400.0, 2000.0, "a locked clutch opens below this", &Calibration<Scalar>::stall_protect_rpm},
  P<Scalar>{"speed_plausibility_tolerance_rad_s", "rad/s", 1.0, 200.0, "speed residual tolerance, absolute", &Calibration<Scalar>::speed_plausibility_tolerance_rad_s},
  P<Scalar>{"speed_plausibility_tolerance_ratio", "-", 0.0, 0.5, "speed residual tolerance, of the expected speed", &Calibration<Scalar>::speed_plausibility_tolerance_ratio},
  P<Scalar>{"speed_plausibility_time_s", "s", 0.005, 2.0, "a speed sensor implausible after this", &Calibration<Scalar>::speed_plausibility_time_s},
  P<Scalar>{"clutch_tracking_error_nm", "N m", 5.0, 400.0, "clutch report vs model: stuck or slow beyond", &Calibration<Scalar>::clutch_tracking_error_nm},
  P<Scalar>{"clutch_tracking_time_s", "s", 0.01, 2.0, "clutch tracking error held this long", &Calibration<Scalar>::clutch_tracking_time_s},
  P<Scalar>{"speed_rate_limit_rad_s2", "rad/s^2", 50.0, 20000.0, "speed extrapolation between samples: rate limit", &Calibration<Scalar>::speed_rate_limit_rad_s2},
  P<Scalar>{"selector_plausible_kmh", "km/h", 1.0, 50.0, "P or R above this speed is implausible", &Calibration<Scalar>::selector_plausible_kmh},
  P<Scalar>{"step_s", "s", 1e-4, 0.02, "control step", &Calibration<Scalar>::step_s},
});
// clang-format on

}  // namespace flyshift::firmware
