// Encode and send: each TX message on its cycle (the DBC's cycle times, phase-shifted so the
// messages do not all leave in one step), through the generated codecs, with E2E protection
// (CRC and alive counter) where the contract asks for it. Only the TX whitelist leaves the
// TCU. It remembers the clutch command it sent: the conditioning's actuator model follows it.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "flyshift/can/codec_support.hpp"
#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/observer.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/tcu/output_guard.hpp"
#include "flyshift/firmware/tcu/signal_conditioning.hpp"
#include "flyshift/firmware/tcu/vehicle_speed.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::firmware {

// What TCU_Status, TCU_Estimates and TCU_Faults report, besides the commands.
template <typename Scalar>
struct TransmitReport {
  const VehicleSignals<Scalar>& signals;
  const SequencerOutputs<Scalar>& sequencer;
  const ObserverEstimates<Scalar>& estimates;
  const MonitorOutputs& verdict;
};

// The TX whitelist, in TxMessage order: identifiers, cycle times, and the phase offsets of the
// schedule (ms from the first step), so that the messages do not all leave in one step.
inline constexpr std::array<std::uint32_t, kTxMessageCount> kTxIds = {
    can::TCU_ClutchCommand::kFrameId, can::TCU_GearCommand::kFrameId,
    can::TCU_EngineRequest::kFrameId, can::TCU_Status::kFrameId,
    can::TCU_Estimates1::kFrameId,    can::TCU_Estimates2::kFrameId,
    can::TCU_Faults::kFrameId,
};
inline constexpr std::array<std::uint32_t, kTxMessageCount> kTxCycleMs = {
    can::TCU_ClutchCommand::kCycleTime_ms, can::TCU_GearCommand::kCycleTime_ms,
    can::TCU_EngineRequest::kCycleTime_ms, can::TCU_Status::kCycleTime_ms,
    can::TCU_Estimates1::kCycleTime_ms,    can::TCU_Estimates2::kCycleTime_ms,
    can::TCU_Faults::kCycleTime_ms,
};
inline constexpr std::array<std::int64_t, kTxMessageCount> kTxOffsetMs = {0, 1, 2, 3, 4, 6, 8};

template <typename Scalar>
class TransmitStage {
 public:
  // The first step: every message is first due at its offset from `now_ns`.
  void start(std::int64_t now_ns) {
    for (std::size_t k = 0; k < kTxMessageCount; ++k) {
      next_ns_[k] = now_ns + kTxOffsetMs[k] * hal::kNsPerMs;
      counter_[k] = 0;
    }
  }

