// Open-loop simulation: the plant driven by a scenario's input table or scripted driver.
#pragma once

#include <functional>

#include "flyshift/model/plant.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/manoeuvre_summary.hpp"

namespace flyshift::sim {

// Called once per output interval (and at t = 0) with the plant's output and the inputs
// that produced it.
using SampleSink = std::function<void(const model::PlantOutput&, const model::PlantInputs&)>;

// Runs a checked scenario on a checked configuration. The scenario's inputs must be valid
// (load_scenario / validate_inputs) and it must have a driver or an input table.
[[nodiscard]] ManoeuvreSummary run_open_loop(const scenario::Scenario& scenario,
                                             const model::PlantConfiguration& configuration,
                                             const SampleSink& sink);

}  // namespace flyshift::sim
