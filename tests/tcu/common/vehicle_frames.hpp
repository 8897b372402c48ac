// A hand-built rest of the vehicle for the TCU tests: the frames the ECU, the actuators, the
// speed sensors and the driver controls send, at their DBC cycle times, packed with the
// generated codecs and E2E-protected (alive counter + CRC). The car cruises in second gear
// at 2000 rpm, clutch locked, selector D; speeds are consistent (eq. 6), so the TCU goes to
// Normal and stays there. `drop_engine_data_from_ms` makes ECU_EngineData stop from that
// step on (the TCU then reports the loss). The car can be set otherwise (speeds, gear, the
// clutch's report), and `keep` and `tamper` drop or change single frames, for the tests of
// the TCU's reactions.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::tcu_test {

class VehicleFrames {
 public:
  static constexpr double kEngineRpm = 2000.0;
  static constexpr double kGearRatio = 2.2;
  static constexpr double kAlphaP = 4.0 / 3.5;
  static constexpr double kAlphaS = 2.0;

  std::uint32_t drop_engine_data_from_ms = UINT32_MAX;
  double engine_rpm = kEngineRpm;
  double output_rpm = kEngineRpm / kGearRatio;
  double primary_rpm = kEngineRpm;  // tau(gear) x output_rpm with a gear in
  int gear = 2;
  double clutch_capacity_nm = 400.0;
  // Whether the frame of `id` due at step k is sent (nullptr: all are), and what is done to
  // it after packing and protection (nullptr: nothing).
  bool (*keep)(std::uint32_t id, std::uint32_t k) = nullptr;
  void (*tamper)(hal::CanFrame& frame, std::uint32_t k) = nullptr;

  // Appends the frames due at step `k` (1-ms steps), in identifier order.
  void frames_at(std::uint32_t k, std::vector<hal::CanFrame>& out) {
    namespace can = flyshift::can;
    const std::size_t first = out.size();
    frames_due(k, out);
    std::size_t kept = first;
    for (std::size_t i = first; i < out.size(); ++i) {
      if (keep != nullptr && !keep(out[i].id, k)) continue;
      if (tamper != nullptr) tamper(out[i], k);
      out[kept++] = out[i];
    }
    out.resize(kept);
  }

 private:
  void frames_due(std::uint32_t k, std::vector<hal::CanFrame>& out) {
    namespace can = flyshift::can;
    if (k % can::CLU_ClutchStatus::kCycleTime_ms == 0) {
      can::CLU_ClutchStatus::Physical<double> p{};
      p.ClutchActuatorState = can::CLU_ClutchStatus::ClutchActuatorStateValue::Holding;
      p.ClutchPosition_pct = 0.0;
      p.ClutchCapacityMeasured_Nm = clutch_capacity_nm;
      p.ClutchFaultCode = can::CLU_ClutchStatus::ClutchFaultCodeValue::None;
      emit<can::CLU_ClutchStatus>(p, counters_[0], out);
    }
    if (k % can::ECU_EngineData::kCycleTime_ms == 0 && k < drop_engine_data_from_ms) {
      can::ECU_EngineData::Physical<double> p{};
      p.EngineRunning = true;
      p.EngineSpeedValid = true;
      p.EngineTorqueValid = true;
      p.EngineSpeed_rpm = engine_rpm;
      p.EngineTorqueActual_Nm = 60.0;
      p.EngineTorqueDriverDemand_Nm = 60.0;
      emit<can::ECU_EngineData>(p, counters_[1], out);
    }
    if (k % can::SPD_PrimarySpeed::kCycleTime_ms == 0) {
      can::SPD_PrimarySpeed::Physical<double> p{};
      p.PrimarySpeedQuality = can::SPD_PrimarySpeed::PrimarySpeedQualityValue::Valid;
      p.PrimaryShaftSpeed_rpm = primary_rpm;
      emit<can::SPD_PrimarySpeed>(p, counters_[2], out);
    }
    if (k % can::GEA_GearStatus::kCycleTime_ms == 0) {
      can::GEA_GearStatus::Physical<double> p{};
      p.GearActuatorState = can::GEA_GearStatus::GearActuatorStateValue::Holding;
      p.GearEngaged = static_cast<can::GEA_GearStatus::GearEngagedValue>(gear);
      p.GearNeutral = gear == 0;
      p.SelectorForkPosition_mm = 8.0;
      p.GearFaultCode = can::GEA_GearStatus::GearFaultCodeValue::None;
      emit<can::GEA_GearStatus>(p, counters_[3], out);
    }
    if (k % can::ECU_EngineStatus::kCycleTime_ms == 0) {
      can::ECU_EngineStatus::Physical<double> p{};
      p.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::NoFault;
      p.AcceleratorPedal_pct = 30.0;
      p.EngineTorqueMaxAvailable_Nm = 180.0;
      emit<can::ECU_EngineStatus>(p, counters_[4], out);
    }
    if (k % can::SPD_OutputSpeed::kCycleTime_ms == 0) {
      can::SPD_OutputSpeed::Physical<double> p{};
      p.OutputSpeedQuality = can::SPD_OutputSpeed::OutputSpeedQualityValue::Valid;
      p.OutputShaftSpeed_rpm = output_rpm;
      emit<can::SPD_OutputSpeed>(p, counters_[5], out);
    }
    if (k % can::SPD_FlywheelSpeed::kCycleTime_ms == 0) {
      can::SPD_FlywheelSpeed::Physical<double> p{};
      p.FlywheelSpeedQuality = can::SPD_FlywheelSpeed::FlywheelSpeedQualityValue::Valid;
      p.FlywheelSpeed_rpm = kAlphaP * engine_rpm - kAlphaS * output_rpm;  // eq. 6
      emit<can::SPD_FlywheelSpeed>(p, counters_[6], out);
    }
    if (k % can::DRV_DriverControls::kCycleTime_ms == 0) {
      can::DRV_DriverControls::Physical<double> p{};
      p.SelectorPosition = can::DRV_DriverControls::SelectorPositionValue::Drive;
      emit<can::DRV_DriverControls>(p, counters_[7], out);
    }
  }

  template <typename Message>
  static void emit(const typename Message::template Physical<double>& physical,
                   std::uint8_t& counter, std::vector<hal::CanFrame>& out) {
    hal::CanFrame frame{};
    frame.id = Message::kFrameId;
    frame.length = static_cast<std::uint8_t>(Message::kLengthBytes);
    static_cast<void>(Message::pack(physical, frame.payload()));
    static_cast<void>(Message::e2e_protect(frame.payload(), counter));
    counter = static_cast<std::uint8_t>((counter + 1U) & 0x0FU);
    out.push_back(frame);
  }

  std::array<std::uint8_t, 8> counters_{};
};

}  // namespace flyshift::tcu_test
