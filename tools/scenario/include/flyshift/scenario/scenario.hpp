// A driving scenario: which car, where it starts, and what drives it — either a time table
// of inputs or the paper's scripted driver.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "flyshift/model/configuration.hpp"
#include "flyshift/model/engine.hpp"
#include "flyshift/model/scripted_driver.hpp"

namespace flyshift::scenario {

// A located, explained problem with an input file.
struct InputError {
  std::string file;
  std::size_t line = 0;    // 1-based; 0 when the problem has no line (a missing key)
  std::size_t column = 0;  // 1-based; 0 when unknown
  std::string key;         // dotted key or CSV column, when there is one
  std::string reason;

  [[nodiscard]] std::string message() const;
};

// Either a value or the error that prevented it.
template <typename T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}           // NOLINT(google-explicit-constructor)
  Result(InputError error) : value_(std::move(error)) {}  // NOLINT(google-explicit-constructor)
  [[nodiscard]] bool ok() const { return std::holds_alternative<T>(value_); }
  [[nodiscard]] const T& value() const { return std::get<T>(value_); }
  [[nodiscard]] T& value() { return std::get<T>(value_); }
  [[nodiscard]] const InputError& error() const { return std::get<InputError>(value_); }

 private:
  std::variant<T, InputError> value_;
};

// One row of an input time table. Continuous inputs are interpolated linearly between rows;
// the gear and the intervention mode hold from their row to the next (a step).
struct InputSample {
  double t_s = 0.0;
  double tvo = 0.0;
  double clutch_capacity_nm = 0.0;
  int gear = 0;
  model::InterventionMode intervention = model::InterventionMode::none;
  double intervention_torque_nm = 0.0;
  bool fast_path = false;
};

struct ParameterOverride {
  std::string name;  // dotted, e.g. "driveline.J_f_kg_m2"
  double value = 0.0;
  std::size_t line = 0;
};

// Closed loop: what the driver does (the TCU chooses the gears). Between rows the pedal
// is interpolated linearly, everything else holds the earlier row's value.
struct DriverInputSample {
  double t_s = 0.0;
  double tvo = 0.0;
  std::string selector = "D";  // P R N D M
  bool kickdown = false;
  double brake_bar = 0.0;
  bool paddle_up = false;
  bool paddle_down = false;
};

// Closed loop: the TCU's settings for the run. Calibration overrides are checked against
// the firmware's parameter table by the closed-loop runner (it reports their line).
struct TcuSettings {
  std::string strategy = "max_power";  // max_power | min_slip | comfort (the FAT run)
  std::string schedule = "rpm_rule";   // rpm_rule | speed_maps
  int max_gear = model::kGearCount;
  bool compare_baseline = true;  // also run the AMT baseline (mt car, amt_baseline strategy)
  std::vector<ParameterOverride> calibration;
};

struct Scenario {
  std::string source_file;
  std::string name;
  std::string description;
  std::string config = "fat";  // fat | mt
  double v0_kmh = 0.0;
  int gear0 = 1;
  double slope = 0.0;  // rise / run
  double dt_s = 1e-4;
  double output_interval_s = 1e-3;
  double t_end_s = 0.0;
  std::optional<double> stop_at_kmh;  // end the run early once this speed is reached
  bool ideal_actuators = false;
  // Exactly one of these drives the car.
  std::optional<model::ScriptedDriverParameters> driver;
  std::vector<InputSample> inputs;
  std::vector<ParameterOverride> parameters;
  // Closed loop only.
  std::optional<TcuSettings> tcu;
  std::vector<DriverInputSample> driver_inputs;
  // The road: from each row's time on, its slope (rise/run); before the first, `slope`.
  struct SlopeChange {
    double t_s = 0.0;
    double slope = 0.0;
  };
  std::vector<SlopeChange> slope_profile;
};

// Reads and checks a scenario file: unknown or missing keys, wrong types and values out of
// range are errors with file, line and key.
[[nodiscard]] Result<Scenario> load_scenario(const std::string& path);
// Reads an input table `t_s,tvo,clutch_capacity_nm,gear[,intervention,intervention_torque_nm,
// fast_path]` with a header row.
[[nodiscard]] Result<std::vector<InputSample>> load_inputs_csv(const std::string& path);
// Checks a table (time strictly increasing, values in range); `file` names it in errors.
[[nodiscard]] std::optional<InputError> validate_inputs(const std::vector<InputSample>& inputs,
                                                        const std::string& file);

// The plant configuration a scenario asks for (base config, its settings, overrides).
[[nodiscard]] Result<model::PlantConfiguration> build_configuration(const Scenario& scenario);
// Names accepted in a scenario's [parameters] table.
[[nodiscard]] std::vector<std::string> parameter_names();
// Applies one override; false if the name is unknown.
[[nodiscard]] bool apply_parameter(model::PlantConfiguration& configuration,
                                   const std::string& name, double value);

}  // namespace flyshift::scenario
