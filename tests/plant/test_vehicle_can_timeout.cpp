// What the ECU and the actuators do when the TCU's commands stop: stale after three cycles.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "tcu_frames.hpp"

namespace flyshift::plant {
namespace {

using namespace flyshift::plant::test;  // NOLINT(google-build-using-namespace)
using ClutchMode = can::TCU_ClutchCommand::ClutchControlModeValue;
using GearRequest = can::TCU_GearCommand::GearActuatorRequestValue;
using EngineMode = can::TCU_EngineRequest::TorqueInterventionModeValue;
using ClutchState = can::CLU_ClutchStatus::ClutchActuatorStateValue;
using ClutchCode = can::CLU_ClutchStatus::ClutchFaultCodeValue;
using GearState = can::GEA_GearStatus::GearActuatorStateValue;
using GearCode = can::GEA_GearStatus::GearFaultCodeValue;

constexpr std::int64_t kMs = 1'000'000;

// Status frames over [from, to] ms with the plant settled at the commands.
std::vector<hal::CanFrame> statuses(VehicleCanAdapter& adapter, std::int64_t from_ms,
                                    std::int64_t to_ms, double capacity_nm, int gear) {
  model::PlantOutput output;
  output.sensors.clutch_capacity_nm = capacity_nm;
  output.sensors.engaged_gear = gear;
  output.sensors.gear_phase = gear > 0 ? model::GearPhase::engaged : model::GearPhase::neutral;
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = from_ms; t <= to_ms; ++t)
    adapter.transmit(t * kMs, output, {}, frames);
  return frames;
}

TEST(VehicleCanTimeout, StaleAfterMoreThanThreeCycles) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  adapter.receive(0, gear_command(GearRequest::Engage, 2, 0));
  adapter.receive(0, engine_request(EngineMode::Set, 50.0, false, 0));
  EXPECT_FALSE(adapter.timed_out(TcuCommand::clutch, 6 * kMs));
  EXPECT_TRUE(adapter.timed_out(TcuCommand::clutch, 6 * kMs + 1));
  EXPECT_FALSE(adapter.timed_out(TcuCommand::gear, 15 * kMs));
  EXPECT_TRUE(adapter.timed_out(TcuCommand::gear, 15 * kMs + 1));
  EXPECT_FALSE(adapter.timed_out(TcuCommand::engine, 30 * kMs));
  EXPECT_TRUE(adapter.timed_out(TcuCommand::engine, 30 * kMs + 1));
}

TEST(VehicleCanTimeout, TimeoutCyclesAreAnOption) {
  VehicleCanOptions options;
  options.command_timeout_cycles = 5;
  VehicleCanAdapter adapter(options);
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  EXPECT_FALSE(adapter.timed_out(TcuCommand::clutch, 10 * kMs));
  EXPECT_TRUE(adapter.timed_out(TcuCommand::clutch, 10 * kMs + 1));
}

TEST(VehicleCanTimeout, RejectedFramesDoNotKeepACommandAlive) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  for (std::int64_t t = 2; t <= 10; t += 2) {
    hal::CanFrame corrupted =
        clutch_command(ClutchMode::Capacity, 100.0, 0.0, static_cast<std::uint8_t>(t / 2));
    corrupted.data[0] ^= 0x01U;
    adapter.receive(t * kMs, corrupted);
  }
  EXPECT_TRUE(adapter.timed_out(TcuCommand::clutch, 10 * kMs));
  EXPECT_EQ(adapter.counters().clutch_command.bad_crc, 5U);
}

TEST(VehicleCanTimeout, AFrozenCounterStaysRejectedAfterTheTimeout) {
  // A TCU repeating one frame must not revive the command once per timeout window.
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  for (std::int64_t t = 2; t <= 40; t += 2) {
    adapter.receive(t * kMs, clutch_command(ClutchMode::Capacity, 100.0, 0.0, 0));
  }
  EXPECT_TRUE(adapter.timed_out(TcuCommand::clutch, 40 * kMs));
  EXPECT_EQ(adapter.counters().clutch_command.repeated_counter, 20U);
  EXPECT_EQ(adapter.counters().clutch_command.accepted, 1U);
}

TEST(VehicleCanTimeout, EcuDropsTheIntervention) {
  VehicleCanAdapter adapter;
  adapter.receive(0, engine_request(EngineMode::Set, 50.0, false, 0));
  EXPECT_EQ(adapter.plant_inputs(30 * kMs, {}).intervention.mode, model::InterventionMode::set);
  EXPECT_EQ(adapter.plant_inputs(31 * kMs, {}).intervention.mode, model::InterventionMode::none);
}

