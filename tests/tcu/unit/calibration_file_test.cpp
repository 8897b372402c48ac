// Calibration files of flyshift-tcu: the shipped default is the firmware's default
// calibration field by field; every kind of bad input is refused with its line and column.
#include "flyshift/tcu_linux/calibration_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "flyshift/firmware/calibration_table.hpp"

namespace {

namespace firmware = flyshift::firmware;
namespace tcu_linux = flyshift::tcu_linux;
using Calibration = firmware::Calibration<double>;

tcu_linux::CalibrationResult parse(const std::string& text) {
  return tcu_linux::parse_calibration(text, "cal.toml");
}

// The error of a file that must be refused (a test failure otherwise).
tcu_linux::CalibrationFileError error_of(const std::string& text) {
  const tcu_linux::CalibrationResult result = parse(text);
  if (const auto* error = std::get_if<tcu_linux::CalibrationFileError>(&result)) return *error;
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

Calibration calibration_of(const std::string& text) {
  const tcu_linux::CalibrationResult result = parse(text);
  if (const auto* error = std::get_if<tcu_linux::CalibrationFileError>(&result)) {
    ADD_FAILURE() << error->message();
    return {};
  }
  return std::get<tcu_linux::LoadedCalibration>(result).calibration;
}

// Every member of Calibration<double>, compared exactly: the scalars of the parameter table
// (which the file format follows by itself) and the rest by name. A member outside the
// table makes the size check fail: add it to the file format (calibration_file.cpp),
// default.toml and here.
void expect_same(const Calibration& actual, const Calibration& expected) {
  constexpr std::size_t kOutsideTheTable = 520;  // bool, enums, int, arrays (and padding)
  static_assert(
      sizeof(Calibration) ==
          kOutsideTheTable + sizeof(double) * firmware::kCalibrationParameters<double>.size(),
      "Calibration has a member outside the parameter table that this test does not "
      "know: teach calibration_file.cpp, default.toml and this test");
  for (const auto& p : firmware::kCalibrationParameters<double>) {
    EXPECT_EQ(actual.*p.member, expected.*p.member) << p.name;
  }
  EXPECT_EQ(actual.has_planetary, expected.has_planetary);
  EXPECT_EQ(actual.gear_ratios, expected.gear_ratios);
  EXPECT_EQ(actual.schedule_mode, expected.schedule_mode);
  EXPECT_EQ(actual.pedal_breakpoints, expected.pedal_breakpoints);
  EXPECT_EQ(actual.upshift_kmh, expected.upshift_kmh);
  EXPECT_EQ(actual.downshift_kmh, expected.downshift_kmh);
  EXPECT_EQ(actual.max_auto_gear, expected.max_auto_gear);
  EXPECT_EQ(actual.strategy, expected.strategy);
  EXPECT_EQ(actual.clutch_curve_capacity_nm, expected.clutch_curve_capacity_nm);
  EXPECT_EQ(actual.clutch_curve_position_pct, expected.clutch_curve_position_pct);
}

TEST(CalibrationFile, DefaultFileIsTheFirmwareDefaultCalibration) {
  const tcu_linux::CalibrationResult result =
      tcu_linux::load_calibration_file(FLYSHIFT_TCU_DEFAULT_CALIBRATION);
  ASSERT_TRUE(std::holds_alternative<tcu_linux::LoadedCalibration>(result))
      << std::get<tcu_linux::CalibrationFileError>(result).message();
  expect_same(std::get<tcu_linux::LoadedCalibration>(result).calibration, Calibration{});
}

TEST(CalibrationFile, DefaultFileSpellsOutEveryKey) {
  std::ifstream in(FLYSHIFT_TCU_DEFAULT_CALIBRATION);
  std::set<std::string> present;
  for (std::string line; std::getline(in, line);) {
    const std::size_t start = line.find_first_not_of(' ');
    const std::size_t equals = line.find(" =");
    if (start != std::string::npos && line[start] != '#' && equals != std::string::npos)
      present.insert(line.substr(start, equals - start));
  }
  std::string missing;
  for (const std::string& key : tcu_linux::calibration_keys()) {
    if (!present.contains(key)) missing += " " + key;
  }
  EXPECT_TRUE(missing.empty()) << "default.toml lacks (add each with its firmware default):"
                               << missing;
}

TEST(CalibrationFile, KeysAreTheParameterTableAndTheStructuredMembersOnce) {
  const std::vector<std::string> keys = tcu_linux::calibration_keys();
  const std::set<std::string> unique(keys.begin(), keys.end());
  EXPECT_EQ(unique.size(), keys.size());
  EXPECT_EQ(keys.size(), firmware::kCalibrationParameters<double>.size() + 10);
  for (const char* key : {"strategy", "schedule", "max_auto_gear", "has_planetary", "gear_ratios",
                          "upshift_kmh", "clutch_curve_position_pct"}) {
    EXPECT_TRUE(unique.contains(key)) << key;
  }
}

TEST(CalibrationFile, EmptyFileIsTheDefaults) {
  const tcu_linux::CalibrationResult result = parse("# nothing\n");
  ASSERT_TRUE(std::holds_alternative<tcu_linux::LoadedCalibration>(result));
  EXPECT_EQ(std::get<tcu_linux::LoadedCalibration>(result).keys_set, 0U);
  expect_same(std::get<tcu_linux::LoadedCalibration>(result).calibration, Calibration{});
}

TEST(CalibrationFile, EveryKindOfValueIsRead) {
  const Calibration c = calibration_of(R"(
mass_kg = 1350                      # an integer is a number too
J_f_kg_m2 = 0.75
strategy = "comfort"
schedule = "rpm_rule"
max_auto_gear = 4
has_planetary = true
gear_ratios = [3.6, 2.1, 1.4, 1.0, 0.8]
pedal_breakpoints = [0.0, 0.2, 0.5, 0.8, 1.0]
upshift_kmh = [[20, 25, 33, 39, 45], [29, 36, 49, 63, 71], [43, 53, 73, 96, 111], [56, 69, 96, 131, 151]]
clutch_curve_capacity_nm = [0, 4, 31, 151, 301, 420]
clutch_curve_position_pct = [100, 61, 56, 41, 21, 0]
)");
  EXPECT_EQ(c.mass_kg, 1350.0);
  EXPECT_EQ(c.J_f_kg_m2, 0.75);
  EXPECT_EQ(c.strategy, firmware::ShiftStrategy::comfort);
  EXPECT_EQ(c.schedule_mode, firmware::ScheduleMode::rpm_rule);
  EXPECT_EQ(c.max_auto_gear, 4);
  EXPECT_EQ(c.gear_ratios[4], 0.8);
  EXPECT_EQ(c.pedal_breakpoints[1], 0.2);
  EXPECT_EQ(c.upshift_kmh[3][4], 151.0);
  EXPECT_EQ(c.clutch_curve_capacity_nm[5], 420.0);
  EXPECT_EQ(c.clutch_curve_position_pct[1], 61.0);
  EXPECT_EQ(c.downshift_kmh, Calibration{}.downshift_kmh);  // not given: the default
}

TEST(CalibrationFile, EveryStrategyAndScheduleName) {
  for (const auto strategy :
       {firmware::ShiftStrategy::max_power, firmware::ShiftStrategy::min_slip,
        firmware::ShiftStrategy::comfort, firmware::ShiftStrategy::amt_baseline}) {
    const std::string name(tcu_linux::strategy_name(strategy));
    EXPECT_EQ(calibration_of("strategy = \"" + name + "\"\n").strategy, strategy) << name;
  }
  for (const auto mode : {firmware::ScheduleMode::rpm_rule, firmware::ScheduleMode::speed_maps}) {
    const std::string name(tcu_linux::schedule_name(mode));
    EXPECT_EQ(calibration_of("schedule = \"" + name + "\"\n").schedule_mode, mode) << name;
  }
}

TEST(CalibrationFile, UnknownKeyIsLocatedWithASuggestion) {
  const auto e = error_of("mass_kg = 1200\n  J_f_kgm2 = 0.5\n");
  EXPECT_EQ(e.message(),
            "cal.toml:2:3: 'J_f_kgm2': unknown calibration key (did you mean 'J_f_kg_m2'?)");
  EXPECT_EQ(error_of("colour = \"red\"\n").message(),
            "cal.toml:1:1: 'colour': unknown calibration key");
}

TEST(CalibrationFile, TablesAreNotPartOfTheFormat) {
  const auto e = error_of("mass_kg = 1200\n[car]\nmass_kg = 1300\n");
  EXPECT_EQ(e.key, "car");
  EXPECT_EQ(e.line, 2U);
  EXPECT_NE(e.reason.find("unknown calibration key"), std::string::npos) << e.reason;
}

TEST(CalibrationFile, WrongTypesAreLocatedAtTheValue) {
  EXPECT_EQ(error_of("mass_kg = \"heavy\"\n").message(),
            "cal.toml:1:11: 'mass_kg': expected a number, not a string");
  EXPECT_EQ(error_of("\nmass_kg = true\n").message(),
            "cal.toml:2:11: 'mass_kg': expected a number, not a boolean");
  EXPECT_EQ(error_of("has_planetary = 1\n").message(),
            "cal.toml:1:17: 'has_planetary': expected true or false, not an integer");
  EXPECT_EQ(error_of("max_auto_gear = 4.0\n").message(),
            "cal.toml:1:17: 'max_auto_gear': expected an integer 1..5, not a floating-point "
            "number");
  EXPECT_EQ(error_of("strategy = 2\n").message(),
            "cal.toml:1:12: 'strategy': expected one of max_power, min_slip, comfort, "
            "amt_baseline, not an integer");
  EXPECT_EQ(error_of("gear_ratios = 3.9\n").message(),
            "cal.toml:1:15: 'gear_ratios': expected an array of 5 numbers, not a floating-point "
            "number");
}

TEST(CalibrationFile, UnknownNamesOfChoices) {
  EXPECT_EQ(error_of("strategy = \"fast\"\n").message(),
            "cal.toml:1:12: 'strategy': 'fast' is not one of max_power, min_slip, comfort, "
            "amt_baseline");
  EXPECT_EQ(error_of("schedule = \"maps\"\n").message(),
            "cal.toml:1:12: 'schedule': 'maps' is not one of rpm_rule, speed_maps");
}

TEST(CalibrationFile, ValuesOutsideTheTableLimitsAreRefusedWithThem) {
  EXPECT_EQ(error_of("clutch_hold_capacity_nm = 900.0\n").message(),
            "cal.toml:1:27: 'clutch_hold_capacity_nm': 900 out of range [50, 800] N m "
            "(capacity held in Drive (Table 1: 400))");
  EXPECT_EQ(error_of("max_auto_gear = 6\n").message(),
            "cal.toml:1:17: 'max_auto_gear': 6 out of range [1, 5]");
  EXPECT_EQ(error_of("k_f_n_m_s2 = nan\n").message(),
            "cal.toml:1:14: 'k_f_n_m_s2': not a finite number");
  EXPECT_EQ(error_of("mass_kg = inf\n").message(), "cal.toml:1:11: 'mass_kg': not a finite number");
}

TEST(CalibrationFile, EveryParameterIsCheckedAgainstItsLimits) {
  for (const auto& p : firmware::kCalibrationParameters<double>) {
    const std::string name(p.name);
    for (const double outside : {p.minimum - 0.01 * std::abs(p.minimum) - 1e-6,
                                 p.maximum + 0.01 * std::abs(p.maximum) + 1e-6}) {
      std::array<char, 64> value{};
      std::snprintf(value.data(), value.size(), "%.17g", outside);
      const auto e = error_of(name + " = " + value.data() + "\n");
      EXPECT_EQ(e.key, name);
      EXPECT_EQ(e.line, 1U);
      EXPECT_EQ(e.column, name.size() + 4);
      EXPECT_NE(e.reason.find("out of range"), std::string::npos) << e.message();
    }
    // The limits themselves are inside (the TCU's cross checks may still refuse a
    // combination, but not for the limit).
    for (const double inside : {p.minimum, p.maximum}) {
      std::array<char, 64> value{};
      std::snprintf(value.data(), value.size(), "%.17g", inside);
      const tcu_linux::CalibrationResult result = parse(name + " = " + value.data() + "\n");
      if (const auto* e = std::get_if<tcu_linux::CalibrationFileError>(&result)) {
        EXPECT_EQ(e->reason.find("out of range ["), std::string::npos) << e->message();
      }
    }
  }
}

TEST(CalibrationFile, ArrayShapesAndElementsAreLocated) {
  EXPECT_EQ(error_of("gear_ratios = [3.9, 2.2, 1.4, 1.0]\n").message(),
            "cal.toml:1:15: 'gear_ratios': expected 5 numbers, got 4");
  EXPECT_EQ(error_of("gear_ratios = [3.9, 2.2, \"x\", 1.0, 0.7]\n").message(),
            "cal.toml:1:26: 'gear_ratios[2]': expected a number, not a string");
  EXPECT_EQ(error_of("clutch_curve_capacity_nm = [0, 3, 30, 150, 300, nan]\n").message(),
            "cal.toml:1:49: 'clutch_curve_capacity_nm[5]': not a finite number");
  EXPECT_EQ(error_of("upshift_kmh = [[15, 20, 28, 35, 40]]\n").message(),
            "cal.toml:1:15: 'upshift_kmh': expected 4 rows (one per gear pair) of 5 numbers, got "
            "1 rows");
  EXPECT_EQ(error_of("downshift_kmh = [\n  [8, 10, 14, 20, 28],\n  [20, 24, 32, 45],\n"
                     "  [32, 38, 50, 70, 85],\n  [42, 50, 68, 95, 115],\n]\n")
                .message(),
            "cal.toml:3:3: 'downshift_kmh[1]': expected 5 numbers, got 4");
  EXPECT_EQ(error_of("downshift_kmh = [\n  [8, 10, 14, 20, 28],\n  [20, 24, 32, 45, true],\n"
                     "  [32, 38, 50, 70, 85],\n  [42, 50, 68, 95, 115],\n]\n")
                .message(),
            "cal.toml:3:20: 'downshift_kmh[1][4]': expected a number, not a boolean");
  EXPECT_EQ(error_of("pedal_breakpoints = { a = 1 }\n").message(),
            "cal.toml:1:21: 'pedal_breakpoints': expected an array of 5 numbers, not a table");
}

TEST(CalibrationFile, TomlSyntaxErrorsAreLocated) {
  const auto e = error_of("mass_kg = 1200\nJ_f_kg_m2 = = 0.5\n");
  EXPECT_EQ(e.line, 2U);
  EXPECT_GT(e.column, 0U);
  EXPECT_TRUE(e.key.empty());
  EXPECT_EQ(e.message().rfind("cal.toml:2:", 0), 0U) << e.message();

  const auto duplicate = error_of("mass_kg = 1200\nmass_kg = 1300\n");
  EXPECT_EQ(duplicate.line, 2U) << duplicate.message();
}

TEST(CalibrationFile, TheFirstProblemInFileOrderIsReported) {
  // toml++ keeps keys sorted; the report follows the file.
  const auto e = error_of("zeta = 1\nalpha = 2\n");
  EXPECT_EQ(e.key, "zeta");
  EXPECT_EQ(e.line, 1U);
}

TEST(CalibrationFile, TheTcusOwnCheckIsReportedAtTheOffendingKey) {
  // Each value within its limits, the pair inconsistent: firmware::validate() refuses it.
  EXPECT_EQ(error_of("upshift_rpm = 2000\ndownshift_rpm = 2500\n").message(),
            "cal.toml:2:1: 'downshift_rpm': rejected by the TCU's calibration check (inverted "
            "hysteresis): must be below upshift_rpm");
  EXPECT_EQ(error_of("mass_kg = 1200\ngear_ratios = [3.9, 2.2, 2.4, 1.0, 0.7]\n").message(),
            "cal.toml:2:1: 'gear_ratios': rejected by the TCU's calibration check (map not "
            "monotonic): ratios must fall gear by gear");
  EXPECT_EQ(error_of("clutch_curve_position_pct = [100, 60, 65, 40, 20, 0]\n").message(),
            "cal.toml:1:1: 'clutch_curve': rejected by the TCU's calibration check (curve not "
            "monotonic): capacity must rise as the release position falls");
  // A problem between a given key and a default one is located at the given key.
  EXPECT_EQ(error_of("\nstall_protect_rpm = 1500\n").message(),
            "cal.toml:2:1: 'stall_protect_rpm': rejected by the TCU's calibration check "
            "(inconsistent): must be below launch_engage_rpm");
  EXPECT_EQ(error_of("\nlaunch_engage_rpm = 800\n").message(),
            "cal.toml: 'stall_protect_rpm': rejected by the TCU's calibration check "
            "(inconsistent): must be below launch_engage_rpm (not set in this file: its firmware "
            "default conflicts with the file)");
  // A planetary with alpha_s = 0 is inconsistent.
  EXPECT_EQ(error_of("alpha_s = 0.0\n").key, "alpha_p/alpha_s");
  // Without the planetary it is not.
  EXPECT_EQ(calibration_of("has_planetary = false\nalpha_s = 0.0\nalpha_p = 0.0\n").alpha_s, 0.0);
}

TEST(CalibrationFile, AFormattedCalibrationReadsBackBitForBit) {
  Calibration c{};
  c.J_l_kg_m2 = 9.0775510204081627;  // more digits than the default has
  c.alpha_p = 4.0 / 3.5;
  c.k_f_n_m_s2 = 1.0 / 3.0 * 1e-3;
  c.mass_kg = 1234.0;  // an integral value is written as a float
  c.has_planetary = false;
  c.strategy = firmware::ShiftStrategy::min_slip;
  c.schedule_mode = firmware::ScheduleMode::rpm_rule;
  c.max_auto_gear = 3;
  c.upshift_kmh[2][3] = 96.125;
  const std::string text = tcu_linux::format_calibration(c);
  const tcu_linux::CalibrationResult result = parse(text);
  ASSERT_TRUE(std::holds_alternative<tcu_linux::LoadedCalibration>(result))
      << std::get<tcu_linux::CalibrationFileError>(result).message() << "\n"
      << text;
  EXPECT_EQ(std::get<tcu_linux::LoadedCalibration>(result).keys_set,
            tcu_linux::calibration_keys().size());
  expect_same(std::get<tcu_linux::LoadedCalibration>(result).calibration, c);
  EXPECT_NE(text.find("mass_kg = 1234.0  # kg: vehicle mass (Table 1)\n"), std::string::npos)
      << text;
}

class CalibrationFileOnDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("flyshift-tcu-calibration-" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(CalibrationFileOnDisk, MissingOrUnreadableFile) {
  const std::string missing = (dir_ / "missing.toml").string();
  const tcu_linux::CalibrationResult result = tcu_linux::load_calibration_file(missing);
  ASSERT_TRUE(std::holds_alternative<tcu_linux::CalibrationFileError>(result));
  EXPECT_EQ(std::get<tcu_linux::CalibrationFileError>(result).message(),
            missing + ": cannot read the file (No such file or directory)");

  const tcu_linux::CalibrationResult directory = tcu_linux::load_calibration_file(dir_.string());
  ASSERT_TRUE(std::holds_alternative<tcu_linux::CalibrationFileError>(directory));
  EXPECT_NE(std::get<tcu_linux::CalibrationFileError>(directory).reason.find("cannot read"),
            std::string::npos);
}

TEST_F(CalibrationFileOnDisk, ErrorsNameThePath) {
  const std::string path = (dir_ / "bad.toml").string();
  std::ofstream(path) << "# line 1\nmass_kg = 10\n";
  const tcu_linux::CalibrationResult result = tcu_linux::load_calibration_file(path);
  ASSERT_TRUE(std::holds_alternative<tcu_linux::CalibrationFileError>(result));
  EXPECT_EQ(std::get<tcu_linux::CalibrationFileError>(result).message().rfind(
                path + ":2:11: 'mass_kg': 10 out of range", 0),
            0U);
}

}  // namespace
