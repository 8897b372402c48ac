#include "flyshift/plant/hil/fault_spec.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <initializer_list>

#include "flyshift/can/flyshift.hpp"

namespace flyshift::plant::hil {

namespace {

struct NamedMessage {
  std::string_view name;
  std::uint32_t frame_id;
};
// The plant's messages (VehicleCanAdapter's kTransmitPhases), by DBC name.
constexpr std::array<NamedMessage, 8> kPlantMessages{{
    {can::CLU_ClutchStatus::kName, can::CLU_ClutchStatus::kFrameId},
    {can::ECU_EngineData::kName, can::ECU_EngineData::kFrameId},
    {can::SPD_PrimarySpeed::kName, can::SPD_PrimarySpeed::kFrameId},
    {can::GEA_GearStatus::kName, can::GEA_GearStatus::kFrameId},
    {can::ECU_EngineStatus::kName, can::ECU_EngineStatus::kFrameId},
    {can::SPD_OutputSpeed::kName, can::SPD_OutputSpeed::kFrameId},
    {can::SPD_FlywheelSpeed::kName, can::SPD_FlywheelSpeed::kFrameId},
    {can::DRV_DriverControls::kName, can::DRV_DriverControls::kFrameId},
}};

struct NamedKind {
  std::string_view name;
  FaultKind kind;
};
constexpr std::array<NamedKind, 15> kKinds{{
    {"drop", FaultKind::drop},
    {"delay", FaultKind::delay},
    {"freeze-counter", FaultKind::freeze_counter},
    {"corrupt-crc", FaultKind::corrupt_crc},
    {"stuck-clutch", FaultKind::stuck_clutch},
    {"ecu-ignores-torque", FaultKind::ecu_ignores_torque},
    {"stuck-sensor", FaultKind::stuck_sensor},
    {"noisy-sensor", FaultKind::noisy_sensor},
    {"out-of-range", FaultKind::out_of_range},
    {"slow-clutch", FaultKind::slow_clutch},
    {"stuck-gear", FaultKind::stuck_gear},
    {"gear-fails-to-engage", FaultKind::gear_fails_to_engage},
    {"gear-reports-two-gears", FaultKind::gear_reports_two_gears},
    {"sensor-gain", FaultKind::sensor_gain},
    {"selector-override", FaultKind::selector_override},
}};

// The messages with a raw value outside their DBC range (VehicleFaults::MessageFaults::
// out_of_range).
constexpr std::array<NamedMessage, 3> kOutOfRangeMessages{{
    {can::CLU_ClutchStatus::kName, can::CLU_ClutchStatus::kFrameId},
    {can::ECU_EngineStatus::kName, can::ECU_EngineStatus::kFrameId},
    {can::DRV_DriverControls::kName, can::DRV_DriverControls::kFrameId},
}};

struct NamedPosition {
  std::string_view name;
  int value;
};
// DRV_DriverControls.SelectorPosition: the DBC's value table, and the letters on the lever.
constexpr std::array<NamedPosition, 11> kPositions{{
    {"P", 0},
    {"R", 1},
    {"N", 2},
    {"D", 3},
    {"M", 4},
    {"Park", 0},
    {"Reverse", 1},
    {"Neutral", 2},
    {"Drive", 3},
    {"Manual", 4},
    {"NotAvailable", 7},
}};

struct NamedSensor {
  std::string_view name;
  SpeedSensor sensor;
};
constexpr std::array<NamedSensor, 4> kSensors{{
    {"engine", SpeedSensor::engine},
    {"primary", SpeedSensor::primary},
    {"output", SpeedSensor::output},
    {"flywheel", SpeedSensor::flywheel},
}};

// Concatenation by appending (GCC 12's -Wrestrict misfires on "literal" + std::string&&).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string text;
  for (const std::string_view part : parts)
    text.append(part);
  return text;
}

bool iequal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

template <typename Table>
std::string names_of(const Table& table) {
  std::string names;
  for (const auto& entry : table) {
    if (!names.empty()) names += ", ";
    names += entry.name;
  }
  return names;
}

// A field of the spec: its text and where it starts (0-based).
struct Field {
  std::string_view text;
  std::size_t offset = 0;
};

struct Failure {
  std::size_t offset;  // 0-based
  std::string reason;
};

// A non-negative decimal number ("5", "5.25") at the start of `text`; its length in `used`.
std::optional<double> leading_number(std::string_view text, std::size_t& used) {
  std::size_t i = 0;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])) != 0)
    ++i;
  const std::size_t integer_digits = i;
  std::size_t fraction_digits = 0;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])) != 0) {
      ++i;
      ++fraction_digits;
    }
    if (fraction_digits == 0) return std::nullopt;
  }
  if (integer_digits == 0) return std::nullopt;
  used = i;
  double value = 0.0;
  for (std::size_t k = 0; k < i; ++k) {
    if (text[k] == '.') continue;
    value = value * 10.0 + static_cast<double>(text[k] - '0');
  }
  return value / std::pow(10.0, static_cast<double>(fraction_digits));
}

