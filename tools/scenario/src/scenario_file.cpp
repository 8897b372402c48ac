// Scenario files in TOML. Every key is known and checked: a typo is an error, not a default.
#include <toml++/toml.h>

#include <cmath>
#include <set>
#include <sstream>

#include "flyshift/scenario/scenario.hpp"

namespace flyshift::scenario {

std::string InputError::message() const {
  std::ostringstream out;
  out << file;
  if (line > 0) {
    out << ':' << line;
    if (column > 0) out << ':' << column;
  }
  out << ": ";
  if (!key.empty()) out << "'" << key << "': ";
  out << reason;
  return out.str();
}

namespace {

// Reads the keys of one table, remembering which were used so that the rest can be
// reported as unknown.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix, std::string file)
      : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {}

  [[nodiscard]] InputError error_at(const toml::node* node, const std::string& key,
                                    std::string reason) const {
    InputError error{file_, 0, 0, prefix_ + key, std::move(reason)};
    const toml::source_region& where = node != nullptr ? node->source() : table_.source();
    error.line = where.begin.line;
    error.column = node != nullptr ? where.begin.column : 0;
    return error;
  }

  // A number (integer or float) within [min, max].
  std::optional<InputError> number(const std::string& key, double& out, bool required, double min,
                                   double max) {
    const toml::node* node = find(key);
    if (node == nullptr) return missing(key, required);
    const std::optional<double> value = node->value<double>();
    if (!value || !(node->is_integer() || node->is_floating_point())) {
      return error_at(node, key, "expected a number");
    }
    if (!std::isfinite(*value) || *value < min || *value > max) {
      std::ostringstream reason;
      reason << "value " << *value << " out of range [" << min << ", " << max << "]";
      return error_at(node, key, reason.str());
    }
    out = *value;
    return std::nullopt;
  }

  std::optional<InputError> integer(const std::string& key, int& out, bool required, int min,
                                    int max) {
    const toml::node* node = find(key);
    if (node == nullptr) return missing(key, required);
    if (!node->is_integer()) return error_at(node, key, "expected an integer");
    const auto value = node->value<std::int64_t>().value_or(0);
    if (value < min || value > max) {
      return error_at(node, key,
                      "value " + std::to_string(value) + " out of range [" + std::to_string(min) +
                          ", " + std::to_string(max) + "]");
    }
    out = static_cast<int>(value);
    return std::nullopt;
  }

  std::optional<InputError> boolean(const std::string& key, bool& out) {
    const toml::node* node = find(key);
    if (node == nullptr) return std::nullopt;
    if (!node->is_boolean()) return error_at(node, key, "expected true or false");
    out = node->value<bool>().value_or(false);
    return std::nullopt;
  }

  std::optional<InputError> string(const std::string& key, std::string& out, bool required) {
    const toml::node* node = find(key);
    if (node == nullptr) return missing(key, required);
    if (!node->is_string()) return error_at(node, key, "expected a string");
    out = node->value<std::string>().value_or("");
    return std::nullopt;
  }

  [[nodiscard]] const toml::node* node(const std::string& key) { return find(key); }

  // The first key that nothing asked for.
  [[nodiscard]] std::optional<InputError> unknown_keys() const {
    for (const auto& [key, value] : table_) {
      if (!used_.contains(std::string(key.str()))) {
        return error_at(&value, std::string(key.str()), "unknown key");
      }
    }
    return std::nullopt;
  }

 private:
  const toml::node* find(const std::string& key) {
    used_.insert(key);
    return table_.get(key);
  }
  [[nodiscard]] std::optional<InputError> missing(const std::string& key, bool required) const {
    if (!required) return std::nullopt;
    InputError error{file_, table_.source().begin.line, 0, prefix_ + key,
                     "required key is missing"};
    return error;
  }

