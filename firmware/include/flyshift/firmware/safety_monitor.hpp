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
//              aborts (clutch opens, gear held) but for a clutch engagement without an engine
//              intervention, which holds its clutch command for feedback_hold_s, and a torque
//              restore, which completes (ShiftSequencer::step); in Drive the present gear and
//              clutch state are held; no engine request. With a gear actuator fault only the
//              abort recovers (the clutch closes again on the gear the box has).
//   Degraded   engine status (intervention acknowledgement) lost or the ECU reporting
//              Degraded or worse: shifts continue clutch-only, no engine request. Driver
//              controls lost: the last selector is kept, no shifts (no over-rev up shift
//              either: the scheduler is told none is allowed); the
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

#include "flyshift/can/flyshift.hpp"

namespace flyshift::firmware {

enum class OperatingMode : std::uint8_t {
  init = 0,
  normal = 1,
  degraded = 2,
  limp_home = 3,
  safe_state = 4
};

// The values are the contract's (TCU_Status.TcuOperatingMode): sent as they are.
static_assert(static_cast<unsigned>(OperatingMode::init) ==
              static_cast<unsigned>(can::TCU_Status::TcuOperatingModeValue::Init));
static_assert(static_cast<unsigned>(OperatingMode::normal) ==
              static_cast<unsigned>(can::TCU_Status::TcuOperatingModeValue::Normal));
static_assert(static_cast<unsigned>(OperatingMode::degraded) ==
              static_cast<unsigned>(can::TCU_Status::TcuOperatingModeValue::Degraded));
static_assert(static_cast<unsigned>(OperatingMode::limp_home) ==
              static_cast<unsigned>(can::TCU_Status::TcuOperatingModeValue::LimpHome));
static_assert(static_cast<unsigned>(OperatingMode::safe_state) ==
              static_cast<unsigned>(can::TCU_Status::TcuOperatingModeValue::SafeState));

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
  bool step_timing = false;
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
  bool ecu_e2e_errors = false;     // recent E2E rejections (for the code only)
  bool step_timing_fault = false;  // a step recently late or early by over half a period
};

struct MonitorOutputs {
  OperatingMode mode = OperatingMode::init;
  FaultReport faults{};
};

namespace detail {
// The conditions evaluate_safety judges, as bits of one word. Bits 0-19 are the fault
// entries by severity (kFaultCodes[k] is entry k's code); the rest only decide the mode.
enum FaultBit : unsigned {
  kCalibrationInvalid = 0,
  kSequencerSafeState,
  // Before the loss it explains: ECU_EngineData lost through E2E rejections is coded EcuE2E
  // (MonitorAssembly sets it only while the message is lost). Below kEngineDataLost it could
  // never be the active code.
  kEcuE2eErrors,
  kEngineDataLost,
  kClutchStatusLost,
  kClutchFault,
  kGearStatusLost,
  kGearEngageTimeout,
  kGearFaultReported,  // a gear fault other than the engage timeout
  kOutputSpeedLost,
  kOutputSpeedImplausible,
  kEngineStatusLost,
  kShiftAborted,
  kPrimarySpeedLost,
  kFlywheelSpeedLost,
  kSpeedsImplausible,
  kDriverControlsLost,
  kSelectorImplausible,
  kObserverFault,
  kStepTiming,
  kFaultEntries,               // 20: the entries above are counted and coded
  kGearFault = kFaultEntries,  // any gear fault (the mode's condition)
  kEngineDegraded,
  kNotAllReceived,
};
using FaultCode = can::TCU_Faults::ActiveFaultCodeValue;  // the contract's codes
[[nodiscard]] constexpr std::uint16_t code_of(FaultCode code) {
  return static_cast<std::uint16_t>(code);
}
inline constexpr std::array<std::uint16_t, kFaultEntries> kFaultCodes = {
    code_of(FaultCode::CalibrationInvalid),
    code_of(FaultCode::ShiftTimeout),
    code_of(FaultCode::EcuE2E),
    code_of(FaultCode::EcuMessageLost),
    code_of(FaultCode::ClutchMessageLost),
    code_of(FaultCode::ClutchActuatorFault),
    code_of(FaultCode::GearMessageLost),
    code_of(FaultCode::GearEngageTimeout),
    code_of(FaultCode::GearActuatorFault),
    code_of(FaultCode::OutputSpeedLost),
    code_of(FaultCode::SpeedPlausibility),
    code_of(FaultCode::EcuMessageLost),
    code_of(FaultCode::ShiftTimeout),
    code_of(FaultCode::PrimarySpeedLost),
    code_of(FaultCode::FlywheelSpeedLost),
    code_of(FaultCode::SpeedPlausibility),
    code_of(FaultCode::DriverControlsLost),
    code_of(FaultCode::DriverControlsLost),
    code_of(FaultCode::ObserverDivergence),
    code_of(FaultCode::StepTiming),
};
[[nodiscard]] constexpr std::uint32_t fault_bit(FaultBit bit, bool present) {
  return static_cast<std::uint32_t>(present) << static_cast<unsigned>(bit);
}
template <typename... Bits>
[[nodiscard]] constexpr std::uint32_t fault_mask(Bits... bits) {
  return ((std::uint32_t{1} << static_cast<unsigned>(bits)) | ...);
}
}  // namespace detail