// A time "5.6", "5.6s" or "5600ms" in nanoseconds.
std::variant<std::int64_t, Failure> parse_time(const Field& field, const char* what) {
  std::size_t used = 0;
  const std::optional<double> number = leading_number(field.text, used);
  if (!number) {
    return Failure{field.offset,
                   cat({"expected the ", what, " time in seconds (e.g. 5.6, 5.6s or 5600ms)"})};
  }
  const std::string_view unit = field.text.substr(used);
  double scale = 1e9;
  if (unit == "ms") {
    scale = 1e6;
  } else if (!unit.empty() && unit != "s") {
    return Failure{field.offset + used, cat({"unknown time unit '", unit, "' (use s or ms)"})};
  }
  const double ns = *number * scale;
  if (!(ns < 1e18)) return Failure{field.offset, cat({what, " time too large"})};
  return static_cast<std::int64_t>(std::llround(ns));
}

// A value with a mandatory unit, e.g. "20ms", "2rpm".
std::variant<double, Failure> parse_quantity(const Field& field, std::string_view unit,
                                             const char* what) {
  std::size_t used = 0;
  const std::optional<double> number = leading_number(field.text, used);
  if (!number) {
    return Failure{field.offset, cat({"expected ", what, " in ", unit, " (e.g. 20", unit, ")"})};
  }
  const std::string_view given = field.text.substr(used);
  if (given != unit) {
    return Failure{field.offset + used,
                   given.empty() ? cat({"missing unit: write ", what, " as N", unit})
                                 : cat({"unit '", given, "' where ", unit, " was expected"})};
  }
  return *number;
}

std::vector<Field> split(std::string_view text, std::size_t offset, char separator) {
  std::vector<Field> fields;
  std::size_t begin = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == separator) {
      fields.push_back({text.substr(begin, i - begin), offset + begin});
      begin = i + 1;
    }
  }
  return fields;
}

std::optional<Failure> parse_message(const Field& field, FaultSpec& spec) {
  for (const NamedMessage& message : kPlantMessages) {
    if (iequal(field.text, message.name)) {
      spec.frame_id = message.frame_id;
      return std::nullopt;
    }
  }
  const std::string names = names_of(kPlantMessages);
  return Failure{
      field.offset,
      field.text.empty()
          ? cat({"missing message name (one of: ", names, ")"})
          : cat({"'", field.text, "' is no message the plant sends (one of: ", names, ")"})};
}

std::optional<Failure> parse_sensor(const Field& field, FaultSpec& spec) {
  for (const NamedSensor& sensor : kSensors) {
    if (iequal(field.text, sensor.name)) {
      spec.sensor = sensor.sensor;
      return std::nullopt;
    }
  }
  const std::string names = names_of(kSensors);
  return Failure{field.offset, field.text.empty() ? cat({"missing sensor (one of: ", names, ")"})
                                                  : cat({"unknown sensor '", field.text,
                                                         "' (one of: ", names, ")"})};
}

