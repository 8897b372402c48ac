// Each fault switch changes what the TCU sees (and nothing else).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "flyshift/model/units.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "tcu_frames.hpp"

namespace flyshift::plant {
namespace {

using namespace flyshift::plant::test;  // NOLINT(google-build-using-namespace)
using model::rpm_to_rad_s;
using ClutchMode = can::TCU_ClutchCommand::ClutchControlModeValue;
using EngineMode = can::TCU_EngineRequest::TorqueInterventionModeValue;

constexpr std::int64_t kMs = 1'000'000;

model::PlantOutput output_at(double engine_rpm) {
  model::PlantOutput output;
  output.sensors.engine_speed_rad_s = rpm_to_rad_s(engine_rpm);
  output.sensors.primary_speed_rad_s = rpm_to_rad_s(2000.0);
  output.sensors.output_speed_rad_s = rpm_to_rad_s(1000.0);
  output.sensors.flywheel_speed_rad_s = rpm_to_rad_s(3000.0);
  output.sensors.engaged_gear = 2;
  output.sensors.gear_phase = model::GearPhase::engaged;
  return output;
}

std::vector<hal::CanFrame> run(VehicleCanAdapter& adapter, std::int64_t from_ms, std::int64_t to_ms,
                               double engine_rpm = 2000.0) {
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = from_ms; t <= to_ms; ++t) {
    adapter.transmit(t * kMs, output_at(engine_rpm), {}, frames);
  }
  return frames;
}

double engine_rpm_of(const hal::CanFrame& frame) {
  can::ECU_EngineData::Physical<double> data;
  EXPECT_TRUE(can::ECU_EngineData::unpack(frame.payload(), data).frame_done());
  return data.EngineSpeed_rpm;
}

constexpr std::uint32_t kEngineData = can::ECU_EngineData::kFrameId;

TEST(VehicleCanFaults, DropRemovesTheMessageAndItsCounterRunsOn) {
  VehicleCanAdapter adapter;
  VehicleFaults faults;
  faults.messages[kEngineData].drop = true;
  adapter.set_faults(faults);
  const auto dropped = run(adapter, 0, 19);
  EXPECT_TRUE(frames_with_id(dropped, kEngineData).empty());
  EXPECT_EQ(frames_with_id(dropped, can::SPD_PrimarySpeed::kFrameId).size(), 4U);
  adapter.set_faults({});
  const auto after = frames_with_id(run(adapter, 20, 24), kEngineData);
  ASSERT_EQ(after.size(), 1U);
  EXPECT_EQ(alive_counter_of(after.front()), 4U);  // 0..3 were sent and lost
}

TEST(VehicleCanFaults, DelayShiftsFramesWithTheirOldContent) {
  VehicleCanAdapter adapter;
  VehicleFaults faults;
  faults.messages[kEngineData].delay_ms = 4;
  adapter.set_faults(faults);
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = 0; t <= 20; ++t) {
    adapter.transmit(t * kMs, output_at(1000.0 + 10.0 * static_cast<double>(t)), {}, frames);
  }
  const auto engine = frames_with_id(frames, kEngineData);
  ASSERT_EQ(engine.size(), 4U);  // due at 1, 6, 11, 16; out at 5, 10, 15, 20
  for (std::size_t k = 0; k < engine.size(); ++k) {
    const auto due_ms = 1 + 5 * static_cast<std::int64_t>(k);
    EXPECT_EQ(engine[k].timestamp_ns, (due_ms + 4) * kMs);
    EXPECT_NEAR(engine_rpm_of(engine[k]), 1000.0 + 10.0 * static_cast<double>(due_ms), 0.25);
    EXPECT_EQ(alive_counter_of(engine[k]), k);
    EXPECT_TRUE(can::ECU_EngineData::e2e_crc_ok(engine[k].payload()));
  }
  // Delayed frames go out first in the call that releases them (CLU_ClutchStatus, a lower
  // identifier, and SPD_OutputSpeed are due at 5 ms too).
  std::vector<hal::CanFrame> at_five;
  for (const hal::CanFrame& frame : frames) {
    if (frame.timestamp_ns == 5 * kMs) at_five.push_back(frame);
  }
  ASSERT_EQ(at_five.size(), 3U);
  EXPECT_EQ(at_five[0].id, kEngineData);
  EXPECT_EQ(at_five[1].id, can::CLU_ClutchStatus::kFrameId);
  EXPECT_EQ(at_five[2].id, can::SPD_OutputSpeed::kFrameId);
}

