// Plant sensor output -> frames: cycle times, phases, alive counters, CRCs and values.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <vector>

#include "flyshift/model/engine.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "tcu_frames.hpp"

namespace flyshift::plant {
namespace {

using namespace flyshift::plant::test;  // NOLINT(google-build-using-namespace)
using model::rpm_to_rad_s;

constexpr std::int64_t kMs = 1'000'000;

// A plant output whose sensors and truth differ everywhere, so that a value taken from the
// truth shows.
model::PlantOutput sample_output() {
  model::PlantOutput output;
  model::PlantSensors& s = output.sensors;
  s.engine_speed_rad_s = rpm_to_rad_s(3123.4);
  s.primary_speed_rad_s = rpm_to_rad_s(3101.1);
  s.output_speed_rad_s = rpm_to_rad_s(1409.9);
  s.flywheel_speed_rad_s = rpm_to_rad_s(-4567.3);
  s.engine_torque_nm = 97.3;
  s.driver_demand_torque_nm = 121.6;
  s.intervention_active = true;
  s.tvo = 0.537;
  s.clutch_capacity_nm = 92.3;
  s.engaged_gear = 3;
  s.gear_phase = model::GearPhase::engaged;
  model::PlantTruth& t = output.truth;
  t.speeds.w_e_rad_s = 1.0;
  t.speeds.w_p_rad_s = 2.0;
  t.speeds.w_l_rad_s = 3.0;
  t.w_f_rad_s = 4.0;
  t.T_e_nm = 5.0;
  t.clutch_capacity_nm = 6.0;
  t.mechanical_gear = 1;
  return output;
}

std::vector<hal::CanFrame> run(VehicleCanAdapter& adapter, const model::PlantOutput& output,
                               const DriverControls& driver, std::int64_t from_ms,
                               std::int64_t to_ms) {
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = from_ms; t <= to_ms; ++t) {
    const std::size_t before = frames.size();
    const std::size_t appended = adapter.transmit(t * kMs, output, driver, frames);
    EXPECT_EQ(appended, frames.size() - before);
  }
  return frames;
}

bool crc_ok(const hal::CanFrame& frame) {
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

TEST(VehicleCanTransmit, EveryMessageAtItsCycleWithItsPhaseCounterAndCrc) {
  VehicleCanAdapter adapter;
  const auto frames = run(adapter, sample_output(), {}, 0, 199);
  const std::map<std::uint32_t, std::uint32_t> cycle_ms{
      {can::CLU_ClutchStatus::kFrameId, 5},   {can::ECU_EngineData::kFrameId, 5},
      {can::SPD_PrimarySpeed::kFrameId, 5},   {can::GEA_GearStatus::kFrameId, 5},
      {can::ECU_EngineStatus::kFrameId, 10},  {can::SPD_OutputSpeed::kFrameId, 10},
      {can::SPD_FlywheelSpeed::kFrameId, 10}, {can::DRV_DriverControls::kFrameId, 10}};
  std::size_t expected_total = 0;
  for (const TransmitPhase& message : kTransmitPhases) {
    SCOPED_TRACE(message.frame_id);
    const std::uint32_t cycle = cycle_ms.at(message.frame_id);
    for (const can::MessageInfo& info : can::kMessages) {
      if (info.frame_id == message.frame_id) {
        EXPECT_EQ(info.cycle_time_ms, cycle);  // the DBC's
      }
    }
    const auto selected = frames_with_id(frames, message.frame_id);
    ASSERT_EQ(selected.size(), 200U / cycle);
    expected_total += selected.size();
    for (std::size_t k = 0; k < selected.size(); ++k) {
      const hal::CanFrame& frame = selected[k];
      EXPECT_EQ(frame.timestamp_ns,
                (message.phase_ms + static_cast<std::int64_t>(k) * cycle) * kMs);
      EXPECT_EQ(alive_counter_of(frame), k % 16);
      EXPECT_TRUE(crc_ok(frame)) << k;
      EXPECT_EQ(frame.check(), hal::CanFrameError::kOk);
      EXPECT_FALSE(frame.is_fd());
      EXPECT_FALSE(frame.is_extended());
    }
  }
  EXPECT_EQ(frames.size(), expected_total);
}

TEST(VehicleCanTransmit, IdentifierOrderWithinACall) {
  VehicleCanAdapter adapter;
  model::PlantOutput output = sample_output();
  std::vector<hal::CanFrame> frames;
  // After the origin at 0 every message falls due by 17 ms (phases 0..7 ms): one call then
  // sends all eight, in identifier order.
  adapter.transmit(0, output, {}, frames);
  frames.clear();
  EXPECT_EQ(adapter.transmit(17 * kMs, output, {}, frames), 8U);
  for (std::size_t k = 1; k < frames.size(); ++k)
    EXPECT_LT(frames[k - 1].id, frames[k].id);
}

TEST(VehicleCanTransmit, ValuesAreTheSensorsWithinOneLsb) {
  VehicleCanAdapter adapter;
  const model::PlantOutput output = sample_output();
  const model::PlantSensors& s = output.sensors;
  const DriverControls driver{.selector = Selector::manual,
                              .paddle_up = true,
                              .paddle_down = false,
                              .kickdown = true,
                              .brake_switch = true,
                              .brake_pressure_bar = 12.34,
                              .tvo = 0.9};
  const auto frames = run(adapter, output, driver, 0, 10);

  const auto engine = last_decoded<can::ECU_EngineData>(frames);
  ASSERT_TRUE(engine.has_value());
  EXPECT_NEAR(engine->EngineSpeed_rpm, 3123.4, 0.25);
  EXPECT_NEAR(engine->EngineTorqueActual_Nm, 97.3, 0.25);
  EXPECT_NEAR(engine->EngineTorqueDriverDemand_Nm, 121.6, 0.25);
  EXPECT_TRUE(engine->EngineRunning);
  EXPECT_TRUE(engine->EngineSpeedValid);
  EXPECT_TRUE(engine->EngineTorqueValid);

  const auto status = last_decoded<can::ECU_EngineStatus>(frames);
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(status->TorqueInterventionActive);
  EXPECT_NEAR(status->AcceleratorPedal_pct, 53.7, 0.1);  // the plant's throttle, not the driver's
  EXPECT_NEAR(status->EngineTorqueMaxAvailable_Nm,
              model::full_load_torque_nm({}, s.engine_speed_rad_s), 0.25);
  EXPECT_EQ(status->EngineFaultState, can::ECU_EngineStatus::EngineFaultStateValue::NoFault);

  const auto primary = last_decoded<can::SPD_PrimarySpeed>(frames);
  ASSERT_TRUE(primary.has_value());
  EXPECT_NEAR(primary->PrimaryShaftSpeed_rpm, 3101.1, 0.25);
  EXPECT_EQ(primary->PrimarySpeedQuality, can::SPD_PrimarySpeed::PrimarySpeedQualityValue::Valid);
  const auto output_speed = last_decoded<can::SPD_OutputSpeed>(frames);
  ASSERT_TRUE(output_speed.has_value());
  EXPECT_NEAR(output_speed->OutputShaftSpeed_rpm, 1409.9, 0.25);
  const auto flywheel = last_decoded<can::SPD_FlywheelSpeed>(frames);
  ASSERT_TRUE(flywheel.has_value());
  EXPECT_NEAR(flywheel->FlywheelSpeed_rpm, -4567.3, 0.5);

  const auto clutch = last_decoded<can::CLU_ClutchStatus>(frames);
  ASSERT_TRUE(clutch.has_value());
  EXPECT_NEAR(clutch->ClutchCapacityMeasured_Nm, 92.3, 0.2);
  // Inverse characteristic: 92.3 N m lies between 30 (55 %) and 150 (40 %).
  EXPECT_NEAR(clutch->ClutchPosition_pct, 55.0 - (92.3 - 30.0) / 120.0 * 15.0, 0.025);

  const auto gear = last_decoded<can::GEA_GearStatus>(frames);
  ASSERT_TRUE(gear.has_value());
  EXPECT_EQ(gear->GearEngaged, can::GEA_GearStatus::GearEngagedValue::Gear3);
  EXPECT_FALSE(gear->GearNeutral);
  EXPECT_FALSE(gear->GearSynchronising);
  EXPECT_NEAR(gear->SelectorForkPosition_mm, 8.0, 0.01);

  const auto controls = last_decoded<can::DRV_DriverControls>(frames);
  ASSERT_TRUE(controls.has_value());
  EXPECT_EQ(controls->SelectorPosition, can::DRV_DriverControls::SelectorPositionValue::Manual);
  EXPECT_TRUE(controls->PaddleUp);
  EXPECT_FALSE(controls->PaddleDown);
  EXPECT_TRUE(controls->KickdownSwitch);
  EXPECT_TRUE(controls->BrakePedalSwitch);
  EXPECT_NEAR(controls->BrakePressure_bar, 12.34, 0.05);
}

TEST(VehicleCanTransmit, GearPhasesAreReported) {
  VehicleCanOptions options;
  options.command_timeout_cycles = 1000;  // one command for the whole test
  VehicleCanAdapter adapter(options);
  adapter.receive(0, gear_command(can::TCU_GearCommand::GearActuatorRequestValue::Engage, 4, 0));
  model::PlantOutput output = sample_output();
  output.sensors.engaged_gear = 0;
  using State = can::GEA_GearStatus::GearActuatorStateValue;
  struct Case {
    model::GearPhase phase;
    bool neutral;
    bool synchronising;
    State state;
    double fork_mm;  // gear 3 being left, gear 4 being engaged
  };
  const Case cases[] = {
      {model::GearPhase::disengaging, false, false, State::Moving, 4.0},
      {model::GearPhase::neutral, true, false, State::Ready, 0.0},
      {model::GearPhase::synchronising, false, true, State::Engaging, -4.0},
      {model::GearPhase::engaging, false, false, State::Engaging, -4.0},
  };
  std::vector<hal::CanFrame> frames;
  adapter.transmit(0, sample_output(), {}, frames);  // gear 3 engaged
  std::int64_t t = 0;
  for (const Case& c : cases) {
    output.sensors.gear_phase = c.phase;
    frames.clear();
    t += 5;
    for (std::int64_t k = t - 4; k <= t; ++k)
      adapter.transmit(k * kMs, output, {}, frames);
    const auto gear = last_decoded<can::GEA_GearStatus>(frames);
    ASSERT_TRUE(gear.has_value());
    EXPECT_EQ(gear->GearEngaged, can::GEA_GearStatus::GearEngagedValue::Neutral);
    EXPECT_EQ(gear->GearNeutral, c.neutral);
    EXPECT_EQ(gear->GearSynchronising, c.synchronising);
    EXPECT_EQ(gear->GearActuatorState, c.state);
    EXPECT_NEAR(gear->SelectorForkPosition_mm, c.fork_mm, 0.01);
  }
}

TEST(VehicleCanTransmit, ClutchStateFollowsTheCommand) {
  using Mode = can::TCU_ClutchCommand::ClutchControlModeValue;
  using State = can::CLU_ClutchStatus::ClutchActuatorStateValue;
  VehicleCanAdapter adapter;
  model::PlantOutput output = sample_output();
  std::vector<hal::CanFrame> frames;
  const auto status_at = [&](std::int64_t t_ms, double measured_nm) {
    output.sensors.clutch_capacity_nm = measured_nm;
    frames.clear();
    adapter.transmit(t_ms * kMs, output, {}, frames);
    return last_decoded<can::CLU_ClutchStatus>(frames)->ClutchActuatorState;
  };
  EXPECT_EQ(status_at(0, 0.0), State::Init);
  adapter.receive(5 * kMs, clutch_command(Mode::Capacity, 200.0, 0.0, 0));
  EXPECT_EQ(status_at(5, 100.0), State::Engaging);
  adapter.receive(10 * kMs, clutch_command(Mode::Capacity, 50.0, 0.0, 1));
  EXPECT_EQ(status_at(10, 100.0), State::Moving);
  adapter.receive(15 * kMs, clutch_command(Mode::Capacity, 50.0, 0.0, 2));
  EXPECT_EQ(status_at(15, 51.0), State::Ready);
  adapter.receive(20 * kMs, clutch_command(Mode::Hold, 0.0, 0.0, 3));
  EXPECT_EQ(status_at(20, 50.0), State::Holding);
}

TEST(VehicleCanTransmit, EngineNotRunningBelowStallSpeed) {
  VehicleCanAdapter adapter;
  model::PlantOutput output = sample_output();
  output.sensors.engine_speed_rad_s = rpm_to_rad_s(250.0);
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = 0; t <= 1; ++t)
    adapter.transmit(t * kMs, output, {}, frames);
  EXPECT_FALSE(last_decoded<can::ECU_EngineData>(frames)->EngineRunning);
}

TEST(VehicleCanTransmit, OutOfRangeValuesSaturate) {
  VehicleCanAdapter adapter;
  model::PlantOutput output = sample_output();
  output.sensors.primary_speed_rad_s = rpm_to_rad_s(-50.0);  // unsigned signal
  output.sensors.engine_torque_nm = 900.0;
  std::vector<hal::CanFrame> frames;
  for (std::int64_t t = 0; t <= 2; ++t)
    adapter.transmit(t * kMs, output, {}, frames);
  EXPECT_EQ(last_decoded<can::SPD_PrimarySpeed>(frames)->PrimaryShaftSpeed_rpm, 0.0);
  EXPECT_EQ(last_decoded<can::ECU_EngineData>(frames)->EngineTorqueActual_Nm, 511.75);
}

TEST(VehicleCanTransmit, DeterministicAndResettable) {
  const auto record = [](VehicleCanAdapter& adapter) {
    return run(adapter, sample_output(), {}, 0, 50);
  };
  VehicleCanAdapter a;
  VehicleCanAdapter b;
  const auto first = record(a);
  EXPECT_EQ(first, record(b));
  a.reset({});
  EXPECT_EQ(first, record(a));
}

}  // namespace
}  // namespace flyshift::plant