std::optional<Failure> parse_out_of_range_message(const Field& field, FaultSpec& spec) {
  if (auto failure = parse_message(field, spec)) return failure;
  for (const NamedMessage& message : kOutOfRangeMessages) {
    if (message.frame_id == spec.frame_id) return std::nullopt;
  }
  const std::string names = names_of(kOutOfRangeMessages);
  return Failure{field.offset, cat({"'", field.text, "' has no raw value outside its range ",
                                    "(out-of-range takes one of: ", names, ")"})};
}

// A selector position by name or as the raw value 0..7.
std::optional<Failure> parse_position(const Field& field, FaultSpec& spec) {
  for (const NamedPosition& position : kPositions) {
    if (iequal(field.text, position.name)) {
      spec.selector_position = position.value;
      return std::nullopt;
    }
  }
  std::size_t used = 0;
  const std::optional<double> number = leading_number(field.text, used);
  if (number && used == field.text.size()) {
    if (*number > 7.0 || *number != std::floor(*number)) {
      return Failure{field.offset, "the selector position must be a whole number 0 to 7"};
    }
    spec.selector_position = static_cast<int>(*number);
    return std::nullopt;
  }
  const std::string names = names_of(kPositions);
  return Failure{
      field.offset,
      field.text.empty()
          ? cat({"missing selector position (0..7 or one of: ", names, ")"})
          : cat({"unknown selector position '", field.text, "' (0..7 or one of: ", names, ")"})};
}

// The number of ':' arguments each kind takes (after the kind), and how to read them.
std::optional<Failure> parse_arguments(const std::vector<Field>& fields, std::size_t end_offset,
                                       FaultSpec& spec) {
  const std::size_t arguments = fields.size() - 1;
  std::size_t wanted = 0;
  std::size_t optional_extra = 0;
  const char* usage = "";
  switch (spec.kind) {
    case FaultKind::drop:
    case FaultKind::freeze_counter:
    case FaultKind::corrupt_crc:
    case FaultKind::out_of_range:
      wanted = 1;
      usage = "KIND:MESSAGE";
      break;
    case FaultKind::delay:
      wanted = 2;
      usage = "delay:MESSAGE:Nms";
      break;
    case FaultKind::stuck_clutch:
      optional_extra = 1;
      usage = "stuck-clutch or stuck-clutch:silent";
      break;
    case FaultKind::ecu_ignores_torque:
      usage = "ecu-ignores-torque";
      break;
    case FaultKind::stuck_gear:
      usage = "stuck-gear";
      break;
    case FaultKind::gear_fails_to_engage:
      usage = "gear-fails-to-engage";
      break;
    case FaultKind::gear_reports_two_gears:
      usage = "gear-reports-two-gears";
      break;
    case FaultKind::slow_clutch:
      wanted = 1;
      usage = "slow-clutch:XNm/s";
      break;
    case FaultKind::sensor_gain:
      wanted = 2;
      usage = "sensor-gain:SENSOR:X%";
      break;
    case FaultKind::selector_override:
      wanted = 1;
      usage = "selector-override:POSITION";
      break;
    case FaultKind::stuck_sensor:
      wanted = 1;
      usage = "stuck-sensor:SENSOR";
      break;
    case FaultKind::noisy_sensor:
      wanted = 2;
      usage = "noisy-sensor:SENSOR:Xrpm";
      break;
  }
  if (arguments < wanted) {
    return Failure{end_offset, cat({"too few arguments (", usage, ")"})};
  }
  if (arguments > wanted + optional_extra) {
    return Failure{fields[wanted + optional_extra + 1].offset - 1,
                   cat({"too many arguments (", usage, ")"})};
  }
  switch (spec.kind) {
    case FaultKind::drop:
    case FaultKind::freeze_counter:
    case FaultKind::corrupt_crc:
      return parse_message(fields[1], spec);
    case FaultKind::delay: {
      if (auto failure = parse_message(fields[1], spec)) return failure;
      auto delay = parse_quantity(fields[2], "ms", "the delay");
      if (auto* failure = std::get_if<Failure>(&delay)) return *failure;
      const double ms = std::get<double>(delay);
      if (ms < 1.0 || ms > 10000.0 || ms != std::floor(ms)) {
        return Failure{fields[2].offset, "the delay must be a whole number of ms, 1 to 10000"};
      }
      spec.delay_ms = static_cast<std::uint32_t>(ms);
      return std::nullopt;
    }
    case FaultKind::stuck_clutch:
      if (arguments == 1) {
        if (fields[1].text != "silent") {
          return Failure{fields[1].offset, cat({"unknown option '", fields[1].text,
                                                "' (stuck-clutch takes only 'silent')"})};
        }
        spec.silent = true;
      }
      return std::nullopt;
    case FaultKind::ecu_ignores_torque:
    case FaultKind::stuck_gear:
    case FaultKind::gear_fails_to_engage:
    case FaultKind::gear_reports_two_gears:
      return std::nullopt;
    case FaultKind::out_of_range:
      return parse_out_of_range_message(fields[1], spec);
    case FaultKind::slow_clutch: {
      auto slew = parse_quantity(fields[1], "Nm/s", "the slew limit");
      if (auto* failure = std::get_if<Failure>(&slew)) return *failure;
      spec.clutch_slew_limit_nm_s = std::get<double>(slew);
      if (!(spec.clutch_slew_limit_nm_s > 0.0) || spec.clutch_slew_limit_nm_s > 100000.0) {
        return Failure{fields[1].offset, "the slew limit must be above 0 and at most 100000 Nm/s"};
      }
      return std::nullopt;
    }
    case FaultKind::sensor_gain: {
      if (auto failure = parse_sensor(fields[1], spec)) return failure;
      auto gain = parse_quantity(fields[2], "%", "the gain");
      if (auto* failure = std::get_if<Failure>(&gain)) return *failure;
      const double pct = std::get<double>(gain);
      if (!(pct > 0.0) || pct > 1000.0) {
        return Failure{fields[2].offset, "the gain must be above 0 and at most 1000 %"};
      }
      spec.gain = pct / 100.0;
      return std::nullopt;
    }
    case FaultKind::selector_override:
      return parse_position(fields[1], spec);
    case FaultKind::stuck_sensor:
      return parse_sensor(fields[1], spec);
    case FaultKind::noisy_sensor: {
      if (auto failure = parse_sensor(fields[1], spec)) return failure;
      auto noise = parse_quantity(fields[2], "rpm", "the noise");
      if (auto* failure = std::get_if<Failure>(&noise)) return *failure;
      spec.noise_rpm = std::get<double>(noise);
      if (!(spec.noise_rpm > 0.0) || spec.noise_rpm > 10000.0) {
        return Failure{fields[2].offset, "the noise must be above 0 and at most 10000 rpm"};
      }
      return std::nullopt;
    }
  }
  return std::nullopt;
}

}  // namespace

