// TCU commands -> plant inputs, for every mode; what is refused and how it is counted.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "tcu_frames.hpp"

namespace flyshift::plant {
namespace {

using namespace flyshift::plant::test;  // NOLINT(google-build-using-namespace)
using ClutchMode = can::TCU_ClutchCommand::ClutchControlModeValue;
using GearRequest = can::TCU_GearCommand::GearActuatorRequestValue;
using EngineMode = can::TCU_EngineRequest::TorqueInterventionModeValue;

constexpr std::int64_t kMs = 1'000'000;

model::InitialCondition initial_condition() {
  model::InitialCondition initial;
  initial.v_kmh = 30.0;
  initial.gear = 2;
  initial.clutch_capacity_nm = 250.0;
  return initial;
}

TEST(VehicleCanReceive, BeforeAnyCommandTheActuatorsHoldTheInitialCondition) {
  const VehicleCanAdapter adapter({}, initial_condition());
  const model::PlantInputs inputs = adapter.plant_inputs(0, {.tvo = 0.3});
  EXPECT_EQ(inputs.tvo, 0.3);
  EXPECT_EQ(inputs.clutch_capacity_command_nm, 250.0);
  EXPECT_EQ(inputs.gear_command, 2);
  EXPECT_EQ(inputs.intervention.mode, model::InterventionMode::none);
  EXPECT_FALSE(adapter.timed_out(TcuCommand::clutch, 1000 * kMs));
}

TEST(VehicleCanReceive, ThrottleIsClampedToZeroOne) {
  const VehicleCanAdapter adapter;
  EXPECT_EQ(adapter.plant_inputs(0, {.tvo = 1.5}).tvo, 1.0);
  EXPECT_EQ(adapter.plant_inputs(0, {.tvo = -0.5}).tvo, 0.0);
  EXPECT_EQ(adapter.plant_inputs(0, {.tvo = std::numeric_limits<double>::quiet_NaN()}).tvo, 0.0);
}

TEST(VehicleCanReceive, ClutchEveryMode) {
  VehicleCanAdapter adapter({}, initial_condition());
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 123.4, 10.0, 0));
  EXPECT_NEAR(adapter.plant_inputs(0, {}).clutch_capacity_command_nm, 123.4, 1e-9);
  // Position mode goes through the true characteristic: 47.5 % -> 90 N m.
  adapter.receive(2 * kMs, clutch_command(ClutchMode::Position, 300.0, 47.5, 1));
  EXPECT_NEAR(adapter.plant_inputs(2 * kMs, {}).clutch_capacity_command_nm, 90.0, 1e-9);
  adapter.receive(4 * kMs, clutch_command(ClutchMode::Hold, 300.0, 0.0, 2));
  EXPECT_NEAR(adapter.plant_inputs(4 * kMs, {}).clutch_capacity_command_nm, 90.0, 1e-9);
  // Open releases whatever the targets say.
  adapter.receive(6 * kMs, clutch_command(ClutchMode::Open, 300.0, 0.0, 3));
  EXPECT_EQ(adapter.plant_inputs(6 * kMs, {}).clutch_capacity_command_nm, 0.0);
  adapter.receive(8 * kMs, clutch_command(ClutchMode::Hold, 300.0, 0.0, 4));
  EXPECT_EQ(adapter.plant_inputs(8 * kMs, {}).clutch_capacity_command_nm, 0.0);
  EXPECT_EQ(adapter.counters().clutch_command.accepted, 5U);
  EXPECT_EQ(adapter.counters().clutch_command.rejected(), 0U);
}

TEST(VehicleCanReceive, ClutchCustomCharacteristic) {
  VehicleCanOptions options;
  options.clutch_characteristic = ClutchCharacteristic({100.0, 0.0}, {0.0, 500.0});
  VehicleCanAdapter adapter(options);
  adapter.receive(0, clutch_command(ClutchMode::Position, 0.0, 40.0, 0));
  EXPECT_NEAR(adapter.plant_inputs(0, {}).clutch_capacity_command_nm, 300.0, 1e-9);
}

