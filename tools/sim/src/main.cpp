// flyshift-sim: the offline simulator.
//
//   flyshift-sim open-loop SCENARIO.toml [--out FILE.csv] [--inputs FILE.csv] [overrides]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/open_loop.hpp"
#include "flyshift/sim/trajectory_csv.hpp"

namespace {

struct OpenLoopOptions {
  std::string scenario_path;
  std::string out_path;
  std::string inputs_path;
  std::optional<std::string> config;
  std::optional<double> v0_kmh;
  std::optional<int> gear0;
  std::optional<double> slope;
  std::optional<double> dt_s;
  std::optional<double> t_end_s;
  bool ideal_actuators = false;
  bool quiet = false;
};

int fail(const std::string& message) {
  std::cerr << "flyshift-sim: error: " << message << '\n';
  return 1;
}

int run_open_loop_command(const OpenLoopOptions& options) {
  using flyshift::scenario::Result;
  Result<flyshift::scenario::Scenario> loaded =
      flyshift::scenario::load_scenario(options.scenario_path);
  if (!loaded.ok()) return fail(loaded.error().message());
  flyshift::scenario::Scenario scenario = loaded.value();

  if (!options.inputs_path.empty()) {
    auto inputs = flyshift::scenario::load_inputs_csv(options.inputs_path);
    if (!inputs.ok()) return fail(inputs.error().message());
    scenario.inputs = inputs.value();
    scenario.driver.reset();
  }
  if (options.config) scenario.config = *options.config;
  if (options.v0_kmh) scenario.v0_kmh = *options.v0_kmh;
  if (options.gear0) scenario.gear0 = *options.gear0;
  if (options.slope) scenario.slope = *options.slope;
  if (options.dt_s) scenario.dt_s = *options.dt_s;
  if (options.t_end_s) scenario.t_end_s = *options.t_end_s;
  if (options.ideal_actuators) scenario.ideal_actuators = true;
  if (!scenario.driver && scenario.inputs.empty()) {
    return fail(options.scenario_path +
                ": nothing drives the car: give a [driver] table, [[inputs]] rows or --inputs");
  }
  if (scenario.output_interval_s < scenario.dt_s) scenario.output_interval_s = scenario.dt_s;

  auto configuration = flyshift::scenario::build_configuration(scenario);
  if (!configuration.ok()) return fail(configuration.error().message());

  flyshift::sim::TrajectoryCsv csv;
  std::string error;
  if (!options.out_path.empty() && !csv.open(options.out_path, error)) return fail(error);
  const auto summary = flyshift::sim::run_open_loop(
      scenario, configuration.value(),
      [&](const flyshift::model::PlantOutput& output, const flyshift::model::PlantInputs& inputs) {
        csv.write(output, inputs);
      });
  if (!options.out_path.empty() && !csv.commit(error)) return fail(error);
  if (!options.quiet) {
    const std::string title = scenario.name + " (" + scenario.config +
                              (scenario.ideal_actuators ? ", ideal actuators" : "") + ")";
    std::cout << flyshift::sim::format_summary(title, summary);
    if (!options.out_path.empty())
      std::cout << "  trajectory          : " << options.out_path << '\n';
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flyshift-sim: the flywheel-assisted AMT plant, simulated offline"};
  app.require_subcommand(1);
  OpenLoopOptions options;
  CLI::App* open_loop = app.add_subcommand("open-loop", "drive the plant from a scenario's inputs");
  open_loop->add_option("scenario", options.scenario_path, "scenario file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  open_loop->add_option("--out", options.out_path, "trajectory CSV to write");
  open_loop
      ->add_option("--inputs", options.inputs_path,
                   "input table CSV (t_s,tvo,clutch_capacity_nm,gear) replacing the scenario's")
      ->check(CLI::ExistingFile);
  open_loop->add_option("--config", options.config, "car: fat or mt")
      ->check(CLI::IsMember({"fat", "mt"}));
  open_loop->add_option("--v0-kmh", options.v0_kmh, "initial speed, km/h")
      ->check(CLI::Range(0.0, 250.0));
  open_loop->add_option("--gear0", options.gear0, "initial gear, 0 (neutral) to 5")
      ->check(CLI::Range(0, 5));
  open_loop->add_option("--slope", options.slope, "road slope, rise/run (0.2 = 20 %)")
      ->check(CLI::Range(-1.0, 1.0));
  open_loop->add_option("--dt", options.dt_s, "integration step, s")->check(CLI::Range(1e-6, 1e-2));
  open_loop->add_option("--t-end", options.t_end_s, "simulated time, s")
      ->check(CLI::Range(1e-3, 3600.0));
  open_loop->add_flag("--ideal-actuators", options.ideal_actuators,
                      "engine torque, clutch capacity and gear follow their commands instantly");
  open_loop->add_flag("--quiet", options.quiet, "print no summary");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return run_open_loop_command(options);
}
