// What the Linux target says about the TCU: the one-line status (mode, gear, phase, faults)
// and an event log that prints a line whenever the mode, the active fault, the engaged gear
// or the controller's bus state changes. Lines are formatted into a fixed buffer and written with
// stdio: no allocation while stepping.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <span>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/tcu_linux/tcu_port.hpp"

namespace flyshift::tcu_linux {

// The DBC's value-table names (TCU_Status.ShiftPhase, TCU_Faults.ActiveFaultCode).
[[nodiscard]] const char* shift_phase_name(firmware::ShiftPhase phase);
[[nodiscard]] const char* fault_code_name(std::uint16_t code);
[[nodiscard]] const char* abort_cause_name(firmware::AbortCause cause);

// "mode Normal, gear 3, phase Drive, faults 0" or "..., faults 2 (first: EcuMessageLost 257)",
// then ", aborted: feedback_lost" (why) while a shift aborts, and ", bus bus-off" (or
// error-warning, error-passive, restarted) unless error-active.
using StatusText = std::array<char, 160>;
void format_status(const firmware::TcuDiagnostics<double>& diagnostics, StatusText& text);

class EventLog final : public StepObserver {
 public:
  // Prints a line when the mode, the first fault, the engaged gear or the controller's state
  // changes, and when a shift aborts or its abort ends.
  // Prints to `out` when `enabled`; the first step always gives a line. Times are given
  // from the first step (`relative_time`, real time) or as the steps' own (lockstep).
  EventLog(std::FILE* out, bool enabled, bool relative_time)
      : out_(out), enabled_(enabled), relative_time_(relative_time) {}

  void after_step(std::int64_t now_ns, const firmware::TcuDiagnostics<double>& diagnostics,
                  std::span<const hal::CanFrame> sent) override;

 private:
  std::FILE* out_;
  bool enabled_;
  bool relative_time_;
  bool first_ = true;
  std::int64_t origin_ns_ = 0;
  firmware::OperatingMode mode_ = firmware::OperatingMode::init;
  std::uint16_t fault_code_ = 0;
  int gear_ = 0;
  bool aborting_ = false;
  hal::BusState bus_state_ = hal::BusState::kErrorActive;
};

}  // namespace flyshift::tcu_linux
