// The TCU's calibration: one struct of named, unit-suffixed parameters with the paper's
// values as defaults, each declared with its unit, limits and a line of documentation in
// the parameter table below, and checked at start-up (a bad calibration is an error and
// the TCU stays in its safe state; nothing is clamped silently).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

inline constexpr int kGearCount = 5;
inline constexpr std::size_t kPedalBreakpoints = 5;
inline constexpr std::size_t kClutchCurvePoints = 6;

enum class ShiftStrategy : std::uint8_t {
  max_power = 0,     // paper §3.2, first option: keep engine torque, flywheel and slip deliver
  min_slip = 1,      // paper §3.2, second option: pull the engine speed down before closing
  comfort = 2,       // jerk-limited ramps
  amt_baseline = 3,  // conventional AMT: torque cut during the shift, no flywheel
};

enum class ScheduleMode : std::uint8_t {
  speed_maps = 0,  // vehicle speed against pedal, per gear pair, with hysteresis
  rpm_rule = 1,    // the paper's driver: up at upshift_rpm, down at downshift_rpm (§4)
};

template <typename Scalar>
struct Calibration {
  using PedalTable = std::array<Scalar, kPedalBreakpoints>;
  using ClutchCurve = std::array<Scalar, kClutchCurvePoints>;

  // --- The car, as the observer models it (paper Table 1; DESIGN.md defaults) -----------
  bool has_planetary = true;
  Scalar J_1_kg_m2 = from_double<Scalar>(0.25);
  Scalar J_f_kg_m2 = from_double<Scalar>(0.5);
  Scalar J_p_kg_m2 = from_double<Scalar>(0.015);
  Scalar J_l_kg_m2 = from_double<Scalar>(9.0775510204);  // eq. 1 with m, R, J_w, tau_f below
  Scalar k_f_n_m_s2 = from_double<Scalar>(3e-4);
  Scalar alpha_p = from_double<Scalar>(4.0 / 3.5);  // eq. 7 from i1 = 3.5, sigma = 4
  Scalar alpha_s = from_double<Scalar>(2.0);        // eq. 7 from i2 = 0.4, sigma = 4
  Scalar mass_kg = from_double<Scalar>(1200.0);
  Scalar wheel_radius_m = from_double<Scalar>(0.3);
  Scalar final_drive_ratio = from_double<Scalar>(3.5);
  Scalar coastdown_f0_n = from_double<Scalar>(114.0);
  Scalar coastdown_f2_n_s2_m2 = from_double<Scalar>(0.45);
  std::array<Scalar, kGearCount> gear_ratios{from_double<Scalar>(3.9), from_double<Scalar>(2.2),
                                             from_double<Scalar>(1.4), from_double<Scalar>(1.0),
                                             from_double<Scalar>(0.7)};

  // --- Observer (pole placement: each estimate's error decays as exp(-bandwidth t)) ------
  Scalar observer_grade_bandwidth_rad_s = from_double<Scalar>(4.0);
  // The slipping clutch's torque is its reported capacity (the model part, instant) plus a
  // correction for what the report gets wrong (friction coefficient, sensor error): those
  // drift slowly, so a slow pole (0.2 s) that does not chase the 10-ms difference quotients
  // of the speeds through capacity transients.
  Scalar observer_clutch_bandwidth_rad_s = from_double<Scalar>(5.0);
  Scalar observer_engine_bias_bandwidth_rad_s = from_double<Scalar>(4.0);

