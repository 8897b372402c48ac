// The rest of the vehicle in a lockstep run: the plant model, the vehicle CAN adapter
// (tools/plant) and the scenario's driver, advanced one control step at a time. SIL runs it
// in-process against the firmware; the HIL plant process runs the same object against a
// SocketCAN bus, so both give the TCU the same frames at the same step.
//
// One control step k at now_ns = k * step_ns():
//   transmit(now_ns, frames)  the frames the ECU, actuators, sensors and driver send
//   (the TCU steps on them and answers)
//   receive(now_ns, frame)    each TCU frame of the step
//   advance(now_ns)           the plant integrates one control period with the commands
#pragma once

#include <cstdint>
#include <vector>

#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/plant/driver_controls.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/manoeuvre_summary.hpp"

namespace flyshift::sim {

// The driver of a closed-loop scenario at time t: [[driver_inputs]] (pedal interpolated,
// the rest held) or the [driver] table's constant pedal in Drive.
[[nodiscard]] plant::DriverControls driver_at(const scenario::Scenario& scenario, double t_s);

class VehicleSide {
 public:
  // `control_step_s`: the TCU's period (its calibration's step_s).
  VehicleSide(const scenario::Scenario& scenario, const model::PlantConfiguration& configuration,
              double control_step_s);

  [[nodiscard]] std::int64_t step_ns() const { return step_ns_; }
  // Control steps in the scenario (t_end_s / step).
  [[nodiscard]] long long step_count() const { return step_count_; }

  void transmit(std::int64_t now_ns, std::vector<hal::CanFrame>& out);
  void receive(std::int64_t now_ns, const hal::CanFrame& frame);
  // Integrates one control period; false once the scenario's stop speed is reached.
  bool advance(std::int64_t now_ns);

  [[nodiscard]] const model::PlantOutput& output() const { return plant_.output(); }
  [[nodiscard]] const model::PlantInputs& inputs() const { return inputs_; }
  [[nodiscard]] const plant::DriverControls& driver() const { return driver_; }
  [[nodiscard]] const ManoeuvreSummary& summary() const { return recorder_.summary(); }
  [[nodiscard]] plant::VehicleCanAdapter& adapter() { return adapter_; }
  [[nodiscard]] const model::PlantConfiguration& configuration() const { return configuration_; }
  // The road's slope (rise/run) at t: the scenario's slope, then its [[road]] profile.
  [[nodiscard]] double slope_at(double t_s) const;

 private:
  const scenario::Scenario& scenario_;
  model::PlantConfiguration configuration_;
  model::Plant plant_;
  plant::VehicleCanAdapter adapter_;
  SummaryRecorder recorder_;
  model::PlantInputs inputs_{};
  plant::DriverControls driver_{};
  std::int64_t step_ns_ = 1'000'000;
  long long substeps_ = 10;
  long long step_count_ = 0;
};

}  // namespace flyshift::sim
