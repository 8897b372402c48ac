#include "flyshift/tcu_linux/calibration_file.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "flyshift/firmware/calibration_table.hpp"

namespace flyshift::tcu_linux {

std::string CalibrationFileError::message() const {
  std::string text = file;
  if (line > 0) {
    text += ':' + std::to_string(line);
    if (column > 0) text += ':' + std::to_string(column);
  }
  text += ": ";
  if (!key.empty()) text += "'" + key + "': ";
  text += reason;
  return text;
}

std::string_view strategy_name(firmware::ShiftStrategy strategy) {
  switch (strategy) {
    case firmware::ShiftStrategy::max_power:
      return "max_power";
    case firmware::ShiftStrategy::min_slip:
      return "min_slip";
    case firmware::ShiftStrategy::comfort:
      return "comfort";
    case firmware::ShiftStrategy::amt_baseline:
      return "amt_baseline";
  }
  return "?";
}

std::string_view schedule_name(firmware::ScheduleMode mode) {
  switch (mode) {
    case firmware::ScheduleMode::speed_maps:
      return "speed_maps";
    case firmware::ScheduleMode::rpm_rule:
      return "rpm_rule";
  }
  return "?";
}

namespace {

using Calibration = firmware::Calibration<double>;
using Error = std::optional<CalibrationFileError>;

constexpr std::array kStrategies = {
    firmware::ShiftStrategy::max_power, firmware::ShiftStrategy::min_slip,
    firmware::ShiftStrategy::comfort, firmware::ShiftStrategy::amt_baseline};
constexpr std::array kSchedules = {firmware::ScheduleMode::rpm_rule,
                                   firmware::ScheduleMode::speed_maps};

// The keys beside the scalar parameter table.
constexpr std::array<std::string_view, 10> kOtherKeys = {"has_planetary",
                                                         "gear_ratios",
                                                         "schedule",
                                                         "pedal_breakpoints",
                                                         "upshift_kmh",
                                                         "downshift_kmh",
                                                         "max_auto_gear",
                                                         "strategy",
                                                         "clutch_curve_capacity_nm",
                                                         "clutch_curve_position_pct"};

std::string format_number(double value) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.10g", value);
  return text.data();
}

std::string describe(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time:
      return "a date or time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

// Edit distance, for "did you mean" on an unknown key.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitution = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitution});
      diagonal = above;
    }
  }
  return row[b.size()];
}

struct Location {
  std::size_t line = 0;
  std::size_t column = 0;
};

Location location_of(const toml::source_region& region) {
  return {region.begin.line, region.begin.column};
}

class Loader {
 public:
  explicit Loader(std::string file) : file_(std::move(file)) {}

  [[nodiscard]] CalibrationFileError error(Location where, std::string key,
                                           std::string reason) const {
    return {file_, where.line, where.column, std::move(key), std::move(reason)};
  }
  [[nodiscard]] CalibrationFileError error(const toml::node& node, std::string key,
                                           std::string reason) const {
    return error(location_of(node.source()), std::move(key), std::move(reason));
  }

  Error apply(const toml::key& key, const toml::node& node, Calibration& c) {
    const std::string name(key.str());
    locations_[name] = location_of(key.source());
    for (const auto& parameter : firmware::kCalibrationParameters<double>) {
      if (parameter.name == name) return scalar(parameter, node, c.*parameter.member);
    }
    if (name == "has_planetary") {
      if (!node.is_boolean())
        return error(node, name, "expected true or false, not " + describe(node));
      c.has_planetary = node.value<bool>().value_or(true);
      return std::nullopt;
    }
    if (name == "max_auto_gear") {
      if (!node.is_integer())
        return error(node, name, "expected an integer 1..5, not " + describe(node));
      const std::int64_t gear = node.value<std::int64_t>().value_or(0);
      if (gear < 1 || gear > firmware::kGearCount) {
        return error(node, name, std::to_string(gear) + " out of range [1, 5]");
      }
      c.max_auto_gear = static_cast<int>(gear);
      return std::nullopt;
    }
    if (name == "strategy") return choice(node, name, kStrategies, strategy_name, c.strategy);
    if (name == "schedule") return choice(node, name, kSchedules, schedule_name, c.schedule_mode);
    if (name == "gear_ratios") return numbers(node, name, c.gear_ratios);
    if (name == "pedal_breakpoints") return numbers(node, name, c.pedal_breakpoints);
    if (name == "clutch_curve_capacity_nm") return numbers(node, name, c.clutch_curve_capacity_nm);
    if (name == "clutch_curve_position_pct") {
      return numbers(node, name, c.clutch_curve_position_pct);
    }
    if (name == "upshift_kmh") return map(node, name, c.upshift_kmh);
    if (name == "downshift_kmh") return map(node, name, c.downshift_kmh);
    return error(location_of(key.source()), name, unknown_key_reason(name));
  }

