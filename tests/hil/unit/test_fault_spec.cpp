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
