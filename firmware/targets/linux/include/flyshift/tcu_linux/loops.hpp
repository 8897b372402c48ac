// The Linux target's two ways of running the TCU.
//
// Real time: a step at every absolute deadline start + n * period on CLOCK_MONOTONIC
// (clock_nanosleep TIMER_ABSTIME), with now_ns = the deadline. A step that ends after the
// next deadline is a deadline miss; the next step then runs at once, late, and periods that
// are wholly gone are skipped (counted; the firmware sees the longer spacing as a timing
// fault). Wake-up lateness (wake-up time - deadline) and step time are kept as histograms.
//
// Lockstep: blocks on the socket (ppoll) and runs one step per HIL_Tick (LockstepSession);
// ends when no tick came for `timeout_ns` after the first one, after `duration_ns` of
// simulated time, or on SIGINT/SIGTERM.
//
// Stop requests: SIGINT and SIGTERM set a flag (install_stop_handlers); both loops end at
// the next step or wake-up. Neither loop allocates.
#pragma once

#include <csignal>
#include <cstdint>
#include <string>
#include <vector>

#include "flyshift/tcu_linux/latency_histogram.hpp"
#include "flyshift/tcu_linux/tcu_port.hpp"

namespace flyshift::tcu_linux {

// SIGINT and SIGTERM set the stop flag (no SA_RESTART: they interrupt a sleep).
void install_stop_handlers();
// 0 while running; the signal number once one asked to stop.
[[nodiscard]] int stop_signal();

// Start-up for real time: timer slack 1 ns, mlockall(MCL_CURRENT | MCL_FUTURE), SCHED_FIFO
// at `priority` (0: leave the scheduler alone), a pre-faulted stack. Returns a warning for
// each that was not permitted.
[[nodiscard]] std::vector<std::string> prepare_realtime(int priority);

struct RealtimeOptions {
  std::int64_t period_ns = 1'000'000;
  std::int64_t duration_ns = 0;  // 0: until stopped
};

struct RealtimeReport {
  std::uint64_t steps = 0;
  std::uint64_t deadline_misses = 0;  // steps that ended after the next deadline
  std::uint64_t skipped_periods = 0;  // periods with no step (wholly missed)
  std::int64_t run_ns = 0;            // first deadline to the end
  LatencyHistogram lateness{};        // wake-up time - deadline
  LatencyHistogram step_time{};       // wake-up to frames sent
};

void run_realtime(RealtimeStepper& stepper, const RealtimeOptions& options, RealtimeReport& report);

struct LockstepOptions {
  int wait_fd = -1;  // the socket, readable when a frame waits
  std::int64_t timeout_ns = 5'000'000'000;
  std::int64_t duration_ns = 0;  // simulated time; 0: no limit
};

enum class LockstepEnd : std::uint8_t {
  stopped,    // SIGINT or SIGTERM
  timed_out,  // no tick for timeout_ns after the first one
  duration,   // the simulated time reached duration_ns
  poll_failed,
};

[[nodiscard]] LockstepEnd run_lockstep(LockstepSession& session, const LockstepOptions& options);

}  // namespace flyshift::tcu_linux