TEST(VehicleCanReceive, GearEveryRequest) {
  VehicleCanAdapter adapter({}, initial_condition());
  adapter.receive(0, gear_command(GearRequest::Engage, 3, 0));
  EXPECT_EQ(adapter.plant_inputs(0, {}).gear_command, 3);
  adapter.receive(5 * kMs, gear_command(GearRequest::Hold, 5, 1));
  EXPECT_EQ(adapter.plant_inputs(5 * kMs, {}).gear_command, 3);
  adapter.receive(10 * kMs, gear_command(GearRequest::Disengage, 5, 2));
  EXPECT_EQ(adapter.plant_inputs(10 * kMs, {}).gear_command, 0);
  adapter.receive(15 * kMs, gear_command(GearRequest::Engage, 5, 3));
  EXPECT_EQ(adapter.plant_inputs(15 * kMs, {}).gear_command, 5);
  adapter.receive(20 * kMs, gear_command(GearRequest::Engage, 0, 4));  // Engage Neutral
  EXPECT_EQ(adapter.plant_inputs(20 * kMs, {}).gear_command, 0);
  EXPECT_EQ(adapter.counters().gear_command.accepted, 5U);
}

TEST(VehicleCanReceive, GearRefusesReverseUndefinedTargetsAndReserved) {
  VehicleCanAdapter adapter({}, initial_condition());
  adapter.receive(0, gear_command(GearRequest::Engage, 6, 0));  // Reverse: no such gear
  adapter.receive(5 * kMs, gear_command(GearRequest::Engage, 9, 1));
  adapter.receive(10 * kMs, gear_command(GearRequest::Reserved, 1, 2));
  EXPECT_EQ(adapter.plant_inputs(10 * kMs, {}).gear_command, 2);
  EXPECT_EQ(adapter.counters().gear_command.invalid_value, 3U);
  EXPECT_EQ(adapter.counters().gear_command.accepted, 0U);
  // The counter sequence went on: the next frame is in sequence.
  adapter.receive(15 * kMs, gear_command(GearRequest::Engage, 1, 3));
  EXPECT_EQ(adapter.plant_inputs(15 * kMs, {}).gear_command, 1);
}

TEST(VehicleCanReceive, EngineEveryMode) {
  VehicleCanAdapter adapter;
  adapter.receive(0, engine_request(EngineMode::Limit, 55.5, false, 0));
  model::TorqueIntervention intervention = adapter.plant_inputs(0, {}).intervention;
  EXPECT_EQ(intervention.mode, model::InterventionMode::limit);
  EXPECT_EQ(intervention.torque_nm, 55.5);
  EXPECT_FALSE(intervention.fast_path);
  adapter.receive(10 * kMs, engine_request(EngineMode::Set, -20.25, true, 1));
  intervention = adapter.plant_inputs(10 * kMs, {}).intervention;
  EXPECT_EQ(intervention.mode, model::InterventionMode::set);
  EXPECT_EQ(intervention.torque_nm, -20.25);
  EXPECT_TRUE(intervention.fast_path);
  adapter.receive(20 * kMs, engine_request(EngineMode::None, 100.0, true, 2));
  EXPECT_EQ(adapter.plant_inputs(20 * kMs, {}).intervention.mode, model::InterventionMode::none);
  EXPECT_EQ(adapter.counters().engine_request.accepted, 3U);
}

TEST(VehicleCanReceive, EngineIgnoresInterventionsWhileTcuNotReady) {
  VehicleCanAdapter adapter;
  adapter.receive(0, engine_request(EngineMode::Set, 20.0, false, 0, /*tcu_ready=*/false));
  EXPECT_EQ(adapter.plant_inputs(0, {}).intervention.mode, model::InterventionMode::none);
  EXPECT_EQ(adapter.counters().engine_request.accepted, 1U);
}

TEST(VehicleCanReceive, EngineRefusesReservedMode) {
  VehicleCanAdapter adapter;
  adapter.receive(0, engine_request(EngineMode::Set, 20.0, false, 0));
  adapter.receive(10 * kMs, engine_request(EngineMode::Reserved, 30.0, false, 1));
  EXPECT_EQ(adapter.plant_inputs(10 * kMs, {}).intervention.torque_nm, 20.0);
  EXPECT_EQ(adapter.counters().engine_request.invalid_value, 1U);
}