  // Where the file sets the parameter the firmware's check named ("a/b": either; a prefix
  // such as "clutch_curve" matches its arrays).
  [[nodiscard]] std::optional<Location> find(std::string_view parameter) const {
    std::size_t start = 0;
    while (start <= parameter.size()) {
      const std::size_t slash = std::min(parameter.find('/', start), parameter.size());
      const std::string_view part = parameter.substr(start, slash - start);
      if (!part.empty()) {
        for (const auto& [key, where] : locations_) {
          if (key.starts_with(part)) return where;
        }
      }
      start = slash + 1;
    }
    return std::nullopt;
  }

  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  Error number(const toml::node& node, const std::string& key, double& out) const {
    if (!node.is_integer() && !node.is_floating_point()) {
      return error(node, key, "expected a number, not " + describe(node));
    }
    const double value = node.value<double>().value_or(0.0);
    if (!std::isfinite(value)) return error(node, key, "not a finite number");
    out = value;
    return std::nullopt;
  }

  Error scalar(const firmware::CalibrationParameter<double>& parameter, const toml::node& node,
               double& out) const {
    const std::string key(parameter.name);
    double value = 0.0;
    if (Error problem = number(node, key, value)) return problem;
    if (value < parameter.minimum || value > parameter.maximum) {
      return error(node, key,
                   format_number(value) + " out of range [" + format_number(parameter.minimum) +
                       ", " + format_number(parameter.maximum) + "] " +
                       std::string(parameter.unit) + " (" + std::string(parameter.doc) + ")");
    }
    out = value;
    return std::nullopt;
  }

  template <std::size_t N>
  Error numbers(const toml::node& node, const std::string& key, std::array<double, N>& out) const {
    const toml::array* array = node.as_array();
    if (array == nullptr) {
      return error(node, key,
                   "expected an array of " + std::to_string(N) + " numbers, not " + describe(node));
    }
    if (array->size() != N) {
      return error(
          node, key,
          "expected " + std::to_string(N) + " numbers, got " + std::to_string(array->size()));
    }
    std::array<double, N> values{};
    for (std::size_t i = 0; i < N; ++i) {
      if (Error problem = number((*array)[i], key + "[" + std::to_string(i) + "]", values[i])) {
        return problem;
      }
    }
    out = values;
    return std::nullopt;
  }

  template <std::size_t Rows, std::size_t N>
  Error map(const toml::node& node, const std::string& key,
            std::array<std::array<double, N>, Rows>& out) const {
    const std::string shape =
        std::to_string(Rows) + " rows (one per gear pair) of " + std::to_string(N) + " numbers";
    const toml::array* array = node.as_array();
    if (array == nullptr) return error(node, key, "expected " + shape + ", not " + describe(node));
    if (array->size() != Rows) {
      return error(node, key,
                   "expected " + shape + ", got " + std::to_string(array->size()) + " rows");
    }
    std::array<std::array<double, N>, Rows> values{};
    for (std::size_t row = 0; row < Rows; ++row) {
      if (Error problem =
              numbers((*array)[row], key + "[" + std::to_string(row) + "]", values[row])) {
        return problem;
      }
    }
    out = values;
    return std::nullopt;
  }

  template <typename Enum, std::size_t N>
  Error choice(const toml::node& node, const std::string& key, const std::array<Enum, N>& values,
               std::string_view (*name_of)(Enum), Enum& out) const {
    std::string allowed;
    for (const Enum value : values) {
      if (!allowed.empty()) allowed += ", ";
      allowed += name_of(value);
    }
    if (!node.is_string())
      return error(node, key, "expected one of " + allowed + ", not " + describe(node));
    const std::string text = node.value<std::string>().value_or("");
    for (const Enum value : values) {
      if (text == name_of(value)) {
        out = value;
        return std::nullopt;
      }
    }
    return error(node, key, "'" + text + "' is not one of " + allowed);
  }

  [[nodiscard]] static std::string unknown_key_reason(const std::string& name) {
    std::string best;
    std::size_t best_distance = std::max<std::size_t>(2, name.size() / 4) + 1;
    for (const std::string& candidate : calibration_keys()) {
      const std::size_t distance = edit_distance(name, candidate);
      if (distance < best_distance) {
        best = candidate;
        best_distance = distance;
      }
    }
    std::string reason = "unknown calibration key";
    if (!best.empty()) reason += " (did you mean '" + best + "'?)";
    return reason;
  }

  std::string file_;
  std::map<std::string, Location> locations_;
};

std::string_view status_name(firmware::CalibrationStatus status) {
  switch (status) {
    case firmware::CalibrationStatus::valid:
      return "valid";
    case firmware::CalibrationStatus::out_of_range:
      return "out of range";
    case firmware::CalibrationStatus::map_not_monotonic:
      return "map not monotonic";
    case firmware::CalibrationStatus::inverted_hysteresis:
      return "inverted hysteresis";
    case firmware::CalibrationStatus::curve_not_monotonic:
      return "curve not monotonic";
    case firmware::CalibrationStatus::inconsistent:
      return "inconsistent";
  }
  return "?";
}

}  // namespace

