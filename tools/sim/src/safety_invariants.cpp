#include "flyshift/sim/safety_invariants.hpp"

#include <cmath>
#include <cstdio>

#include "flyshift/can/flyshift.hpp"

namespace flyshift::sim {

namespace {

namespace can = flyshift::can;
using firmware::OperatingMode;
using firmware::RxMessage;

constexpr double kRadSPerRpm = 3.14159265358979323846 / 30.0;
constexpr std::int64_t kNsPerMs = 1'000'000;

struct RxRule {
  std::uint32_t id;
  std::uint32_t cycle_ms;
  OperatingMode at_least;  // the mode its loss must lead to
};
// The README's reaction table (firmware/include/flyshift/firmware/safety_monitor.hpp).
constexpr std::array<RxRule, firmware::kRxMessageCount> kRxRules = {{
    {can::ECU_EngineData::kFrameId, can::ECU_EngineData::kCycleTime_ms, OperatingMode::limp_home},
    {can::ECU_EngineStatus::kFrameId, can::ECU_EngineStatus::kCycleTime_ms,
     OperatingMode::degraded},
    {can::CLU_ClutchStatus::kFrameId, can::CLU_ClutchStatus::kCycleTime_ms,
     OperatingMode::limp_home},
    {can::GEA_GearStatus::kFrameId, can::GEA_GearStatus::kCycleTime_ms, OperatingMode::limp_home},
    {can::SPD_PrimarySpeed::kFrameId, can::SPD_PrimarySpeed::kCycleTime_ms,
     OperatingMode::degraded},
    {can::SPD_OutputSpeed::kFrameId, can::SPD_OutputSpeed::kCycleTime_ms, OperatingMode::limp_home},
    {can::SPD_FlywheelSpeed::kFrameId, can::SPD_FlywheelSpeed::kCycleTime_ms,
     OperatingMode::degraded},
    {can::DRV_DriverControls::kFrameId, can::DRV_DriverControls::kCycleTime_ms,
     OperatingMode::degraded},
}};
constexpr std::array<std::uint32_t, firmware::kTxMessageCount> kTxIds = {
    can::TCU_ClutchCommand::kFrameId, can::TCU_GearCommand::kFrameId,
    can::TCU_EngineRequest::kFrameId, can::TCU_Status::kFrameId,
    can::TCU_Estimates1::kFrameId,    can::TCU_Estimates2::kFrameId,
    can::TCU_Faults::kFrameId,
};
constexpr std::array<std::uint32_t, firmware::kTxMessageCount> kTxCycleMs = {
    can::TCU_ClutchCommand::kCycleTime_ms, can::TCU_GearCommand::kCycleTime_ms,
    can::TCU_EngineRequest::kCycleTime_ms, can::TCU_Status::kCycleTime_ms,
    can::TCU_Estimates1::kCycleTime_ms,    can::TCU_Estimates2::kCycleTime_ms,
    can::TCU_Faults::kCycleTime_ms,
};

// Severity order of the modes; Init is not an active control mode and satisfies any rule.
int severity(OperatingMode mode) {
  switch (mode) {
    case OperatingMode::init:
      return 10;
    case OperatingMode::normal:
      return 0;
    case OperatingMode::degraded:
      return 1;
    case OperatingMode::limp_home:
      return 2;
    case OperatingMode::safe_state:
      return 3;
  }
  return 0;
}

std::string printf_string(const char* format, double a, double b = 0.0, double c = 0.0) {
  std::array<char, 256> buffer{};
  std::snprintf(buffer.data(), buffer.size(), format, a, b, c);
  return buffer.data();
}

}  // namespace

std::string SafetyReport::format() const {
  std::string text = "safety invariants: " + std::to_string(steps_checked) + " steps checked, " +
                     std::to_string(violations) + " violations\n";
  for (const SafetyViolation& v : first) {
    text += printf_string("  t=%.3f s  ", v.t_s) + v.rule + ": " + v.detail + "\n";
  }
  return text;
}

void SafetyInvariants::violation(std::int64_t now_ns, const char* rule, std::string detail) {
  ++report_.violations;
  if (report_.first.size() < SafetyReport::kKept) {
    report_.first.push_back({static_cast<double>(now_ns) * 1e-9, rule, std::move(detail)});
  }
}

void SafetyInvariants::restarted(std::int64_t now_ns) {
  // A TCU message is due within its phase offset (at most 8 ms) plus its cycle of the start.
  last_sent_ns_.fill(now_ns + 8 * kNsPerMs);
}

void SafetyInvariants::delivered(const hal::CanFrame& frame, std::int64_t now_ns) {
  if (frame.is_error()) return;  // the TCU controller's own state reports
  for (std::size_t k = 0; k < kRxRules.size(); ++k) {
    if (frame.id == kRxRules[k].id && !frame.is_extended()) {
      last_delivered_ns_[k] = now_ns;
      ever_delivered_[k] = true;
    }
  }
}

void SafetyInvariants::check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
                             const firmware::TcuDiagnostics<double>& diagnostics,
                             const model::PlantOutput& plant) {
  if (!started_) {
    started_ = true;
    start_ns_ = now_ns;
    last_sent_ns_.fill(now_ns);
  }
  ++report_.steps_checked;
  for (const hal::CanFrame& frame : sent) {
    for (std::size_t k = 0; k < kTxIds.size(); ++k) {
      if (frame.id == kTxIds[k]) {
        last_sent_ns_[k] = now_ns;
        ever_sent_[k] = true;
      }
    }
    if (frame.id == can::TCU_ClutchCommand::kFrameId) {
      can::TCU_ClutchCommand::Physical<double> m{};
      static_cast<void>(can::TCU_ClutchCommand::unpack(frame.payload(), m));
      using Mode = can::TCU_ClutchCommand::ClutchControlModeValue;
      clutch_command_open_ = m.ClutchControlMode == Mode::Open;
      if (m.ClutchControlMode != Mode::Hold) clutch_command_nm_ = m.ClutchCapacityTarget_Nm;
    }
  }
  for (const hal::CanFrame& frame : sent) {
    if (frame.id == can::TCU_GearCommand::kFrameId) {
      can::TCU_GearCommand::Physical<double> m{};
      static_cast<void>(can::TCU_GearCommand::unpack(frame.payload(), m));
      using Request = can::TCU_GearCommand::GearActuatorRequestValue;
      if (m.GearActuatorRequest == Request::Engage || m.GearActuatorRequest == Request::Disengage) {
        const double commanded = clutch_command_open_ ? 0.0 : clutch_command_nm_;
        const double reported = diagnostics.signals.clutch_capacity_nm;
        if (commanded > limits_.clutch_open_threshold_nm ||
            reported > limits_.clutch_open_threshold_nm) {
          violation(now_ns, "gear_with_clutch_closed",
                    printf_string("gear request with clutch commanded %.1f N m, reported %.1f N m",
                                  commanded, reported));
        }
      }
    } else if (frame.id == can::TCU_EngineRequest::kFrameId) {
      can::TCU_EngineRequest::Physical<double> m{};
      static_cast<void>(can::TCU_EngineRequest::unpack(frame.payload(), m));
      using Mode = can::TCU_EngineRequest::TorqueInterventionModeValue;
      if (m.TorqueInterventionMode != Mode::None) {
        const double torque = m.TorqueInterventionRequest_Nm;
        if (!m.TcuReady || !m.ShiftInProgress) {
          violation(now_ns, "engine_request", "intervention outside a shift or while not ready");
        }
        if (torque < limits_.engine_request_min_nm - 0.125 ||
            torque > limits_.engine_request_max_nm + 0.125) {
          violation(now_ns, "engine_request",
                    printf_string("request %.2f N m outside its limits", torque));
        }
      }
    }
  }
  // The plant's gear moves only against an open clutch.
  const model::PlantTruth& truth = plant.truth;
  const bool gear_moving = truth.gear_phase == model::GearPhase::disengaging ||
                           truth.gear_phase == model::GearPhase::synchronising ||
                           truth.gear_phase == model::GearPhase::engaging;
  if (gear_moving && truth.clutch_capacity_nm > limits_.plant_gear_move_capacity_nm) {
    violation(now_ns, "gear_with_clutch_closed",
              printf_string("plant gear moving with true clutch capacity %.2f N m",
                            truth.clutch_capacity_nm));
  }
  if (diagnostics.sequencer.lockup_commanded) {
    const double slip_rpm = std::abs(truth.speeds.w_e_rad_s - truth.speeds.w_p_rad_s) / kRadSPerRpm;
    if (slip_rpm > limits_.lockup_slip_rpm + limits_.lockup_slip_tolerance_rpm) {
      violation(now_ns, "lockup_with_slip",
                printf_string("lock-up commanded at %.1f rpm of slip", slip_rpm));
    }
  }
  for (std::size_t k = 0; k < kRxRules.size(); ++k) {
    const std::int64_t since = now_ns - (ever_delivered_[k] ? last_delivered_ns_[k] : start_ns_);
    // Stale after three cycles; the TCU must react in the step after that.
    const std::int64_t deadline =
        3 * static_cast<std::int64_t>(kRxRules[k].cycle_ms) * kNsPerMs + kNsPerMs;
    if (since > deadline && severity(diagnostics.mode) < severity(kRxRules[k].at_least)) {
      violation(now_ns, "lost_message_mode",
                "message id " + std::to_string(kRxRules[k].id) + " lost, TCU in " +
                    firmware::operating_mode_name(diagnostics.mode));
    }
  }
  for (std::size_t k = 0; k < kTxIds.size(); ++k) {
    const std::int64_t late = static_cast<std::int64_t>(kTxCycleMs[k]) * kNsPerMs + kNsPerMs;
    if (now_ns - last_sent_ns_[k] > late) {
      violation(now_ns, "tx_timing",
                printf_string("TCU message %.0f late by %.0f ms", static_cast<double>(kTxIds[k]),
                              static_cast<double>(now_ns - last_sent_ns_[k]) * 1e-6));
      last_sent_ns_[k] = now_ns;  // one report per late period
    }
  }
}

}  // namespace flyshift::sim