TEST(VehicleCanReceive, BadCrcIsCountedAndNotApplied) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 100.0, 0.0, 0));
  hal::CanFrame corrupted = clutch_command(ClutchMode::Capacity, 300.0, 0.0, 1);
  corrupted.data[2] ^= 0x01U;  // a payload bit flipped on the way
  adapter.receive(2 * kMs, corrupted);
  hal::CanFrame wrong_crc = clutch_command(ClutchMode::Capacity, 300.0, 0.0, 1);
  wrong_crc.data[0] ^= 0x80U;
  adapter.receive(2 * kMs, wrong_crc);
  EXPECT_NEAR(adapter.plant_inputs(2 * kMs, {}).clutch_capacity_command_nm, 100.0, 1e-9);
  EXPECT_EQ(adapter.counters().clutch_command.bad_crc, 2U);
  // The bad frames did not move the counter reference: counter 1 is still next.
  adapter.receive(2 * kMs, clutch_command(ClutchMode::Capacity, 300.0, 0.0, 1));
  EXPECT_NEAR(adapter.plant_inputs(2 * kMs, {}).clutch_capacity_command_nm, 300.0, 1e-9);
}

TEST(VehicleCanReceive, DataIdOfAnotherMessageFailsTheCrc) {
  // The gear command's layout is 4 bytes; a clutch-command CRC computed with the gear
  // command's data ID must not pass.
  VehicleCanAdapter adapter;
  hal::CanFrame frame = clutch_command(ClutchMode::Capacity, 100.0, 0.0, 0);
  frame.data[0] = can::e2e_profile1_crc(can::TCU_GearCommand::kE2eDataId, frame.payload(), 0);
  adapter.receive(0, frame);
  EXPECT_EQ(adapter.counters().clutch_command.bad_crc, 1U);
}

TEST(VehicleCanReceive, WrongLengthIsCountedAndNotApplied) {
  VehicleCanAdapter adapter;
  hal::CanFrame short_frame = clutch_command(ClutchMode::Capacity, 100.0, 0.0, 0);
  short_frame.length = 4;
  adapter.receive(0, short_frame);
  hal::CanFrame long_frame = gear_command(GearRequest::Engage, 4, 0);
  long_frame.length = 8;
  adapter.receive(0, long_frame);
  hal::CanFrame fd = engine_request(EngineMode::Set, 10.0, false, 0);
  fd.set(hal::CanFlag::kFd);
  adapter.receive(0, fd);
  hal::CanFrame remote = hal::CanFrame::remote(can::TCU_ClutchCommand::kFrameId, 5);
  adapter.receive(0, remote);
  const ReceiveCounters counters = adapter.counters();
  EXPECT_EQ(counters.clutch_command.wrong_length, 2U);
  EXPECT_EQ(counters.gear_command.wrong_length, 1U);
  EXPECT_EQ(counters.engine_request.wrong_length, 1U);
  const model::PlantInputs inputs = adapter.plant_inputs(0, {});
  EXPECT_EQ(inputs.clutch_capacity_command_nm, 0.0);
  EXPECT_EQ(inputs.gear_command, 1);
  EXPECT_EQ(inputs.intervention.mode, model::InterventionMode::none);
}

TEST(VehicleCanReceive, RepeatedCounterIsRejected) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 100.0, 0.0, 7));
  adapter.receive(2 * kMs, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 7));
  EXPECT_NEAR(adapter.plant_inputs(2 * kMs, {}).clutch_capacity_command_nm, 100.0, 1e-9);
  EXPECT_EQ(adapter.counters().clutch_command.repeated_counter, 1U);
  adapter.receive(4 * kMs, clutch_command(ClutchMode::Capacity, 200.0, 0.0, 8));
  EXPECT_NEAR(adapter.plant_inputs(4 * kMs, {}).clutch_capacity_command_nm, 200.0, 1e-9);
}