  // Writes the messages due at `now_ns` to `to_send` (at most one of each); returns how many.
  // Of each frame only the payload (`length` bytes) is written.
  [[nodiscard]] std::size_t run(std::int64_t now_ns, const OutputGuard<Scalar>& guard,
                                const TransmitReport<Scalar>& report,
                                const Calibration<Scalar>& calibration,
                                std::span<hal::CanFrame> to_send) {
    std::array<bool, kTxMessageCount> due{};
    for (std::size_t k = 0; k < kTxMessageCount; ++k) {
      if (now_ns < next_ns_[k]) continue;
      due[k] = true;
      const std::int64_t cycle_ns = static_cast<std::int64_t>(kTxCycleMs[k]) * hal::kNsPerMs;
      next_ns_[k] += cycle_ns;
      if (next_ns_[k] <= now_ns) next_ns_[k] = now_ns + cycle_ns;  // fell behind: no burst
    }
    const VehicleSignals<Scalar>& s = report.signals;
    const SequencerOutputs<Scalar>& q = report.sequencer;
    const ObserverEstimates<Scalar>& e = report.estimates;
    std::size_t written = 0;

    if (due[index(TxMessage::clutch_command)]) {
      emit_clutch_command(now_ns, guard.clutch(), calibration, to_send, written);
    }
    if (due[index(TxMessage::gear_command)]) {
      const GearCommand command = guard.gear(q, s, calibration);
      can::TCU_GearCommand::Physical<Scalar> m{};
      m.GearActuatorRequest =
          static_cast<can::TCU_GearCommand::GearActuatorRequestValue>(command.request);
      m.GearTarget = static_cast<can::TCU_GearCommand::GearTargetValue>(command.target);
      m.SynchroForceLimit_pct = 100U;
      static_cast<void>(
          emit<can::TCU_GearCommand>(m, TxMessage::gear_command, now_ns, to_send, written));
    }
    if (due[index(TxMessage::engine_request)]) {
      const EngineCommand<Scalar> command = guard.engine(q, calibration);
      can::TCU_EngineRequest::Physical<Scalar> m{};
      m.TorqueInterventionMode =
          static_cast<can::TCU_EngineRequest::TorqueInterventionModeValue>(command.mode);
      m.TorqueInterventionRequest_Nm = command.torque_nm;
      m.TorqueInterventionFastPath = command.fast_path;
      m.TcuReady = command.tcu_ready;
      m.ShiftInProgress = command.shift_in_progress;
      static_cast<void>(
          emit<can::TCU_EngineRequest>(m, TxMessage::engine_request, now_ns, to_send, written));
    }
    if (due[index(TxMessage::status)]) {
      can::TCU_Status::Physical<Scalar> m{};
      m.TcuOperatingMode = static_cast<can::TCU_Status::TcuOperatingModeValue>(report.verdict.mode);
      m.GearCurrent = static_cast<can::TCU_Status::GearCurrentValue>(s.engaged_gear);
      m.GearTarget = static_cast<can::TCU_Status::GearTargetValue>(
          q.shift_in_progress ? q.to_gear : s.engaged_gear);
      m.ShiftPhase = static_cast<can::TCU_Status::ShiftPhaseValue>(q.phase);
      m.ShiftStrategy = static_cast<can::TCU_Status::ShiftStrategyValue>(calibration.strategy);
      m.ShiftDirection = static_cast<can::TCU_Status::ShiftDirectionValue>(q.direction);
      m.VehicleSpeed_kph = max_of(vehicle_speed_kmh(s.w_l_rad_s, calibration), Scalar{});
      m.ClutchSlip_rpm = rad_s_to_rpm(finite_or_zero(s.w_e_rad_s - s.w_p_rad_s));
      static_cast<void>(emit<can::TCU_Status>(m, TxMessage::status, now_ns, to_send, written));
    }
    if (due[index(TxMessage::estimates1)]) {
      can::TCU_Estimates1::Physical<Scalar> m{};
      m.FlywheelSpeedEstimate_rpm = rad_s_to_rpm(finite_or_zero(e.w_f_rad_s));
      m.FlywheelEnergy_kJ = finite_or_zero(e.E_f_j) / from_double<Scalar>(1000.0);
      m.RoadLoadTorque_Nm = finite_or_zero(e.T_l_nm);
      m.RoadGrade_pct = finite_or_zero(e.grade_pct);
      static_cast<void>(
          emit<can::TCU_Estimates1>(m, TxMessage::estimates1, now_ns, to_send, written));
    }
    if (due[index(TxMessage::estimates2)]) {
      can::TCU_Estimates2::Physical<Scalar> m{};
      m.ClutchTorqueEstimate_Nm = finite_or_zero(e.T_cl_nm);
      m.EngineTorqueBias_Nm = finite_or_zero(e.dT_e_nm);
      using State = can::TCU_Estimates2::ObserverStateValue;
      m.ObserverState = e.valid ? State::Valid : State::Converging;
      using Model = can::TCU_Estimates2::ObserverClutchModelValue;
      m.ObserverClutchModel = e.topology == ObserverTopology::locked     ? Model::Locked
                              : e.topology == ObserverTopology::slipping ? Model::Slipping
                                                                         : Model::Open;
      m.SpeedRatioEstimate = finite_or_zero(e.ratio_i);
      static_cast<void>(
          emit<can::TCU_Estimates2>(m, TxMessage::estimates2, now_ns, to_send, written));
    }
    if (due[index(TxMessage::faults)]) {
      can::TCU_Faults::Physical<Scalar> m{};
      const FaultReport& f = report.verdict.faults;
      m.ActiveFaultCode = static_cast<can::TCU_Faults::ActiveFaultCodeValue>(f.active_code);
      m.ActiveFaultCount = f.count;
      m.FaultEcuComms = f.ecu_comms;
      m.FaultClutchComms = f.clutch_comms;
      m.FaultGearComms = f.gear_comms;
      m.FaultSpeedSensors = f.speed_sensors;
      m.FaultDriverComms = f.driver_comms;
      m.FaultClutchActuator = f.clutch_actuator;
      m.FaultGearActuator = f.gear_actuator;
      m.FaultShiftTimeout = f.shift_timeout;
      m.FaultCalibration = f.calibration;
      m.FaultObserver = f.observer;
      m.FaultStepTiming = f.step_timing;
      static_cast<void>(emit<can::TCU_Faults>(m, TxMessage::faults, now_ns, to_send, written));
    }
    return written;
  }

