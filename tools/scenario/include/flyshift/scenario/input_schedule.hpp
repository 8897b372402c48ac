// Plant inputs at any time from a table of samples (linear, gear and mode as steps).
#pragma once

#include <cstddef>
#include <span>

#include "flyshift/model/plant.hpp"
#include "flyshift/scenario/scenario.hpp"

namespace flyshift::scenario {

class InputSchedule {
 public:
  // The samples must outlive the schedule and satisfy validate_inputs().
  explicit InputSchedule(std::span<const InputSample> samples) : samples_(samples) {}

  // Inputs at time t. Cheapest when t never decreases between calls (a cursor walks on).
  [[nodiscard]] model::PlantInputs at(double t_s);

 private:
  std::span<const InputSample> samples_;
  std::size_t cursor_ = 0;
};

}  // namespace flyshift::scenario