TEST(VehicleCanReceive, SkippedCounterIsRejectedThenResynchronised) {
  VehicleCanAdapter adapter;
  adapter.receive(0, engine_request(EngineMode::Set, 10.0, false, 14));
  adapter.receive(10 * kMs, engine_request(EngineMode::Set, 20.0, false, 15));
  adapter.receive(20 * kMs, engine_request(EngineMode::Set, 30.0, false, 1));  // 0 lost
  EXPECT_EQ(adapter.plant_inputs(20 * kMs, {}).intervention.torque_nm, 20.0);
  EXPECT_EQ(adapter.counters().engine_request.skipped_counter, 1U);
  adapter.receive(30 * kMs, engine_request(EngineMode::Set, 40.0, false, 2));
  EXPECT_EQ(adapter.plant_inputs(30 * kMs, {}).intervention.torque_nm, 40.0);
  EXPECT_EQ(adapter.counters().engine_request.accepted, 3U);
}

TEST(VehicleCanReceive, CounterWrapsFrom15To0) {
  VehicleCanAdapter adapter;
  for (int k = 0; k < 40; ++k) {
    adapter.receive(k * 5 * kMs, gear_command(GearRequest::Engage, 1 + k % 5,
                                              static_cast<std::uint8_t>(k % 16)));
  }
  EXPECT_EQ(adapter.counters().gear_command.accepted, 40U);
  EXPECT_EQ(adapter.counters().gear_command.rejected(), 0U);
}

TEST(VehicleCanReceive, OutOfRangeSignalIsRejected) {
  VehicleCanAdapter adapter;
  // Raw capacity 4095 = 819 N m, beyond the DBC's 800: E2E-valid but refused.
  can::TCU_ClutchCommand::Raw raw;
  raw.ClutchControlMode = 1;
  raw.ClutchCapacityTarget_Nm = 4095;
  std::array<std::uint8_t, can::TCU_ClutchCommand::kLengthBytes> payload{};
  ASSERT_TRUE(can::TCU_ClutchCommand::pack(raw, payload).ok());
  ASSERT_TRUE(can::TCU_ClutchCommand::e2e_protect(payload, 0).ok());
  adapter.receive(0, hal::CanFrame::classic(can::TCU_ClutchCommand::kFrameId, payload));
  EXPECT_EQ(adapter.counters().clutch_command.invalid_value, 1U);
  EXPECT_EQ(adapter.plant_inputs(0, {}).clutch_capacity_command_nm, 0.0);
}

TEST(VehicleCanReceive, OtherFramesAreIgnored) {
  VehicleCanAdapter adapter;
  const std::array<std::uint8_t, 5> bytes{};
  adapter.receive(0, hal::CanFrame::classic(can::TCU_Status::kFrameId, bytes));
  adapter.receive(0, hal::CanFrame::classic(can::ECU_EngineData::kFrameId, bytes));
  adapter.receive(0, hal::CanFrame::classic(can::TCU_ClutchCommand::kFrameId, bytes, true));
  hal::CanFrame error;
  error.set(hal::CanFlag::kError);
  error.id = hal::can_error::kBusOff;
  adapter.receive(0, error);
  const ReceiveCounters counters = adapter.counters();
  EXPECT_EQ(counters.ignored, 4U);
  EXPECT_EQ(counters.clutch_command.accepted + counters.clutch_command.rejected(), 0U);
}

TEST(VehicleCanReceive, ResetForgetsCommandsAndCounters) {
  VehicleCanAdapter adapter;
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 100.0, 0.0, 0));
  adapter.reset(initial_condition());
  EXPECT_EQ(adapter.counters().clutch_command.accepted, 0U);
  EXPECT_EQ(adapter.plant_inputs(0, {}).clutch_capacity_command_nm, 250.0);
  adapter.receive(0, clutch_command(ClutchMode::Capacity, 50.0, 0.0, 0));  // any counter again
  EXPECT_NEAR(adapter.plant_inputs(0, {}).clutch_capacity_command_nm, 50.0, 1e-9);
}

TEST(VehicleCanReceive, RefusesBadOptions) {
  VehicleCanOptions options;
  options.command_timeout_cycles = 0;
  EXPECT_THROW(VehicleCanAdapter{options}, std::invalid_argument);
  options = {};
  options.clutch_settled_nm = -1.0;
  EXPECT_THROW(VehicleCanAdapter{options}, std::invalid_argument);
}

}  // namespace
}  // namespace flyshift::plant
