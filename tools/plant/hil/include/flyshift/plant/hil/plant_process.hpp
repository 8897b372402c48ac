// The HIL plant process: sim::VehicleSide (the plant model, the vehicle CAN adapter and the
// scenario's driver) on a SocketCAN interface, against a TCU in another process.
//
// Lockstep (flyshift_hil.dbc): for control step k at now = k * period the plant sends the
// vehicle frames of the step, then HIL_Tick{HilStepCounter = k, HilStepPeriod_us}; the TCU
// runs one step on the frames it got since the previous tick, sends its frames and
// HIL_TickAck{HilStepCounterEcho = k}. The plant hands every TCU frame up to that ack to
// VehicleSide::receive and integrates the step: SIL's order exactly, so the TCU sends the
// frames of SIL bit for bit. No ack within the tick timeout ends the run with a report of
// the TCU messages that were due in that step and did not come.
//
// Real time: steps on absolute CLOCK_MONOTONIC deadlines t0 + k * period; the TCU runs
// free on its own clock. At deadline k the plant takes the frames received since the last
// step (the TCU's answers to step k-1 and before), sends the vehicle frames of step k and
// integrates the step. A wake-up later than a whole period integrates the missed periods
// without sending their frames (what a node would have sent then is lost, not bunched) and
// counts them.
//
// The candump -L log (--record) holds every frame on the bus, in bus order as the plant
// sees it. Timestamps: lockstep writes the simulated time k * period of the step for every
// frame of step k (the plant's, the tick, the TCU's and the ack), so the log is the run on a
// simulated clock and a replay of it reproduces the run; real time writes the kernel's
// receive timestamp (SO_TIMESTAMPNS, CLOCK_REALTIME as candump) of received frames and the
// CLOCK_REALTIME at which the plant sent its own. The file is flushed every 100 steps, and
// at the end, on SIGINT and SIGTERM, and when the run fails.
#pragma once

#include <csignal>
#include <cstdint>
#include <string>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/plant/hil/fault_spec.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/vehicle_side.hpp"

namespace flyshift::plant::hil {

enum class StatusLine : std::uint8_t { automatic, always, never };

struct PlantProcessOptions {
  std::string interface;
  bool lockstep = false;
  std::string record_path;  // candump -L log; empty: none
  std::string csv_path;     // trajectory CSV (flyshift-sim closed-loop's columns); empty: none
  FaultTimeline faults;
  // A tester on the bus plays the driver-controls node: the plant sends no
  // DRV_DriverControls (the scenario's pedal still drives the throttle).
  bool external_driver = false;
  StatusLine status = StatusLine::automatic;
  bool quiet = false;                            // no end report
  std::int64_t tick_timeout_ns = 2'000'000'000;  // lockstep: longest wait for the ack
  std::string title;                             // the report's heading
};

// Exit statuses of flyshift-plant.
inline constexpr int kExitOk = 0;
inline constexpr int kExitSetup = 1;          // bad arguments, scenario, interface, files
inline constexpr int kExitTcu = 2;            // lockstep: no ack in time, or a protocol error
inline constexpr int kExitViolations = 3;     // safety invariants violated
inline constexpr int kExitInterrupted = 130;  // SIGINT or SIGTERM (the report is printed)

// Runs the scenario to its end (or its stop speed, or until `stop` is set by a signal
// handler) and prints the report to stdout. Returns the exit status.
[[nodiscard]] int run_plant_process(const scenario::Scenario& scenario, sim::VehicleSide& vehicle,
                                    const firmware::Calibration<double>& calibration,
                                    const PlantProcessOptions& options,
                                    const volatile std::sig_atomic_t& stop);

}  // namespace flyshift::plant::hil
