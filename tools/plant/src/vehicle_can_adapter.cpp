// VehicleCanAdapter: construction, the fault switches and the receive side (TCU commands ->
// plant inputs). The transmit side is in vehicle_can_transmit.cpp.
#include "flyshift/plant/vehicle_can_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "flyshift/hal/clock.hpp"

namespace flyshift::plant {

namespace {

using hal::kNsPerMs;

VehicleCanOptions validated(VehicleCanOptions options) {
  if (options.command_timeout_cycles < 1) {
    throw std::invalid_argument("vehicle CAN options: command_timeout_cycles must be >= 1");
  }
  if (!(std::isfinite(options.clutch_settled_nm) && options.clutch_settled_nm >= 0.0)) {
    throw std::invalid_argument("vehicle CAN options: clutch_settled_nm must be finite, >= 0");
  }
  return options;
}

std::int64_t cycle_ns(std::uint32_t frame_id) {
  for (const can::MessageInfo& message : can::kMessages) {
    if (message.frame_id == frame_id && !message.is_extended) {
      return static_cast<std::int64_t>(message.cycle_time_ms) * kNsPerMs;
    }
  }
  throw std::logic_error("vehicle CAN adapter: message not in the DBC");
}

// SplitMix64 (Steele, Lea, Flood 2014): independent seeds for the sensors from one seed.
std::uint64_t split_mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

// The frame as a TCU command of message M: length, CRC and alive counter checked, decoded,
// every signal within its DBC range. Counts the reason and returns nothing otherwise.
template <typename Message>
std::optional<typename Message::template Physical<double>> admit(CommandSupervisor& supervisor,
                                                                 const hal::CanFrame& frame,
                                                                 std::int64_t now_ns) {
  const auto payload = frame.payload();
  if (frame.is_rtr() || frame.is_fd() || payload.size() != Message::kLengthBytes) {
    supervisor.reject(CommandVerdict::wrong_length);
    return std::nullopt;
  }
  if (!Message::e2e_crc_ok(payload)) {
    supervisor.reject(CommandVerdict::bad_crc);
    return std::nullopt;
  }
  typename Message::template Physical<double> command{};
  const can::CodecResult result = Message::unpack(payload, command);
  if (!supervisor.check_sequence(command.AliveCounter, now_ns)) return std::nullopt;
  if (!result.ok()) {
    supervisor.reject(CommandVerdict::invalid_value);
    return std::nullopt;
  }
  return command;
}

}  // namespace

VehicleCanAdapter::TxChannel::TxChannel(const TransmitPhase& message)
    : schedule(cycle_ns(message.frame_id), message.phase_ms * kNsPerMs) {}

VehicleCanAdapter::TxChannels VehicleCanAdapter::make_tx_channels() {
  return []<std::size_t... k>(std::index_sequence<k...>) {
    return TxChannels{TxChannel(kTransmitPhases[k])...};
  }
  (std::make_index_sequence<kTransmitPhases.size()>{});
}

VehicleCanAdapter::VehicleCanAdapter(VehicleCanOptions options,
                                     const model::InitialCondition& initial)
    : options_(validated(std::move(options))),
      clutch_rx_(cycle_ns(can::TCU_ClutchCommand::kFrameId), options_.command_timeout_cycles),
      gear_rx_(cycle_ns(can::TCU_GearCommand::kFrameId), options_.command_timeout_cycles),
      engine_rx_(cycle_ns(can::TCU_EngineRequest::kFrameId), options_.command_timeout_cycles),
      tx_(make_tx_channels()),
      speed_channels_{
          SpeedSensorChannel(split_mix(options_.noise_seed + 0U)),
          SpeedSensorChannel(split_mix(options_.noise_seed + 1U)),
          SpeedSensorChannel(split_mix(options_.noise_seed + 2U)),
          SpeedSensorChannel(split_mix(options_.noise_seed + 3U)),
      } {
  reset(initial);
}

void VehicleCanAdapter::reset(const model::InitialCondition& initial) {
  clutch_rx_.reset();
  gear_rx_.reset();
  engine_rx_.reset();
  ignored_ = 0;
  clutch_command_nm_ = initial.clutch_capacity_nm;
  clutch_mode_ = can::TCU_ClutchCommand::ClutchControlModeValue::Hold;
  gear_command_ = initial.gear >= 1 && initial.gear <= model::kGearCount ? initial.gear : 0;
  gear_request_ = can::TCU_GearCommand::GearActuatorRequestValue::Hold;
  intervention_ = {};
  measured_clutch_nm_ = initial.clutch_capacity_nm;
  stuck_clutch_nm_ = initial.clutch_capacity_nm;
  slow_clutch_nm_ = initial.clutch_capacity_nm;
  last_transmit_ns_ = 0;
  reported_gear_ = gear_command_;
  stuck_gear_ = gear_command_;
  last_engaged_gear_ = gear_command_;
  for (TxChannel& channel : tx_) {
    channel.schedule.reset();
    channel.next_counter = 0;
    channel.last_counter.reset();
  }
  delayed_.clear();
  for (SpeedSensorChannel& channel : speed_channels_)
    channel.reset();
}

void VehicleCanAdapter::set_faults(const VehicleFaults& faults) {
  for (const auto& [frame_id, fault] : faults.messages) {
    const bool sent =
        std::any_of(kTransmitPhases.begin(), kTransmitPhases.end(),
                    [id = frame_id](const TransmitPhase& m) { return m.frame_id == id; });
    if (!sent) {
      throw std::invalid_argument(
          "vehicle faults: a message fault on a frame the plant does not send");
    }
  }
  for (const auto& [frame_id, fault] : faults.messages) {
    const bool has_out_of_range = frame_id == can::CLU_ClutchStatus::kFrameId ||
                                  frame_id == can::ECU_EngineStatus::kFrameId ||
                                  frame_id == can::DRV_DriverControls::kFrameId;
    if (fault.out_of_range && !has_out_of_range) {
      throw std::invalid_argument(
          "vehicle faults: out_of_range on a message with no raw value outside its range");
    }
  }
  for (const SpeedSensorFault& fault : faults.speed_sensors) {
    if (!(std::isfinite(fault.noise_rpm) && fault.noise_rpm >= 0.0)) {
      throw std::invalid_argument("vehicle faults: speed sensor noise must be finite and >= 0");
    }
    if (!(std::isfinite(fault.gain) && fault.gain > 0.0)) {
      throw std::invalid_argument("vehicle faults: speed sensor gain must be finite and > 0");
    }
  }
  if (!(std::isfinite(faults.clutch_slew_limit_nm_s) && faults.clutch_slew_limit_nm_s >= 0.0)) {
    throw std::invalid_argument("vehicle faults: clutch slew limit must be finite and >= 0");
  }
  if (faults.selector_override < -1 || faults.selector_override > 7) {
    throw std::invalid_argument("vehicle faults: selector override must be -1 or 0..7");
  }
  if (faults.clutch_stuck && !faults_.clutch_stuck) stuck_clutch_nm_ = measured_clutch_nm_;
  if (faults.clutch_slew_limit_nm_s > 0.0 && !(faults_.clutch_slew_limit_nm_s > 0.0)) {
    slow_clutch_nm_ = measured_clutch_nm_;
  }
  if (faults.gear_stuck && !faults_.gear_stuck) stuck_gear_ = reported_gear_;
  faults_ = faults;
}

void VehicleCanAdapter::receive(std::int64_t now_ns, const hal::CanFrame& frame) {
  if (frame.is_error() || frame.is_extended()) {
    ++ignored_;
    return;
  }
  switch (frame.id) {
    case can::TCU_ClutchCommand::kFrameId:
      receive_clutch_command(now_ns, frame);
      return;
    case can::TCU_GearCommand::kFrameId:
      receive_gear_command(now_ns, frame);
      return;
    case can::TCU_EngineRequest::kFrameId:
      receive_engine_request(now_ns, frame);
      return;
    default:
      ++ignored_;
      return;
  }
}

void VehicleCanAdapter::receive_clutch_command(std::int64_t now_ns, const hal::CanFrame& frame) {
  using Message = can::TCU_ClutchCommand;
  using Mode = Message::ClutchControlModeValue;
  const auto command = admit<Message>(clutch_rx_, frame, now_ns);
  if (!command.has_value()) return;
  switch (command->ClutchControlMode) {
    case Mode::Open:
      clutch_command_nm_ = 0.0;
      break;
    case Mode::Capacity:
      clutch_command_nm_ = command->ClutchCapacityTarget_Nm;
      break;
    case Mode::Position:
      clutch_command_nm_ =
          options_.clutch_characteristic.capacity_nm(command->ClutchPositionTarget_pct);
      break;
    case Mode::Hold:
      break;
  }
  clutch_mode_ = command->ClutchControlMode;
  clutch_rx_.accept(now_ns);
}

void VehicleCanAdapter::receive_gear_command(std::int64_t now_ns, const hal::CanFrame& frame) {
  using Message = can::TCU_GearCommand;
  using Request = Message::GearActuatorRequestValue;
  const auto command = admit<Message>(gear_rx_, frame, now_ns);
  if (!command.has_value()) return;
  const Request request = command->GearActuatorRequest;
  if (request == Request::Engage) {
    const int target = static_cast<int>(command->GearTarget);
    if (target > model::kGearCount) {  // Reverse, NotAvailable, undefined: refused
      gear_rx_.reject(CommandVerdict::invalid_value);
      return;
    }
    gear_command_ = target;
  } else if (request == Request::Disengage) {
    gear_command_ = 0;
  } else if (request != Request::Hold) {  // Reserved
    gear_rx_.reject(CommandVerdict::invalid_value);
    return;
  }
  gear_request_ = request;
  gear_rx_.accept(now_ns);
}

void VehicleCanAdapter::receive_engine_request(std::int64_t now_ns, const hal::CanFrame& frame) {
  using Message = can::TCU_EngineRequest;
  using Mode = Message::TorqueInterventionModeValue;
  const auto command = admit<Message>(engine_rx_, frame, now_ns);
  if (!command.has_value()) return;
  model::TorqueIntervention intervention;
  switch (command->TorqueInterventionMode) {
    case Mode::None:
      intervention.mode = model::InterventionMode::none;
      break;
    case Mode::Limit:
      intervention.mode = model::InterventionMode::limit;
      break;
    case Mode::Set:
      intervention.mode = model::InterventionMode::set;
      break;
    case Mode::Reserved:
      engine_rx_.reject(CommandVerdict::invalid_value);
      return;
  }
  if (!command->TcuReady) intervention.mode = model::InterventionMode::none;
  if (intervention.mode != model::InterventionMode::none) {
    intervention.torque_nm = command->TorqueInterventionRequest_Nm;
    intervention.fast_path = command->TorqueInterventionFastPath;
  }
  intervention_ = intervention;
  engine_rx_.accept(now_ns);
}

double VehicleCanAdapter::clutch_command_nm(std::int64_t now_ns) const {
  if (faults_.clutch_stuck) return stuck_clutch_nm_;
  if (faults_.clutch_slew_limit_nm_s > 0.0) return slow_clutch_nm_;
  return commanded_clutch_nm(now_ns);
}

double VehicleCanAdapter::commanded_clutch_nm(std::int64_t now_ns) const {
  if (clutch_rx_.timed_out(now_ns) && options_.clutch_on_timeout == ClutchTimeoutAction::open) {
    return 0.0;
  }
  return clutch_command_nm_;
}

int VehicleCanAdapter::gear_command(std::int64_t now_ns) const {
  if (faults_.gear_stuck) return stuck_gear_;
  if (faults_.gear_fails_to_engage && reported_gear_ == 0) return 0;
  if (gear_rx_.timed_out(now_ns) && options_.gear_on_timeout == GearTimeoutAction::neutral) {
    return 0;
  }
  return gear_command_;
}

model::TorqueIntervention VehicleCanAdapter::intervention(std::int64_t now_ns) const {
  if (faults_.ecu_ignores_torque_requests || engine_rx_.timed_out(now_ns)) return {};
  return intervention_;
}

model::PlantInputs VehicleCanAdapter::plant_inputs(std::int64_t now_ns,
                                                   const DriverControls& driver) const {
  model::PlantInputs inputs;
  inputs.tvo = driver.tvo > 0.0 ? std::min(driver.tvo, 1.0) : 0.0;  // NaN -> 0
  inputs.clutch_capacity_command_nm = clutch_command_nm(now_ns);
  inputs.gear_command = gear_command(now_ns);
  inputs.intervention = intervention(now_ns);
  inputs.brake_pressure_bar = driver.brake_pressure_bar > 0.0 ? driver.brake_pressure_bar : 0.0;
  return inputs;
}

ReceiveCounters VehicleCanAdapter::counters() const {
  return {clutch_rx_.counters(), gear_rx_.counters(), engine_rx_.counters(), ignored_};
}

bool VehicleCanAdapter::timed_out(TcuCommand command, std::int64_t now_ns) const {
  switch (command) {
    case TcuCommand::clutch:
      return clutch_rx_.timed_out(now_ns);
    case TcuCommand::gear:
      return gear_rx_.timed_out(now_ns);
    case TcuCommand::engine:
      return engine_rx_.timed_out(now_ns);
  }
  return false;
}

}  // namespace flyshift::plant