TEST(VehicleCanFaults, FrozenAliveCounterRepeats) {
  VehicleCanAdapter adapter;
  const auto before = frames_with_id(run(adapter, 0, 9), kEngineData);
  ASSERT_EQ(before.size(), 2U);
  EXPECT_EQ(alive_counter_of(before.back()), 1U);
  VehicleFaults faults;
  faults.messages[kEngineData].freeze_alive_counter = true;
  adapter.set_faults(faults);
  const auto frozen = frames_with_id(run(adapter, 10, 29), kEngineData);
  ASSERT_EQ(frozen.size(), 4U);
  for (const hal::CanFrame& frame : frozen) {
    EXPECT_EQ(alive_counter_of(frame), 1U);
    EXPECT_TRUE(can::ECU_EngineData::e2e_crc_ok(frame.payload()));  // a valid, stale frame
  }
  adapter.set_faults({});
  const auto thawed = frames_with_id(run(adapter, 30, 34), kEngineData);
  EXPECT_EQ(alive_counter_of(thawed.front()), 2U);
}

TEST(VehicleCanFaults, CorruptCrcFailsTheCheckOfThatMessageOnly) {
  VehicleCanAdapter adapter;
  VehicleFaults faults;
  faults.messages[can::GEA_GearStatus::kFrameId].corrupt_crc = true;
  adapter.set_faults(faults);
  const auto frames = run(adapter, 0, 19);
  const auto gear = frames_with_id(frames, can::GEA_GearStatus::kFrameId);
  ASSERT_EQ(gear.size(), 4U);
  for (const hal::CanFrame& frame : gear) {
    EXPECT_FALSE(can::GEA_GearStatus::e2e_crc_ok(frame.payload()));
  }
  for (const hal::CanFrame& frame : frames_with_id(frames, kEngineData)) {
    EXPECT_TRUE(can::ECU_EngineData::e2e_crc_ok(frame.payload()));
  }
}

TEST(VehicleCanFaults, MessageFaultOnAFrameThePlantDoesNotSendIsRefused) {
  VehicleCanAdapter adapter;
  VehicleFaults faults;
  faults.ecu_ignores_torque_requests = true;
  faults.messages[can::TCU_ClutchCommand::kFrameId].drop = true;
  EXPECT_THROW(adapter.set_faults(faults), std::invalid_argument);
  EXPECT_FALSE(adapter.faults().ecu_ignores_torque_requests);  // nothing changed
  faults = {};
  faults.speed_sensor(SpeedSensor::output).noise_rpm = -1.0;
  EXPECT_THROW(adapter.set_faults(faults), std::invalid_argument);
}

TEST(VehicleCanFaults, StuckClutchKeepsItsCapacityAndSaysSo) {
  using State = can::CLU_ClutchStatus::ClutchActuatorStateValue;
  using Code = can::CLU_ClutchStatus::ClutchFaultCodeValue;
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 150.0, 0.0, 0));
  model::PlantOutput output = output_at(2000.0);
  output.sensors.clutch_capacity_nm = 140.0;  // still on its way
  std::vector<hal::CanFrame> frames;
  adapter.transmit(0, output, {}, frames);
  VehicleFaults faults;
  faults.clutch_stuck = true;
  adapter.set_faults(faults);
  adapter.receive(2 * kMs, clutch_command(ClutchMode::Open, 0.0, 0.0, 1));
  EXPECT_EQ(adapter.plant_inputs(2 * kMs, {}).clutch_capacity_command_nm, 140.0);
  frames.clear();
  adapter.transmit(5 * kMs, output, {}, frames);
  auto status = last_decoded<can::CLU_ClutchStatus>(frames);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->ClutchActuatorState, State::Fault);
  EXPECT_TRUE(status->ClutchFaultActive);
  EXPECT_EQ(status->ClutchFaultCode, Code::Stuck);
  EXPECT_NEAR(status->ClutchCapacityMeasured_Nm, 140.0, 0.2);

  faults.clutch_stuck_reported = false;  // silent: only the measurement betrays it
  adapter.set_faults(faults);
  EXPECT_EQ(adapter.plant_inputs(6 * kMs, {}).clutch_capacity_command_nm, 140.0);
  frames.clear();
  adapter.receive(6 * kMs, clutch_command(ClutchMode::Open, 0.0, 0.0, 2));
  adapter.transmit(10 * kMs, output, {}, frames);
  status = last_decoded<can::CLU_ClutchStatus>(frames);
  EXPECT_FALSE(status->ClutchFaultActive);
  EXPECT_EQ(status->ClutchActuatorState, State::Moving);  // it "tries" to open

  adapter.set_faults({});
  EXPECT_EQ(adapter.plant_inputs(10 * kMs, {}).clutch_capacity_command_nm, 0.0);
}

