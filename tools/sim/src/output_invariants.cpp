#include "flyshift/sim/output_invariants.hpp"

#include <string>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::sim {

namespace {

namespace can = flyshift::can;
using firmware::OperatingMode;
using firmware::RxMessage;

using hal::kNsPerMs;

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

// The TX whitelist in TxMessage order: id, length, cycle and whether E2E protects it.
struct TxRule {
  std::uint32_t id;
  std::size_t length_bytes;
  std::uint32_t cycle_ms;
  bool (*crc_ok)(std::span<const std::uint8_t>);  // nullptr: not protected
};
template <typename Message>
constexpr TxRule tx_rule() {
  if constexpr (requires { Message::kE2eDataId; }) {
    return {Message::kFrameId, Message::kLengthBytes, Message::kCycleTime_ms,
            [](std::span<const std::uint8_t> payload) { return Message::e2e_crc_ok(payload); }};
  } else {
    return {Message::kFrameId, Message::kLengthBytes, Message::kCycleTime_ms, nullptr};
  }
}
constexpr std::array<TxRule, firmware::kTxMessageCount> kTxRules = {
    tx_rule<can::TCU_ClutchCommand>(), tx_rule<can::TCU_GearCommand>(),
    tx_rule<can::TCU_EngineRequest>(), tx_rule<can::TCU_Status>(),
    tx_rule<can::TCU_Estimates1>(),    tx_rule<can::TCU_Estimates2>(),
    tx_rule<can::TCU_Faults>(),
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
}  // namespace

void OutputInvariants::restarted(std::int64_t now_ns) {
  // A TCU message is due within its phase offset (at most 8 ms) plus its cycle of the start.
  last_sent_ns_.fill(now_ns + 8 * kNsPerMs);
  ever_sent_.fill(false);
  was_safe_state_ = false;
  left_init_ = false;
}

void OutputInvariants::delivered(const hal::CanFrame& frame, std::int64_t now_ns) {
  if (frame.is_error()) return;  // the TCU controller's own state reports
  for (std::size_t k = 0; k < kRxRules.size(); ++k) {
    if (frame.id == kRxRules[k].id && !frame.is_extended()) {
      delivered(static_cast<RxMessage>(k), now_ns);
    }
  }
}

void OutputInvariants::delivered(firmware::RxMessage which, std::int64_t now_ns) {
  const auto k = static_cast<std::size_t>(which);
  last_delivered_ns_[k] = now_ns;
  ever_delivered_[k] = true;
}

void OutputInvariants::check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
                             const firmware::TcuDiagnostics<double>& diagnostics,
                             SafetyReport& report) {
  if (!started_) {
    started_ = true;
    start_ns_ = now_ns;
    last_sent_ns_.fill(now_ns);
  }
  // The clutch command of this step first: a gear request is judged against it.
  for (const hal::CanFrame& frame : sent) {
    if (frame.id != can::TCU_ClutchCommand::kFrameId) continue;
    can::TCU_ClutchCommand::Physical<double> m{};
    static_cast<void>(can::TCU_ClutchCommand::unpack(frame.payload(), m));
    using Mode = can::TCU_ClutchCommand::ClutchControlModeValue;
    clutch_command_open_ = m.ClutchControlMode == Mode::Open;
    if (m.ClutchControlMode != Mode::Hold) clutch_command_nm_ = m.ClutchCapacityTarget_Nm;
  }
  std::array<int, firmware::kTxMessageCount> sent_in_step{};
  for (const hal::CanFrame& frame : sent) {
    std::size_t k = 0;
    while (k < kTxRules.size() && kTxRules[k].id != frame.id)
      ++k;
    if (k == kTxRules.size() && view_ == InvariantView::wire) continue;
    if (k == kTxRules.size() || frame.is_extended() || frame.is_rtr() || frame.is_fd() ||
        frame.is_error()) {
      report.add(now_ns, "tx_frame",
                 "frame id " + std::to_string(frame.id) +
                     " outside the TX whitelist or of the wrong kind");
      continue;
    }
    const TxRule& rule = kTxRules[k];
    if (view_ == InvariantView::wire) {
      last_sent_ns_[k] = now_ns;
      check_frame(now_ns, frame, diagnostics, report);
      continue;
    }
    if (frame.length != rule.length_bytes) {
      report.add(now_ns, "tx_frame",
                 "TCU message " + std::to_string(rule.id) + " with " +
                     std::to_string(frame.length) + " bytes");
      continue;
    }
    if (++sent_in_step[k] > 1) {
      report.add(now_ns, "tx_frame", "TCU message " + std::to_string(rule.id) + " twice in a step");
    }
    if (rule.crc_ok != nullptr) {
      const auto counter = static_cast<std::uint8_t>(frame.data[1] & 0x0FU);
      if (!rule.crc_ok(frame.payload())) {
        report.add(now_ns, "tx_frame", "TCU message " + std::to_string(rule.id) + " bad CRC");
      }
      if (ever_sent_[k] && counter != ((last_counter_[k] + 1U) & 0x0FU)) {
        report.add(now_ns, "tx_frame",
                   printf_string("TCU message %.0f alive counter %.0f after %.0f",
                                 static_cast<double>(rule.id), counter, last_counter_[k]));
      }
      last_counter_[k] = counter;
    }
    last_sent_ns_[k] = now_ns;
    ever_sent_[k] = true;
    check_frame(now_ns, frame, diagnostics, report);
  }
  check_mode(now_ns, diagnostics, report);
  for (std::size_t k = 0; k < kTxRules.size(); ++k) {
    const std::int64_t late = static_cast<std::int64_t>(kTxRules[k].cycle_ms) * kNsPerMs + kNsPerMs;
    if (now_ns - last_sent_ns_[k] > late) {
      report.add(
          now_ns, "tx_timing",
          printf_string("TCU message %.0f late by %.0f ms", static_cast<double>(kTxRules[k].id),
                        static_cast<double>(now_ns - last_sent_ns_[k]) * 1e-6));
      last_sent_ns_[k] = now_ns;  // one report per late period
    }
  }
}

