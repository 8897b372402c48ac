#include "flyshift/sim/safety_invariants.hpp"

#include <cmath>

namespace flyshift::sim {

namespace {
constexpr double kRadSPerRpm = 3.14159265358979323846 / 30.0;
}  // namespace

void SafetyInvariants::check(std::int64_t now_ns, std::span<const hal::CanFrame> sent,
                             const firmware::TcuDiagnostics<double>& diagnostics,
                             const model::PlantOutput& plant) {
  ++report_.steps_checked;
  outputs_.check(now_ns, sent, diagnostics, report_);
  // The plant's gear moves only against an open clutch.
  const model::PlantTruth& truth = plant.truth;
  const bool gear_moving = truth.gear_phase == model::GearPhase::disengaging ||
                           truth.gear_phase == model::GearPhase::synchronising ||
                           truth.gear_phase == model::GearPhase::engaging;
  if (gear_moving && truth.clutch_capacity_nm > limits_.plant_gear_move_capacity_nm) {
    report_.add(now_ns, "gear_with_clutch_closed",
                printf_string("plant gear moving with true clutch capacity %.2f N m",
                              truth.clutch_capacity_nm));
  }
  if (diagnostics.sequencer.lockup_commanded) {
    const double slip_rpm = std::abs(truth.speeds.w_e_rad_s - truth.speeds.w_p_rad_s) / kRadSPerRpm;
    if (slip_rpm > limits_.lockup_slip_rpm + limits_.lockup_slip_tolerance_rpm) {
      report_.add(now_ns, "lockup_with_slip",
                  printf_string("lock-up commanded at %.1f rpm of slip", slip_rpm));
    }
  }
}

}  // namespace flyshift::sim