  const toml::table& table_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> used_;
};

// Early return of a located error; a function cannot return from its caller.
#define FLYSHIFT_TRY(expression) /* NOLINT(cppcoreguidelines-macro-usage) */ \
  if (auto problem = (expression); problem) {                                \
    return *std::move(problem);                                              \
  }

std::optional<InputError> read_driver(TableReader& r, model::ScriptedDriverParameters& d) {
  FLYSHIFT_TRY(r.number("tvo", d.tvo, false, 0.0, 1.0));
  FLYSHIFT_TRY(r.number("upshift_rpm", d.upshift_rpm, false, 1000.0, 8000.0));
  FLYSHIFT_TRY(r.number("downshift_rpm", d.downshift_rpm, false, 500.0, 6000.0));
  FLYSHIFT_TRY(r.integer("min_gear", d.min_gear, false, 1, model::kGearCount));
  FLYSHIFT_TRY(r.integer("max_gear", d.max_gear, false, 1, model::kGearCount));
  FLYSHIFT_TRY(r.boolean("lift_pedal_during_shift", d.lift_pedal_during_shift));
  FLYSHIFT_TRY(
      r.number("clutch_closed_capacity_nm", d.clutch_closed_capacity_nm, false, 0.0, 2000.0));
  FLYSHIFT_TRY(r.number("clutch_release_s", d.clutch_release_s, false, 1e-3, 10.0));
  FLYSHIFT_TRY(r.number("clutch_open_s", d.clutch_open_s, false, 0.0, 10.0));
  FLYSHIFT_TRY(r.number("clutch_engage_s", d.clutch_engage_s, false, 1e-3, 10.0));
  FLYSHIFT_TRY(r.number("shift_dwell_s", d.shift_dwell_s, false, 0.0, 60.0));
  if (d.downshift_rpm >= d.upshift_rpm) {
    return r.error_at(r.node("downshift_rpm"), "downshift_rpm", "must be below upshift_rpm");
  }
  if (d.min_gear > d.max_gear) {
    return r.error_at(r.node("min_gear"), "min_gear", "must not exceed max_gear");
  }
  return r.unknown_keys();
}

std::optional<InputError> read_input_row(TableReader& r, InputSample& s) {
  FLYSHIFT_TRY(r.number("t_s", s.t_s, true, 0.0, 1e6));
  FLYSHIFT_TRY(r.number("tvo", s.tvo, true, 0.0, 1.0));
  FLYSHIFT_TRY(r.number("clutch_capacity_nm", s.clutch_capacity_nm, true, 0.0, 2000.0));
  FLYSHIFT_TRY(r.integer("gear", s.gear, true, 0, model::kGearCount));
  std::string mode = "none";
  FLYSHIFT_TRY(r.string("intervention", mode, false));
  if (mode == "none") {
    s.intervention = model::InterventionMode::none;
  } else if (mode == "limit") {
    s.intervention = model::InterventionMode::limit;
  } else if (mode == "set") {
    s.intervention = model::InterventionMode::set;
  } else {
    return r.error_at(r.node("intervention"), "intervention",
                      "'" + mode + "' is not one of none, limit, set");
  }
  FLYSHIFT_TRY(r.number("intervention_torque_nm", s.intervention_torque_nm, false, -500.0, 1000.0));
  FLYSHIFT_TRY(r.boolean("fast_path", s.fast_path));
  return r.unknown_keys();
}

std::optional<InputError> read_driver_input_row(TableReader& r, DriverInputSample& s) {
  FLYSHIFT_TRY(r.number("t_s", s.t_s, true, 0.0, 1e6));
  FLYSHIFT_TRY(r.number("tvo", s.tvo, true, 0.0, 1.0));
  FLYSHIFT_TRY(r.string("selector", s.selector, false));
  if (s.selector != "P" && s.selector != "R" && s.selector != "N" && s.selector != "D" &&
      s.selector != "M") {
    return r.error_at(r.node("selector"), "selector",
                      "'" + s.selector + "' is not one of P R N D M");
  }
  FLYSHIFT_TRY(r.boolean("kickdown", s.kickdown));
  FLYSHIFT_TRY(r.number("brake_bar", s.brake_bar, false, 0.0, 200.0));
  FLYSHIFT_TRY(r.boolean("paddle_up", s.paddle_up));
  FLYSHIFT_TRY(r.boolean("paddle_down", s.paddle_down));
  return r.unknown_keys();
}

std::optional<InputError> read_tcu(TableReader& r, TcuSettings& t, const std::string& file) {
  FLYSHIFT_TRY(r.string("strategy", t.strategy, false));
  if (t.strategy != "max_power" && t.strategy != "min_slip" && t.strategy != "comfort") {
    return r.error_at(r.node("strategy"), "strategy",
                      "'" + t.strategy + "' is not one of max_power, min_slip, comfort");
  }
  FLYSHIFT_TRY(r.string("schedule", t.schedule, false));
  if (t.schedule != "rpm_rule" && t.schedule != "speed_maps") {
    return r.error_at(r.node("schedule"), "schedule",
                      "'" + t.schedule + "' is not rpm_rule or speed_maps");
  }
  FLYSHIFT_TRY(r.integer("max_gear", t.max_gear, false, 1, model::kGearCount));
  FLYSHIFT_TRY(r.boolean("compare_baseline", t.compare_baseline));
  if (const toml::node* node = r.node("calibration"); node != nullptr) {
    if (!node->is_table()) return r.error_at(node, "calibration", "expected a table");
    for (const auto& [key, value] : *node->as_table()) {
      const std::optional<double> number = value.value<double>();
      if (!number || !std::isfinite(*number)) {
        return InputError{file, value.source().begin.line, value.source().begin.column,
                          "tcu.calibration." + std::string(key.str()), "expected a finite number"};
      }
      t.calibration.push_back({std::string(key.str()), *number, value.source().begin.line});
    }
  }
  return r.unknown_keys();
}

Result<Scenario> read_scenario(const toml::table& root, const std::string& file) {
  Scenario scenario;
  scenario.source_file = file;
  TableReader top(root, "", file);

  const toml::node* scenario_node = top.node("scenario");
  if (scenario_node == nullptr || !scenario_node->is_table()) {
    return InputError{file, 1, 0, "scenario", "a [scenario] table is required"};
  }
  TableReader s(*scenario_node->as_table(), "scenario.", file);
  FLYSHIFT_TRY(s.string("name", scenario.name, true));
  FLYSHIFT_TRY(s.string("description", scenario.description, false));
  FLYSHIFT_TRY(s.string("config", scenario.config, true));
  if (scenario.config != "fat" && scenario.config != "mt") {
    return s.error_at(s.node("config"), "config", "'" + scenario.config + "' is not fat or mt");
  }
  FLYSHIFT_TRY(s.number("v0_kmh", scenario.v0_kmh, true, 0.0, 250.0));
  FLYSHIFT_TRY(s.integer("gear0", scenario.gear0, true, 0, model::kGearCount));
  FLYSHIFT_TRY(s.number("slope", scenario.slope, false, -1.0, 1.0));
  FLYSHIFT_TRY(s.number("dt_s", scenario.dt_s, false, 1e-6, 1e-2));
  FLYSHIFT_TRY(s.number("output_interval_s", scenario.output_interval_s, false, 1e-6, 10.0));
  FLYSHIFT_TRY(s.number("t_end_s", scenario.t_end_s, true, 1e-3, 3600.0));
  double stop_at_kmh = 0.0;
  FLYSHIFT_TRY(s.number("stop_at_kmh", stop_at_kmh, false, 0.0, 300.0));
  if (s.node("stop_at_kmh") != nullptr) scenario.stop_at_kmh = stop_at_kmh;
  FLYSHIFT_TRY(s.boolean("ideal_actuators", scenario.ideal_actuators));
  FLYSHIFT_TRY(s.unknown_keys());

  if (const toml::node* driver_node = top.node("driver"); driver_node != nullptr) {
    if (!driver_node->is_table()) return top.error_at(driver_node, "driver", "expected a table");
    TableReader d(*driver_node->as_table(), "driver.", file);
    model::ScriptedDriverParameters parameters;
    FLYSHIFT_TRY(read_driver(d, parameters));
    scenario.driver = parameters;
  }
  if (const toml::node* inputs_node = top.node("inputs"); inputs_node != nullptr) {
    const toml::array* rows = inputs_node->as_array();
    if (rows == nullptr || !rows->is_array_of_tables()) {
      return top.error_at(inputs_node, "inputs", "expected [[inputs]] rows");
    }
    for (const toml::node& row : *rows) {
      TableReader r(*row.as_table(), "inputs.", file);
      InputSample sample;
      FLYSHIFT_TRY(read_input_row(r, sample));
      scenario.inputs.push_back(sample);
    }
    if (auto problem = validate_inputs(scenario.inputs, file); problem) {
      // Point at the offending row of the file.
      const std::size_t index = problem->line - 1;
      problem->line = (*rows)[index].source().begin.line;
      return *problem;
    }
  }
  if (const toml::node* tcu_node = top.node("tcu"); tcu_node != nullptr) {
    if (!tcu_node->is_table()) return top.error_at(tcu_node, "tcu", "expected a table");
    TableReader t(*tcu_node->as_table(), "tcu.", file);
    TcuSettings settings;
    FLYSHIFT_TRY(read_tcu(t, settings, file));
    scenario.tcu = settings;
  }
  if (const toml::node* rows_node = top.node("driver_inputs"); rows_node != nullptr) {
    const toml::array* rows = rows_node->as_array();
    if (rows == nullptr || !rows->is_array_of_tables()) {
      return top.error_at(rows_node, "driver_inputs", "expected [[driver_inputs]] rows");
    }
    for (const toml::node& row : *rows) {
      TableReader r(*row.as_table(), "driver_inputs.", file);
      DriverInputSample sample;
      FLYSHIFT_TRY(read_driver_input_row(r, sample));
      if (!scenario.driver_inputs.empty() && !(sample.t_s > scenario.driver_inputs.back().t_s)) {
        return r.error_at(r.node("t_s"), "t_s", "rows must be in increasing time");
      }
      scenario.driver_inputs.push_back(sample);
    }
  }
  if (const toml::node* rows_node = top.node("road"); rows_node != nullptr) {
    const toml::array* rows = rows_node->as_array();
    if (rows == nullptr || !rows->is_array_of_tables()) {
      return top.error_at(rows_node, "road", "expected [[road]] rows (t_s, slope)");
    }
    for (const toml::node& row : *rows) {
      TableReader r(*row.as_table(), "road.", file);
      Scenario::SlopeChange change;
      FLYSHIFT_TRY(r.number("t_s", change.t_s, true, 0.0, 1e6));
      FLYSHIFT_TRY(r.number("slope", change.slope, true, -1.0, 1.0));
      FLYSHIFT_TRY(r.unknown_keys());
      if (!scenario.slope_profile.empty() && !(change.t_s > scenario.slope_profile.back().t_s)) {
        return r.error_at(r.node("t_s"), "t_s", "rows must be in increasing time");
      }
      scenario.slope_profile.push_back(change);
    }
  }
  if (const toml::node* parameters_node = top.node("parameters"); parameters_node != nullptr) {
    if (!parameters_node->is_table()) {
      return top.error_at(parameters_node, "parameters", "expected a table");
    }
    model::PlantConfiguration probe;
    for (const auto& [key, value] : *parameters_node->as_table()) {
      const std::string name(key.str());
      const std::optional<double> number = value.value<double>();
      if (!number || !std::isfinite(*number)) {
        return top.error_at(&value, "parameters." + name, "expected a finite number");
      }
      if (!apply_parameter(probe, name, *number)) {
        return top.error_at(&value, "parameters." + name, "unknown parameter");
      }
      scenario.parameters.push_back({name, *number, value.source().begin.line});
    }
  }
  FLYSHIFT_TRY(top.unknown_keys());
  if (scenario.driver && !scenario.inputs.empty()) {
    return InputError{file, 1, 0, "driver", "give either a [driver] or [[inputs]] rows, not both"};
  }
  if (!scenario.driver_inputs.empty() && (scenario.driver || !scenario.inputs.empty())) {
    return InputError{file, 1, 0, "driver_inputs",
                      "[[driver_inputs]] (closed loop) goes with neither [driver] nor [[inputs]]"};
  }
  return scenario;
}

#undef FLYSHIFT_TRY

}  // namespace

