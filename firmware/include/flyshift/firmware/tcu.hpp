// The TCU: the firmware's one entry point (DESIGN.md §2, "One control step"). A step is a
// short pipeline of stages, each a unit with its own state and its own tests (tcu/):
//
//   StepClock          the step's time; late or early steps (StepTiming)
//   ReceiveStage       E2E and timeout supervision, decode into VehicleSignals, bus state
//   SignalConditioning speeds carried to the step's time, the clutch actuator model, the
//                      observer's inputs -> FatObserver, SpeedPlausibility, ClutchTracking
//   MonitorAssembly    the safety monitor's inputs from every stage and unit
//   ModeArbitration    evaluate_safety: the operating mode, the fault report, the selector
//   ShiftMachineStage  ShiftScheduler and ShiftSequencer (the shift state machine)
//   OutputGuard        Init/SafeState outputs, the LimpHome hold, the gear interlock, limits
//   TransmitStage      the TX schedule, encode, E2E protection, the TX whitelist
//
// `step` runs at the control rate (1 kHz by default) with the frames received since the
// last step and the time; it returns the frames to send. Every signal crosses the DBC
// contract through the generated codecs, so the same object runs on a microcontroller, on
// SocketCAN, in SIL and in replay, and gives the same frames for the same inputs. All state
// is in this object: place it in static storage (it allocates nothing, throws nothing).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/clutch_tracking.hpp"
#include "flyshift/firmware/observer.hpp"
#include "flyshift/firmware/rx_supervision.hpp"
#include "flyshift/firmware/safety_monitor.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "flyshift/firmware/tcu/messages.hpp"
#include "flyshift/firmware/tcu/mode_arbitration.hpp"
#include "flyshift/firmware/tcu/monitor_assembly.hpp"
#include "flyshift/firmware/tcu/output_guard.hpp"
#include "flyshift/firmware/tcu/receive_stage.hpp"
#include "flyshift/firmware/tcu/shift_machine_stage.hpp"
#include "flyshift/firmware/tcu/signal_conditioning.hpp"
#include "flyshift/firmware/tcu/step_clock.hpp"
#include "flyshift/firmware/tcu/transmit_stage.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::firmware {

template <typename Scalar>
struct TcuDiagnostics {
  OperatingMode mode = OperatingMode::init;
  FaultReport faults{};
  CalibrationCheck calibration{};
  VehicleSignals<Scalar> signals{};
  ObserverEstimates<Scalar> estimates{};
  SequencerOutputs<Scalar> sequencer{};
  int scheduler_target = 0;
  Scalar clutch_position_target_pct{};
  std::array<RxCounters, kRxMessageCount> rx{};
  std::array<bool, kRxMessageCount> rx_ok{};
  std::uint32_t foreign_frames = 0;  // ids outside the contract's RX set
  // The controller's state from the error frames among the received ones (bus-off: every
  // received message is treated as lost until the controller has restarted).
  hal::BusState bus_state = hal::BusState::kErrorActive;
  std::uint32_t bus_off_events = 0;
  SpeedPlausibilityVerdict speed_plausibility{};
  bool clutch_tracking_fault = false;  // latched: stuck or slow clutch actuator
  bool gear_actuator_timeout = false;  // latched: a gear not left or reached in time
  bool selector_plausible = true;
  std::uint32_t timing_faults = 0;  // steps whose spacing was off by more than half a step
  std::uint32_t tx_overflows = 0;   // frames that did not fit the caller's buffer
  std::uint32_t tx_refused = 0;     // frames outside the TX whitelist (a programming error)
  std::uint64_t steps = 0;
};

template <typename Scalar>
class Tcu {
 public:
  // Validates and applies a calibration and restarts the TCU in Init. An invalid calibration
  // is reported and leaves the TCU in SafeState (with the default calibration's numbers).
  [[nodiscard]] CalibrationCheck configure(const Calibration<Scalar>& calibration);

  // One control step at `now_ns` (monotonic). `received`: the frames since the last step.
  // Writes at most kMaxTxFramesPerStep frames to `to_send`; returns how many. Of each frame's
  // data only the payload (`length` bytes) is written.
  [[nodiscard]] std::size_t step(std::int64_t now_ns, std::span<const hal::CanFrame> received,
                                 std::span<hal::CanFrame> to_send);

  // Assembled when asked: most of it is state the TCU keeps anyway, and copying it every step
  // was an eighth of the step on a Cortex-M4F. The reference stays valid; the next step
  // leaves it stale until diagnostics() is asked again.
  [[nodiscard]] const TcuDiagnostics<Scalar>& diagnostics() const;
  [[nodiscard]] const Calibration<Scalar>& calibration() const { return calibration_; }

 private:
  void start(std::int64_t now_ns);
  // The stages between receive and transmit, in two functions: one step function with every
  // stage inlined spilled registers (a 244-byte frame) and cost a Cortex-M4F some 180
  // instructions a step more.
  void condition(std::int64_t now_ns, const Reception& reception);
  void control(std::int64_t now_ns, const Reception& reception);

  // The members the step reads most come first, within a Cortex-M4F's short load offsets
  // (VLDR reaches 1020 bytes from the object's address): the small stages, the calibration,
  // then the receive stage, whose signals lead it (its supervisors, read with integer loads,
  // which reach 4095 bytes, follow). With the receive stage first the calibration moved out of
  // reach, and the step cost some 190 instructions more. Each stage is reset by one assignment
  // (or its configure) in configure().
  StepClock clock_{};
  SignalConditioning<Scalar> conditioning_{};
  MonitorAssembly<Scalar> monitor_{};
  ModeArbitration arbitration_{};
  OutputGuard<Scalar> guard_{};
  TransmitStage<Scalar> transmit_{};
  // What configure() sets and nothing else changes.
  Calibration<Scalar> calibration_{};
  bool calibration_valid_ = false;
  std::int64_t period_ns_ = 0;  // calibration_.step_s, in ns
  ReceiveStage<Scalar> receive_{};
  // The units the stages feed, each reset by its configure().
  FatObserver<Scalar> observer_{};
  SpeedPlausibility<Scalar> speed_plausibility_{};
  ClutchTracking<Scalar> clutch_tracking_{};
  ShiftMachineStage<Scalar> shift_{};
  // Filled in by diagnostics() from the stages and units (hence mutable).
  mutable TcuDiagnostics<Scalar> diag_{};
};

}  // namespace flyshift::firmware