  // --- Scheduler ----------------------------------------------------------------------
  ScheduleMode schedule_mode = ScheduleMode::speed_maps;
  Scalar upshift_rpm = from_double<Scalar>(5000.0);
  Scalar downshift_rpm = from_double<Scalar>(1500.0);
  PedalTable pedal_breakpoints{from_double<Scalar>(0.0), from_double<Scalar>(0.25),
                               from_double<Scalar>(0.5), from_double<Scalar>(0.75),
                               from_double<Scalar>(1.0)};
  // Up-shift speed (km/h) from gear g to g+1, against pedal; row g-1.
  std::array<PedalTable, kGearCount - 1> upshift_kmh{{
      {from_double<Scalar>(20.0), from_double<Scalar>(24.0), from_double<Scalar>(32.0),
       from_double<Scalar>(38.0), from_double<Scalar>(44.0)},
      {from_double<Scalar>(28.0), from_double<Scalar>(35.0), from_double<Scalar>(48.0),
       from_double<Scalar>(62.0), from_double<Scalar>(70.0)},
      {from_double<Scalar>(42.0), from_double<Scalar>(52.0), from_double<Scalar>(72.0),
       from_double<Scalar>(95.0), from_double<Scalar>(110.0)},
      {from_double<Scalar>(55.0), from_double<Scalar>(68.0), from_double<Scalar>(95.0),
       from_double<Scalar>(130.0), from_double<Scalar>(150.0)},
  }};
  // Down-shift speed (km/h) from gear g+1 to g, against pedal; row g-1. Below upshift_kmh.
  // Their lowest (closed-pedal) values keep the engine above about 1000 rpm in the upper
  // gear (gear 2 at 14 km/h: 1020 rpm; 3 at 24: 1040; 4 at 32: 990; 5 at 46: 1000).
  std::array<PedalTable, kGearCount - 1> downshift_kmh{{
      {from_double<Scalar>(14.0), from_double<Scalar>(16.0), from_double<Scalar>(20.0),
       from_double<Scalar>(24.0), from_double<Scalar>(28.0)},
      {from_double<Scalar>(24.0), from_double<Scalar>(26.0), from_double<Scalar>(32.0),
       from_double<Scalar>(45.0), from_double<Scalar>(55.0)},
      {from_double<Scalar>(32.0), from_double<Scalar>(38.0), from_double<Scalar>(50.0),
       from_double<Scalar>(70.0), from_double<Scalar>(85.0)},
      {from_double<Scalar>(46.0), from_double<Scalar>(50.0), from_double<Scalar>(68.0),
       from_double<Scalar>(95.0), from_double<Scalar>(115.0)},
  }};
  Scalar min_hysteresis_kmh = from_double<Scalar>(3.0);
  Scalar max_engine_rpm = from_double<Scalar>(5800.0);  // over-rev protection (manual, kickdown)
  Scalar lugging_rpm = from_double<Scalar>(1100.0);     // lugging protection (manual)
  Scalar grade_hold_pct = from_double<Scalar>(8.0);     // hold the gear uphill above this grade
  Scalar hard_braking_bar = from_double<Scalar>(30.0);  // no shifts under harder braking
  Scalar min_time_between_shifts_s = from_double<Scalar>(1.0);
  int max_auto_gear = kGearCount;  // highest gear the automatic mode selects

