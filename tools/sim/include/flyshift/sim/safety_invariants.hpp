// The TCU's safety invariants, checked from outside the firmware after every control step
// of every SIL run, against what it sent and against the plant's truth (issue: "safety
// invariants checked at every step"):
//   gear_with_clutch_closed  a gear engage/disengage request while the clutch is commanded
//                            or reported above the open threshold; or the plant's gear
//                            moving while its true clutch capacity is above it
//   engine_request           an intervention outside its limits, or outside the handshake
//                            (not ready, or no shift in progress)
//   lockup_with_slip         lock-up commanded while the true slip is above the threshold
//   lost_message_mode        a message not delivered for three cycles, and one step later
//                            the TCU not in the degraded mode the README documents for it
//   tx_timing                a TCU message later than its cycle time plus one step
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/plant.hpp"

namespace flyshift::sim {

struct SafetyViolation {
  double t_s = 0.0;
  std::string rule;
  std::string detail;
};

struct SafetyReport {
  std::uint64_t steps_checked = 0;
  std::uint64_t violations = 0;
  std::vector<SafetyViolation> first;  // the first kKept, in time order
  static constexpr std::size_t kKept = 20;

  [[nodiscard]] std::string format() const;
};

struct InvariantLimits {
  double clutch_open_threshold_nm = 2.0;
  double plant_gear_move_capacity_nm = 2.5;  // the threshold plus the actuator's quantisation
  double lockup_slip_rpm = 25.0;
  double lockup_slip_tolerance_rpm = 2.0;  // sensor quantisation and one step of motion
  double engine_request_min_nm = -40.0;
  double engine_request_max_nm = 180.0;
};

class SafetyInvariants {
 public:
  explicit SafetyInvariants(InvariantLimits limits) : limits_(limits) {}

  // A frame the TCU received at now_ns.
  void delivered(const hal::CanFrame& frame, std::int64_t now_ns);
  // The TCU was restarted (power cycle) at now_ns: its TX schedule starts again from there.
  void restarted(std::int64_t now_ns);
  // After the TCU's step at now_ns, with what it sent in that step.
  void check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
             const firmware::TcuDiagnostics<double>& diagnostics, const model::PlantOutput& plant);

  [[nodiscard]] const SafetyReport& report() const { return report_; }

 private:
  void violation(std::int64_t now_ns, const char* rule, std::string detail);

  InvariantLimits limits_;
  SafetyReport report_;
  std::array<std::int64_t, firmware::kRxMessageCount> last_delivered_ns_{};
  std::array<bool, firmware::kRxMessageCount> ever_delivered_{};
  std::array<std::int64_t, firmware::kTxMessageCount> last_sent_ns_{};
  std::array<bool, firmware::kTxMessageCount> ever_sent_{};
  double clutch_command_nm_ = 0.0;
  bool clutch_command_open_ = true;
  bool started_ = false;
  std::int64_t start_ns_ = 0;
};

}  // namespace flyshift::sim