  // The clutch command as last sent (the actuator model's input).
  [[nodiscard]] const SentClutchCommand<Scalar>& sent_clutch_command() const { return sent_; }
  [[nodiscard]] std::uint32_t overflows() const { return overflows_; }  // did not fit the buffer
  [[nodiscard]] std::uint32_t refused() const { return refused_; }      // outside the whitelist

 private:
  static constexpr std::size_t index(TxMessage which) { return static_cast<std::size_t>(which); }

  // The clutch command goes every 2 ms, more often than any other message: its encoder is
  // inlined whole here (the codec's per-signal encode folds with the signal's constants),
  // which saves a Cortex-M4F some 80 instructions a frame for a few hundred bytes of flash.
  [[gnu::flatten]] void emit_clutch_command(std::int64_t now_ns,
                                            const ClutchCommand<Scalar>& command,
                                            const Calibration<Scalar>& calibration,
                                            std::span<hal::CanFrame> to_send,
                                            std::size_t& written) {
    can::TCU_ClutchCommand::Physical<Scalar> m{};
    m.ClutchControlMode =
        static_cast<can::TCU_ClutchCommand::ClutchControlModeValue>(command.control);
    m.ClutchCapacityTarget_Nm = command.capacity_nm;
    m.ClutchPositionTarget_pct = clutch_position_pct(command.capacity_nm, calibration);
    // Taken as sent only if it fits the caller's buffer (emit's one way to fail): the actuator
    // model follows what the actuator got. Asked before emit: with emit's result as the
    // condition the step cost a Cortex-M4F 25 instructions more.
    if (written < to_send.size()) {
      sent_.commanded = command.control != ClutchControl::hold;
      sent_.capacity_nm =
          command.control == ClutchControl::position ? command.capacity_nm : Scalar{};
    }
    static_cast<void>(
        emit<can::TCU_ClutchCommand>(m, TxMessage::clutch_command, now_ns, to_send, written));
  }

  template <typename Message>
  bool emit(const typename Message::template Physical<Scalar>& physical, TxMessage which,
            std::int64_t now_ns, std::span<hal::CanFrame> to_send, std::size_t& written) {
    const std::size_t k = index(which);
    if (Message::kFrameId != kTxIds[k]) {
      ++refused_;  // only the whitelist leaves the TCU (a programming error)
      return false;
    }
    if (written >= to_send.size()) {
      ++overflows_;
      return false;
    }
    hal::CanFrame& frame = to_send[written];
    // Every member is written but the data bytes beyond the payload, which are no part of the
    // frame (CanFrame::same_content) and stay as the caller's buffer had them: clearing the
    // whole frame first cost a Cortex-M4F a memset, some 140 instructions a frame. pack writes
    // every payload byte.
    frame.timestamp_ns = now_ns;
    frame.id = Message::kFrameId;
    frame.flags = 0;
    frame.length = static_cast<std::uint8_t>(Message::kLengthBytes);
    // Saturation of an out-of-range value is the documented policy (codec_support.hpp).
    static_cast<void>(Message::pack(physical, frame.payload()));
    if constexpr (requires { Message::kE2eDataId; }) {
      static_cast<void>(Message::e2e_protect(frame.payload(), counter_[k]));
      counter_[k] = can::next_alive_counter(counter_[k]);
    }
    ++written;
    return true;
  }

  SentClutchCommand<Scalar> sent_{};
  std::array<std::int64_t, kTxMessageCount> next_ns_{};
  std::array<std::uint8_t, kTxMessageCount> counter_{};
  std::uint32_t overflows_ = 0;
  std::uint32_t refused_ = 0;
};

}  // namespace flyshift::firmware
