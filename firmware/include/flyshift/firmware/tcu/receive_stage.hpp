// Receive and decode: the step's frames through E2E and timeout supervision (one RxSupervisor
// per message) into the vehicle's signals in the firmware's units, and the bus state from the
// controller's error frames. What it hands on (Reception) is each message's state after this
// step's supervision, as bit sets, for the many questions the later stages ask.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <type_traits>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/rx_supervision.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::firmware {

// Each message's state after a step's supervision.
struct Reception {
  std::uint32_t ok_bits = 0;            // received and not timed out
  std::uint32_t usable_bits = 0;        // ok, and the bus not off
  std::uint32_t fresh_bits = 0;         // a frame accepted in this step
  bool required_received_once = false;  // every message the car has, at least once
  // Bus-off: the controller neither sends nor receives, so every message counts as lost at
  // once (not only after its timeout), until the controller reports its restart.
  bool bus_off = false;

  [[nodiscard]] constexpr bool ok(RxMessage which) const { return (ok_bits & bit_of(which)) != 0U; }
  [[nodiscard]] constexpr bool fresh(RxMessage which) const {
    return (fresh_bits & bit_of(which)) != 0U;
  }
  // Received, in time, and the bus on.
  [[nodiscard]] constexpr bool usable(RxMessage which) const {
    return (usable_bits & bit_of(which)) != 0U;
  }
};

// Cycle times of the received messages, in RxMessage order (the timeouts follow from them).
inline constexpr std::array<std::uint32_t, kRxMessageCount> kRxCycleMs = {
    can::ECU_EngineData::kCycleTime_ms,    can::ECU_EngineStatus::kCycleTime_ms,
    can::CLU_ClutchStatus::kCycleTime_ms,  can::GEA_GearStatus::kCycleTime_ms,
    can::SPD_PrimarySpeed::kCycleTime_ms,  can::SPD_OutputSpeed::kCycleTime_ms,
    can::SPD_FlywheelSpeed::kCycleTime_ms, can::DRV_DriverControls::kCycleTime_ms,
};

template <typename Scalar>
class ReceiveStage {
 public:
  ReceiveStage() = default;
  // `required_bits`: the messages (bit_of) that must each be received once to leave Init.
  explicit ReceiveStage(std::uint32_t required_bits) : required_bits_(required_bits) {}

  // The first step: every timeout runs from `now_ns`.
  void start(std::int64_t now_ns) {
    for (std::size_t k = 0; k < kRxMessageCount; ++k) {
      rx_[k].configure(kRxCycleMs[k], true);
      rx_[k].reset(now_ns);
    }
  }

  // One step's frames at `now_ns`.
  const Reception& run(std::int64_t now_ns, std::span<const hal::CanFrame> received) {
    for (RxSupervisor& supervisor : rx_)
      supervisor.begin_step();
    reception_.fresh_bits = 0;  // set by accept(), as each supervisor's fresh()
    for (const hal::CanFrame& frame : received)
      receive(frame, now_ns);
    std::uint32_t ok_bits = 0;
    std::uint32_t received_bits = 0;
    for (std::size_t k = 0; k < kRxMessageCount; ++k) {
      RxSupervisor& supervisor = rx_[k];
      supervisor.end_step(now_ns);
      if (supervisor.ok()) ok_bits |= 1U << k;
      if (supervisor.received_once()) received_bits |= 1U << k;
    }
    reception_.ok_bits = ok_bits;
    reception_.required_received_once = (received_bits & required_bits_) == required_bits_;
    reception_.bus_off = bus_state_.state() == hal::BusState::kBusOff;
    reception_.usable_bits = reception_.bus_off ? 0U : ok_bits;
    return reception_;
  }

  [[nodiscard]] const Reception& reception() const { return reception_; }
  [[nodiscard]] const VehicleSignals<Scalar>& signals() const { return signals_; }
  [[nodiscard]] const RxSupervisor& supervisor(RxMessage which) const {
    return rx_[static_cast<std::size_t>(which)];
  }
  [[nodiscard]] const hal::BusStateTracker& bus_state() const { return bus_state_; }
  // Standard frames outside the contract's RX set, and extended frames.
  [[nodiscard]] std::uint32_t foreign_frames() const { return foreign_frames_; }

 private:
  // A speed sensor's quality: Valid or Degraded are usable.
  static constexpr bool quality_usable(unsigned quality) { return quality <= 1U; }

  void receive(const hal::CanFrame& frame, std::int64_t now_ns) {
    if (frame.is_error()) {
      bus_state_.apply(frame);  // the controller's own report: warning, passive, bus-off
      return;
    }
    if (frame.is_extended()) {
      ++foreign_frames_;
      return;
    }
    switch (frame.id) {
      case can::ECU_EngineData::kFrameId:
        accept<can::ECU_EngineData>(frame, now_ns, RxMessage::engine_data);
        break;
      case can::ECU_EngineStatus::kFrameId:
        accept<can::ECU_EngineStatus>(frame, now_ns, RxMessage::engine_status);
        break;
      case can::CLU_ClutchStatus::kFrameId:
        accept<can::CLU_ClutchStatus>(frame, now_ns, RxMessage::clutch_status);
        break;
      case can::GEA_GearStatus::kFrameId:
        accept<can::GEA_GearStatus>(frame, now_ns, RxMessage::gear_status);
        break;
      case can::SPD_PrimarySpeed::kFrameId:
        accept<can::SPD_PrimarySpeed>(frame, now_ns, RxMessage::primary_speed);
        break;
      case can::SPD_OutputSpeed::kFrameId:
        accept<can::SPD_OutputSpeed>(frame, now_ns, RxMessage::output_speed);
        break;
      case can::SPD_FlywheelSpeed::kFrameId:
        accept<can::SPD_FlywheelSpeed>(frame, now_ns, RxMessage::flywheel_speed);
        break;
      case can::DRV_DriverControls::kFrameId:
        accept<can::DRV_DriverControls>(frame, now_ns, RxMessage::driver_controls);
        break;
      default:
        ++foreign_frames_;  // our own TX echoed, other nodes, a babbler: not ours to read
        break;
    }
  }

