// VehicleCanAdapter, transmit side: the plant's sensor output -> the frames of the ECU, the
// actuators, the speed sensors and the driver controls, with the message faults.
#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <type_traits>

#include "flyshift/hal/clock.hpp"
#include "flyshift/model/engine.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"

namespace flyshift::plant {

namespace {

using hal::kNsPerMs;
constexpr double kForkEngagedMm = 8.0;  // nominal fork travel from neutral into a gear

void require_frame(const can::CodecResult& result) {
  // Only a span of the wrong size stops a frame; the arrays here have the message's size.
  if (!result.frame_done()) throw std::logic_error("vehicle CAN adapter: payload size mismatch");
}

// The message's signal a fault sends beyond its DBC range: its raw field at the raw maximum.
template <typename Message>
void put_out_of_range(std::span<std::uint8_t> payload) {
  typename Message::Raw raw{};
  require_frame(Message::unpack(payload, raw));
  if constexpr (std::is_same_v<Message, can::CLU_ClutchStatus>) {
    raw.ClutchCapacityMeasured_Nm = 0xFFFU;  // 819 N m, range 0..800
  } else if constexpr (std::is_same_v<Message, can::ECU_EngineStatus>) {
    raw.AcceleratorPedal_pct = 0x3FFU;  // 102.3 %, range 0..100
  } else if constexpr (std::is_same_v<Message, can::DRV_DriverControls>) {
    raw.BrakePressure_bar = 0xFFFU;  // 204.75 bar, range 0..200
  }
  require_frame(Message::pack(raw, payload));
}

// Packs and E2E-protects one message; `corrupt_crc` inverts the CRC afterwards.
template <typename Message>
hal::CanFrame protected_frame(const typename Message::template Physical<double>& physical,
                              std::uint8_t alive_counter, const MessageFaults& fault) {
  std::array<std::uint8_t, Message::kLengthBytes> payload{};
  require_frame(Message::pack(physical, payload));
  if (fault.out_of_range) put_out_of_range<Message>(payload);
  require_frame(Message::e2e_protect(payload, alive_counter));
  if (fault.corrupt_crc) payload[Message::kE2eCrcByte] ^= 0xFFU;
  return hal::CanFrame::classic(Message::kFrameId, payload);
}

// Fork position of a gear's side: odd gears one way, even gears the other.
double fork_side_mm(int gear) {
  if (gear < 1) return 0.0;
  return gear % 2 == 1 ? kForkEngagedMm : -kForkEngagedMm;
}

}  // namespace

double VehicleCanAdapter::read_speed_rpm(SpeedSensor sensor, double speed_rad_s) {
  return speed_channels_[static_cast<std::size_t>(sensor)].read(model::rad_s_to_rpm(speed_rad_s),
                                                                faults_.speed_sensor(sensor));
}

can::CLU_ClutchStatus::Physical<double> VehicleCanAdapter::clutch_status(
    std::int64_t now_ns, const model::PlantSensors& sensors) const {
  using Message = can::CLU_ClutchStatus;
  using State = Message::ClutchActuatorStateValue;
  using Code = Message::ClutchFaultCodeValue;
  Message::Physical<double> status;
  status.ClutchCapacityMeasured_Nm = sensors.clutch_capacity_nm;
  status.ClutchPosition_pct =
      options_.clutch_characteristic.position_pct(sensors.clutch_capacity_nm);
  status.ClutchFaultActive = false;
  status.ClutchFaultCode = Code::None;
  const double command_nm = commanded_clutch_nm(now_ns);
  const double error_nm = sensors.clutch_capacity_nm - command_nm;
  if (error_nm < -options_.clutch_settled_nm) {
    status.ClutchActuatorState = State::Engaging;
  } else if (error_nm > options_.clutch_settled_nm) {
    status.ClutchActuatorState = State::Moving;
  } else {
    status.ClutchActuatorState =
        clutch_mode_ == can::TCU_ClutchCommand::ClutchControlModeValue::Hold ? State::Holding
                                                                             : State::Ready;
  }
  if (!clutch_rx_.ever_accepted()) status.ClutchActuatorState = State::Init;
  if (clutch_rx_.timed_out(now_ns)) {
    status.ClutchFaultActive = true;
    status.ClutchFaultCode = Code::CommandTimeout;
    if (options_.clutch_on_timeout == ClutchTimeoutAction::hold) {
      status.ClutchActuatorState = State::Holding;
    }
  }
  if (faults_.clutch_stuck && faults_.clutch_stuck_reported) {
    status.ClutchActuatorState = State::Fault;
    status.ClutchFaultActive = true;
    status.ClutchFaultCode = Code::Stuck;
  }
  return status;
}

can::GEA_GearStatus::Physical<double> VehicleCanAdapter::gear_status(
    std::int64_t now_ns, const model::PlantSensors& sensors) const {
  using Message = can::GEA_GearStatus;
  using State = Message::GearActuatorStateValue;
  using Code = Message::GearFaultCodeValue;
  Message::Physical<double> status;
  status.GearEngaged = static_cast<Message::GearEngagedValue>(sensors.engaged_gear);
  status.GearNeutral = sensors.gear_phase == model::GearPhase::neutral;
  status.GearSynchronising = sensors.gear_phase == model::GearPhase::synchronising;
  status.GearFaultActive = false;
  status.GearFaultCode = Code::None;
  if (faults_.gear_reports_two_gears) {
    // In a gear and in neutral at once; in neutral, the gear it last had besides.
    status.GearNeutral = true;
    if (sensors.engaged_gear == 0) {
      status.GearEngaged = static_cast<Message::GearEngagedValue>(last_engaged_gear_);
    }
  }
  switch (sensors.gear_phase) {
    case model::GearPhase::engaged:
      status.SelectorForkPosition_mm = fork_side_mm(sensors.engaged_gear);
      break;
    case model::GearPhase::disengaging:
      status.SelectorForkPosition_mm = 0.5 * fork_side_mm(last_engaged_gear_);
      break;
    case model::GearPhase::neutral:
      status.SelectorForkPosition_mm = 0.0;
      break;
    case model::GearPhase::synchronising:
    case model::GearPhase::engaging:
      status.SelectorForkPosition_mm = 0.5 * fork_side_mm(gear_command(now_ns));
      break;
  }
  if (sensors.gear_phase == model::GearPhase::disengaging) {
    status.GearActuatorState = State::Moving;
  } else if (sensors.gear_phase == model::GearPhase::synchronising ||
             sensors.gear_phase == model::GearPhase::engaging) {
    status.GearActuatorState = State::Engaging;
  } else {
    status.GearActuatorState = gear_request_ == can::TCU_GearCommand::GearActuatorRequestValue::Hold
                                   ? State::Holding
                                   : State::Ready;
  }
  if (!gear_rx_.ever_accepted()) status.GearActuatorState = State::Init;
  if (gear_rx_.timed_out(now_ns)) {
    status.GearFaultActive = true;
    status.GearFaultCode = Code::CommandTimeout;
    if (options_.gear_on_timeout == GearTimeoutAction::hold) {
      status.GearActuatorState = State::Holding;
    }
  }
  return status;
}

std::uint8_t VehicleCanAdapter::take_counter(std::size_t k, bool frozen) {
  TxChannel& channel = tx_[k];
  if (frozen && channel.last_counter.has_value()) return *channel.last_counter;
  const std::uint8_t counter = channel.next_counter;
  channel.last_counter = counter;
  channel.next_counter = can::next_alive_counter(counter);
  return counter;
}

MessageFaults VehicleCanAdapter::message_faults(std::uint32_t frame_id) const {
  const auto found = faults_.messages.find(frame_id);
  return found == faults_.messages.end() ? MessageFaults{} : found->second;
}

void VehicleCanAdapter::dispatch(hal::CanFrame frame, const MessageFaults& fault,
                                 std::int64_t now_ns, std::vector<hal::CanFrame>& out) {
  if (fault.drop) return;
  if (fault.delay_ms > 0) {
    delayed_.emplace(now_ns + static_cast<std::int64_t>(fault.delay_ms) * kNsPerMs, frame);
    return;
  }
  frame.timestamp_ns = now_ns;
  out.push_back(frame);
}

std::size_t VehicleCanAdapter::transmit(std::int64_t now_ns, const model::PlantOutput& output,
                                        const DriverControls& driver,
                                        std::vector<hal::CanFrame>& out) {
  const std::size_t before = out.size();
  const model::PlantSensors& sensors = output.sensors;
  measured_clutch_nm_ = sensors.clutch_capacity_nm;
  if (sensors.engaged_gear > 0) last_engaged_gear_ = sensors.engaged_gear;
  reported_gear_ = sensors.engaged_gear;
  // A slow clutch actuator: the command slews towards the TCU's at the fault's limit.
  const double dt_s = static_cast<double>(now_ns - last_transmit_ns_) * 1e-9;
  last_transmit_ns_ = now_ns;
  if (faults_.clutch_slew_limit_nm_s > 0.0 && dt_s > 0.0) {
    const double wanted = commanded_clutch_nm(now_ns);
    const double room = faults_.clutch_slew_limit_nm_s * dt_s;
    slow_clutch_nm_ += std::clamp(wanted - slow_clutch_nm_, -room, room);
  }

  while (!delayed_.empty() && delayed_.begin()->first <= now_ns) {
    hal::CanFrame frame = delayed_.begin()->second;
    frame.timestamp_ns = now_ns;
    out.push_back(frame);
    delayed_.erase(delayed_.begin());
  }

  for (std::size_t k = 0; k < tx_.size(); ++k) {
    if (!tx_[k].schedule.due(now_ns)) continue;
    const std::uint32_t frame_id = kTransmitPhases[k].frame_id;
    const MessageFaults fault = message_faults(frame_id);
    // Encodes `physical` as message M with this channel's counter and faults.
    const auto send = [&](auto message, const auto& physical) {
      using Message = typename decltype(message)::type;
      const std::uint8_t counter = take_counter(k, fault.freeze_alive_counter);
      dispatch(protected_frame<Message>(physical, counter, fault), fault, now_ns, out);
    };
    switch (frame_id) {
      case can::CLU_ClutchStatus::kFrameId:
        send(std::type_identity<can::CLU_ClutchStatus>{}, clutch_status(now_ns, sensors));
        break;
      case can::ECU_EngineData::kFrameId: {
        can::ECU_EngineData::Physical<double> data;
        data.EngineSpeed_rpm = read_speed_rpm(SpeedSensor::engine, sensors.engine_speed_rad_s);
        data.EngineRunning = data.EngineSpeed_rpm >= options_.engine.stall_rpm;
        data.EngineSpeedValid = true;
        data.EngineTorqueValid = true;
        data.EngineTorqueActual_Nm = sensors.engine_torque_nm;
        data.EngineTorqueDriverDemand_Nm = sensors.driver_demand_torque_nm;
        send(std::type_identity<can::ECU_EngineData>{}, data);
        break;
      }
      case can::SPD_PrimarySpeed::kFrameId: {
        can::SPD_PrimarySpeed::Physical<double> speed;
        speed.PrimarySpeedQuality = can::SPD_PrimarySpeed::PrimarySpeedQualityValue::Valid;
        speed.PrimaryShaftSpeed_rpm =
            read_speed_rpm(SpeedSensor::primary, sensors.primary_speed_rad_s);
        send(std::type_identity<can::SPD_PrimarySpeed>{}, speed);
        break;
      }
      case can::GEA_GearStatus::kFrameId:
        send(std::type_identity<can::GEA_GearStatus>{}, gear_status(now_ns, sensors));
        break;
      case can::ECU_EngineStatus::kFrameId: {
        can::ECU_EngineStatus::Physical<double> status;
        status.TorqueInterventionActive = sensors.intervention_active;
        status.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::NoFault;
        status.AcceleratorPedal_pct = 100.0 * sensors.tvo;
        status.EngineTorqueMaxAvailable_Nm =
            model::full_load_torque_nm(options_.engine, sensors.engine_speed_rad_s);
        send(std::type_identity<can::ECU_EngineStatus>{}, status);
        break;
      }
      case can::SPD_OutputSpeed::kFrameId: {
        can::SPD_OutputSpeed::Physical<double> speed;
        speed.OutputSpeedQuality = can::SPD_OutputSpeed::OutputSpeedQualityValue::Valid;
        speed.OutputShaftSpeed_rpm =
            read_speed_rpm(SpeedSensor::output, sensors.output_speed_rad_s);
        send(std::type_identity<can::SPD_OutputSpeed>{}, speed);
        break;
      }
      case can::SPD_FlywheelSpeed::kFrameId: {
        can::SPD_FlywheelSpeed::Physical<double> speed;
        speed.FlywheelSpeedQuality = can::SPD_FlywheelSpeed::FlywheelSpeedQualityValue::Valid;
        speed.FlywheelSpeed_rpm =
            read_speed_rpm(SpeedSensor::flywheel, sensors.flywheel_speed_rad_s);
        send(std::type_identity<can::SPD_FlywheelSpeed>{}, speed);
        break;
      }
      case can::DRV_DriverControls::kFrameId: {
        can::DRV_DriverControls::Physical<double> controls;
        controls.SelectorPosition =
            static_cast<can::DRV_DriverControls::SelectorPositionValue>(driver.selector);
        if (faults_.selector_override >= 0) {
          controls.SelectorPosition = static_cast<can::DRV_DriverControls::SelectorPositionValue>(
              faults_.selector_override);
        }
        controls.KickdownSwitch = driver.kickdown;
        controls.PaddleUp = driver.paddle_up;
        controls.PaddleDown = driver.paddle_down;
        controls.BrakePedalSwitch = driver.brake_switch;
        controls.BrakePressure_bar = driver.brake_pressure_bar;
        send(std::type_identity<can::DRV_DriverControls>{}, controls);
        break;
      }
      default:
        throw std::logic_error("vehicle CAN adapter: no encoder for a scheduled message");
    }
  }
  return out.size() - before;
}

}  // namespace flyshift::plant
