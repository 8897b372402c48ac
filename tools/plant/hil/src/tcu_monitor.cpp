#include "flyshift/plant/hil/tcu_monitor.hpp"

#include <algorithm>
#include <cstdio>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/plant/hil/seconds_text.hpp"

namespace flyshift::plant::hil {

namespace {

template <typename Message>
TcuMessageStats stats_of() {
  TcuMessageStats stats;
  stats.name = Message::kName;
  stats.frame_id = Message::kFrameId;
  stats.cycle_ms = Message::kCycleTime_ms;
  return stats;
}

template <typename Message>
bool e2e_ok(const hal::CanFrame& frame) {
  if (frame.length != Message::kLengthBytes) return false;
  if constexpr (requires { Message::e2e_crc_ok(frame.payload()); }) {
    return Message::e2e_crc_ok(frame.payload());
  }
  return true;
}

template <typename Message>
bool unpacked(const hal::CanFrame& frame, typename Message::template Physical<double>& m) {
  return Message::unpack(frame.payload(), m).frame_done();
}

}  // namespace

std::string_view mode_name(int mode) {
  switch (mode) {
    case 0:
      return "Init";
    case 1:
      return "Normal";
    case 2:
      return "Degraded";
    case 3:
      return "LimpHome";
    case 4:
      return "SafeState";
    default:
      return "?";
  }
}

std::string_view phase_name(int phase) {
  constexpr std::array<std::string_view, 9> kNames{"Drive",         "ClutchRelease", "Neutral",
                                                   "GearEngage",    "RatioChange",   "ClutchEngage",
                                                   "TorqueRestore", "Abort",         "SafeState"};
  return phase >= 0 && phase < static_cast<int>(kNames.size())
             ? kNames[static_cast<std::size_t>(phase)]
             : "?";
}

std::string fault_code_name(int code) {
  using Code = can::TCU_Faults::ActiveFaultCodeValue;
  switch (static_cast<Code>(code)) {
    case Code::None:
      return "None";
    case Code::EcuMessageLost:
      return "EcuMessageLost";
    case Code::EcuE2E:
      return "EcuE2E";
    case Code::ClutchMessageLost:
      return "ClutchMessageLost";
    case Code::ClutchE2E:
      return "ClutchE2E";
    case Code::ClutchActuatorFault:
      return "ClutchActuatorFault";
    case Code::GearMessageLost:
      return "GearMessageLost";
    case Code::GearE2E:
      return "GearE2E";
    case Code::GearActuatorFault:
      return "GearActuatorFault";
    case Code::GearEngageTimeout:
      return "GearEngageTimeout";
    case Code::PrimarySpeedLost:
      return "PrimarySpeedLost";
    case Code::OutputSpeedLost:
      return "OutputSpeedLost";
    case Code::FlywheelSpeedLost:
      return "FlywheelSpeedLost";
    case Code::SpeedPlausibility:
      return "SpeedPlausibility";
    case Code::DriverControlsLost:
      return "DriverControlsLost";
    case Code::ShiftTimeout:
      return "ShiftTimeout";
    case Code::CalibrationInvalid:
      return "CalibrationInvalid";
    case Code::ObserverDivergence:
      return "ObserverDivergence";
    case Code::StepTiming:
      return "StepTiming";
  }
  return "code " + std::to_string(code);
}

TcuMonitor::TcuMonitor()
    : messages_{stats_of<can::TCU_ClutchCommand>(), stats_of<can::TCU_GearCommand>(),
                stats_of<can::TCU_EngineRequest>(), stats_of<can::TCU_Status>(),
                stats_of<can::TCU_Estimates1>(),    stats_of<can::TCU_Estimates2>(),
                stats_of<can::TCU_Faults>()} {
  fault_first_ns_.fill(-1);
}

bool TcuMonitor::is_tcu_frame(const hal::CanFrame& frame) {
  if (frame.is_error() || frame.is_extended() || frame.is_rtr()) return false;
  switch (frame.id) {
    case can::TCU_ClutchCommand::kFrameId:
    case can::TCU_GearCommand::kFrameId:
    case can::TCU_EngineRequest::kFrameId:
    case can::TCU_Status::kFrameId:
    case can::TCU_Estimates1::kFrameId:
    case can::TCU_Estimates2::kFrameId:
    case can::TCU_Faults::kFrameId:
      return true;
    default:
      return false;
  }
}

bool TcuMonitor::observe(std::int64_t now_ns, const hal::CanFrame& frame) {
  if (!is_tcu_frame(frame)) return false;
  const auto found = std::find_if(messages_.begin(), messages_.end(),
                                  [&](const TcuMessageStats& s) { return s.frame_id == frame.id; });
  if (found == messages_.end()) return false;
  TcuMessageStats& stats = *found;
  ++stats.frames;
  stats.seen = true;
  stats.last_ns = now_ns;
  TcuWireState& s = state_;
  bool good = false;
  switch (frame.id) {
    case can::TCU_Status::kFrameId: {
      can::TCU_Status::Physical<double> m{};
      good = e2e_ok<can::TCU_Status>(frame) && unpacked<can::TCU_Status>(frame, m);
      if (!good) break;
      s.status_seen = true;
      const int mode = static_cast<int>(m.TcuOperatingMode);
      if (mode_changes_.empty() || mode_changes_.back().mode != mode) {
        if (mode_changes_.size() < kKeptChanges) mode_changes_.push_back({now_ns, mode});
        ++mode_change_count_;
      }
      worst_mode_ = std::max(worst_mode_, mode);
      s.mode = mode;
      s.gear_current = static_cast<int>(m.GearCurrent);
      s.gear_target = static_cast<int>(m.GearTarget);
      s.phase = static_cast<int>(m.ShiftPhase);
      s.strategy = static_cast<int>(m.ShiftStrategy);
      s.direction = static_cast<int>(m.ShiftDirection);
      s.vehicle_speed_kph = m.VehicleSpeed_kph;
      s.clutch_slip_rpm = m.ClutchSlip_rpm;
      break;
    }
    case can::TCU_Faults::kFrameId: {
      can::TCU_Faults::Raw m{};
      good = e2e_ok<can::TCU_Faults>(frame) &&
             can::TCU_Faults::unpack(frame.payload(), m).frame_done();
      if (!good) break;
      s.faults_seen = true;
      const std::array<std::uint8_t, kFaultFlagNames.size()> flags{
          m.FaultEcuComms,    m.FaultClutchComms,    m.FaultGearComms,    m.FaultSpeedSensors,
          m.FaultDriverComms, m.FaultClutchActuator, m.FaultGearActuator, m.FaultShiftTimeout,
          m.FaultCalibration, m.FaultObserver,       m.FaultStepTiming};
      s.fault_flags = 0;
      for (std::size_t k = 0; k < flags.size(); ++k) {
        if (flags[k] == 0U) continue;
        s.fault_flags = static_cast<std::uint16_t>(s.fault_flags | (1U << k));
        if (fault_first_ns_[k] < 0) fault_first_ns_[k] = now_ns;
      }
      fault_flags_ever_ = static_cast<std::uint16_t>(fault_flags_ever_ | s.fault_flags);
      s.active_fault_code = m.ActiveFaultCode;
      s.active_fault_count = m.ActiveFaultCount;
      if (m.ActiveFaultCode != 0U && std::find(fault_codes_seen_.begin(), fault_codes_seen_.end(),
                                               m.ActiveFaultCode) == fault_codes_seen_.end()) {
        fault_codes_seen_.push_back(m.ActiveFaultCode);
      }
      break;
    }
    case can::TCU_Estimates1::kFrameId: {
      can::TCU_Estimates1::Physical<double> m{};
      good = e2e_ok<can::TCU_Estimates1>(frame) && unpacked<can::TCU_Estimates1>(frame, m);
      if (!good) break;
      s.flywheel_speed_rpm = m.FlywheelSpeedEstimate_rpm;
      s.flywheel_energy_kj = m.FlywheelEnergy_kJ;
      s.road_load_nm = m.RoadLoadTorque_Nm;
      s.road_grade_pct = m.RoadGrade_pct;
      break;
    }
    case can::TCU_Estimates2::kFrameId: {
      can::TCU_Estimates2::Physical<double> m{};
      good = e2e_ok<can::TCU_Estimates2>(frame) && unpacked<can::TCU_Estimates2>(frame, m);
      if (!good) break;
      s.clutch_torque_nm = m.ClutchTorqueEstimate_Nm;
      s.engine_torque_bias_nm = m.EngineTorqueBias_Nm;
      break;
    }
    case can::TCU_ClutchCommand::kFrameId: {
      can::TCU_ClutchCommand::Physical<double> m{};
      good = e2e_ok<can::TCU_ClutchCommand>(frame) && unpacked<can::TCU_ClutchCommand>(frame, m);
      if (!good) break;
      s.clutch_mode = static_cast<int>(m.ClutchControlMode);
      s.clutch_capacity_target_nm = m.ClutchCapacityTarget_Nm;
      break;
    }
    case can::TCU_EngineRequest::kFrameId: {
      can::TCU_EngineRequest::Physical<double> m{};
      good = e2e_ok<can::TCU_EngineRequest>(frame) && unpacked<can::TCU_EngineRequest>(frame, m);
      if (!good) break;
      s.engine_mode = static_cast<int>(m.TorqueInterventionMode);
      s.engine_request_nm = m.TorqueInterventionRequest_Nm;
      break;
    }
    case can::TCU_GearCommand::kFrameId:
      good = e2e_ok<can::TCU_GearCommand>(frame);
      break;
    default:
      break;
  }
  if (!good) ++stats.e2e_failures;
  return good && frame.id == can::TCU_Status::kFrameId;
}

std::uint64_t TcuMonitor::frames() const {
  std::uint64_t n = 0;
  for (const TcuMessageStats& s : messages_)
    n += s.frames;
  return n;
}

std::uint64_t TcuMonitor::e2e_failures() const {
  std::uint64_t n = 0;
  for (const TcuMessageStats& s : messages_)
    n += s.e2e_failures;
  return n;
}

std::vector<std::string> TcuMonitor::overdue(std::int64_t now_ns, std::int64_t since_ns) const {
  std::vector<std::string> missing;
  for (const TcuMessageStats& s : messages_) {
    if (s.seen && s.last_ns >= since_ns) continue;  // it came
    const std::int64_t cycle_ns = static_cast<std::int64_t>(s.cycle_ms) * 1'000'000;
    if (s.seen && now_ns - s.last_ns < cycle_ns) continue;  // not due yet
    missing.push_back(std::string(s.name) + " (every " + std::to_string(s.cycle_ms) + " ms, " +
                      (s.seen ? "last at " + seconds_text(s.last_ns) : std::string("never seen")) +
                      ")");
  }
  return missing;
}

std::string TcuMonitor::format_report() const {
  std::string text = "  TCU (on the bus)    : " + std::to_string(frames()) + " frames";
  std::string per_message;
  for (const TcuMessageStats& s : messages_) {
    per_message +=
        (per_message.empty() ? "" : ", ") + std::string(s.name) + " " + std::to_string(s.frames);
  }
  text += " (" + per_message + ")";
  if (e2e_failures() > 0) text += "; " + std::to_string(e2e_failures()) + " failing E2E";
  text += "\n";
  if (!state_.status_seen) return text + "  TCU status          : no TCU_Status received\n";
  text += "  TCU status          : final mode " + std::string(mode_name(state_.mode)) + ", gear " +
          std::to_string(state_.gear_current) + ", phase " + std::string(phase_name(state_.phase)) +
          "; worst mode " + std::string(mode_name(worst_mode_)) + "\n";
  text += "  TCU modes           :";
  for (const ModeChange& change : mode_changes_) {
    text += ' ';
    text += mode_name(change.mode);
    text += " from ";
    text += seconds_text(change.at_ns);
    text += ';';
  }
  if (mode_change_count_ > mode_changes_.size()) {
    text += " ... (" + std::to_string(mode_change_count_) + " changes)";
  }
  text += "\n  TCU faults          : ";
  if (fault_flags_ever_ == 0U) {
    text += "none reported\n";
  } else {
    std::string flags;
    for (std::size_t k = 0; k < kFaultFlagNames.size(); ++k) {
      if (fault_first_ns_[k] < 0) continue;
      flags += (flags.empty() ? "" : ", ") + std::string(kFaultFlagNames[k]) + " from " +
               seconds_text(fault_first_ns_[k]);
    }
    std::string codes;
    for (int code : fault_codes_seen_)
      codes +=
          (codes.empty() ? "" : ", ") + fault_code_name(code) + " (" + std::to_string(code) + ")";
    text += flags + "; fault codes " + (codes.empty() ? std::string("none") : codes) + "\n";
  }
  return text;
}

}  // namespace flyshift::plant::hil