// Every condition is one bit of a word and every verdict a mask test, so the evaluation is a
// handful of instructions without branches or tables (it runs every step; a table of
// {present, code} entries built and cleared each time cost a Cortex-M4F some 300
// instructions).
[[nodiscard, gnu::always_inline]] constexpr MonitorOutputs evaluate_safety(
    const MonitorInputs& in) {
  using namespace detail;  // the bit names, here only
  const std::uint32_t present =
      fault_bit(kCalibrationInvalid, !in.calibration_valid) |
      fault_bit(kSequencerSafeState, in.sequencer_safe_state) |
      fault_bit(kEngineDataLost, !in.engine_data_ok) |
      fault_bit(kClutchStatusLost, !in.clutch_status_ok) |
      fault_bit(kClutchFault, in.clutch_fault) | fault_bit(kGearStatusLost, !in.gear_status_ok) |
      fault_bit(kGearEngageTimeout, in.gear_engage_timeout) |
      fault_bit(kGearFaultReported, in.gear_fault && !in.gear_engage_timeout) |
      fault_bit(kOutputSpeedLost, !in.output_speed_ok) |
      fault_bit(kOutputSpeedImplausible, !in.output_speed_plausible) |
      fault_bit(kEngineStatusLost, !in.engine_status_ok) |
      fault_bit(kEcuE2eErrors, in.ecu_e2e_errors) | fault_bit(kShiftAborted, in.shift_aborted) |
      fault_bit(kPrimarySpeedLost, !in.primary_speed_ok) |
      fault_bit(kFlywheelSpeedLost, !in.flywheel_speed_ok) |
      fault_bit(kSpeedsImplausible, !in.speeds_plausible) |
      fault_bit(kDriverControlsLost, !in.driver_controls_ok) |
      fault_bit(kSelectorImplausible, !in.selector_plausible) |
      fault_bit(kObserverFault, in.observer_fault) | fault_bit(kStepTiming, in.step_timing_fault) |
      fault_bit(kGearFault, in.gear_fault || in.gear_engage_timeout) |
      fault_bit(kEngineDegraded, in.engine_degraded) |
      fault_bit(kNotAllReceived, !in.all_received_once);
  const auto any = [present](std::uint32_t mask) { return (present & mask) != 0U; };
  // The first present entry gives the code; all present entries count.
  const std::uint32_t entries = present & ((std::uint32_t{1} << kFaultEntries) - 1U);
  const std::uint16_t code =
      entries != 0U ? kFaultCodes[static_cast<std::size_t>(std::countr_zero(entries))] : 0U;

  OperatingMode mode = OperatingMode::normal;
  if (any(fault_mask(kCalibrationInvalid, kSequencerSafeState))) {
    mode = OperatingMode::safe_state;
  } else if (any(fault_mask(kNotAllReceived))) {
    mode = OperatingMode::init;
  } else if (any(fault_mask(kEngineDataLost, kClutchStatusLost, kGearStatusLost, kOutputSpeedLost,
                            kOutputSpeedImplausible, kClutchFault, kGearFault))) {
    mode = OperatingMode::limp_home;
  } else if (any(fault_mask(kEngineStatusLost, kEngineDegraded, kDriverControlsLost,
                            kSelectorImplausible, kPrimarySpeedLost, kFlywheelSpeedLost,
                            kSpeedsImplausible))) {
    mode = OperatingMode::degraded;
  }
  // Every member given: no clearing of the whole first.
  return MonitorOutputs{
      mode,
      FaultReport{
          .ecu_comms = any(fault_mask(kEngineDataLost, kEngineStatusLost)),
          .clutch_comms = any(fault_mask(kClutchStatusLost)),
          .gear_comms = any(fault_mask(kGearStatusLost)),
          .speed_sensors = any(fault_mask(kOutputSpeedLost, kPrimarySpeedLost, kFlywheelSpeedLost,
                                          kSpeedsImplausible, kOutputSpeedImplausible)),
          .driver_comms = any(fault_mask(kDriverControlsLost, kSelectorImplausible)),
          .clutch_actuator = any(fault_mask(kClutchFault)),
          .gear_actuator = any(fault_mask(kGearFault)),
          .shift_timeout = any(fault_mask(kShiftAborted)),
          .calibration = any(fault_mask(kCalibrationInvalid)),
          .observer = any(fault_mask(kObserverFault)),
          .step_timing = any(fault_mask(kStepTiming)),
          .active_code = code,
          .count = static_cast<std::uint8_t>(std::popcount(entries)),
      },
  };
}

}  // namespace flyshift::firmware
