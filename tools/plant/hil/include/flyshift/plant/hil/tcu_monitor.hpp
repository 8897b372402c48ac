// What the TCU says on the bus, decoded by the plant process from the frames alone (the HIL
// plant cannot see the firmware's internals): TCU_Status, TCU_Faults, the estimates and the
// commands, with per-message counts, E2E failures, the modes and fault flags seen and when,
// and which TCU messages were due but did not come (the lockstep timeout report).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/hal/can_frame.hpp"

namespace flyshift::plant::hil {

// The TCU's messages (flyshift.dbc, sender TCU), in identifier order.
inline constexpr std::size_t kTcuMessageCount = 7;

struct TcuMessageStats {
  std::string_view name;
  std::uint32_t frame_id = 0;
  std::uint32_t cycle_ms = 0;
  std::uint64_t frames = 0;
  std::uint64_t e2e_failures = 0;  // wrong length or CRC (messages with E2E protection)
  bool seen = false;
  std::int64_t last_ns = 0;
};

// The latest decoded content.
struct TcuWireState {
  bool status_seen = false;
  int mode = 0;  // TCU_Status.TcuOperatingMode (firmware::OperatingMode numbering)
  int gear_current = 0;
  int gear_target = 0;
  int phase = 0;  // TCU_Status.ShiftPhase (firmware::ShiftPhase numbering)
  int strategy = 0;
  int direction = 0;
  double vehicle_speed_kph = 0.0;
  double clutch_slip_rpm = 0.0;

  bool faults_seen = false;
  std::uint16_t fault_flags = 0;  // bit k: kFaultFlagNames[k]
  int active_fault_code = 0;
  int active_fault_count = 0;

  double flywheel_speed_rpm = 0.0;
  double flywheel_energy_kj = 0.0;
  double road_load_nm = 0.0;
  double road_grade_pct = 0.0;
  double clutch_torque_nm = 0.0;
  double engine_torque_bias_nm = 0.0;

  int clutch_mode = 3;  // TCU_ClutchCommand.ClutchControlMode (3 Hold)
  double clutch_capacity_target_nm = 0.0;
  int engine_mode = 0;  // TCU_EngineRequest.TorqueInterventionMode (0 None)
  double engine_request_nm = 0.0;
};

inline constexpr std::array<std::string_view, 11> kFaultFlagNames{
    "FaultEcuComms",    "FaultClutchComms",    "FaultGearComms",    "FaultSpeedSensors",
    "FaultDriverComms", "FaultClutchActuator", "FaultGearActuator", "FaultShiftTimeout",
    "FaultCalibration", "FaultObserver",       "FaultStepTiming"};

// DBC value-table names (TCU_Status, TCU_Faults); "?" for values outside the table.
[[nodiscard]] std::string_view mode_name(int mode);
[[nodiscard]] std::string_view phase_name(int phase);
[[nodiscard]] std::string fault_code_name(int code);

struct ModeChange {
  std::int64_t at_ns = 0;
  int mode = 0;
};

class TcuMonitor {
 public:
  TcuMonitor();

  // True when `frame` is one of the TCU's messages (it is then counted and decoded).
  [[nodiscard]] static bool is_tcu_frame(const hal::CanFrame& frame);
  // Counts and decodes a TCU frame seen at now_ns; other frames are ignored. Returns true
  // when it was a TCU_Status with a good CRC.
  bool observe(std::int64_t now_ns, const hal::CanFrame& frame);

  [[nodiscard]] const TcuWireState& state() const { return state_; }
  [[nodiscard]] const std::array<TcuMessageStats, kTcuMessageCount>& messages() const {
    return messages_;
  }
  [[nodiscard]] std::uint64_t frames() const;
  [[nodiscard]] std::uint64_t e2e_failures() const;
  // Mode transitions as reported (the first kKeptChanges).
  [[nodiscard]] const std::vector<ModeChange>& mode_changes() const { return mode_changes_; }
  [[nodiscard]] int worst_mode() const { return worst_mode_; }
  // When each fault flag was first reported set (-1: never).
  [[nodiscard]] const std::array<std::int64_t, kFaultFlagNames.size()>& fault_flag_first_ns()
      const {
    return fault_first_ns_;
  }
  [[nodiscard]] std::uint16_t fault_flags_ever() const { return fault_flags_ever_; }
  [[nodiscard]] const std::vector<int>& fault_codes_seen() const { return fault_codes_seen_; }

  // The TCU messages that were due by now_ns (not seen for at least their cycle time, or
  // never seen) but did not come after `since_ns`: "TCU_ClutchCommand (every 2 ms, last at
  // 1.234 s)". For the lockstep timeout report.
  [[nodiscard]] std::vector<std::string> overdue(std::int64_t now_ns, std::int64_t since_ns) const;

  // The "TCU (on the bus)" lines of the end report.
  [[nodiscard]] std::string format_report() const;

  static constexpr std::size_t kKeptChanges = 32;

 private:
  std::array<TcuMessageStats, kTcuMessageCount> messages_;
  TcuWireState state_;
  std::vector<ModeChange> mode_changes_;
  std::uint64_t mode_change_count_ = 0;
  int worst_mode_ = 0;
  std::array<std::int64_t, kFaultFlagNames.size()> fault_first_ns_{};
  std::uint16_t fault_flags_ever_ = 0;
  std::vector<int> fault_codes_seen_;
};

}  // namespace flyshift::plant::hil
