// flyshift-sim: the offline simulator.
//
//   flyshift-sim open-loop SCENARIO.toml [--out FILE.csv] [--inputs FILE.csv] [overrides]
//   flyshift-sim closed-loop SCENARIO.toml [--out FILE.csv] [--strategy S] [--no-baseline]
//   [--bound]
//                            [--candump FILE.log]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include "flyshift/hal/atomic_file.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "flyshift/optimal/front.hpp"
#include "flyshift/optimal/strategy_shifts.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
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

struct ClosedLoopOptions {
  std::string scenario_path;
  std::string out_path;
  std::string candump_path;
  std::optional<std::string> strategy;
  std::optional<double> slope;
  std::optional<double> t_end_s;
  bool no_baseline = false;
  bool quiet = false;
  bool bound = false;
};

// Every frame of a SIL run as candump -L, in bus order (each step: the vehicle's frames the
// TCU received, then the TCU's), stamped with the simulated time of the step, on interface
// vcan0: the lines of a lockstep HIL log on vcan0 (tests/hil compares the two). Written to a
// temporary file and renamed into place when the run succeeds, like the trajectory.
class SilCandump {
 public:
  [[nodiscard]] bool open(const std::string& path, std::string& error) {
    return file_.open(path, error);
  }
  void write(std::int64_t now_ns, std::span<const flyshift::hal::CanFrame> frames) {
    lines_.str({});
    for (flyshift::hal::CanFrame frame : frames) {
      frame.timestamp_ns = now_ns;
      static_cast<void>(writer_.write(frame, "vcan0"));  // a string stream does not fail
    }
    file_.write(lines_.view());
  }
  [[nodiscard]] bool commit(std::string& error) { return file_.commit(error); }

 private:
  flyshift::hal::AtomicFile file_;  // discarded when not committed
  std::ostringstream lines_;        // one step's lines
  flyshift::hal::CandumpWriter writer_{lines_};
};

// The baseline run's trajectory goes beside the FAT one: up.csv -> up-baseline.csv.
std::string baseline_path(const std::string& path) {
  const std::size_t dot = path.rfind('.');
  const std::size_t slash = path.rfind('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return path + "-baseline";
  return path.substr(0, dot) + "-baseline" + path.substr(dot);
}

std::string tcu_columns() {
  return "tcu_mode,shift_phase,target_gear,clutch_target_nm,engine_request_nm,observer_w_f_rad_s,"
         "observer_grade_pct,observer_T_cl_nm,observer_T_l_nm";
}

std::string tcu_row(const flyshift::firmware::TcuDiagnostics<double>& d) {
  std::array<char, 256> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%d,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g",
                static_cast<int>(d.mode), static_cast<int>(d.sequencer.phase),
                d.sequencer.shift_in_progress ? d.sequencer.to_gear : d.signals.engaged_gear,
                d.sequencer.clutch_capacity_nm,
                d.sequencer.engine.mode == flyshift::firmware::InterventionMode::none
                    ? -1.0
                    : d.sequencer.engine.torque_nm,
                d.estimates.w_f_rad_s, d.estimates.grade_pct, d.estimates.T_cl_nm,
                d.estimates.T_l_nm);
  return buffer.data();
}

