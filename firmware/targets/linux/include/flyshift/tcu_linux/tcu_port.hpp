// The TCU on a bus, one step at a time: what the Linux target's two loops share.
//
//   TcuPort           steps firmware::Tcu<double> with the frames it is given (stamped in
//                     the TCU's time base, or 0), and sends the frames the step returns.
//   RealtimeStepper   one real-time step: every frame pending on the bus, its kernel stamp
//                     moved onto the loop's clock, then TcuPort.
//   LockstepSession   the HIL lockstep protocol (can_dbc/flyshift_hil.dbc): vehicle frames
//                     are collected until HIL_Tick(k); then one step at
//                     now = k * HilStepPeriod_us, its frames, then HIL_TickAck(k).
//
// The frames of the HIL contract (tick, ack, scenario control and status) never reach the
// controller: in SIL it sees the vehicle's frames only, and HIL must give the same frames.
// Error frames do, in their place among the others, as SIL's TCU node hands them over
// (sim::ClosedLoopHooks::tcu_controller): SocketCanBus subscribes every error class, so the
// controller's reports (warning, passive, bus-off, restarted) reach Tcu::step, whose bus
// state treats every message as lost while bus-off. A full receive buffer never drops an
// error frame for a data frame (lockstep: it takes the newest data frame's place; real time:
// what does not fit waits for the next step). Every frame handed to Tcu::step carries its
// time of reception in the TCU's time base, so that the firmware's supervision judges it
// (from the future, a delayed or replayed copy): in real time the kernel's CLOCK_REALTIME
// stamp moved onto the loop's CLOCK_MONOTONIC by the offset between the two clocks, read each
// step; in lockstep none (0: unknown), since the bus's clock has no relation to the
// simulated time.
//
// Nothing here allocates: the buffers are members, sized at compile time (place the objects
// in static storage or allocate them at start-up).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/can_bus.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::tcu_linux {

// Frames one step takes from the bus (a 1-ms step on a 500 kbit/s bus sees at most ~5).
inline constexpr std::size_t kRxFramesPerStep = 256;

struct BusStats {
  std::uint64_t frames_received = 0;  // frames handed to the controller (error frames too)
  std::uint64_t frames_sent = 0;      // frames the bus accepted
  std::uint64_t send_failures = 0;    // frames the bus refused (queue full, link down)
  std::uint64_t receive_errors = 0;   // receive() failures (e.g. the link went down)
  std::uint64_t error_frames = 0;     // CAN error frames seen (given to the controller)
  std::uint64_t hil_frames = 0;       // frames of the HIL contract (ticks included)
  std::uint64_t rx_buffer_full = 0;   // real time: steps that left frames for the next one;
                                      // lockstep: frames dropped, more than one step holds
                                      // (data frames only while there is one to drop)
};

// Receives a step's diagnostics (the event log, tests).
class StepObserver {
 public:
  StepObserver() = default;
  StepObserver(const StepObserver&) = delete;
  StepObserver& operator=(const StepObserver&) = delete;
  StepObserver(StepObserver&&) = delete;
  StepObserver& operator=(StepObserver&&) = delete;
  virtual ~StepObserver() = default;
  virtual void after_step(std::int64_t now_ns, const firmware::TcuDiagnostics<double>& diagnostics,
                          std::span<const hal::CanFrame> sent) = 0;
};

// True for an identifier of can_dbc/flyshift_hil.dbc.
[[nodiscard]] bool is_hil_frame(const hal::CanFrame& frame);

class TcuPort {
 public:
  TcuPort(firmware::Tcu<double>& tcu, hal::CanBus& bus, StepObserver* observer = nullptr)
      : tcu_(tcu), bus_(bus), observer_(observer) {}

  // Steps the TCU with `received` (stamped in its time base, or 0), sends its frames in
  // order. Returns the frames the step produced (sent or not).
  std::span<const hal::CanFrame> step(std::int64_t now_ns, std::span<hal::CanFrame> received);
  // Sends one frame of our own (the tick acknowledgement), counted like the TCU's.
  void send(const hal::CanFrame& frame);

  [[nodiscard]] const BusStats& stats() const { return stats_; }
  [[nodiscard]] BusStats& stats() { return stats_; }
  [[nodiscard]] firmware::Tcu<double>& tcu() { return tcu_; }
  [[nodiscard]] hal::CanBus& bus() { return bus_; }

 private:
  firmware::Tcu<double>& tcu_;
  hal::CanBus& bus_;
  StepObserver* observer_;
  std::array<hal::CanFrame, firmware::kMaxTxFramesPerStep> to_send_{};
  BusStats stats_{};
};

// The two clocks read together after a step drained the socket: the loop's (CLOCK_MONOTONIC)
// and how far a kernel receive stamp (CLOCK_REALTIME) is ahead of it.
struct ClockReading {
  std::int64_t monotonic_ns = 0;
  std::int64_t realtime_minus_monotonic_ns = 0;
};
[[nodiscard]] ClockReading read_kernel_clocks();

// The jitter of reading the two clocks one after the other: a stamp up to this far after the
// socket was drained is taken as received then.
inline constexpr std::int64_t kArrivalToleranceNs = 1'000'000;

class RealtimeStepper {
 public:
  using ClockSource = ClockReading (*)();
  explicit RealtimeStepper(TcuPort& port, ClockSource clocks = &read_kernel_clocks)
      : port_(port), clocks_(clocks) {}
  // Takes every frame pending on the bus (up to kRxFramesPerStep; the rest stay queued for
  // the next step), moves their stamps onto the step's clock and runs one step at `now_ns`
  // (the time the step woke). A frame that arrived after `now_ns`, while the step was
  // draining the socket (a stall between the wake and the read), counts as received at
  // `now_ns`: the kernel stamps on arrival, so only a stamp after the socket was drained is
  // from the future.
  void step(std::int64_t now_ns);

 private:
  TcuPort& port_;
  ClockSource clocks_;
  std::array<hal::CanFrame, kRxFramesPerStep> received_{};
};

struct LockstepCounters {
  std::uint64_t ticks = 0;            // steps run
  std::uint64_t tick_gaps = 0;        // ticks whose counter was not the last one + 1
  std::uint64_t malformed_ticks = 0;  // HIL_Tick frames of the wrong length or format
  std::uint32_t first_tick = 0;
  std::uint32_t last_tick = 0;
  std::uint16_t period_us = 0;       // of the last tick
  std::uint64_t period_changes = 0;  // ticks whose period differed from the one before
};

class LockstepSession {
 public:
  explicit LockstepSession(TcuPort& port) : port_(port) {}

  // Reads every frame pending on the bus, in order; runs a step for each HIL_Tick among
  // them. Returns the number of steps run.
  std::size_t service();

  [[nodiscard]] bool seen_tick() const { return counters_.ticks > 0; }
  [[nodiscard]] std::int64_t last_step_ns() const { return last_step_ns_; }
  [[nodiscard]] const LockstepCounters& counters() const { return counters_; }
  [[nodiscard]] std::size_t pending() const { return pending_count_; }

 private:
  // One step for a tick; false (and no step) for a frame that is not a readable tick.
  bool tick(const hal::CanFrame& frame);
  // Keeps a frame for the next tick.
  void hold(const hal::CanFrame& frame);

  TcuPort& port_;
  std::array<hal::CanFrame, kRxFramesPerStep> pending_{};
  std::size_t pending_count_ = 0;
  std::int64_t last_step_ns_ = 0;
  LockstepCounters counters_{};
};

}  // namespace flyshift::tcu_linux
