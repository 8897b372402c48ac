// Smoke test: the plant model stepped at 1 kHz behind the adapter, the TCU's side played by
// hand-built command frames over a hal::MemoryBus. Closing the clutch in gear 1 at TVO 0.5
// must accelerate the car, and the whole run must be reproducible bit for bit.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "flyshift/hal/memory_bus.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "tcu_frames.hpp"

namespace flyshift::plant {
namespace {

using namespace flyshift::plant::test;  // NOLINT(google-build-using-namespace)
using ClutchMode = can::TCU_ClutchCommand::ClutchControlModeValue;
using GearRequest = can::TCU_GearCommand::GearActuatorRequestValue;
using EngineMode = can::TCU_EngineRequest::TorqueInterventionModeValue;

constexpr std::int64_t kMs = 1'000'000;

struct LaunchRun {
  model::PlantOutput start;
  model::PlantOutput end;
  std::vector<hal::CanFrame> seen_by_tcu;
  ReceiveCounters counters;
  std::size_t commands_sent = 0;
  std::size_t bad_crc_at_tcu = 0;
};

bool plant_crc_ok(const hal::CanFrame& frame) {
  switch (frame.id) {
    case can::CLU_ClutchStatus::kFrameId:
      return can::CLU_ClutchStatus::e2e_crc_ok(frame.payload());
    case can::ECU_EngineData::kFrameId:
      return can::ECU_EngineData::e2e_crc_ok(frame.payload());
    case can::SPD_PrimarySpeed::kFrameId:
      return can::SPD_PrimarySpeed::e2e_crc_ok(frame.payload());
    case can::GEA_GearStatus::kFrameId:
      return can::GEA_GearStatus::e2e_crc_ok(frame.payload());
    case can::ECU_EngineStatus::kFrameId:
      return can::ECU_EngineStatus::e2e_crc_ok(frame.payload());
    case can::SPD_OutputSpeed::kFrameId:
      return can::SPD_OutputSpeed::e2e_crc_ok(frame.payload());
    case can::SPD_FlywheelSpeed::kFrameId:
      return can::SPD_FlywheelSpeed::e2e_crc_ok(frame.payload());
    case can::DRV_DriverControls::kFrameId:
      return can::DRV_DriverControls::e2e_crc_ok(frame.payload());
    default:
      return false;
  }
}

LaunchRun run_launch(std::int64_t duration_ms) {
  const model::PlantConfiguration configuration = model::fat_configuration();
  const int substeps = static_cast<int>(1e-3 / configuration.step_s + 0.5);  // 1 kHz control
  model::Plant plant(configuration);
  model::InitialCondition initial;
  initial.v_kmh = 10.0;
  initial.gear = 1;
  initial.clutch_capacity_nm = 0.0;  // open: the engine idles
  plant.reset(initial);

  VehicleCanOptions options;
  options.engine = configuration.engine;
  VehicleCanAdapter adapter(options, initial);

  hal::MemoryBus bus;
  hal::StaticMemoryBusNode<64> tcu(bus);
  hal::StaticMemoryBusNode<64> vehicle(bus);
  const DriverControls driver{.tvo = 0.5};

  LaunchRun result;
  result.start = plant.output();
  std::uint8_t clutch_counter = 0;
  std::uint8_t gear_counter = 0;
  std::uint8_t engine_counter = 0;
  std::vector<hal::CanFrame> outgoing;
  for (std::int64_t k = 0; k < duration_ms; ++k) {
    const std::int64_t now = k * kMs;
    // The TCU: engage gear 1, close the clutch to 250 N m, no torque intervention.
    const auto send = [&](const hal::CanFrame& frame) {
      EXPECT_EQ(tcu.send(frame), hal::SendStatus::kSent);
      ++result.commands_sent;
    };
    if (k % 2 == 0) send(clutch_command(ClutchMode::Capacity, 250.0, 0.0, clutch_counter++ & 15U));
    if (k % 5 == 0) send(gear_command(GearRequest::Engage, 1, gear_counter++ & 15U));
    if (k % 10 == 0) send(engine_request(EngineMode::None, 0.0, false, engine_counter++ & 15U));

    // The vehicle: commands in, frames out, plant stepped to the next millisecond.
    hal::CanFrame frame;
    while (vehicle.receive(frame) == hal::ReceiveStatus::kReceived)
      adapter.receive(now, frame);
    outgoing.clear();
    adapter.transmit(now, plant.output(), driver, outgoing);
    for (const hal::CanFrame& out : outgoing)
      EXPECT_EQ(vehicle.send(out), hal::SendStatus::kSent);
    const model::PlantInputs inputs = adapter.plant_inputs(now, driver);
    for (int s = 0; s < substeps; ++s)
      plant.step(inputs);

    while (tcu.receive(frame) == hal::ReceiveStatus::kReceived) {
      if (!plant_crc_ok(frame)) ++result.bad_crc_at_tcu;
      result.seen_by_tcu.push_back(frame);
    }
  }
  result.end = plant.output();
  result.counters = adapter.counters();
  return result;
}

TEST(VehicleCanClosedLoop, ClosingTheClutchInFirstGearAcceleratesTheCar) {
  const LaunchRun run = run_launch(3000);
  EXPECT_GT(run.end.truth.v_m_s, run.start.truth.v_m_s + model::kmh_to_m_s(10.0));
  EXPECT_EQ(run.end.truth.mechanical_gear, 1);
  EXPECT_EQ(run.end.truth.clutch_state, model::ClutchState::locked);
  EXPECT_GT(run.end.truth.clutch_capacity_nm, 240.0);

  // Every command was accepted, nothing rejected, nothing timed out.
  const std::size_t accepted = run.counters.clutch_command.accepted +
                               run.counters.gear_command.accepted +
                               run.counters.engine_request.accepted;
  EXPECT_EQ(accepted, run.commands_sent);
  EXPECT_EQ(run.counters.clutch_command.rejected() + run.counters.gear_command.rejected() +
                run.counters.engine_request.rejected(),
            0U);

  // The TCU saw every message at its rate with good CRCs, and the sensor values of the plant.
  EXPECT_EQ(run.bad_crc_at_tcu, 0U);
  EXPECT_EQ(frames_with_id(run.seen_by_tcu, can::CLU_ClutchStatus::kFrameId).size(), 600U);
  EXPECT_EQ(frames_with_id(run.seen_by_tcu, can::DRV_DriverControls::kFrameId).size(), 300U);
  const auto output_speed = last_decoded<can::SPD_OutputSpeed>(run.seen_by_tcu);
  ASSERT_TRUE(output_speed.has_value());
  EXPECT_GT(output_speed->OutputShaftSpeed_rpm,
            model::rad_s_to_rpm(run.start.sensors.output_speed_rad_s) + 100.0);
  const auto gear = last_decoded<can::GEA_GearStatus>(run.seen_by_tcu);
  ASSERT_TRUE(gear.has_value());
  EXPECT_EQ(gear->GearEngaged, can::GEA_GearStatus::GearEngagedValue::Gear1);
  const auto clutch = last_decoded<can::CLU_ClutchStatus>(run.seen_by_tcu);
  ASSERT_TRUE(clutch.has_value());
  EXPECT_EQ(clutch->ClutchActuatorState, can::CLU_ClutchStatus::ClutchActuatorStateValue::Ready);
}

TEST(VehicleCanClosedLoop, ReproducibleBitForBit) {
  const LaunchRun first = run_launch(500);
  const LaunchRun second = run_launch(500);
  EXPECT_EQ(first.seen_by_tcu, second.seen_by_tcu);
  EXPECT_EQ(first.end.truth.v_m_s, second.end.truth.v_m_s);
  EXPECT_EQ(first.end.truth.speeds.w_e_rad_s, second.end.truth.speeds.w_e_rad_s);
}

}  // namespace
}  // namespace flyshift::plant