std::string_view plant_message_name(std::uint32_t frame_id) {
  for (const NamedMessage& message : kPlantMessages) {
    if (message.frame_id == frame_id) return message.name;
  }
  return {};
}

std::variant<FaultSpec, FaultSpecError> parse_fault_spec(std::string_view text) {
  FaultSpec spec;
  spec.text = std::string(text);
  const auto fail = [](const Failure& failure) {
    return FaultSpecError{failure.offset + 1, failure.reason};
  };
  if (text.empty()) return fail({0, "empty fault spec"});
  const std::size_t at = text.find('@');
  const std::string_view fault = text.substr(0, at);
  const std::vector<Field> fields = split(fault, 0, ':');
  const Field& kind = fields.front();
  bool known = false;
  for (const NamedKind& entry : kKinds) {
    if (iequal(kind.text, entry.name)) {
      spec.kind = entry.kind;
      known = true;
    }
  }
  if (!known) {
    const std::string names = names_of(kKinds);
    return fail({0, kind.text.empty()
                        ? cat({"missing fault kind (one of: ", names, ")"})
                        : cat({"unknown fault kind '", kind.text, "' (one of: ", names, ")"})});
  }
  if (auto failure = parse_arguments(fields, fault.size(), spec)) return fail(*failure);
  if (at == std::string_view::npos) return spec;

  const std::string_view when = text.substr(at + 1);
  const std::size_t when_offset = at + 1;
  if (when.find('@') != std::string_view::npos) {
    return fail({when_offset + when.find('@'), "a second '@'"});
  }
  const std::size_t dash = when.find('-');
  const Field start{when.substr(0, dash), when_offset};
  auto start_ns = parse_time(start, "start");
  if (auto* failure = std::get_if<Failure>(&start_ns)) return fail(*failure);
  spec.start_ns = std::get<std::int64_t>(start_ns);
  if (dash != std::string_view::npos) {
    const Field end{when.substr(dash + 1), when_offset + dash + 1};
    auto end_ns = parse_time(end, "end");
    if (auto* failure = std::get_if<Failure>(&end_ns)) return fail(*failure);
    if (std::get<std::int64_t>(end_ns) <= spec.start_ns) {
      return fail({end.offset, "the end time must be after the start time"});
    }
    spec.end_ns = std::get<std::int64_t>(end_ns);
  }
  return spec;
}