Result<Scenario> load_scenario(const std::string& path) {
  try {
    const toml::table root = toml::parse_file(path);
    return read_scenario(root, path);
  } catch (const toml::parse_error& error) {
    const auto& where = error.source().begin;
    std::string reason(error.description());
    if (where.line == 0) reason = "cannot read the file: " + reason;
    return InputError{path, where.line, where.column, "", reason};
  }
}

std::optional<InputError> validate_inputs(const std::vector<InputSample>& inputs,
                                          const std::string& file) {
  // Errors carry the 1-based row index in `line`; callers map it to a file line.
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const InputSample& s = inputs[i];
    const std::size_t row = i + 1;
    if (!std::isfinite(s.t_s) || s.t_s < 0.0)
      return InputError{file, row, 0, "t_s", "time must be >= 0"};
    if (i > 0 && !(s.t_s > inputs[i - 1].t_s)) {
      return InputError{file, row, 0, "t_s", "time does not increase (it must grow row by row)"};
    }
    if (!(s.tvo >= 0.0 && s.tvo <= 1.0))
      return InputError{file, row, 0, "tvo", "throttle must be within [0, 1]"};
    if (!(s.clutch_capacity_nm >= 0.0) || !std::isfinite(s.clutch_capacity_nm)) {
      return InputError{file, row, 0, "clutch_capacity_nm", "capacity must be a number >= 0"};
    }
    if (s.gear < 0 || s.gear > model::kGearCount) {
      return InputError{file, row, 0, "gear", "gear must be 0 (neutral) to 5"};
    }
    if (!std::isfinite(s.intervention_torque_nm)) {
      return InputError{file, row, 0, "intervention_torque_nm", "not a finite number"};
    }
  }
  return std::nullopt;
}

}  // namespace flyshift::scenario