TEST(VehicleCanTimeout, ActuatorsHoldAndReportCommandTimeout) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  adapter.receive(0, gear_command(GearRequest::Engage, 2, 0));
  const auto fresh = statuses(adapter, 0, 5, 200.0, 2);
  EXPECT_FALSE(last_decoded<can::CLU_ClutchStatus>(fresh)->ClutchFaultActive);
  EXPECT_EQ(last_decoded<can::CLU_ClutchStatus>(fresh)->ClutchActuatorState, ClutchState::Ready);
  EXPECT_EQ(last_decoded<can::GEA_GearStatus>(fresh)->GearActuatorState, GearState::Ready);

  const model::PlantInputs inputs = adapter.plant_inputs(100 * kMs, {});
  EXPECT_NEAR(inputs.clutch_capacity_command_nm, 200.0, 1e-9);
  EXPECT_EQ(inputs.gear_command, 2);
  const auto stale = statuses(adapter, 6, 100, 200.0, 2);
  const auto clutch = last_decoded<can::CLU_ClutchStatus>(stale);
  ASSERT_TRUE(clutch.has_value());
  EXPECT_TRUE(clutch->ClutchFaultActive);
  EXPECT_EQ(clutch->ClutchFaultCode, ClutchCode::CommandTimeout);
  EXPECT_EQ(clutch->ClutchActuatorState, ClutchState::Holding);
  const auto gear = last_decoded<can::GEA_GearStatus>(stale);
  ASSERT_TRUE(gear.has_value());
  EXPECT_TRUE(gear->GearFaultActive);
  EXPECT_EQ(gear->GearFaultCode, GearCode::CommandTimeout);
  EXPECT_EQ(gear->GearActuatorState, GearState::Holding);
}

TEST(VehicleCanTimeout, OptionalOpenClutchAndNeutralGear) {
  VehicleCanOptions options;
  options.clutch_on_timeout = ClutchTimeoutAction::open;
  options.gear_on_timeout = GearTimeoutAction::neutral;
  VehicleCanAdapter adapter(options);
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  adapter.receive(0, gear_command(GearRequest::Engage, 2, 0));
  EXPECT_NEAR(adapter.plant_inputs(6 * kMs, {}).clutch_capacity_command_nm, 200.0, 1e-9);
  EXPECT_EQ(adapter.plant_inputs(7 * kMs, {}).clutch_capacity_command_nm, 0.0);
  EXPECT_EQ(adapter.plant_inputs(15 * kMs, {}).gear_command, 2);
  EXPECT_EQ(adapter.plant_inputs(16 * kMs, {}).gear_command, 0);
  const auto stale = statuses(adapter, 20, 40, 0.0, 0);
  const auto clutch = last_decoded<can::CLU_ClutchStatus>(stale);
  EXPECT_EQ(clutch->ClutchFaultCode, ClutchCode::CommandTimeout);
  EXPECT_EQ(clutch->ClutchActuatorState, ClutchState::Ready);  // it opened, as commanded
}

TEST(VehicleCanTimeout, FirstValidCommandAfterTimeoutRecoversWhateverItsCounter) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 0));
  // 50 ms later the TCU comes back with counter 9 (a skip, were the command fresh).
  adapter.receive(50 * kMs, clutch_command(ClutchMode::Capacity, 120.0, 0.0, 9));
  EXPECT_FALSE(adapter.timed_out(TcuCommand::clutch, 50 * kMs));
  EXPECT_NEAR(adapter.plant_inputs(50 * kMs, {}).clutch_capacity_command_nm, 120.0, 1e-9);
  EXPECT_EQ(adapter.counters().clutch_command.skipped_counter, 0U);
  const auto recovered = statuses(adapter, 50, 56, 120.0, 1);
  EXPECT_FALSE(last_decoded<can::CLU_ClutchStatus>(recovered)->ClutchFaultActive);
}

TEST(VehicleCanTimeout, NoTimeoutBeforeTheFirstCommand) {
  VehicleCanAdapter adapter;
  const auto frames = statuses(adapter, 0, 100, 0.0, 1);
  const auto clutch = last_decoded<can::CLU_ClutchStatus>(frames);
  EXPECT_EQ(clutch->ClutchActuatorState, ClutchState::Init);
  EXPECT_FALSE(clutch->ClutchFaultActive);
  EXPECT_EQ(clutch->ClutchFaultCode, ClutchCode::None);
  EXPECT_EQ(last_decoded<can::GEA_GearStatus>(frames)->GearActuatorState, GearState::Init);
}

}  // namespace
}  // namespace flyshift::plant