void OutputInvariants::check_frame(std::int64_t now_ns, const hal::CanFrame& frame,
                                   const firmware::TcuDiagnostics<double>& diagnostics,
                                   SafetyReport& report) {
  if (frame.id == can::TCU_GearCommand::kFrameId) {
    can::TCU_GearCommand::Physical<double> m{};
    static_cast<void>(can::TCU_GearCommand::unpack(frame.payload(), m));
    using Request = can::TCU_GearCommand::GearActuatorRequestValue;
    if (m.GearActuatorRequest == Request::Engage || m.GearActuatorRequest == Request::Disengage) {
      const double commanded = clutch_command_open_ ? 0.0 : clutch_command_nm_;
      const double reported = diagnostics.signals.clutch_capacity_nm;
      if (commanded > limits_.clutch_open_threshold_nm ||
          reported > limits_.clutch_open_threshold_nm) {
        report.add(now_ns, "gear_with_clutch_closed",
                   printf_string("gear request with clutch commanded %.1f N m, reported %.1f N m",
                                 commanded, reported));
      }
    }
  } else if (frame.id == can::TCU_EngineRequest::kFrameId) {
    can::TCU_EngineRequest::Physical<double> m{};
    static_cast<void>(can::TCU_EngineRequest::unpack(frame.payload(), m));
    using Mode = can::TCU_EngineRequest::TorqueInterventionModeValue;
    if (m.TorqueInterventionMode == Mode::None) return;
    const double torque = m.TorqueInterventionRequest_Nm;
    if (!m.TcuReady || !m.ShiftInProgress) {
      report.add(now_ns, "engine_request", "intervention outside a shift or while not ready");
    }
    if (torque < limits_.engine_request_min_nm - 0.125 ||
        torque > limits_.engine_request_max_nm + 0.125) {
      report.add(now_ns, "engine_request",
                 printf_string("request %.2f N m outside its limits", torque));
    }
    const OperatingMode mode = diagnostics.mode;
    const bool engine_status_ok =
        diagnostics.rx_ok[static_cast<std::size_t>(RxMessage::engine_status)];
    if (view_ == InvariantView::tcu &&
        (mode == OperatingMode::init || mode == OperatingMode::limp_home ||
         mode == OperatingMode::safe_state || !engine_status_ok)) {
      report.add(now_ns, "engine_request",
                 std::string("intervention in ") + firmware::operating_mode_name(mode) +
                     (engine_status_ok ? "" : " with the engine status lost"));
    }
  }
}

void OutputInvariants::check_mode(std::int64_t now_ns,
                                  const firmware::TcuDiagnostics<double>& diagnostics,
                                  SafetyReport& report) {
  const OperatingMode mode = diagnostics.mode;
  if (view_ == InvariantView::tcu) {
    if (was_safe_state_ && mode != OperatingMode::safe_state) {
      report.add(now_ns, "mode_transition",
                 std::string("SafeState left for ") + firmware::operating_mode_name(mode));
    }
    if (left_init_ && mode == OperatingMode::init) {
      report.add(now_ns, "mode_transition", "Init re-entered");
    }
  }
  was_safe_state_ = was_safe_state_ || mode == OperatingMode::safe_state;
  left_init_ = left_init_ || mode != OperatingMode::init;
  for (std::size_t k = 0; k < kRxRules.size(); ++k) {
    const std::int64_t since = now_ns - (ever_delivered_[k] ? last_delivered_ns_[k] : start_ns_);
    // Stale after three cycles; the TCU must react in the step after that.
    const std::int64_t deadline =
        3 * static_cast<std::int64_t>(kRxRules[k].cycle_ms) * kNsPerMs + kNsPerMs;
    if (since > deadline && severity(mode) < severity(kRxRules[k].at_least)) {
      report.add(now_ns, "lost_message_mode",
                 "message id " + std::to_string(kRxRules[k].id) + " lost, TCU in " +
                     firmware::operating_mode_name(mode));
    }
  }
}

}  // namespace flyshift::sim
