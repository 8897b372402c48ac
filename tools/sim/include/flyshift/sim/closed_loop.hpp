// SIL: the firmware (firmware::Tcu<double>) and the plant in one process, lockstep, over a
// hal::MemoryBus, with the plant-side vehicle adapter (tools/plant) playing the ECU, the
// actuators, the sensors and the driver through the same generated codecs. Deterministic:
// the same scenario gives the same frames and the same trajectory bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/manoeuvre_summary.hpp"
#include "flyshift/sim/safety_invariants.hpp"

namespace flyshift::sim {

// The calibration of one run: the firmware's defaults, the car's data taken from the plant
// configuration (as a calibration engineer measures them), the scenario's [tcu] settings
// and overrides. `baseline` selects the AMT baseline strategy. Errors name the file and line.
[[nodiscard]] scenario::Result<firmware::Calibration<double>> build_calibration(
    const scenario::Scenario& scenario, const model::PlantConfiguration& configuration,
    bool baseline);

// Observer accuracy against the plant's truth, over the run.
struct ObserverAccuracy {
  double max_flywheel_speed_error_pct = 0.0;         // |w_f^ - w_f| / max(|w_f|, 50 rad/s)
  double max_grade_error_pct_points = 0.0;           // after the settling window of a slope change
  std::uint64_t grade_samples = 0;                   // steps the grade was judged in
  double max_slipping_clutch_error_pct = 0.0;        // |T_cl^ - T_cl| / capacity, while slipping
  double max_slipping_clutch_error_rated_pct = 0.0;  // the same over the rated capacity
  double p95_slipping_clutch_error_pct = 0.0;        // 95th percentile of the error over capacity
  std::uint64_t slipping_samples = 0;
  std::vector<double> slipping_errors_pct;  // working storage, emptied at the end
};

struct ClosedLoopResult {
  ManoeuvreSummary summary;
  SafetyReport safety;
  ObserverAccuracy observer;
  std::uint64_t tcu_steps = 0;
  std::uint64_t frames_to_tcu = 0;
  std::uint64_t frames_from_tcu = 0;
  firmware::TcuDiagnostics<double> final_diagnostics{};
};

// What one control step did, for sinks: the plant after the step's plant time, its
// inputs, the TCU's diagnostics and the frames it received and sent in that step.
struct StepView {
  std::int64_t now_ns;
  const model::PlantOutput& output;
  const model::PlantInputs& inputs;
  const firmware::TcuDiagnostics<double>& diagnostics;
  std::span<const hal::CanFrame> received;
  std::span<const hal::CanFrame> sent;
};

struct ClosedLoopHooks {
  std::function<void(const StepView&)> sink;  // after every step
  // Around every call of Tcu::step (true before, false after): the allocation trap.
  std::function<void(bool in_step)> around_tcu_step;
  // Before every step: fault injection on the vehicle side.
  std::function<void(std::int64_t now_ns, plant::VehicleCanAdapter& vehicle)> before_step;
  // Before every step: frames other nodes put on the bus (a babbling node), after the
  // vehicle's; they reach the TCU and the vehicle like any traffic.
  std::function<void(std::int64_t now_ns, std::vector<hal::CanFrame>& frames)> other_nodes;
  // Before every step: error frames the TCU's own CAN controller reports (bus-off, restart;
  // hal::can_error). While it is bus-off the TCU neither sends nor receives.
  std::function<void(std::int64_t now_ns, std::vector<hal::CanFrame>& error_frames)> tcu_controller;
  // Before every step: true power-cycles the TCU (configure() again: Init, all state lost)
  // while the car goes on as it is.
  std::function<bool(std::int64_t now_ns)> reset_tcu;
};

[[nodiscard]] ClosedLoopResult run_closed_loop(const scenario::Scenario& scenario,
                                               const model::PlantConfiguration& configuration,
                                               const firmware::Calibration<double>& calibration,
                                               const ClosedLoopHooks& hooks = {});

}  // namespace flyshift::sim