  // --- Sequencer ----------------------------------------------------------------------
  ShiftStrategy strategy = ShiftStrategy::max_power;
  Scalar clutch_hold_capacity_nm = from_double<Scalar>(400.0);  // Table 1: T_cl
  Scalar clutch_release_rate_nm_s = from_double<Scalar>(2000.0);
  Scalar clutch_apply_rate_nm_s = from_double<Scalar>(1500.0);  // after lock-up
  Scalar clutch_open_threshold_nm = from_double<Scalar>(2.0);   // gear may move below this
  // The clutch actuator's response (its data sheet): the setpoint slews at most this fast,
  // the capacity follows it with a first-order lag. The observer runs the commands through
  // it between the actuator's 5-ms reports.
  Scalar clutch_actuator_rate_nm_s = from_double<Scalar>(4000.0);
  Scalar clutch_actuator_time_constant_s = from_double<Scalar>(0.02);
  Scalar engage_time_s = from_double<Scalar>(0.45);    // slip -> 0 profile duration
  Scalar lockup_slip_rpm = from_double<Scalar>(25.0);  // lock-up allowed below
  Scalar lockup_margin = from_double<Scalar>(1.3);     // capacity / lock torque
  // The slip's rate as it crosses zero: the torque step at lock-up is this rate over the
  // slip's sensitivity to clutch torque (about 1.5 rad/s^2 per N m in gear II), 100 rpm/s
  // ~ 7 N m, against 60 N m when the clutch closed on the last 25 rpm at the apply rate.
  Scalar lockup_slip_rate_rpm_s = from_double<Scalar>(100.0);
  // Below this slip the clutch counts as locked and the engagement ends (speed signals resolve
  // 0.25 rpm; the two sensors' samples are up to a step apart).
  Scalar synchronised_slip_rpm = from_double<Scalar>(1.0);
  Scalar release_timeout_s = from_double<Scalar>(0.6);
  Scalar neutral_timeout_s = from_double<Scalar>(0.4);
  Scalar gear_engage_timeout_s = from_double<Scalar>(0.8);
  Scalar ratio_change_timeout_s = from_double<Scalar>(1.2);
  // The ratio change's planned end (the speed-control strategies): the engine steers its speed
  // towards the new gear's for at most this long, then the clutch closes the slip that is left
  // on its profile to synchronism. Below the timeout, which then only guards.
  Scalar ratio_change_time_s = from_double<Scalar>(0.5);
  Scalar clutch_engage_timeout_s = from_double<Scalar>(2.0);
  Scalar torque_restore_time_s = from_double<Scalar>(0.25);
  Scalar shift_timeout_s = from_double<Scalar>(4.0);
  // An aborted shift recovers within this or the car is left in the safe state: the clutch
  // has not reported open (stuck closed), or the feedback has not come back (a lost message
  // that stays lost). Longer than a release and a short loss of feedback; a loss for longer
  // needs the driver's attention (a key cycle), not a TCU that waits for ever.
  Scalar abort_timeout_s = from_double<Scalar>(3.0);
  // The clutch engagement holds its command this long while the feedback is missing before
  // it aborts (a stall of a few message cycles; the clutch meanwhile slips under a capacity
  // the loop chose): 100 ms ~ 10 cycles of the 10-ms messages, 1-2 kJ in the clutch.
  Scalar feedback_hold_s = from_double<Scalar>(0.1);
  Scalar torque_cut_time_s = from_double<Scalar>(0.15);      // baseline: torque ramp out
  Scalar engine_speed_gain_1_s = from_double<Scalar>(12.0);  // ratio-change speed loop
  Scalar slip_gain_1_s = from_double<Scalar>(12.0);          // slip tracking loop
  Scalar min_slip_exit_rpm = from_double<Scalar>(300.0);     // min_slip: close from here
  Scalar ack_timeout_s = from_double<Scalar>(0.06);          // ECU must acknowledge by then
  Scalar engine_request_min_nm = from_double<Scalar>(-40.0);
  Scalar engine_request_max_nm = from_double<Scalar>(180.0);
  Scalar comfort_engage_time_s = from_double<Scalar>(0.8);          // comfort: slower closing
  Scalar comfort_capacity_rate_nm_s = from_double<Scalar>(1000.0);  // comfort: jerk limit
  Scalar comfort_torque_rate_nm_s = from_double<Scalar>(400.0);     // comfort: engine request rate
  // max_power's up shift, the point on its optimal front (flyshift-optimal): 0 keeps the
  // driver's torque through the shift (the slipping clutch turns it into heat); above 0, from
  // the release to the lock-up the engine torque is set, through the driveline model, so that
  // the vehicle keeps this share of its acceleration before the shift. The engine then goes
  // to its least torque as the clutch takes over the drive (less slip heat, a shorter
  // engagement), and a smaller share trades a deeper gap for less heat still. The torque
  // comes back over the torque restore.
  Scalar upshift_fill_fraction = from_double<Scalar>(0.0);
  // With the output torque tracked, the engine torque is handed back to the driver over the
  // engagement's last this-long: about the ECU's torque rise lag and the clutch's.
  Scalar upshift_torque_lead_s = from_double<Scalar>(0.12);
  // The capacity the engagement's steepest slip rate may take, of the hold capacity (the rest
  // is the margin for the model's error).
  Scalar engage_capacity_fraction = from_double<Scalar>(0.7);
  // Launch and stall protection in Drive (a stop-and-go car): below the lock-up the clutch
  // follows the engine speed, capacity = launch_capacity_per_rpm (rpm - launch_engage_rpm);
  // a locked clutch opens when the engine falls to stall_protect_rpm.
  Scalar launch_engage_rpm = from_double<Scalar>(1000.0);
  Scalar launch_capacity_per_rpm = from_double<Scalar>(0.3);
  Scalar stall_protect_rpm = from_double<Scalar>(850.0);
  // Clutch characteristic: capacity (increasing) against release-bearing position (% released).
  ClutchCurve clutch_curve_capacity_nm{from_double<Scalar>(0.0),   from_double<Scalar>(3.0),
                                       from_double<Scalar>(30.0),  from_double<Scalar>(150.0),
                                       from_double<Scalar>(300.0), from_double<Scalar>(400.0)};
  ClutchCurve clutch_curve_position_pct{from_double<Scalar>(100.0), from_double<Scalar>(60.0),
                                        from_double<Scalar>(55.0),  from_double<Scalar>(40.0),
                                        from_double<Scalar>(20.0),  from_double<Scalar>(0.0)};

