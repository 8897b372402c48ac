// The TCU: the firmware's one entry point (DESIGN.md §2, "One control step").
//
//   frames in -> E2E/timeout supervision + decode -> signal conditioning -> FAT observer
//   -> shift scheduler -> shift sequencer -> actuation -> safety monitor -> encode -> frames out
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
#include "flyshift/firmware/scheduler.hpp"
#include "flyshift/firmware/sequencer.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::firmware {

// The received messages, in this order in TcuDiagnostics::rx.
enum class RxMessage : std::uint8_t {
  engine_data = 0,
  engine_status,
  clutch_status,
  gear_status,
  primary_speed,
  output_speed,
  flywheel_speed,
  driver_controls,
  count,
};
inline constexpr std::size_t kRxMessageCount = static_cast<std::size_t>(RxMessage::count);

// The transmitted messages (the TX whitelist), in this order.
enum class TxMessage : std::uint8_t {
  clutch_command = 0,
  gear_command,
  engine_request,
  status,
  estimates1,
  estimates2,
  faults,
  count,
};
inline constexpr std::size_t kTxMessageCount = static_cast<std::size_t>(TxMessage::count);
// At most one frame of each TX message per step.
inline constexpr std::size_t kMaxTxFramesPerStep = kTxMessageCount;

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
  void receive(const hal::CanFrame& frame, std::int64_t now_ns);
  template <typename Message>
  void accept(const hal::CanFrame& frame, std::int64_t now_ns, RxMessage which);
  void condition(std::int64_t now_ns);
  void control();
  [[nodiscard]] std::size_t transmit(std::int64_t now_ns, std::span<hal::CanFrame> to_send);
  template <typename Message>
  [[nodiscard]] bool emit(typename Message::template Physical<Scalar> physical, TxMessage which,
                          std::span<hal::CanFrame> to_send, std::size_t& written);
  [[nodiscard]] RxSupervisor& rx(RxMessage which) { return rx_[static_cast<std::size_t>(which)]; }
  // Received and not timed out, as of this step's supervision (rx_ok_bits_).
  [[nodiscard]] bool rx_ok(RxMessage which) const {
    return (run_.rx_ok_bits & (1U << static_cast<unsigned>(which))) != 0U;
  }

  // Engine (5 ms) and output (10 ms) speeds come at different times: each is carried to the
  // step's time with the rate of its last two samples, so the kinematics (eq. 6) and the
  // slip see one instant. The rate is limited to what the driveline can do, and a sample is
  // carried at most two of its cycles (then the supervision reports the loss).
  struct SampledSpeed {
    Scalar value{};
    Scalar rate{};
    std::int64_t time_ns = 0;
    bool have = false;
    void sample(Scalar w, std::int64_t now_ns, Scalar rate_limit) {
      if (have && now_ns > time_ns) {
        rate = clamp_of((w - value) / seconds_from_ns<Scalar>(now_ns - time_ns), -rate_limit,
                        rate_limit);
      }
      value = w;
      time_ns = now_ns;
      have = true;
    }
    [[nodiscard]] Scalar at(std::int64_t now_ns) const {
      return value + rate * seconds_from_ns<Scalar>(now_ns - time_ns);
    }
  };

  // Everything else a step changes, in one struct: configure() resets it with one assignment,
  // so a reconfigured TCU is a fresh one (members reset one by one were forgotten).
  struct Run {
    bool started = false;
    // Bit k: rx_[k].ok() after this step's supervision; one word for the many questions the
    // monitor and the conditioning ask (ok() was not inlined at -Os).
    std::uint32_t rx_ok_bits = 0;
    bool all_received_once = false;
    VehicleSignals<Scalar> signals{};
    std::array<std::int64_t, kTxMessageCount> next_tx_ns{};
    std::array<std::uint8_t, kTxMessageCount> tx_counter{};
    std::int64_t last_now_ns = 0;
    std::int64_t last_output_sample_ns = 0;
    bool have_output_sample = false;
    bool paddle_up_before = false;
    bool paddle_down_before = false;
    Selector selector{Selector::unknown};
    bool gear_actuator_timeout = false;
    bool resumed = false;  // the sequencer has taken over the car as reported
    SampledSpeed w_e_sampled{};
    SampledSpeed w_l_sampled{};
    // The clutch capacity between the actuator's 5-ms reports: the commands sent, through
    // the actuator's slew limit and lag, plus the offset the last report showed.
    Scalar sent_capacity_nm{};
    bool capacity_commanded = false;  // a Position/Open command has gone out (not Hold)
    Scalar actuator_setpoint_nm{};
    Scalar actuator_model_nm{};
    Scalar actuator_offset_nm{};
    Scalar w_e_now{};
    Scalar w_l_now{};
    Scalar capacity_now{};
    // The clutch command as the output guard lets it out; in LimpHome in Drive the command
    // held since LimpHome began (limp_hold).
    Scalar limp_capacity_nm{};
    bool limp_hold = false;
    Scalar clutch_position_pct{};
    std::int64_t timing_fault_until_ns = 0;  // StepTiming reported until then
  };
  // First the members the step reads most, within a Cortex-M4F's short load offsets (VLDR
  // reaches 1020 bytes from the object's address).
  Run run_{};
  // What configure() sets and nothing else changes.
  Calibration<Scalar> calibration_{};
  bool calibration_valid_ = false;
  std::int64_t period_ns_ = 0;          // calibration_.step_s, in ns
  std::uint32_t required_rx_bits_ = 0;  // bit k: RxMessage k must be received to leave Init
  // The units, each with its own state, reset by its configure().
  FatObserver<Scalar> observer_{};
  ShiftScheduler<Scalar> scheduler_{};
  ShiftSequencer<Scalar> sequencer_{};
  std::array<RxSupervisor, kRxMessageCount> rx_{};
  SpeedPlausibility<Scalar> speed_plausibility_{};
  ClutchTracking<Scalar> clutch_tracking_{};
  hal::BusStateTracker bus_state_{};
  // The counters and the step's verdicts are kept here as they happen; the rest is filled in
  // by diagnostics() (hence mutable).
  mutable TcuDiagnostics<Scalar> diag_{};
};

}  // namespace flyshift::firmware
