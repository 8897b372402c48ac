// The --fault grammar of flyshift-plant: what each spec means, and where a bad one is wrong.
#include <gtest/gtest.h>

#include <string>
#include <variant>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/plant/hil/fault_spec.hpp"

namespace flyshift::plant::hil {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

FaultSpec parsed(const std::string& text) {
  auto result = parse_fault_spec(text);
  if (const auto* error = std::get_if<FaultSpecError>(&result)) {
    ADD_FAILURE() << format_fault_spec_error(text, *error);
    return {};
  }
  return std::get<FaultSpec>(result);
}

FaultSpecError error_of(const std::string& text) {
  auto result = parse_fault_spec(text);
  if (std::holds_alternative<FaultSpec>(result)) {
    ADD_FAILURE() << "'" << text << "' was accepted";
    return {};
  }
  return std::get<FaultSpecError>(result);
}

TEST(FaultSpec, TheBriefsExamples) {
  const FaultSpec drop = parsed("drop:ECU_EngineData@5.6");
  EXPECT_EQ(drop.kind, FaultKind::drop);
  EXPECT_EQ(drop.frame_id, can::ECU_EngineData::kFrameId);
  EXPECT_EQ(drop.start_ns, 5'600'000'000);
  EXPECT_FALSE(drop.end_ns.has_value());

  const FaultSpec delay = parsed("delay:SPD_OutputSpeed:20ms@3");
  EXPECT_EQ(delay.kind, FaultKind::delay);
  EXPECT_EQ(delay.frame_id, can::SPD_OutputSpeed::kFrameId);
  EXPECT_EQ(delay.delay_ms, 20U);
  EXPECT_EQ(delay.start_ns, 3 * kS);

  EXPECT_EQ(parsed("freeze-counter:CLU_ClutchStatus@4").kind, FaultKind::freeze_counter);
  EXPECT_EQ(parsed("corrupt-crc:GEA_GearStatus@4").frame_id, can::GEA_GearStatus::kFrameId);
  EXPECT_EQ(parsed("stuck-clutch@6").kind, FaultKind::stuck_clutch);
  EXPECT_FALSE(parsed("stuck-clutch@6").silent);
  EXPECT_TRUE(parsed("stuck-clutch:silent@6").silent);
  EXPECT_EQ(parsed("ecu-ignores-torque@0").kind, FaultKind::ecu_ignores_torque);
  const FaultSpec stuck = parsed("stuck-sensor:output@5");
  EXPECT_EQ(stuck.kind, FaultKind::stuck_sensor);
  EXPECT_EQ(stuck.sensor, SpeedSensor::output);
  const FaultSpec noisy = parsed("noisy-sensor:output:2rpm@5");
  EXPECT_EQ(noisy.kind, FaultKind::noisy_sensor);
  EXPECT_DOUBLE_EQ(noisy.noise_rpm, 2.0);
}

// The switches of the fault matrix's plant faults (VehicleFaults beyond the message faults).
TEST(FaultSpec, TheMatrixsPlantFaults) {
  const FaultSpec range = parsed("out-of-range:CLU_ClutchStatus@1.5");
  EXPECT_EQ(range.kind, FaultKind::out_of_range);
  EXPECT_EQ(range.frame_id, can::CLU_ClutchStatus::kFrameId);
  EXPECT_EQ(range.start_ns, 1'500'000'000);
  EXPECT_EQ(parsed("out-of-range:ecu_enginestatus").frame_id, can::ECU_EngineStatus::kFrameId);
  EXPECT_EQ(parsed("out-of-range:DRV_DriverControls").frame_id, can::DRV_DriverControls::kFrameId);

  const FaultSpec slow = parsed("slow-clutch:300Nm/s@0.5");
  EXPECT_EQ(slow.kind, FaultKind::slow_clutch);
  EXPECT_DOUBLE_EQ(slow.clutch_slew_limit_nm_s, 300.0);
  EXPECT_DOUBLE_EQ(parsed("slow-clutch:0.5Nm/s").clutch_slew_limit_nm_s, 0.5);

  EXPECT_EQ(parsed("stuck-gear@0.5").kind, FaultKind::stuck_gear);
  EXPECT_EQ(parsed("gear-fails-to-engage@0.5").kind, FaultKind::gear_fails_to_engage);
  EXPECT_EQ(parsed("Gear-Reports-Two-Gears@1.5").kind, FaultKind::gear_reports_two_gears);

  const FaultSpec gain = parsed("sensor-gain:output:130%@0.5");
  EXPECT_EQ(gain.kind, FaultKind::sensor_gain);
  EXPECT_EQ(gain.sensor, SpeedSensor::output);
  EXPECT_DOUBLE_EQ(gain.gain, 1.3);
  EXPECT_DOUBLE_EQ(parsed("sensor-gain:primary:80%").gain, 0.8);
  EXPECT_DOUBLE_EQ(parsed("sensor-gain:flywheel:1000%").gain, 10.0);

  const FaultSpec selector = parsed("selector-override:R@1.5");
  EXPECT_EQ(selector.kind, FaultKind::selector_override);
  EXPECT_EQ(selector.selector_position, 1);
  EXPECT_EQ(parsed("selector-override:6").selector_position, 6);  // undefined in the DBC
  EXPECT_EQ(parsed("selector-override:0").selector_position, 0);
  EXPECT_EQ(parsed("selector-override:manual").selector_position, 4);
  EXPECT_EQ(parsed("selector-override:NotAvailable").selector_position, 7);
}

// What each switch sets in VehicleFaults, alone and combined, and only while in force.
TEST(FaultTimeline, TheMatrixsPlantFaultsReachVehicleFaults) {
  FaultTimeline timeline({parsed("out-of-range:ECU_EngineStatus@1"),
                          parsed("slow-clutch:300Nm/s@1"), parsed("slow-clutch:500Nm/s@1"),
                          parsed("stuck-gear@1-2"), parsed("gear-fails-to-engage@1"),
                          parsed("gear-reports-two-gears@1"), parsed("sensor-gain:output:130%@1"),
                          parsed("sensor-gain:output:50%@1.5"), parsed("selector-override:6@1"),
                          parsed("selector-override:P@1.5")});
  const VehicleFaults before = timeline.faults_at(999'999'999);
  EXPECT_TRUE(before.messages.empty());
  EXPECT_DOUBLE_EQ(before.clutch_slew_limit_nm_s, 0.0);
  EXPECT_FALSE(before.gear_stuck);
  EXPECT_FALSE(before.gear_fails_to_engage);
  EXPECT_FALSE(before.gear_reports_two_gears);
  EXPECT_DOUBLE_EQ(before.speed_sensor(SpeedSensor::output).gain, 1.0);
  EXPECT_EQ(before.selector_override, -1);

  VehicleFaults at1 = timeline.faults_at(1 * kS);
  EXPECT_TRUE(at1.messages[can::ECU_EngineStatus::kFrameId].out_of_range);
  EXPECT_FALSE(at1.messages[can::ECU_EngineStatus::kFrameId].drop);
  EXPECT_DOUBLE_EQ(at1.clutch_slew_limit_nm_s, 300.0);  // the slower of the two
  EXPECT_TRUE(at1.gear_stuck);
  EXPECT_TRUE(at1.gear_fails_to_engage);
  EXPECT_TRUE(at1.gear_reports_two_gears);
  EXPECT_DOUBLE_EQ(at1.speed_sensor(SpeedSensor::output).gain, 1.3);
  EXPECT_DOUBLE_EQ(at1.speed_sensor(SpeedSensor::primary).gain, 1.0);
  EXPECT_EQ(at1.selector_override, 6);

  const VehicleFaults at2 = timeline.faults_at(2 * kS);
  EXPECT_FALSE(at2.gear_stuck);  // its window has ended
  EXPECT_TRUE(at2.gear_fails_to_engage);
  EXPECT_DOUBLE_EQ(at2.speed_sensor(SpeedSensor::output).gain, 1.3 * 0.5);  // gains multiply
  EXPECT_EQ(at2.selector_override, 0);                                      // the later spec
}

TEST(FaultSpec, BadMatrixSwitchesAreLocated) {
  const auto check = [](const std::string& text, std::size_t column, const std::string& words) {
    const FaultSpecError error = error_of(text);
    EXPECT_EQ(error.column, column) << text << ": " << error.reason;
    EXPECT_NE(error.reason.find(words), std::string::npos) << text << ": " << error.reason;
    // The message names the switch.
    EXPECT_NE(format_fault_spec_error(text, error).find("--fault '" + text + "'"),
              std::string::npos);
  };
  check("out-of-range", 13, "too few arguments (KIND:MESSAGE)");
  check("out-of-range:SPD_OutputSpeed", 14, "'SPD_OutputSpeed' has no raw value outside its range");
  check("out-of-range:GEA_GearStatus@1", 14, "one of: CLU_ClutchStatus, ECU_EngineStatus");
  check("out-of-range:TCU_Status", 14, "no message the plant sends");
  check("slow-clutch", 12, "too few arguments (slow-clutch:XNm/s)");
  check("slow-clutch:300", 16, "missing unit: write the slew limit as NNm/s");
  check("slow-clutch:300rpm", 16, "unit 'rpm' where Nm/s was expected");
  check("slow-clutch:0Nm/s", 13, "above 0 and at most 100000 Nm/s");
  check("slow-clutch:200000Nm/s", 13, "above 0 and at most 100000 Nm/s");
  check("slow-clutch:-5Nm/s", 13, "expected the slew limit in Nm/s");
  check("slow-clutch:300Nm/s:x", 20, "too many arguments");
  check("stuck-gear:1", 11, "too many arguments (stuck-gear)");
  check("gear-fails-to-engage:now", 21, "too many arguments (gear-fails-to-engage)");
  check("gear-reports-two-gears:2:3", 23, "too many arguments");
  check("gear-reports-two-gear", 1, "unknown fault kind 'gear-reports-two-gear'");
  check("sensor-gain:output", 19, "too few arguments (sensor-gain:SENSOR:X%)");
  check("sensor-gain:wheel:130%", 13, "unknown sensor 'wheel'");
  check("sensor-gain:output:130", 23, "missing unit: write the gain as N%");
  check("sensor-gain:output:1.3x", 23, "unit 'x' where % was expected");
  check("sensor-gain:output:0%", 20, "above 0 and at most 1000 %");
  check("sensor-gain:output:1500%", 20, "above 0 and at most 1000 %");
  check("selector-override", 18, "too few arguments (selector-override:POSITION)");
  check("selector-override:", 19, "missing selector position");
  check("selector-override:8", 19, "whole number 0 to 7");
  check("selector-override:2.5", 19, "whole number 0 to 7");
  check("selector-override:Drv", 19, "unknown selector position 'Drv' (0..7 or one of: P, R");
  check("selector-override:R@5-1", 23, "after the start");
}

TEST(FaultSpec, TimesAndWindows) {
  EXPECT_EQ(parsed("ecu-ignores-torque").start_ns, 0);
  EXPECT_EQ(parsed("drop:ECU_EngineData@5600ms").start_ns, 5'600'000'000);
  EXPECT_EQ(parsed("drop:ECU_EngineData@5.6s").start_ns, 5'600'000'000);
  const FaultSpec window = parsed("drop:ECU_EngineData@1.5-2.25");
  EXPECT_EQ(window.start_ns, 1'500'000'000);
  ASSERT_TRUE(window.end_ns.has_value());
  EXPECT_EQ(*window.end_ns, 2'250'000'000);
  // Names in any letter case.
  EXPECT_EQ(parsed("DROP:ecu_enginedata").frame_id, can::ECU_EngineData::kFrameId);
}

TEST(FaultSpec, BadSpecsAreLocated) {
  const auto check = [](const std::string& text, std::size_t column, const std::string& words) {
    const FaultSpecError error = error_of(text);
    EXPECT_EQ(error.column, column) << text << ": " << error.reason;
    EXPECT_NE(error.reason.find(words), std::string::npos) << text << ": " << error.reason;
  };
  check("dorp:ECU_EngineData", 1, "unknown fault kind 'dorp'");
  check("drop:ECU_EngineDta@1", 6, "no message the plant sends");
  check("drop:TCU_Status", 6, "no message the plant sends");  // the TCU's own message
  check("drop", 5, "too few arguments");
  check("drop:ECU_EngineData:x", 20, "too many arguments");
  check("delay:SPD_OutputSpeed:20@3", 25, "missing unit");
  check("delay:SPD_OutputSpeed:20s@3", 25, "unit 's' where ms");
  check("delay:SPD_OutputSpeed:0ms", 23, "whole number of ms");
  check("noisy-sensor:output:-2rpm", 21, "the noise in rpm");
  check("noisy-sensor:wheel:2rpm", 14, "unknown sensor 'wheel'");
  check("stuck-sensor:output@x", 21, "start time");
  check("stuck-sensor:output@5min", 22, "unknown time unit 'min'");
  check("stuck-sensor:output@5-4", 23, "after the start");
  check("stuck-clutch:loud", 14, "only 'silent'");
  check("", 1, "empty");

  const std::string message =
      format_fault_spec_error("delay:SPD_OutputSpeed:20@3", error_of("delay:SPD_OutputSpeed:20@3"));
  EXPECT_EQ(message,
            "--fault 'delay:SPD_OutputSpeed:20@3': column 25: missing unit: write the delay as "
            "Nms\n    delay:SPD_OutputSpeed:20@3\n                            ^");
}

TEST(FaultTimeline, CombinesTheSpecsInForce) {
  FaultTimeline timeline(
      {parsed("drop:ECU_EngineData@1-2"), parsed("corrupt-crc:ECU_EngineData@1.5"),
       parsed("delay:SPD_OutputSpeed:20ms@1"), parsed("delay:SPD_OutputSpeed:40ms@1.2"),
       parsed("stuck-clutch:silent@3"), parsed("noisy-sensor:primary:3rpm@0")});
  EXPECT_TRUE(timeline.changes_at(0));  // the noisy sensor, from the start
  VehicleFaults at0 = timeline.faults_at(0);
  EXPECT_DOUBLE_EQ(at0.speed_sensor(SpeedSensor::primary).noise_rpm, 3.0);
  EXPECT_TRUE(at0.messages.empty());
  EXPECT_FALSE(timeline.changes_at(999'999'999));
  EXPECT_TRUE(timeline.changes_at(1 * kS));

  VehicleFaults at16 = timeline.faults_at(1'600'000'000);
  EXPECT_TRUE(at16.messages[can::ECU_EngineData::kFrameId].drop);
  EXPECT_TRUE(at16.messages[can::ECU_EngineData::kFrameId].corrupt_crc);
  EXPECT_EQ(at16.messages[can::SPD_OutputSpeed::kFrameId].delay_ms, 40U);  // the longer

  VehicleFaults at2 = timeline.faults_at(2 * kS);  // the drop has ended
  EXPECT_FALSE(at2.messages[can::ECU_EngineData::kFrameId].drop);
  EXPECT_TRUE(at2.messages[can::ECU_EngineData::kFrameId].corrupt_crc);
  EXPECT_FALSE(at2.clutch_stuck);

  VehicleFaults at3 = timeline.faults_at(3 * kS);
  EXPECT_TRUE(at3.clutch_stuck);
  EXPECT_FALSE(at3.clutch_stuck_reported);
}

TEST(FaultTimeline, NoSpecsNeverChange) {
  FaultTimeline timeline;
  EXPECT_TRUE(timeline.empty());
  EXPECT_FALSE(timeline.changes_at(0));
  EXPECT_FALSE(timeline.changes_at(kS));
}

}  // namespace
}  // namespace flyshift::plant::hil