std::string format_fault_spec_error(std::string_view text, const FaultSpecError& error) {
  const std::string column = std::to_string(error.column);
  const std::string pad(error.column > 0 ? error.column - 1 : 0, ' ');
  return cat({"--fault '", text, "': column ", column, ": ", error.reason, "\n    ", text, "\n    ",
              pad, "^"});
}

bool FaultTimeline::active(const FaultSpec& spec, std::int64_t now_ns) const {
  return spec.start_ns <= now_ns && (!spec.end_ns || now_ns < *spec.end_ns);
}

VehicleFaults FaultTimeline::faults_at(std::int64_t now_ns) const {
  VehicleFaults faults;
  for (const FaultSpec& spec : specs_) {
    if (!active(spec, now_ns)) continue;
    switch (spec.kind) {
      case FaultKind::drop:
        faults.messages[spec.frame_id].drop = true;
        break;
      case FaultKind::delay: {
        std::uint32_t& delay = faults.messages[spec.frame_id].delay_ms;
        delay = std::max(delay, spec.delay_ms);
        break;
      }
      case FaultKind::freeze_counter:
        faults.messages[spec.frame_id].freeze_alive_counter = true;
        break;
      case FaultKind::corrupt_crc:
        faults.messages[spec.frame_id].corrupt_crc = true;
        break;
      case FaultKind::out_of_range:
        faults.messages[spec.frame_id].out_of_range = true;
        break;
      case FaultKind::slow_clutch: {
        double& slew = faults.clutch_slew_limit_nm_s;
        slew =
            slew > 0.0 ? std::min(slew, spec.clutch_slew_limit_nm_s) : spec.clutch_slew_limit_nm_s;
        break;
      }
      case FaultKind::stuck_gear:
        faults.gear_stuck = true;
        break;
      case FaultKind::gear_fails_to_engage:
        faults.gear_fails_to_engage = true;
        break;
      case FaultKind::gear_reports_two_gears:
        faults.gear_reports_two_gears = true;
        break;
      case FaultKind::sensor_gain:
        faults.speed_sensor(spec.sensor).gain *= spec.gain;
        break;
      case FaultKind::selector_override:
        faults.selector_override = spec.selector_position;
        break;
      case FaultKind::stuck_clutch:
        faults.clutch_stuck = true;
        faults.clutch_stuck_reported = faults.clutch_stuck_reported && !spec.silent;
        break;
      case FaultKind::ecu_ignores_torque:
        faults.ecu_ignores_torque_requests = true;
        break;
      case FaultKind::stuck_sensor:
        faults.speed_sensor(spec.sensor).stuck = true;
        break;
      case FaultKind::noisy_sensor: {
        double& noise = faults.speed_sensor(spec.sensor).noise_rpm;
        noise = std::max(noise, spec.noise_rpm);
        break;
      }
    }
  }
  return faults;
}

bool FaultTimeline::changes_at(std::int64_t now_ns) {
  std::vector<bool> now(specs_.size());
  for (std::size_t k = 0; k < specs_.size(); ++k)
    now[k] = active(specs_[k], now_ns);
  const bool changed = last_active_.empty() ? std::find(now.begin(), now.end(), true) != now.end()
                                            : now != last_active_;
  last_active_ = std::move(now);
  return changed;
}

}  // namespace flyshift::plant::hil
