#include "flyshift/sim/open_loop.hpp"

#include <cmath>

#include "flyshift/model/scripted_driver.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/scenario/input_schedule.hpp"

namespace flyshift::sim {

ManoeuvreSummary run_open_loop(const scenario::Scenario& scenario,
                               const model::PlantConfiguration& configuration,
                               const SampleSink& sink) {
  model::Plant plant(configuration);
  scenario::InputSchedule schedule(scenario.inputs);
  model::ScriptedDriver driver(scenario.driver.value_or(model::ScriptedDriverParameters{}));
  const bool driven = scenario.driver.has_value();

  const auto inputs_at = [&](double t_s, const model::PlantOutput& output) {
    if (!driven) return schedule.at(t_s);
    const model::DriverCommand command =
        driver.step(t_s, model::rad_s_to_rpm(output.sensors.engine_speed_rad_s));
    model::PlantInputs inputs;
    inputs.tvo = command.tvo;
    inputs.clutch_capacity_command_nm = command.clutch_capacity_command_nm;
    inputs.gear_command = command.gear_command;
    return inputs;
  };

  // Start in steady state on the first inputs.
  model::PlantInputs inputs = driven ? model::PlantInputs{} : schedule.at(0.0);
  if (driven) {
    inputs.tvo = scenario.driver->tvo;
    inputs.clutch_capacity_command_nm = scenario.driver->clutch_closed_capacity_nm;
    inputs.gear_command = scenario.gear0;
    driver.reset(scenario.gear0);
  }
  plant.reset({scenario.v0_kmh, scenario.gear0, inputs.tvo, inputs.clutch_capacity_command_nm});

  SummaryRecorder recorder;
  recorder.observe(plant.output(), inputs);
  if (sink) sink(plant.output(), inputs);

  // Whole steps from integer counters, so that time does not drift with the step size.
  const auto step_count =
      static_cast<long long>(std::llround(scenario.t_end_s / configuration.step_s));
  const long long output_every = std::max(
      1LL, static_cast<long long>(std::llround(scenario.output_interval_s / configuration.step_s)));
  for (long long k = 0; k < step_count; ++k) {
    const double t_s = static_cast<double>(k) * configuration.step_s;
    inputs = inputs_at(t_s, plant.output());
    const model::PlantOutput& output = plant.step(inputs);
    recorder.observe(output, inputs);
    const bool last = k + 1 == step_count;
    const bool stop =
        scenario.stop_at_kmh && model::m_s_to_kmh(output.truth.v_m_s) >= *scenario.stop_at_kmh;
    if (sink && ((k + 1) % output_every == 0 || last || stop)) sink(output, inputs);
    if (stop) break;
  }
  return recorder.summary();
}

}  // namespace flyshift::sim
