// flyshift-plant: the rest of the vehicle (engine ECU, clutch and gear actuators, speed
// sensors, driver) on a CAN interface, for a TCU in another process (HIL).
//
//   flyshift-plant SCENARIO.toml --can IFACE [--lockstep] [--record FILE.log] [--out FILE.csv]
//                  [--fault SPEC]... [--external-driver] [--strategy S] [--slope X]
//                  [--t-end S] [--tick-timeout-ms N] [--status auto|always|never] [--quiet]
//   flyshift-plant SCENARIO.toml --write-calibration FILE.toml [--strategy S] [...]
//
// The scenario files are SIL's (flyshift-sim closed-loop): the same plant, adapter and
// driver run here (sim::VehicleSide). The loop, the log and its timestamps are described in
// flyshift/plant/hil/plant_process.hpp, the fault grammar in flyshift/plant/hil/fault_spec.hpp.
#include <CLI/CLI.hpp>
#include <csignal>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "flyshift/plant/hil/fault_spec.hpp"
#include "flyshift/plant/hil/plant_process.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "flyshift/sim/vehicle_side.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_signal(int /*signal*/) {
  g_stop = 1;
}

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: sleeps and polls return EINTR
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int fail(const std::string& message) {
  std::cerr << "flyshift-plant: error: " << message << '\n';
  return flyshift::plant::hil::kExitSetup;
}

struct Options {
  std::string scenario_path;
  std::string interface;
  bool lockstep = false;
  std::string record_path;
  std::string out_path;
  std::vector<std::string> faults;
  bool external_driver = false;
  std::optional<std::string> strategy;
  std::optional<double> slope;
  std::optional<double> t_end_s;
  std::optional<double> step_ms;
  int tick_timeout_ms = 2000;
  std::string status = "auto";
  bool quiet = false;
  std::string write_calibration_path;
};

// The TCU calibration SIL builds for the scenario, as a flyshift-tcu --calibration file.
int write_calibration(const flyshift::scenario::Scenario& scenario,
                      const flyshift::firmware::Calibration<double>& calibration,
                      const std::string& path) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << "# flyshift-tcu calibration for scenario '" << scenario.name << "' ("
       << scenario.source_file << "), written by flyshift-plant --write-calibration: what SIL\n"
       << "# (flyshift-sim closed-loop) runs for it\n"
       << flyshift::tcu_linux::format_calibration(calibration);
  file.close();
  if (!file) return fail(path + ": cannot write the calibration file");
  return 0;
}

