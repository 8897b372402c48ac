#include "flyshift/tcu_linux/status.hpp"

namespace flyshift::tcu_linux {

const char* shift_phase_name(firmware::ShiftPhase phase) {
  switch (phase) {
    case firmware::ShiftPhase::drive:
      return "Drive";
    case firmware::ShiftPhase::clutch_release:
      return "ClutchRelease";
    case firmware::ShiftPhase::neutral:
      return "Neutral";
    case firmware::ShiftPhase::gear_engage:
      return "GearEngage";
    case firmware::ShiftPhase::ratio_change:
      return "RatioChange";
    case firmware::ShiftPhase::clutch_engage:
      return "ClutchEngage";
    case firmware::ShiftPhase::torque_restore:
      return "TorqueRestore";
    case firmware::ShiftPhase::abort:
      return "Abort";
    case firmware::ShiftPhase::safe_state:
      return "SafeState";
  }
  return "?";
}

const char* fault_code_name(std::uint16_t code) {
  struct Entry {
    std::uint16_t code;
    const char* name;
  };
  static constexpr std::array<Entry, 19> kNames{{
      {0, "None"},
      {257, "EcuMessageLost"},
      {258, "EcuE2E"},
      {513, "ClutchMessageLost"},
      {514, "ClutchE2E"},
      {515, "ClutchActuatorFault"},
      {769, "GearMessageLost"},
      {770, "GearE2E"},
      {771, "GearActuatorFault"},
      {772, "GearEngageTimeout"},
      {1025, "PrimarySpeedLost"},
      {1026, "OutputSpeedLost"},
      {1027, "FlywheelSpeedLost"},
      {1028, "SpeedPlausibility"},
      {1281, "DriverControlsLost"},
      {1537, "ShiftTimeout"},
      {1538, "CalibrationInvalid"},
      {1539, "ObserverDivergence"},
      {1540, "StepTiming"},
  }};
  for (const Entry& entry : kNames) {
    if (entry.code == code) return entry.name;
  }
  return "Unknown";
}

const char* abort_cause_name(firmware::AbortCause cause) {
  switch (cause) {
    case firmware::AbortCause::none:
      return "none";
    case firmware::AbortCause::release_timeout:
      return "release_timeout";
    case firmware::AbortCause::neutral_timeout:
      return "neutral_timeout";
    case firmware::AbortCause::gear_engage_timeout:
      return "gear_engage_timeout";
    case firmware::AbortCause::clutch_engage_timeout:
      return "clutch_engage_timeout";
    case firmware::AbortCause::shift_timeout:
      return "shift_timeout";
    case firmware::AbortCause::feedback_lost:
      return "feedback_lost";
  }
  return "?";
}

void format_status(const firmware::TcuDiagnostics<double>& d, StatusText& text) {
  const int written =
      std::snprintf(text.data(), text.size(), "mode %s, gear %d, phase %s, faults %u",
                    firmware::operating_mode_name(d.mode), d.signals.engaged_gear,
                    shift_phase_name(d.sequencer.phase), static_cast<unsigned>(d.faults.count));
  std::size_t used = written > 0 ? static_cast<std::size_t>(written) : text.size();
  const auto append = [&](const char* format, auto... values) {
    if (used >= text.size()) return;
    const int more = std::snprintf(text.data() + used, text.size() - used, format, values...);
    used = more > 0 ? used + static_cast<std::size_t>(more) : text.size();
  };
  if (d.faults.count > 0) {
    append(" (first: %s %u)", fault_code_name(d.faults.active_code),
           static_cast<unsigned>(d.faults.active_code));
  }
  if (d.sequencer.phase == firmware::ShiftPhase::abort && d.sequencer.shift_in_progress) {
    append(", aborted: %s", abort_cause_name(d.sequencer.last_abort));
  }
  // The controller's state, when it is not the normal one (the bus-off behind a LimpHome).
  if (d.bus_state != hal::BusState::kErrorActive) append(", bus %s", hal::to_string(d.bus_state));
}

void EventLog::after_step(std::int64_t now_ns, const firmware::TcuDiagnostics<double>& d,
                          std::span<const hal::CanFrame> /*sent*/) {
  const bool aborting = d.sequencer.phase == firmware::ShiftPhase::abort;
  const bool changed = first_ || d.mode != mode_ || d.faults.active_code != fault_code_ ||
                       d.signals.engaged_gear != gear_ || d.bus_state != bus_state_ ||
                       aborting != aborting_;
  if (first_) origin_ns_ = relative_time_ ? now_ns : 0;
  first_ = false;
  mode_ = d.mode;
  fault_code_ = d.faults.active_code;
  gear_ = d.signals.engaged_gear;
  bus_state_ = d.bus_state;
  aborting_ = aborting;
  if (!changed || !enabled_) return;
  StatusText status{};
  format_status(d, status);
  std::fprintf(out_, "flyshift-tcu: t=%.3f s: %s\n",
               static_cast<double>(now_ns - origin_ns_) * 1e-9, status.data());
  std::fflush(out_);
}

}  // namespace flyshift::tcu_linux