int run_closed_loop_variant(const flyshift::scenario::Scenario& scenario, bool baseline,
                            const std::string& out_path, const std::string& candump_path,
                            bool quiet, bool& all_safe) {
  flyshift::scenario::Scenario variant = scenario;
  if (baseline) variant.config = "mt";
  auto configuration = flyshift::scenario::build_configuration(variant);
  if (!configuration.ok()) return fail(configuration.error().message());
  auto calibration = flyshift::sim::build_calibration(variant, configuration.value(), baseline);
  if (!calibration.ok()) return fail(calibration.error().message());
  flyshift::sim::TrajectoryCsv csv;
  std::string error;
  if (!out_path.empty() && !csv.open(out_path, error, tcu_columns())) return fail(error);
  SilCandump candump;
  if (!candump_path.empty() && !candump.open(candump_path, error)) return fail(error);
  long long step = 0;
  const auto every =
      std::max(1LL, std::llround(variant.output_interval_s / calibration.value().step_s));
  flyshift::sim::ClosedLoopHooks hooks;
  hooks.sink = [&](const flyshift::sim::StepView& view) {
    if (!candump_path.empty()) {
      candump.write(view.now_ns, view.received);
      candump.write(view.now_ns, view.sent);
    }
    if (step++ % every == 0) csv.write(view.output, view.inputs, tcu_row(view.diagnostics));
  };
  const auto result =
      flyshift::sim::run_closed_loop(variant, configuration.value(), calibration.value(), hooks);
  if (!out_path.empty() && !csv.commit(error)) return fail(error);
  if (!candump_path.empty() && !candump.commit(error)) return fail(error);
  all_safe = all_safe && result.safety.violations == 0;
  if (!quiet) {
    const char* strategy =
        baseline ? "amt_baseline" : (variant.tcu ? variant.tcu->strategy.c_str() : "max_power");
    const std::string title =
        variant.name + " closed loop (" + variant.config + ", " + strategy + ")";
    std::cout << flyshift::sim::format_summary(title, result.summary);
    std::printf("  TCU                 : %llu steps, %llu frames in, %llu out, final mode %s\n",
                static_cast<unsigned long long>(result.tcu_steps),
                static_cast<unsigned long long>(result.frames_to_tcu),
                static_cast<unsigned long long>(result.frames_from_tcu),
                flyshift::firmware::operating_mode_name(result.final_diagnostics.mode));
    if (!baseline) {
      std::printf(
          "  observer            : flywheel speed max error %.2f %%, grade max error %.2f "
          "%%-points "
          "(locked, 2 s after start), slipping clutch torque error max %.1f %% "
          "(95th percentile %.1f %%) of its capacity, max %.1f %% of the rated capacity "
          "(%llu samples)\n",
          result.observer.max_flywheel_speed_error_pct, result.observer.max_grade_error_pct_points,
          result.observer.max_slipping_clutch_error_pct,
          result.observer.p95_slipping_clutch_error_pct,
          result.observer.max_slipping_clutch_error_rated_pct,
          static_cast<unsigned long long>(result.observer.slipping_samples));
    }
    std::cout << "  " << result.safety.format();
    if (!out_path.empty()) std::cout << "  trajectory          : " << out_path << '\n';
    if (!candump_path.empty()) std::cout << "  candump log         : " << candump_path << '\n';
  }
  return 0;
}

// --bound: each up shift of the FAT run beside its optimal-control bound (tools/optimal, from
// the state where the shift starts): the front's least clutch energy for the shift's own gap
// depth, and the shift's cost against the optimum's at the front's weights (the weight where
// it comes nearest). The same figures as flyshift-optimal front --scenario.
int print_bounds(const flyshift::scenario::Scenario& scenario) {
  namespace opt = flyshift::optimal;
  const std::string strategy = scenario.tcu ? scenario.tcu->strategy : "max_power";
  auto run = opt::run_strategy(scenario, strategy);
  if (!run.ok()) return fail(run.error().message());
  auto configuration = flyshift::scenario::build_configuration(scenario);
  if (!configuration.ok()) return fail(configuration.error().message());
  const opt::UpshiftWeights weights{};
  opt::UpshiftSettings settings;
  settings.intervals_per_phase = 16;
  std::printf(
      "  bound (optimal control, w_t %.3g/s, w_gap %.3g, w_jerk %.3g; the least energy for the "
      "shift's gap):\n",
      weights.time_per_s, weights.gap, weights.jerk);
  std::printf("  shift   least_energy_kJ  energy_over_%%  nearest_w_E  cost_over_optimum_%%\n");
  for (const opt::StrategyShift& s : run.value().upshifts) {
    if (s.record.output_torque_before_nm < 1.0) {
      std::printf("  %d -> %d  no traction before the shift: not bounded\n", s.record.from_gear,
                  s.record.to_gear);
      continue;
    }
    const auto front = opt::sweep_front(configuration.value(), s.start, weights, settings,
                                        opt::default_energy_weights());
    const opt::NearestPoint nearest = opt::nearest_on_front(s.terms, front, weights);
    const auto least =
        opt::least_energy_for_gap(configuration.value(), s.start, settings,
                                  std::max(0.01, s.record.torque_gap_depth_pct / 100.0));
    if (least.report.converged) {
      std::printf(
          "  %d -> %d  %15.2f  %13.1f  %11.3f  %19.1f\n", s.record.from_gear, s.record.to_gear,
          least.clutch_energy_j / 1000.0,
          100.0 * (s.record.clutch_energy_j - least.clutch_energy_j) / least.clutch_energy_j,
          nearest.energy_weight_per_kj, nearest.cost_excess_pct);
    } else {
      std::printf("  %d -> %d  %15s  %13s  %11.3f  %19.1f\n", s.record.from_gear, s.record.to_gear,
                  "none", "-", nearest.energy_weight_per_kj, nearest.cost_excess_pct);
    }
  }
  return 0;
}