std::vector<std::string> calibration_keys() {
  std::vector<std::string> keys;
  keys.reserve(firmware::kCalibrationParameters<double>.size() + kOtherKeys.size());
  for (const auto& parameter : firmware::kCalibrationParameters<double>)
    keys.emplace_back(parameter.name);
  for (const std::string_view key : kOtherKeys)
    keys.emplace_back(key);
  return keys;
}

namespace {

// The shortest decimal that reads back as `value` (17 significant digits always do).
std::string exact(double value) {
  std::array<char, 40> text{};
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(text.data(), text.size(), "%.*g", digits, value);
    if (std::strtod(text.data(), nullptr) == value) break;
  }
  std::string number = text.data();
  // A TOML float needs a '.', an exponent, or is inf/nan (refused when read back anyway).
  if (number.find_first_of(".eEn") == std::string::npos) number += ".0";
  return number;
}

template <std::size_t N>
std::string exact(const std::array<double, N>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < N; ++i)
    text += (i == 0 ? "" : ", ") + exact(values[i]);
  return text + "]";
}

template <std::size_t Rows, std::size_t N>
std::string exact(const std::array<std::array<double, N>, Rows>& rows) {
  std::string text = "[\n";
  for (const auto& row : rows)
    text += "  " + exact(row) + ",\n";
  return text + "]";
}

}  // namespace

std::string format_calibration(const firmware::Calibration<double>& c) {
  std::string text = "# flyshift-tcu calibration: every key, numbers as exact decimal doubles.\n";
  for (const auto& parameter : firmware::kCalibrationParameters<double>) {
    text += std::string(parameter.name) + " = " + exact(c.*parameter.member) + "  # " +
            std::string(parameter.unit) + ": " + std::string(parameter.doc) + "\n";
  }
  text += "has_planetary = " + std::string(c.has_planetary ? "true" : "false") + "\n";
  text += "gear_ratios = " + exact(c.gear_ratios) + "\n";
  text += "schedule = \"" + std::string(schedule_name(c.schedule_mode)) + "\"\n";
  text += "pedal_breakpoints = " + exact(c.pedal_breakpoints) + "\n";
  text += "upshift_kmh = " + exact(c.upshift_kmh) + "\n";
  text += "downshift_kmh = " + exact(c.downshift_kmh) + "\n";
  text += "max_auto_gear = " + std::to_string(c.max_auto_gear) + "\n";
  text += "strategy = \"" + std::string(strategy_name(c.strategy)) + "\"\n";
  text += "clutch_curve_capacity_nm = " + exact(c.clutch_curve_capacity_nm) + "\n";
  text += "clutch_curve_position_pct = " + exact(c.clutch_curve_position_pct) + "\n";
  return text;
}

CalibrationResult parse_calibration(std::string_view text, const std::string& source_name) {
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& problem) {
    const toml::source_region& where = problem.source();
    return CalibrationFileError{source_name, where.begin.line, where.begin.column, "",
                                std::string(problem.description())};
  }

  // toml++ keeps a table's keys sorted by name; report the first problem in file order.
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (const auto& [key, node] : root)
    entries.emplace_back(&key, &node);
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const toml::source_position& pa = a.first->source().begin;
    const toml::source_position& pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });

  Loader loader(source_name);
  LoadedCalibration loaded;
  for (const auto& [key, node] : entries) {
    if (Error problem = loader.apply(*key, *node, loaded.calibration)) return *problem;
    ++loaded.keys_set;
  }

  const firmware::CalibrationCheck check = firmware::validate(loaded.calibration);
  if (!check.ok()) {
    const std::optional<Location> where = loader.find(check.parameter);
    std::string reason = "rejected by the TCU's calibration check (" +
                         std::string(status_name(check.status)) + "): " + std::string(check.reason);
    if (!where) reason += " (not set in this file: its firmware default conflicts with the file)";
    const Location at = where.value_or(Location{});
    return CalibrationFileError{source_name, at.line, at.column, std::string(check.parameter),
                                reason};
  }
  return loaded;
}

CalibrationResult load_calibration_file(const std::string& path) {
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored)) {
    return CalibrationFileError{path, 0, 0, "", "cannot read the file (it is a directory)"};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error_number = errno;
    return CalibrationFileError{
        path, 0, 0, "", std::string("cannot read the file (") + std::strerror(error_number) + ")"};
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return CalibrationFileError{path, 0, 0, "", "cannot read the file"};
  return parse_calibration(text.str(), path);
}

}  // namespace flyshift::tcu_linux