  template <typename Message>
  void accept(const hal::CanFrame& frame, std::int64_t now_ns, RxMessage which) {
    typename Message::template Physical<Scalar> m{};
    // A value outside its DBC range in an intact frame: the sender is alive but its data is
    // not usable; the frame is refused like a corrupted one (the timeout then reacts).
    const bool in_range =
        frame.length == Message::kLengthBytes && Message::unpack(frame.payload(), m).ok();
    RxSupervisor& supervisor = rx_[static_cast<std::size_t>(which)];
    if (supervisor.template check<Message>(frame, now_ns, in_range) != RxVerdict::accepted) return;
    reception_.fresh_bits |= bit_of(which);
    VehicleSignals<Scalar>& s = signals_;
    if constexpr (std::is_same_v<Message, can::ECU_EngineData>) {
      s.engine_running = m.EngineRunning;
      s.engine_speed_valid = m.EngineSpeedValid;
      s.engine_torque_valid = m.EngineTorqueValid;
      s.w_e_rad_s = rpm_to_rad_s(m.EngineSpeed_rpm);
      s.T_e_nm = m.EngineTorqueActual_Nm;
      s.T_driver_nm = m.EngineTorqueDriverDemand_Nm;
    } else if constexpr (std::is_same_v<Message, can::ECU_EngineStatus>) {
      s.intervention_active = m.TorqueInterventionActive;
      s.engine_fault_state = static_cast<std::uint8_t>(m.EngineFaultState);
      s.pedal = clamp_of(m.AcceleratorPedal_pct / from_double<Scalar>(100.0), Scalar{},
                         from_double<Scalar>(1.0));
      s.T_e_max_nm = m.EngineTorqueMaxAvailable_Nm;
    } else if constexpr (std::is_same_v<Message, can::CLU_ClutchStatus>) {
      s.clutch_capacity_nm = m.ClutchCapacityMeasured_Nm;
      s.clutch_position_pct = m.ClutchPosition_pct;
      s.clutch_fault = m.ClutchFaultActive;
    } else if constexpr (std::is_same_v<Message, can::GEA_GearStatus>) {
      const auto gear = static_cast<int>(m.GearEngaged);
      s.gear_report_valid = gear >= 0 && gear <= kGearCount && !(gear != 0 && m.GearNeutral);
      // An invalid report (two positions at once, no gear the box has) leaves the engaged gear
      // as last validly reported while the monitor reacts (LimpHome holds it); the report's
      // flags are taken as they come.
      if (s.gear_report_valid) s.engaged_gear = gear;
      s.gear_neutral = m.GearNeutral;
      s.gear_synchronising = m.GearSynchronising;
      s.gear_fault = m.GearFaultActive;
    } else if constexpr (std::is_same_v<Message, can::SPD_PrimarySpeed>) {
      s.primary_speed_valid = quality_usable(static_cast<unsigned>(m.PrimarySpeedQuality));
      s.w_p_rad_s = rpm_to_rad_s(m.PrimaryShaftSpeed_rpm);
    } else if constexpr (std::is_same_v<Message, can::SPD_OutputSpeed>) {
      s.output_speed_valid = quality_usable(static_cast<unsigned>(m.OutputSpeedQuality));
      s.w_l_rad_s = rpm_to_rad_s(m.OutputShaftSpeed_rpm);
    } else if constexpr (std::is_same_v<Message, can::SPD_FlywheelSpeed>) {
      s.flywheel_speed_valid = quality_usable(static_cast<unsigned>(m.FlywheelSpeedQuality));
      s.w_f_measured_rad_s = rpm_to_rad_s(m.FlywheelSpeed_rpm);
    } else if constexpr (std::is_same_v<Message, can::DRV_DriverControls>) {
      const auto selector = static_cast<unsigned>(m.SelectorPosition);
      s.selector = selector <= 4U ? static_cast<Selector>(selector) : Selector::unknown;
      s.kickdown = m.KickdownSwitch;
      s.paddle_up = m.PaddleUp;
      s.paddle_down = m.PaddleDown;
      s.brake_switch = m.BrakePedalSwitch;
      s.brake_bar = m.BrakePressure_bar;
    }
  }

  // The signals first: the later stages read them most (short load offsets on a Cortex-M4F).
  VehicleSignals<Scalar> signals_{};
  Reception reception_{};
  std::uint32_t required_bits_ = kAllRxMessages;
  std::uint32_t foreign_frames_ = 0;
  std::array<RxSupervisor, kRxMessageCount> rx_{};
  hal::BusStateTracker bus_state_{};
};

}  // namespace flyshift::firmware