  // --- Fault detection (README "Degraded modes") ---------------------------------------
  // Speed plausibility: a residual between the speeds (primary against output through the
  // engaged gear; flywheel against eq. 6 from engine and output) is bad beyond
  // tolerance + ratio x |expected|; a sensor is judged implausible once its residuals have
  // been bad for speed_plausibility_time_s (a leaky count: bad steps count 2, good ones -1,
  // so that noise bad more than a third of the time is caught too). Latched until reset.
  Scalar speed_plausibility_tolerance_rad_s = from_double<Scalar>(10.0);
  Scalar speed_plausibility_tolerance_ratio = from_double<Scalar>(0.03);
  Scalar speed_plausibility_time_s = from_double<Scalar>(0.05);
  // Clutch actuator tracking: the reported capacity against the actuator's model driven by
  // the commands sent (rate and lag above); apart by more than the error for the time, the
  // actuator is stuck or slow. Latched until reset.
  Scalar clutch_tracking_error_nm = from_double<Scalar>(40.0);
  Scalar clutch_tracking_time_s = from_double<Scalar>(0.1);
  // The engine and output speeds are carried between their samples (5 and 10 ms) to the
  // step's time with the rate of their last two samples, limited to this: above what the
  // driveline can do (the free engine with the flywheel, 180 N m on 0.9 kg m^2: 200 rad/s^2),
  // so that a glitched sample cannot throw the extrapolation far.
  Scalar speed_rate_limit_rad_s2 = from_double<Scalar>(1000.0);
  // Park or Reverse selected above this speed is implausible (the last plausible selector
  // is kept).
  Scalar selector_plausible_kmh = from_double<Scalar>(5.0);

  // --- Time ---------------------------------------------------------------------------
  Scalar step_s = from_double<Scalar>(1e-3);  // the control step (1 kHz)
};

enum class CalibrationStatus : std::uint8_t {
  valid,
  out_of_range,         // a parameter beyond its documented limits
  map_not_monotonic,    // a shift map or breakpoint table not increasing
  inverted_hysteresis,  // a down-shift speed not below its up-shift speed by the margin
  curve_not_monotonic,  // the clutch characteristic not monotonic
  inconsistent,         // parameters that contradict each other
};

struct CalibrationCheck {
  CalibrationStatus status = CalibrationStatus::valid;
  std::string_view parameter;  // the first offending parameter
  std::string_view reason;
  [[nodiscard]] constexpr bool ok() const { return status == CalibrationStatus::valid; }
};

template <typename Scalar>
[[nodiscard]] CalibrationCheck validate(const Calibration<Scalar>& calibration);

}  // namespace flyshift::firmware
