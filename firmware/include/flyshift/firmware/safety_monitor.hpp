// Safety monitor: from the supervision of every received message and the plausibility of
// what they say, the TCU's operating mode and its fault report. Evaluated every step after
// the frames are checked, so a message that times out (three cycles) changes the mode in
// the same step.
//
// Degraded modes (the reaction table, one row a fault: README "Degraded modes"):
//   SafeState  calibration invalid, or a shift abort that could not recover: clutch open,
//              gear held, no engine request, TcuReady false. Latched until reset.
//   LimpHome   engine data (engine speed), clutch status, gear status or output speed lost,
//              E2E-failing, out of range or invalid; the output speed implausible; the
//              controller bus-off; the clutch actuator faulty (reported, or stuck or slow:
//              not tracking its commands); the gear actuator faulty (reported, or failing to
//              leave or reach a gear in its phase timeout): no new shift; a running shift
//              aborts (clutch opens, gear held); in Drive the present gear and clutch state
//              are held; no engine request. With a gear actuator fault only the abort
//              recovers (the clutch closes again on the gear the box has).
//   Degraded   engine status (intervention acknowledgement) lost or the ECU reporting
//              Degraded or worse: shifts continue clutch-only, no engine request. Driver
//              controls lost: the last selector is kept, no shifts but protection; the
//              selector implausible (undefined, or P/R at speed): the last plausible one is
//              kept. Primary or flywheel speed lost or implausible: reported, shifting goes
//              on (neither is needed by the observer or the sequencer).
//   Init       until every required message has been received once.
//   Normal     otherwise.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace flyshift::firmware {

enum class OperatingMode : std::uint8_t {
  init = 0,
  normal = 1,
  degraded = 2,
  limp_home = 3,
  safe_state = 4
};

// The DBC's value-table names (TCU_Status.TcuOperatingMode).
[[nodiscard]] constexpr const char* operating_mode_name(OperatingMode mode) {
  switch (mode) {
    case OperatingMode::init:
      return "Init";
    case OperatingMode::normal:
      return "Normal";
    case OperatingMode::degraded:
      return "Degraded";
    case OperatingMode::limp_home:
      return "LimpHome";
    case OperatingMode::safe_state:
      return "SafeState";
  }
  return "?";
}

// The DBC's TCU_Faults bits and ActiveFaultCode values.
struct FaultReport {
  bool ecu_comms = false;
  bool clutch_comms = false;
  bool gear_comms = false;
  bool speed_sensors = false;
  bool driver_comms = false;
  bool clutch_actuator = false;
  bool gear_actuator = false;
  bool shift_timeout = false;
  bool calibration = false;
  bool observer = false;
  std::uint16_t active_code = 0;  // the most severe present fault
  std::uint8_t count = 0;
};

struct MonitorInputs {
  bool calibration_valid = true;
  bool sequencer_safe_state = false;
  bool shift_aborted = false;  // latched abort cause of the last shift
  bool all_received_once = false;
  bool engine_data_ok = false;    // received, in time, engine speed valid
  bool engine_status_ok = false;  // received, in time
  bool engine_degraded = false;   // ECU reports Degraded or worse
  bool clutch_status_ok = false;
  bool gear_status_ok = false;
  bool output_speed_ok = false;
  bool primary_speed_ok = false;
  bool flywheel_speed_ok = false;
  bool speeds_plausible = true;        // primary and flywheel (and the no-planetary pair)
  bool output_speed_plausible = true;  // the output speed agrees with the others
  bool driver_controls_ok = false;
  bool selector_plausible = true;
  bool clutch_fault = false;
  bool gear_fault = false;           // reported by the actuator, or a phase timeout below
  bool gear_engage_timeout = false;  // the gear did not leave or reach a gear in time
  bool observer_fault = false;
  bool ecu_e2e_errors = false;  // recent E2E rejections (for the code only)
};

struct MonitorOutputs {
  OperatingMode mode = OperatingMode::init;
  FaultReport faults{};
};

