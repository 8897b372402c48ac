// The safety monitor (safety_monitor.hpp) as a specification: the reaction table of its header,
// one row per input, each input alone spoiled on a car where everything else is good: the
// operating mode, the FaultReport flags (those and only those), the active code (the DBC's
// TCU_Faults.ActiveFaultCode value, taken from the generated enum) and the count. Then every
// pair of rows: the mode of the more severe row (SafeState > Init > LimpHome > Degraded >
// Normal), the flags of both, the code of the more severe entry and the counts added. The
// severity order is written out here from the header's list (FaultBit), not read from it, so
// that a reordered enum or code table fails.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/safety_monitor.hpp"

namespace flyshift::firmware {
namespace {

using Code = can::TCU_Faults::ActiveFaultCodeValue;

// The one call of evaluate_safety in this file: it is always_inline, so every call site is a copy
// of its branches, and the header's branch coverage would count each copy apart.
[[gnu::noinline]] MonitorOutputs evaluate(const MonitorInputs& in) {
  return evaluate_safety(in);
}

constexpr std::uint16_t code_value(Code code) {
  return static_cast<std::uint16_t>(code);
}

// Every message received once and in time, every sensor valid and plausible, the calibration
// valid, no fault reported: the car in which each row below spoils one thing.
constexpr MonitorInputs all_good() {
  MonitorInputs in{};
  in.calibration_valid = true;
  in.sequencer_safe_state = false;
  in.shift_aborted = false;
  in.all_received_once = true;
  in.engine_data_ok = true;
  in.engine_status_ok = true;
  in.engine_degraded = false;
  in.clutch_status_ok = true;
  in.gear_status_ok = true;
  in.output_speed_ok = true;
  in.primary_speed_ok = true;
  in.flywheel_speed_ok = true;
  in.speeds_plausible = true;
  in.output_speed_plausible = true;
  in.driver_controls_ok = true;
  in.selector_plausible = true;
  in.clutch_fault = false;
  in.gear_fault = false;
  in.gear_engage_timeout = false;
  in.observer_fault = false;
  in.ecu_e2e_errors = false;
  in.step_timing_fault = false;
  return in;
}

// A new input or flag must get its row and its comparison here: the sizes of the two structs
// as this test knows them (22 bools; 11 bools, a uint16 code and a uint8 count).
static_assert(sizeof(MonitorInputs) == 22, "a MonitorInputs field without a row in kRows");
static_assert(sizeof(FaultReport) == 16, "a FaultReport member the tests do not compare");

// The FaultReport flags by name (the DBC's TCU_Faults.Fault* bits).
constexpr std::array<std::pair<bool FaultReport::*, const char*>, 11> kFlags{{
    {&FaultReport::ecu_comms, "ecu_comms"},
    {&FaultReport::clutch_comms, "clutch_comms"},
    {&FaultReport::gear_comms, "gear_comms"},
    {&FaultReport::speed_sensors, "speed_sensors"},
    {&FaultReport::driver_comms, "driver_comms"},
    {&FaultReport::clutch_actuator, "clutch_actuator"},
    {&FaultReport::gear_actuator, "gear_actuator"},
    {&FaultReport::shift_timeout, "shift_timeout"},
    {&FaultReport::calibration, "calibration"},
    {&FaultReport::observer, "observer"},
    {&FaultReport::step_timing, "step_timing"},
}};

// The set flags as a readable list ("" when none), so that a failure names them.
std::string flags_of(const FaultReport& report) {
  std::string names;
  for (const auto& [flag, name] : kFlags) {
    if (report.*flag) names += names.empty() ? name : std::string{" "} + name;
  }
  return names;
}

void expect_report(const MonitorOutputs& out, OperatingMode mode, const FaultReport& expected,
                   const std::string& what) {
  EXPECT_STREQ(operating_mode_name(out.mode), operating_mode_name(mode)) << what;
  EXPECT_EQ(flags_of(out.faults), flags_of(expected)) << what;
  EXPECT_EQ(out.faults.active_code, expected.active_code) << what;
  EXPECT_EQ(out.faults.count, expected.count) << what;
}

// Mode precedence, most severe last: SafeState > Init > LimpHome > Degraded > Normal. Not the
// enum's values (the contract's: Init is 0, LimpHome 3).
constexpr int precedence(OperatingMode mode) {
  switch (mode) {
    case OperatingMode::normal:
      return 0;
    case OperatingMode::degraded:
      return 1;
    case OperatingMode::limp_home:
      return 2;
    case OperatingMode::init:
      return 3;
    case OperatingMode::safe_state:
      return 4;
  }
  return -1;
}

// The entries in the order of severity the header lists them (0 most severe): the first
// present entry gives the active code. Conditions that only decide the mode are no entry.
constexpr int kNoEntry = 100;

struct Row {
  const char* input;  // what is bad
  void (*spoil)(MonitorInputs&);
  OperatingMode mode;
  FaultReport report;  // the flags, the active code and the count of this row alone
  int severity;
};

const std::array<Row, 22> kRows{{
    {"calibration invalid",
     [](MonitorInputs& in) { in.calibration_valid = false; },
     OperatingMode::safe_state,
     {.calibration = true, .active_code = code_value(Code::CalibrationInvalid), .count = 1},
     0},
    // The sequencer's latched safe state (a shift abort that could not recover) has no flag of
    // its own: the abort that led there sets shift_timeout (shift_aborted, row below).
    {"sequencer in safe state",
     [](MonitorInputs& in) { in.sequencer_safe_state = true; },
     OperatingMode::safe_state,
     {.active_code = code_value(Code::ShiftTimeout), .count = 1},
     1},
    // E2E rejections alone only give the code: no flag, no mode (the loss they cause does).
    {"ECU E2E errors",
     [](MonitorInputs& in) { in.ecu_e2e_errors = true; },
     OperatingMode::normal,
     {.active_code = code_value(Code::EcuE2E), .count = 1},
     2},
    {"engine data lost",
     [](MonitorInputs& in) { in.engine_data_ok = false; },
     OperatingMode::limp_home,
     {.ecu_comms = true, .active_code = code_value(Code::EcuMessageLost), .count = 1},
     3},
    {"clutch status lost",
     [](MonitorInputs& in) { in.clutch_status_ok = false; },
     OperatingMode::limp_home,
     {.clutch_comms = true, .active_code = code_value(Code::ClutchMessageLost), .count = 1},
     4},
    {"clutch actuator fault",
     [](MonitorInputs& in) { in.clutch_fault = true; },
     OperatingMode::limp_home,
     {.clutch_actuator = true, .active_code = code_value(Code::ClutchActuatorFault), .count = 1},
     5},
    {"gear status lost",
     [](MonitorInputs& in) { in.gear_status_ok = false; },
     OperatingMode::limp_home,
     {.gear_comms = true, .active_code = code_value(Code::GearMessageLost), .count = 1},
     6},
    // A phase timeout is a gear fault (MonitorInputs::gear_fault: "reported by the actuator, or
    // a phase timeout"; MonitorAssembly sets both): one entry, the timeout's code.
    {"gear engage timeout",
     [](MonitorInputs& in) {
       in.gear_fault = true;
       in.gear_engage_timeout = true;
     },
     OperatingMode::limp_home,
     {.gear_actuator = true, .active_code = code_value(Code::GearEngageTimeout), .count = 1},
     7},
    {"gear actuator fault reported",
     [](MonitorInputs& in) { in.gear_fault = true; },
     OperatingMode::limp_home,
     {.gear_actuator = true, .active_code = code_value(Code::GearActuatorFault), .count = 1},
     8},
    {"output speed lost",
     [](MonitorInputs& in) { in.output_speed_ok = false; },
     OperatingMode::limp_home,
     {.speed_sensors = true, .active_code = code_value(Code::OutputSpeedLost), .count = 1},
     9},
    {"output speed implausible",
     [](MonitorInputs& in) { in.output_speed_plausible = false; },
     OperatingMode::limp_home,
     {.speed_sensors = true, .active_code = code_value(Code::SpeedPlausibility), .count = 1},
     10},
    {"engine status lost",
     [](MonitorInputs& in) { in.engine_status_ok = false; },
     OperatingMode::degraded,
     {.ecu_comms = true, .active_code = code_value(Code::EcuMessageLost), .count = 1},
     11},
    // The last shift aborted and recovered: reported, shifting goes on.
    {"shift aborted",
     [](MonitorInputs& in) { in.shift_aborted = true; },
     OperatingMode::normal,
     {.shift_timeout = true, .active_code = code_value(Code::ShiftTimeout), .count = 1},
     12},
    {"primary speed lost",
     [](MonitorInputs& in) { in.primary_speed_ok = false; },
     OperatingMode::degraded,
     {.speed_sensors = true, .active_code = code_value(Code::PrimarySpeedLost), .count = 1},
     13},
    {"flywheel speed lost",
     [](MonitorInputs& in) { in.flywheel_speed_ok = false; },
     OperatingMode::degraded,
     {.speed_sensors = true, .active_code = code_value(Code::FlywheelSpeedLost), .count = 1},
     14},
    {"primary or flywheel speed implausible",
     [](MonitorInputs& in) { in.speeds_plausible = false; },
     OperatingMode::degraded,
     {.speed_sensors = true, .active_code = code_value(Code::SpeedPlausibility), .count = 1},
     15},
    {"driver controls lost",
     [](MonitorInputs& in) { in.driver_controls_ok = false; },
     OperatingMode::degraded,
     {.driver_comms = true, .active_code = code_value(Code::DriverControlsLost), .count = 1},
     16},
    {"selector implausible",
     [](MonitorInputs& in) { in.selector_plausible = false; },
     OperatingMode::degraded,
     {.driver_comms = true, .active_code = code_value(Code::DriverControlsLost), .count = 1},
     17},
    // The observer's and the step's faults are reported; neither is needed to shift.
    {"observer diverged",
     [](MonitorInputs& in) { in.observer_fault = true; },
     OperatingMode::normal,
     {.observer = true, .active_code = code_value(Code::ObserverDivergence), .count = 1},
     18},
    {"step timing",
     [](MonitorInputs& in) { in.step_timing_fault = true; },
     OperatingMode::normal,
     {.step_timing = true, .active_code = code_value(Code::StepTiming), .count = 1},
     19},
    // Mode-only conditions: no entry, no flag, no code. The ECU's own degradation is the ECU's
    // finding, not ours; Init is no fault.
    {"engine reports Degraded",
     [](MonitorInputs& in) { in.engine_degraded = true; },
     OperatingMode::degraded,
     {},
     kNoEntry},
    {"not every message received once",
     [](MonitorInputs& in) { in.all_received_once = false; },
     OperatingMode::init,
     {},
     kNoEntry},
}};

MonitorInputs spoiled(std::initializer_list<const Row*> rows) {
  MonitorInputs in = all_good();
  for (const Row* row : rows)
    row->spoil(in);
  return in;
}

TEST(SafetyMonitor, AllGoodIsNormalWithNoFault) {
  expect_report(evaluate(all_good()), OperatingMode::normal, FaultReport{}, "all good");
  // The evaluation is constexpr (it runs every step): usable at compile time.
  static_assert(evaluate_safety(all_good()).mode == OperatingMode::normal);
}

TEST(SafetyMonitor, EachInputAloneGivesItsModeItsFlagsItsCodeAndOneEntry) {
  for (const Row& row : kRows) {
    expect_report(evaluate(spoiled({&row})), row.mode, row.report, row.input);
  }
}

// The DBC's codes that the table does not use are the other controllers' E2E faults (the TCU
// codes those as messages lost) and None; every other code is some row's.
TEST(SafetyMonitor, EveryTcuFaultCodeOfTheDbcIsSomeRowsCode) {
  for (const Code code :
       {Code::EcuMessageLost, Code::EcuE2E, Code::ClutchMessageLost, Code::ClutchActuatorFault,
        Code::GearMessageLost, Code::GearActuatorFault, Code::GearEngageTimeout,
        Code::PrimarySpeedLost, Code::OutputSpeedLost, Code::FlywheelSpeedLost,
        Code::SpeedPlausibility, Code::DriverControlsLost, Code::ShiftTimeout,
        Code::CalibrationInvalid, Code::ObserverDivergence, Code::StepTiming}) {
    bool found = false;
    for (const Row& row : kRows)
      found = found || row.report.active_code == code_value(code);
    EXPECT_TRUE(found) << code_value(code);
  }
}

// Every pair of rows: the more severe mode, both rows' flags, the code of the more severe
// entry, the counts added.
TEST(SafetyMonitor, EveryPairTakesTheSevererModeAndCodeAndAddsTheCounts) {
  for (std::size_t i = 0; i < kRows.size(); ++i) {
    for (std::size_t j = i + 1; j < kRows.size(); ++j) {
      const Row& a = kRows[i];
      const Row& b = kRows[j];
      // Both gear rows set gear_fault: with the timeout, it is the timeout's one entry (below).
      if (a.severity == 7 && b.severity == 8) continue;
      const OperatingMode mode = precedence(a.mode) >= precedence(b.mode) ? a.mode : b.mode;
      FaultReport expected{};
      for (const auto& [flag, name] : kFlags)
        expected.*flag = a.report.*flag || b.report.*flag;
      expected.active_code = a.severity <= b.severity ? a.report.active_code : b.report.active_code;
      expected.count = static_cast<std::uint8_t>(a.report.count + b.report.count);
      expect_report(evaluate(spoiled({&a, &b})), mode, expected,
                    std::string{a.input} + " + " + b.input);
    }
  }
}

// Examples of the rule above, spelt out.
TEST(SafetyMonitor, ClutchMessageLostIsCodedBeforeEngineStatusLost) {
  MonitorInputs in = all_good();
  in.engine_status_ok = false;
  in.clutch_status_ok = false;
  expect_report(evaluate(in), OperatingMode::limp_home,
                {.ecu_comms = true,
                 .clutch_comms = true,
                 .active_code = code_value(Code::ClutchMessageLost),
                 .count = 2},
                "clutch status and engine status lost");
}

TEST(SafetyMonitor, EngineDataLostIsCodedBeforeClutchMessageLost) {
  MonitorInputs in = all_good();
  in.engine_data_ok = false;
  in.clutch_status_ok = false;
  expect_report(evaluate(in), OperatingMode::limp_home,
                {.ecu_comms = true,
                 .clutch_comms = true,
                 .active_code = code_value(Code::EcuMessageLost),
                 .count = 2},
                "engine data and clutch status lost");
}

TEST(SafetyMonitor, ModePrecedenceSafeStateInitLimpHomeDegradedNormal) {
  MonitorInputs in = all_good();
  in.observer_fault = true;  // Normal, reported
  EXPECT_EQ(evaluate(in).mode, OperatingMode::normal);
  in.primary_speed_ok = false;  // Degraded beats Normal
  EXPECT_EQ(evaluate(in).mode, OperatingMode::degraded);
  in.gear_status_ok = false;  // LimpHome beats Degraded
  EXPECT_EQ(evaluate(in).mode, OperatingMode::limp_home);
  in.all_received_once = false;  // Init beats LimpHome
  EXPECT_EQ(evaluate(in).mode, OperatingMode::init);
  // ... and in Init the faults found so far are reported all the same.
  EXPECT_EQ(evaluate(in).faults.active_code, code_value(Code::GearMessageLost));
  EXPECT_EQ(evaluate(in).faults.count, 3U);
  in.sequencer_safe_state = true;  // SafeState beats Init
  EXPECT_EQ(evaluate(in).mode, OperatingMode::safe_state);
  EXPECT_EQ(evaluate(in).faults.active_code, code_value(Code::ShiftTimeout));
}

// Everything bad at once: SafeState, every flag, the calibration's code, and every entry
// counted once. 19, not 20: with the timeout the gear fault is the timeout's entry.
TEST(SafetyMonitor, CalibrationInvalidIsCodedBeforeEverything) {
  MonitorInputs in = all_good();
  for (const Row& row : kRows)
    row.spoil(in);
  const MonitorOutputs out = evaluate(in);
  FaultReport expected{};
  for (const auto& [flag, name] : kFlags)
    expected.*flag = true;
  expected.active_code = code_value(Code::CalibrationInvalid);
  expected.count = 19;
  expect_report(out, OperatingMode::safe_state, expected, "everything bad");
}

// From everything bad, the most severe entry repaired one at a time: the code is each time the
// next entry's in the header's order, and the count falls by one.
TEST(SafetyMonitor, SeverityLadderFromEverythingBad) {
  std::array<const Row*, kRows.size()> by_severity{};
  std::size_t entries = 0;
  for (const Row& row : kRows) {
    // Without the timeout row: its gear_fault would be the next row's (see the pair test).
    if (row.severity != kNoEntry && row.severity != 7) by_severity[entries++] = &row;
  }
  ASSERT_EQ(entries, 19U);
  for (std::size_t first = 0; first < entries; ++first) {
    MonitorInputs in = all_good();
    for (std::size_t k = first; k < entries; ++k)
      by_severity[k]->spoil(in);
    const FaultReport faults = evaluate(in).faults;
    // The rows are listed in order of severity; the ladder relies on it.
    ASSERT_EQ(by_severity[first]->severity, static_cast<int>(first + (first >= 7 ? 1 : 0)));
    EXPECT_EQ(faults.active_code, by_severity[first]->report.active_code)
        << "most severe: " << by_severity[first]->input;
    EXPECT_EQ(faults.count, entries - first) << "most severe: " << by_severity[first]->input;
  }
}

// The gear actuator, as MonitorAssembly drives it: a fault it reports, a phase timeout (which also
// sets gear_fault), or both: LimpHome and the gear_actuator flag each time, one entry, the
// timeout's code when there is a timeout.
TEST(SafetyMonitor, GearPhaseTimeoutIsOneGearFaultEntryWithItsOwnCode) {
  MonitorInputs in = all_good();
  in.gear_fault = true;
  expect_report(
      evaluate(in), OperatingMode::limp_home,
      {.gear_actuator = true, .active_code = code_value(Code::GearActuatorFault), .count = 1},
      "gear fault reported");
  in.gear_engage_timeout = true;
  expect_report(
      evaluate(in), OperatingMode::limp_home,
      {.gear_actuator = true, .active_code = code_value(Code::GearEngageTimeout), .count = 1},
      "gear fault with the engage timeout");
  // A more severe entry still comes first; the timeout counts once.
  in.clutch_fault = true;
  expect_report(evaluate(in), OperatingMode::limp_home,
                {.clutch_actuator = true,
                 .gear_actuator = true,
                 .active_code = code_value(Code::ClutchActuatorFault),
                 .count = 2},
                "clutch fault and gear engage timeout");
}

// A gear engage timeout is a gear fault by itself (LimpHome, the gear actuator flagged), not
// only when the caller also sets gear_fault (as MonitorAssembly does).
TEST(SafetyMonitor, GearEngageTimeoutAloneIsAGearFault) {
  MonitorInputs in = all_good();
  in.gear_engage_timeout = true;
  expect_report(
      evaluate(in), OperatingMode::limp_home,
      {.gear_actuator = true, .active_code = code_value(Code::GearEngageTimeout), .count = 1},
      "gear engage timeout alone");
}

// ECU_EngineData lost through E2E rejections, as MonitorAssembly reports it (the E2E input
// only while the message is lost): the E2E code names why; LimpHome and the ECU flag as for any
// loss of the message; two entries.
TEST(SafetyMonitor, EngineDataLostThroughE2eErrorsIsCodedEcuE2e) {
  MonitorInputs in = all_good();
  in.engine_data_ok = false;
  in.ecu_e2e_errors = true;
  expect_report(evaluate(in), OperatingMode::limp_home,
                {.ecu_comms = true, .active_code = code_value(Code::EcuE2E), .count = 2},
                "engine data lost through E2E errors");
  in.ecu_e2e_errors = false;  // lost without E2E errors: a message lost
  EXPECT_EQ(evaluate(in).faults.active_code, code_value(Code::EcuMessageLost));
}

TEST(SafetyMonitor, OperatingModeNamesAreTheDbcValueTableNames) {
  EXPECT_STREQ(operating_mode_name(OperatingMode::init), "Init");
  EXPECT_STREQ(operating_mode_name(OperatingMode::normal), "Normal");
  EXPECT_STREQ(operating_mode_name(OperatingMode::degraded), "Degraded");
  EXPECT_STREQ(operating_mode_name(OperatingMode::limp_home), "LimpHome");
  EXPECT_STREQ(operating_mode_name(OperatingMode::safe_state), "SafeState");
  // A value outside the table (a corrupted byte) is named, not undefined.
  EXPECT_STREQ(operating_mode_name(static_cast<OperatingMode>(5)), "?");
}

}  // namespace
}  // namespace flyshift::firmware
