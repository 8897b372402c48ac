// Input tables as CSV: a header naming the columns, then one row per time point.
#include <charconv>
#include <fstream>
#include <string_view>

#include "flyshift/scenario/scenario.hpp"

namespace flyshift::scenario {

namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view field = line.substr(start, comma - start);
    while (!field.empty() && (field.front() == ' ' || field.front() == '\t'))
      field.remove_prefix(1);
    while (!field.empty() &&
           (field.back() == ' ' || field.back() == '\t' || field.back() == '\r')) {
      field.remove_suffix(1);
    }
    fields.push_back(field);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool parse_number(std::string_view text, double& out) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

enum class Column {
  t_s,
  tvo,
  clutch_capacity_nm,
  gear,
  intervention,
  intervention_torque_nm,
  fast_path
};

}  // namespace

Result<std::vector<InputSample>> load_inputs_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InputError{path, 0, 0, "", "cannot open the file"};
  std::string line;
  std::size_t line_number = 0;
  std::vector<Column> columns;
  std::vector<InputSample> samples;
  std::vector<std::size_t> sample_lines;
  while (std::getline(in, line)) {
    ++line_number;
    if (line_number == 1 && line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // UTF-8 BOM
    if (line.find('\0') != std::string::npos) {
      return InputError{path, line_number, 0, "", "binary data (NUL byte) in a text table"};
    }
    const std::string_view trimmed(line);
    if (trimmed.empty() || trimmed == "\r" || trimmed.front() == '#') continue;
    const std::vector<std::string_view> fields = split_fields(trimmed);
    if (columns.empty()) {
      bool seen[7] = {};
      for (std::string_view name : fields) {
        Column column{};
        if (name == "t_s")
          column = Column::t_s;
        else if (name == "tvo")
          column = Column::tvo;
        else if (name == "clutch_capacity_nm")
          column = Column::clutch_capacity_nm;
        else if (name == "gear")
          column = Column::gear;
        else if (name == "intervention")
          column = Column::intervention;
        else if (name == "intervention_torque_nm")
          column = Column::intervention_torque_nm;
        else if (name == "fast_path")
          column = Column::fast_path;
        else
          return InputError{path, line_number, 0, std::string(name), "unknown column"};
        const auto index = static_cast<std::size_t>(column);
        if (seen[index])
          return InputError{path, line_number, 0, std::string(name), "column given twice"};
        seen[index] = true;
        columns.push_back(column);
      }
      for (const char* required : {"t_s", "tvo", "clutch_capacity_nm", "gear"}) {
        bool found = false;
        for (std::string_view name : fields)
          found = found || name == required;
        if (!found) return InputError{path, line_number, 0, required, "required column is missing"};
      }
      continue;
    }
    if (fields.size() != columns.size()) {
      return InputError{path, line_number, 0, "",
                        "expected " + std::to_string(columns.size()) + " fields, found " +
                            std::to_string(fields.size())};
    }
    InputSample sample;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view field = fields[i];
      double number = 0.0;
      const auto column_error = [&](const char* name, const std::string& reason) {
        return InputError{path, line_number, i + 1, name,
                          reason + " (got '" + std::string(field) + "')"};
      };
      switch (columns[i]) {
        case Column::t_s:
          if (!parse_number(field, sample.t_s)) return column_error("t_s", "not a number");
          break;
        case Column::tvo:
          if (!parse_number(field, sample.tvo)) return column_error("tvo", "not a number");
          break;
        case Column::clutch_capacity_nm:
          if (!parse_number(field, sample.clutch_capacity_nm)) {
            return column_error("clutch_capacity_nm", "not a number");
          }
          break;
        case Column::gear:
          if (!parse_number(field, number) ||
              number != static_cast<double>(static_cast<int>(number))) {
            return column_error("gear", "not an integer gear");
          }
          sample.gear = static_cast<int>(number);
          break;
        case Column::intervention:
          if (field == "none")
            sample.intervention = model::InterventionMode::none;
          else if (field == "limit")
            sample.intervention = model::InterventionMode::limit;
          else if (field == "set")
            sample.intervention = model::InterventionMode::set;
          else
            return column_error("intervention", "not one of none, limit, set");
          break;
        case Column::intervention_torque_nm:
          if (!parse_number(field, sample.intervention_torque_nm)) {
            return column_error("intervention_torque_nm", "not a number");
          }
          break;
        case Column::fast_path:
          if (field == "0" || field == "false")
            sample.fast_path = false;
          else if (field == "1" || field == "true")
            sample.fast_path = true;
          else
            return column_error("fast_path", "not 0/1/true/false");
          break;
      }
    }
    samples.push_back(sample);
    sample_lines.push_back(line_number);
  }
  if (in.bad()) return InputError{path, line_number, 0, "", "read error"};
  if (columns.empty()) return InputError{path, 0, 0, "", "empty file: no header row"};
  if (samples.empty()) return InputError{path, line_number, 0, "", "no data rows"};
  if (auto problem = validate_inputs(samples, path); problem) {
    problem->line = sample_lines[problem->line - 1];
    return *problem;
  }
  return samples;
}

}  // namespace flyshift::scenario