namespace detail {
// The fault codes by severity, bit k of evaluate_safety's `present` word for entry k.
inline constexpr std::array<std::uint16_t, 19> kFaultCodes = {
    1538, 1537, 257,  513,  515,  769,  772,  771,  1026, 1028,
    257,  258,  1537, 1025, 1027, 1028, 1281, 1281, 1539,
};
[[nodiscard]] constexpr std::uint32_t fault_bit(unsigned index, bool present) {
  return static_cast<std::uint32_t>(present) << index;
}
}  // namespace detail

[[nodiscard]] constexpr MonitorOutputs evaluate_safety(const MonitorInputs& in) {
  MonitorOutputs out{};
  FaultReport& f = out.faults;
  f.calibration = !in.calibration_valid;
  f.ecu_comms = !in.engine_data_ok || !in.engine_status_ok;
  f.clutch_comms = !in.clutch_status_ok;
  f.gear_comms = !in.gear_status_ok;
  f.speed_sensors = !in.output_speed_ok || !in.primary_speed_ok || !in.flywheel_speed_ok ||
                    !in.speeds_plausible || !in.output_speed_plausible;
  f.driver_comms = !in.driver_controls_ok || !in.selector_plausible;
  f.clutch_actuator = in.clutch_fault;
  f.gear_actuator = in.gear_fault;
  f.shift_timeout = in.shift_aborted;
  f.observer = in.observer_fault;
  // Codes by severity, the first present one reported (values from the DBC's table). The
  // conditions are the bits of one word in that order: the count is its population count and
  // the code the lowest set bit's. (A table of {present, code} entries built, hence cleared,
  // every step cost a Cortex-M4F two memsets and a loop, some 300 instructions a step.)
  const std::uint32_t present =
      detail::fault_bit(0, f.calibration) | detail::fault_bit(1, in.sequencer_safe_state) |
      detail::fault_bit(2, !in.engine_data_ok) | detail::fault_bit(3, !in.clutch_status_ok) |
      detail::fault_bit(4, in.clutch_fault) | detail::fault_bit(5, !in.gear_status_ok) |
      detail::fault_bit(6, in.gear_engage_timeout) |
      detail::fault_bit(7, in.gear_fault && !in.gear_engage_timeout) |
      detail::fault_bit(8, !in.output_speed_ok) | detail::fault_bit(9, !in.output_speed_plausible) |
      detail::fault_bit(10, !in.engine_status_ok) | detail::fault_bit(11, in.ecu_e2e_errors) |
      detail::fault_bit(12, in.shift_aborted) | detail::fault_bit(13, !in.primary_speed_ok) |
      detail::fault_bit(14, !in.flywheel_speed_ok) | detail::fault_bit(15, !in.speeds_plausible) |
      detail::fault_bit(16, !in.driver_controls_ok) |
      detail::fault_bit(17, !in.selector_plausible) | detail::fault_bit(18, in.observer_fault);
  if (present != 0U) {
    f.active_code = detail::kFaultCodes[static_cast<std::size_t>(std::countr_zero(present))];
    f.count = static_cast<std::uint8_t>(std::popcount(present));
  }
  if (!in.calibration_valid || in.sequencer_safe_state) {
    out.mode = OperatingMode::safe_state;
  } else if (!in.all_received_once) {
    out.mode = OperatingMode::init;
  } else if (!in.engine_data_ok || !in.clutch_status_ok || !in.gear_status_ok ||
             !in.output_speed_ok || !in.output_speed_plausible || in.clutch_fault ||
             in.gear_fault) {
    out.mode = OperatingMode::limp_home;
  } else if (!in.engine_status_ok || in.engine_degraded || !in.driver_controls_ok ||
             !in.selector_plausible || !in.primary_speed_ok || !in.flywheel_speed_ok ||
             !in.speeds_plausible) {
    out.mode = OperatingMode::degraded;
  } else {
    out.mode = OperatingMode::normal;
  }
  return out;
}

}  // namespace flyshift::firmware