int run(const Options& options) {
  namespace hil = flyshift::plant::hil;
  std::vector<hil::FaultSpec> specs;
  for (const std::string& text : options.faults) {
    auto parsed = hil::parse_fault_spec(text);
    if (const auto* error = std::get_if<hil::FaultSpecError>(&parsed)) {
      return fail(hil::format_fault_spec_error(text, *error));
    }
    specs.push_back(std::get<hil::FaultSpec>(std::move(parsed)));
  }

  auto loaded = flyshift::scenario::load_scenario(options.scenario_path);
  if (!loaded.ok()) return fail(loaded.error().message());
  flyshift::scenario::Scenario scenario = loaded.value();
  if (!scenario.inputs.empty()) {
    return fail(options.scenario_path +
                ": [[inputs]] drive the plant open loop; the HIL plant takes [driver] or "
                "[[driver_inputs]]");
  }
  if (!scenario.driver && scenario.driver_inputs.empty()) {
    return fail(options.scenario_path +
                ": nothing drives the car: give [driver] or [[driver_inputs]]");
  }
  if (scenario.config == "mt") {
    return fail(options.scenario_path +
                ": the HIL plant runs the FAT car (config = \"fat\"), as flyshift-sim closed-loop");
  }
  if (!scenario.tcu) scenario.tcu = flyshift::scenario::TcuSettings{};
  if (options.strategy) scenario.tcu->strategy = *options.strategy;
  if (options.slope) scenario.slope = *options.slope;
  if (options.t_end_s) scenario.t_end_s = *options.t_end_s;
  auto configuration = flyshift::scenario::build_configuration(scenario);
  if (!configuration.ok()) return fail(configuration.error().message());
  // The TCU's calibration for this scenario, as SIL builds it: its control step is the
  // plant's, its limits are the safety invariants'.
  auto calibration = flyshift::sim::build_calibration(scenario, configuration.value(), false);
  if (!calibration.ok()) return fail(calibration.error().message());
  if (options.step_ms) {
    calibration.value().step_s = *options.step_ms * 1e-3;
    const flyshift::firmware::CalibrationCheck check =
        flyshift::firmware::validate(calibration.value());
    if (!check.ok()) {
      return fail("--step-ms: '" + std::string(check.parameter) +
                  "': " + std::string(check.reason));
    }
  }
  if (!options.write_calibration_path.empty()) {
    return write_calibration(scenario, calibration.value(), options.write_calibration_path);
  }
  if (options.interface.empty()) return fail("--can IFACE is required");

  hil::PlantProcessOptions run_options;
  run_options.interface = options.interface;
  run_options.lockstep = options.lockstep;
  run_options.record_path = options.record_path;
  run_options.csv_path = options.out_path;
  run_options.faults = hil::FaultTimeline(std::move(specs));
  run_options.external_driver = options.external_driver;
  run_options.status = options.status == "always"  ? hil::StatusLine::always
                       : options.status == "never" ? hil::StatusLine::never
                                                   : hil::StatusLine::automatic;
  run_options.quiet = options.quiet;
  run_options.tick_timeout_ns = static_cast<std::int64_t>(options.tick_timeout_ms) * 1'000'000;
  run_options.title = scenario.name + " HIL " + (options.lockstep ? "lockstep" : "real time") +
                      " on " + options.interface + " (" + scenario.config + ", " +
                      scenario.tcu->strategy + ")";

  flyshift::sim::VehicleSide vehicle(scenario, configuration.value(), calibration.value().step_s);
  install_signal_handlers();
  return hil::run_plant_process(scenario, vehicle, calibration.value(), run_options, g_stop);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "flyshift-plant: the rest of the vehicle (ECU, clutch and gear actuators, speed sensors, "
      "driver) on CAN, for a TCU in another process (HIL)"};
  Options options;
  app.add_option("scenario", options.scenario_path,
                 "scenario file (TOML), as flyshift-sim closed-loop")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--can", options.interface, "SocketCAN interface (vcan0, can0); required to run");
  app.add_option("--write-calibration", options.write_calibration_path,
                 "write the scenario's TCU calibration (SIL's) as a flyshift-tcu --calibration "
                 "file and exit");
  app.add_flag("--lockstep", options.lockstep,
               "one step per HIL_Tick / HIL_TickAck with flyshift-tcu --lockstep (deterministic)");
  app.add_option("--record", options.record_path,
                 "candump -L log of the whole bus (lockstep: simulated-time stamps)");
  app.add_option("--out", options.out_path,
                 "trajectory CSV, flyshift-sim closed-loop's columns (TCU ones from its frames)");
  app.add_option("--fault", options.faults,
                 "inject a fault, e.g. drop:ECU_EngineData@5.6, delay:SPD_OutputSpeed:20ms@3-4, "
                 "freeze-counter:CLU_ClutchStatus@4, corrupt-crc:GEA_GearStatus@4, "
                 "stuck-clutch@6, ecu-ignores-torque, stuck-sensor:output@5, "
                 "noisy-sensor:output:2rpm@5, out-of-range:CLU_ClutchStatus@1.5, "
                 "slow-clutch:300Nm/s@0.5, stuck-gear@0.5, gear-fails-to-engage@0.5, "
                 "gear-reports-two-gears@1.5, sensor-gain:output:130%@0.5, "
                 "selector-override:R@1.5 (repeatable; grammar below)");
  app.add_flag("--external-driver", options.external_driver,
               "another node plays the driver controls: send no DRV_DriverControls");
  app.add_option("--strategy", options.strategy, "the TCU strategy the scenario names")
      ->check(CLI::IsMember({"max_power", "min_slip", "comfort"}));
  app.add_option("--slope", options.slope, "road slope, rise/run (0.2 = 20 %)")
      ->check(CLI::Range(-1.0, 1.0));
  app.add_option("--t-end", options.t_end_s, "simulated time, s")->check(CLI::Range(1e-3, 3600.0));
  app.add_option("--step-ms", options.step_ms,
                 "the control step of the plant and of the TCU (its calibration's step_s; "
                 "--write-calibration writes it), ms; default the scenario's")
      ->check(CLI::Range(0.1, 20.0));
  app.add_option("--tick-timeout-ms", options.tick_timeout_ms,
                 "lockstep: how long to wait for the TCU's HIL_TickAck")
      ->check(CLI::Range(1, 600000));
  app.add_option("--status", options.status, "live status line on stderr (auto: on a TTY)")
      ->check(CLI::IsMember({"auto", "always", "never"}));
  app.add_flag("--quiet", options.quiet, "print no report");
  app.footer(R"(Fault specs: FAULT[@START[-END]], times in s of simulated time (5.6, 5.6s, 5600ms):
  drop:MSG  delay:MSG:Nms  freeze-counter:MSG  corrupt-crc:MSG   (MSG: a message the plant
      sends: CLU_ClutchStatus ECU_EngineData SPD_PrimarySpeed GEA_GearStatus ECU_EngineStatus
      SPD_OutputSpeed SPD_FlywheelSpeed DRV_DriverControls)
  out-of-range:MSG   (one signal beyond its DBC range, E2E correct; MSG: CLU_ClutchStatus
      ECU_EngineStatus DRV_DriverControls)
  stuck-clutch[:silent]  slow-clutch:XNm/s (0 < X <= 100000)  ecu-ignores-torque
  stuck-gear  gear-fails-to-engage  gear-reports-two-gears  (the gear actuator)
  stuck-sensor:SENSOR  noisy-sensor:SENSOR:Xrpm  sensor-gain:SENSOR:X% (0 < X <= 1000)
      (SENSOR: engine primary output flywheel)
  selector-override:POS   DRV_DriverControls reports POS: P R N D M NotAvailable or 0..7
Log timestamps: lockstep, the simulated time of the step; real time, the kernel's receive
time (CLOCK_REALTIME, as candump) and, for the plant's own frames, the step's deadline.
Exit status: 0 ok, 1 bad input or setup, 2 lockstep: the TCU did not answer in time,
3 a safety invariant was violated, 130 stopped by SIGINT/SIGTERM (after the report).)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return run(options);
}
