// Test helpers: TCU command frames as the TCU would send them (generated codecs, E2E).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::plant::test {

namespace can = flyshift::can;

template <typename Message>
hal::CanFrame command_frame(const typename Message::template Physical<double>& physical,
                            std::uint8_t alive_counter) {
  std::array<std::uint8_t, Message::kLengthBytes> payload{};
  (void)Message::pack(physical, payload);
  (void)Message::e2e_protect(payload, alive_counter);
  return hal::CanFrame::classic(Message::kFrameId, payload);
}

inline hal::CanFrame clutch_command(can::TCU_ClutchCommand::ClutchControlModeValue mode,
                                    double capacity_nm, double position_pct,
                                    std::uint8_t alive_counter) {
  can::TCU_ClutchCommand::Physical<double> command;
  command.ClutchControlMode = mode;
  command.ClutchCapacityTarget_Nm = capacity_nm;
  command.ClutchPositionTarget_pct = position_pct;
  return command_frame<can::TCU_ClutchCommand>(command, alive_counter);
}

inline hal::CanFrame gear_command(can::TCU_GearCommand::GearActuatorRequestValue request,
                                  int target, std::uint8_t alive_counter) {
  can::TCU_GearCommand::Physical<double> command;
  command.GearActuatorRequest = request;
  command.GearTarget = static_cast<can::TCU_GearCommand::GearTargetValue>(target);
  command.SynchroForceLimit_pct = 100;
  return command_frame<can::TCU_GearCommand>(command, alive_counter);
}

inline hal::CanFrame engine_request(can::TCU_EngineRequest::TorqueInterventionModeValue mode,
                                    double torque_nm, bool fast_path, std::uint8_t alive_counter,
                                    bool tcu_ready = true) {
  can::TCU_EngineRequest::Physical<double> command;
  command.TorqueInterventionMode = mode;
  command.TorqueInterventionRequest_Nm = torque_nm;
  command.TorqueInterventionFastPath = fast_path;
  command.TcuReady = tcu_ready;
  return command_frame<can::TCU_EngineRequest>(command, alive_counter);
}

// The frames of one id, in order.
inline std::vector<hal::CanFrame> frames_with_id(const std::vector<hal::CanFrame>& frames,
                                                 std::uint32_t id) {
  std::vector<hal::CanFrame> selected;
  for (const hal::CanFrame& frame : frames) {
    if (frame.id == id) selected.push_back(frame);
  }
  return selected;
}

// Decodes the last frame of a message (checking its CRC), or nothing.
template <typename Message>
std::optional<typename Message::template Physical<double>> last_decoded(
    const std::vector<hal::CanFrame>& frames) {
  const auto selected = frames_with_id(frames, Message::kFrameId);
  if (selected.empty() || !Message::e2e_crc_ok(selected.back().payload())) return std::nullopt;
  typename Message::template Physical<double> physical;
  if (!Message::unpack(selected.back().payload(), physical).frame_done()) return std::nullopt;
  return physical;
}

inline std::uint8_t alive_counter_of(const hal::CanFrame& frame) {
  return static_cast<std::uint8_t>(frame.data[1] & 0x0FU);
}

}  // namespace flyshift::plant::test
