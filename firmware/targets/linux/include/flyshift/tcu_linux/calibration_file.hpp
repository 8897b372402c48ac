// The TCU's calibration as a TOML file: one top-level key per calibration member, named as
// in firmware::Calibration (the scalars as in kCalibrationParameters, with their units in
// the names), plus
//   strategy        "max_power" | "min_slip" | "comfort" | "amt_baseline"
//   schedule        "rpm_rule" | "speed_maps"                 (Calibration::schedule_mode)
//   max_auto_gear   integer 1..5
//   has_planetary   true | false
//   gear_ratios, pedal_breakpoints                          arrays of 5 numbers
//   upshift_kmh, downshift_kmh                              4 rows of 5 numbers
//   clutch_curve_capacity_nm, clutch_curve_position_pct     arrays of 6 numbers
// A key the file leaves out keeps the firmware default. Unknown keys, wrong types, wrong
// array shapes, numbers that are not finite and scalars outside the parameter table's limits
// are errors located at their key or element (`FILE:LINE:COLUMN: 'key': reason`); the
// complete calibration then goes through firmware::validate(), the TCU's own start-up check,
// whose verdict is reported at the offending key when the file sets it.
//
// Host code for the Linux target: it allocates and may use exceptions internally; it is
// used once at start-up, never while stepping.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "flyshift/firmware/calibration.hpp"

namespace flyshift::tcu_linux {

struct CalibrationFileError {
  std::string file;
  std::size_t line = 0;    // 1-based; 0 when the problem has no line (e.g. unreadable file)
  std::size_t column = 0;  // 1-based; 0 when unknown
  std::string key;         // the key, with [row][column] for an array element; may be empty
  std::string reason;

  // FILE:LINE:COLUMN: 'key': reason (the parts that are known).
  [[nodiscard]] std::string message() const;
};

struct LoadedCalibration {
  firmware::Calibration<double> calibration{};
  std::size_t keys_set = 0;  // keys the file gave; the others are firmware defaults
};

using CalibrationResult = std::variant<LoadedCalibration, CalibrationFileError>;

// Reads and checks a calibration file.
[[nodiscard]] CalibrationResult load_calibration_file(const std::string& path);

// The same for TOML text; `source_name` stands for the file in messages.
[[nodiscard]] CalibrationResult parse_calibration(std::string_view text,
                                                  const std::string& source_name);

// A complete calibration file for `calibration`: every key, numbers with 17 significant
// digits, so that reading it back gives the same doubles bit for bit.
[[nodiscard]] std::string format_calibration(const firmware::Calibration<double>& calibration);

// Every key a calibration file may hold, in the order of the Calibration struct's groups.
[[nodiscard]] std::vector<std::string> calibration_keys();

// The names of the strategy and schedule values, as the file spells them.
[[nodiscard]] std::string_view strategy_name(firmware::ShiftStrategy strategy);
[[nodiscard]] std::string_view schedule_name(firmware::ScheduleMode mode);

}  // namespace flyshift::tcu_linux