TEST(VehicleCanFaults, EcuIgnoringTorqueRequests) {
  VehicleCanAdapter adapter;
  VehicleFaults faults;
  faults.ecu_ignores_torque_requests = true;
  adapter.set_faults(faults);
  adapter.receive(0, engine_request(EngineMode::Set, 20.0, true, 0));
  EXPECT_EQ(adapter.counters().engine_request.accepted, 1U);  // received, but not obeyed
  EXPECT_EQ(adapter.plant_inputs(0, {}).intervention.mode, model::InterventionMode::none);
  adapter.set_faults({});
  EXPECT_EQ(adapter.plant_inputs(0, {}).intervention.mode, model::InterventionMode::set);
}

TEST(VehicleCanFaults, StuckSpeedSensorReportsTheValueItStuckAt) {
  VehicleCanAdapter adapter;
  (void)run(adapter, 0, 4, 2000.0);
  VehicleFaults faults;
  faults.speed_sensor(SpeedSensor::engine).stuck = true;
  adapter.set_faults(faults);
  const auto stuck = frames_with_id(run(adapter, 5, 24, 3500.0), kEngineData);
  ASSERT_EQ(stuck.size(), 4U);
  for (const hal::CanFrame& frame : stuck)
    EXPECT_NEAR(engine_rpm_of(frame), 3500.0, 0.25);
  // It stuck at its first reading: the speed changes, the report does not.
  const auto still = frames_with_id(run(adapter, 25, 34, 4200.0), kEngineData);
  for (const hal::CanFrame& frame : still)
    EXPECT_NEAR(engine_rpm_of(frame), 3500.0, 0.25);
  // The other sensors are unaffected.
  const auto primary = last_decoded<can::SPD_PrimarySpeed>(run(adapter, 35, 44, 4200.0));
  EXPECT_NEAR(primary->PrimaryShaftSpeed_rpm, 2000.0, 0.25);
  adapter.set_faults({});
  const auto healthy = frames_with_id(run(adapter, 45, 54, 4200.0), kEngineData);
  EXPECT_NEAR(engine_rpm_of(healthy.back()), 4200.0, 0.25);
}

TEST(VehicleCanFaults, NoisySpeedSensorIsSeededAndCentred) {
  const auto flywheel_rpms = [](std::uint64_t seed) {
    VehicleCanOptions options;
    options.noise_seed = seed;
    VehicleCanAdapter adapter(options);
    VehicleFaults faults;
    faults.speed_sensor(SpeedSensor::flywheel).noise_rpm = 20.0;
    adapter.set_faults(faults);
    std::vector<double> rpms;
    for (const hal::CanFrame& frame :
         frames_with_id(run(adapter, 0, 9999), can::SPD_FlywheelSpeed::kFrameId)) {
      can::SPD_FlywheelSpeed::Physical<double> speed;
      EXPECT_TRUE(can::SPD_FlywheelSpeed::unpack(frame.payload(), speed).frame_done());
      rpms.push_back(speed.FlywheelSpeed_rpm);
    }
    return rpms;
  };
  const auto rpms = flywheel_rpms(1);
  ASSERT_EQ(rpms.size(), 1000U);
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double rpm : rpms) {
    sum += rpm - 3000.0;
    sum_sq += (rpm - 3000.0) * (rpm - 3000.0);
  }
  const double mean = sum / 1000.0;
  EXPECT_NEAR(mean, 0.0, 2.0);
  EXPECT_NEAR(std::sqrt(sum_sq / 1000.0 - mean * mean), 20.0, 2.0);
  EXPECT_EQ(rpms, flywheel_rpms(1));
  EXPECT_NE(rpms, flywheel_rpms(2));
}

}  // namespace
}  // namespace flyshift::plant