int run_closed_loop_command(const ClosedLoopOptions& options) {
  auto loaded = flyshift::scenario::load_scenario(options.scenario_path);
  if (!loaded.ok()) return fail(loaded.error().message());
  flyshift::scenario::Scenario scenario = loaded.value();
  if (!scenario.inputs.empty()) {
    return fail(
        options.scenario_path +
        ": [[inputs]] drive the plant open loop; closed loop takes [driver] or [[driver_inputs]]");
  }
  if (!scenario.driver && scenario.driver_inputs.empty()) {
    return fail(options.scenario_path +
                ": nothing drives the car: give [driver] or [[driver_inputs]]");
  }
  if (!scenario.tcu) scenario.tcu = flyshift::scenario::TcuSettings{};
  if (options.strategy) scenario.tcu->strategy = *options.strategy;
  if (options.no_baseline) scenario.tcu->compare_baseline = false;
  if (options.slope) scenario.slope = *options.slope;
  if (options.t_end_s) scenario.t_end_s = *options.t_end_s;
  if (scenario.config == "mt") {
    return fail(options.scenario_path +
                ": closed loop runs the FAT car (config = \"fat\") and, "
                "with compare_baseline, the AMT baseline beside it");
  }
  bool all_safe = true;
  if (int status = run_closed_loop_variant(scenario, false, options.out_path, options.candump_path,
                                           options.quiet, all_safe);
      status != 0) {
    return status;
  }
  if (options.bound) {
    if (int status = print_bounds(scenario); status != 0) return status;
  }
  if (scenario.tcu->compare_baseline) {
    const std::string path = options.out_path.empty() ? "" : baseline_path(options.out_path);
    const std::string log = options.candump_path.empty() ? "" : baseline_path(options.candump_path);
    if (int status = run_closed_loop_variant(scenario, true, path, log, options.quiet, all_safe);
        status != 0) {
      return status;
    }
  }
  if (!all_safe) return fail("safety invariants violated (see above)");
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
  ClosedLoopOptions closed;
  CLI::App* closed_loop = app.add_subcommand(
      "closed-loop", "SIL: the TCU firmware drives the plant over an in-process CAN bus");
  closed_loop->add_option("scenario", closed.scenario_path, "scenario file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  closed_loop->add_option(
      "--out", closed.out_path,
      "trajectory CSV of the FAT run (the baseline's beside it, *-baseline.csv)");
  closed_loop->add_option("--strategy", closed.strategy, "the FAT run's shift strategy")
      ->check(CLI::IsMember({"max_power", "min_slip", "comfort"}));
  closed_loop->add_option("--slope", closed.slope, "road slope, rise/run (0.2 = 20 %)")
      ->check(CLI::Range(-1.0, 1.0));
  closed_loop->add_option("--t-end", closed.t_end_s, "simulated time, s")
      ->check(CLI::Range(1e-3, 3600.0));
  closed_loop->add_flag("--no-baseline", closed.no_baseline, "run the FAT car only");
  closed_loop->add_option("--candump", closed.candump_path,
                          "candump -L log of every frame of the FAT run, simulated-time stamps "
                          "(the baseline's beside it, *-baseline.log)");
  closed_loop->add_flag("--quiet", closed.quiet, "print no report");
  closed_loop->add_flag("--bound", closed.bound,
                        "each FAT up shift beside its optimal-control bound (flyshift-optimal)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (closed_loop->parsed()) return run_closed_loop_command(closed);
  return run_open_loop_command(options);
}
