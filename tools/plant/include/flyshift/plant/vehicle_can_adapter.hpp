// VehicleCanAdapter: the rest of the vehicle as the TCU sees it on the CAN bus
// (can_dbc/flyshift.dbc): the engine ECU, the clutch and gear actuators, the three speed
// sensors and the driver controls, wrapped around the plant model. It decodes the TCU's
// commands into model::PlantInputs and encodes the plant's sensor output (never its truth)
// into the cyclic, E2E-protected frames those nodes send, with the generated codecs. Used
// in-process by the SIL simulator (hal::MemoryBus, lockstep) and by the HIL plant process
// (SocketCAN). One lockstep step at time now:
//
//   for (each frame from the bus) adapter.receive(now, frame);
//   plant.step(adapter.plant_inputs(now, driver));   // as many plant steps as the step holds
//   adapter.transmit(now, plant.output(), driver, frames);  // then send `frames`
//
// Commands (receive):
//   TCU_ClutchCommand  Open: capacity command 0. Capacity: ClutchCapacityTarget_Nm. Position:
//                      the true characteristic at ClutchPositionTarget_pct. Hold: keep the
//                      command last applied.
//   TCU_GearCommand    Disengage: gear 0. Engage: GearTarget (Neutral or Gear1..5; Reverse and
//                      undefined values are refused, the plant has no reverse). Hold: keep.
//                      SynchroForceLimit_pct is not modelled.
//   TCU_EngineRequest  None / Limit / Set with TorqueInterventionRequest_Nm and the fast path;
//                      while TcuReady is 0 the ECU ignores the intervention (DBC comment).
//                      ShiftInProgress is not used.
//   A command frame with a wrong length, a bad CRC, a repeated or skipped alive counter, a
//   signal outside its DBC range or a value the node refuses (a Reserved mode) is counted
//   and never applied (see CommandSupervisor for the counter rules). Frames that are no TCU
//   command are ignored (counted in `ignored`). Before the first accepted command the
//   actuators hold the initial condition, the ECU has no intervention, and both actuators
//   report state Init.
//
// Command timeout: the last accepted command older than command_timeout_cycles cycle times
// (3: 6 ms clutch, 15 ms gear, 30 ms engine request). Then
//   the ECU drops the intervention (the engine follows the pedal), as a TSC1 receiver does;
//   the clutch actuator holds the capacity last applied (clutch_on_timeout = open: opens),
//     and reports ClutchFaultActive with ClutchFaultCode CommandTimeout;
//   the gear actuator holds the gear (gear_on_timeout = neutral: disengages), and reports
//     GearFaultActive with GearFaultCode CommandTimeout.
//   Holding actuators report state Holding. The first valid command after the timeout is
//   accepted with any alive counter but a repeat of the last one, and clears the fault.
//
// Frames (transmit): each message at its DBC cycle time on a grid anchored at the first
// transmit() call, first after a fixed phase (kTransmitPhases, spreading the bus load); at
// most once per call, in identifier order after any delayed frames that fall due; timestamps
// now_ns. Alive counters start at 0 and advance by one per frame.
//   ECU_EngineData     engine speed (through its speed sensor channel), actual and driver-
//                      demand torque; EngineRunning while the speed is at least the engine's
//                      stall speed; the valid flags set.
//   ECU_EngineStatus   TorqueInterventionActive = the plant's intervention_active, pedal =
//                      sensors.tvo, EngineTorqueMaxAvailable_Nm = full-load torque at the
//                      reported engine speed, EngineFaultState NoFault.
//   SPD_*Speed         the speed sensor channels in rpm, quality Valid (stuck ones too).
//   CLU_ClutchStatus   measured capacity; position = inverse characteristic of it; state
//                      Engaging (capacity below the TCU's command) or Moving (above) until
//                      within clutch_settled_nm of it, then Ready (Holding in Hold mode).
//   GEA_GearStatus     GearEngaged = sensors.engaged_gear, GearNeutral = phase neutral,
//                      GearSynchronising = phase synchronising; state Moving (disengaging),
//                      Engaging (synchronising, engaging), else Ready (Holding in Hold mode).
//                      SelectorForkPosition_mm is nominal (the plant has no fork): 0 in
//                      neutral, +8 mm odd / -8 mm even gears engaged, half that while moving
//                      out of (disengaging) or into (synchronising, engaging) a gear.
//   DRV_DriverControls from the DriverControls given.
//
// Faults (VehicleFaults): the message faults act on the frames as sent; a stuck or slow
// clutch, a stuck gear actuator or one that fails to engage act on the commands the plant
// gets; the speed sensor faults act on the readings.
//
// Deterministic: the same calls give the same inputs and frames bit for bit (sensor noise
// comes from the seed). Host code: allocates, throws std::invalid_argument on bad options
// or faults. Not thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/plant/clutch_characteristic.hpp"
#include "flyshift/plant/command_supervisor.hpp"
#include "flyshift/plant/cyclic_schedule.hpp"
#include "flyshift/plant/driver_controls.hpp"
#include "flyshift/plant/speed_sensor_channel.hpp"
#include "flyshift/plant/vehicle_faults.hpp"

namespace flyshift::plant {

enum class ClutchTimeoutAction : std::uint8_t { hold, open };
enum class GearTimeoutAction : std::uint8_t { hold, neutral };

struct VehicleCanOptions {
  // The clutch's true characteristic (default: the TCU's default calibration).
  ClutchCharacteristic clutch_characteristic{};
  // The plant's engine: its full-load curve gives EngineTorqueMaxAvailable_Nm, its stall
  // speed EngineRunning. Pass the plant's (Plant::configuration().engine).
  model::EngineParameters engine{};
  int command_timeout_cycles = 3;  // DESIGN.md §3: older than three cycles is stale; >= 1
  ClutchTimeoutAction clutch_on_timeout = ClutchTimeoutAction::hold;
  GearTimeoutAction gear_on_timeout = GearTimeoutAction::hold;
  double clutch_settled_nm = 2.0;      // actuator Ready within this of its command (10 LSB); >= 0
  std::uint64_t noise_seed = 0x5EEDU;  // speed sensor noise; each sensor derives its own seed
};

// Which TCU command message.
enum class TcuCommand : std::uint8_t { clutch, gear, engine };

struct ReceiveCounters {
  CommandCounters clutch_command;  // TCU_ClutchCommand
  CommandCounters gear_command;    // TCU_GearCommand
  CommandCounters engine_request;  // TCU_EngineRequest
  std::uint64_t ignored = 0;       // frames that are no TCU command (other ids, extended, error)
};

struct TransmitPhase {
  std::uint32_t frame_id;
  std::uint32_t phase_ms;  // first frame this long after the grid origin
};
// The messages the plant sends, in identifier (= transmission) order, with their phases.
inline constexpr std::array<TransmitPhase, 8> kTransmitPhases{{
    {can::CLU_ClutchStatus::kFrameId, 0},
    {can::ECU_EngineData::kFrameId, 1},
    {can::SPD_PrimarySpeed::kFrameId, 2},
    {can::GEA_GearStatus::kFrameId, 3},
    {can::ECU_EngineStatus::kFrameId, 4},
    {can::SPD_OutputSpeed::kFrameId, 5},
    {can::SPD_FlywheelSpeed::kFrameId, 6},
    {can::DRV_DriverControls::kFrameId, 7},
}};

class VehicleCanAdapter {
 public:
  // `initial` must be the plant's initial condition: the actuators hold its gear and clutch
  // capacity until the TCU commands otherwise. Throws std::invalid_argument on bad options.
  explicit VehicleCanAdapter(VehicleCanOptions options = {},
                             const model::InitialCondition& initial = {});

  // Back to the state after construction with `initial`: counters, alive counters, command
  // supervision, transmit grid, delayed frames and sensor noise. The faults stay set.
  void reset(const model::InitialCondition& initial);

  // Consumes one frame from the bus, received at now_ns (now_ns must not decrease).
  void receive(std::int64_t now_ns, const hal::CanFrame& frame);

  // The plant inputs at now_ns implied by the latest accepted commands, the timeouts, the
  // faults and the driver.
  [[nodiscard]] model::PlantInputs plant_inputs(std::int64_t now_ns,
                                                const DriverControls& driver) const;

  // Appends to `out` every frame due at now_ns, encoded from output.sensors; returns how
  // many were appended.
  std::size_t transmit(std::int64_t now_ns, const model::PlantOutput& output,
                       const DriverControls& driver, std::vector<hal::CanFrame>& out);

  [[nodiscard]] ReceiveCounters counters() const;
  // True once the command has been accepted and the last accepted one is stale at now_ns.
  [[nodiscard]] bool timed_out(TcuCommand command, std::int64_t now_ns) const;

  // Replaces the fault switches (any time; they act from the next call on). Throws
  // std::invalid_argument, changing nothing, for a message fault on an id the plant does not
  // send or a negative or non-finite noise.
  void set_faults(const VehicleFaults& faults);
  [[nodiscard]] const VehicleFaults& faults() const { return faults_; }
  [[nodiscard]] const VehicleCanOptions& options() const { return options_; }

 private:
  struct TxChannel {
    explicit TxChannel(const TransmitPhase& message);
    CyclicSchedule schedule;
    std::uint8_t next_counter = 0;
    std::optional<std::uint8_t> last_counter;
  };

  using TxChannels = std::array<TxChannel, kTransmitPhases.size()>;
  [[nodiscard]] static TxChannels make_tx_channels();

  void receive_clutch_command(std::int64_t now_ns, const hal::CanFrame& frame);
  void receive_gear_command(std::int64_t now_ns, const hal::CanFrame& frame);
  void receive_engine_request(std::int64_t now_ns, const hal::CanFrame& frame);

  // What the TCU commands the clutch actuator (after the timeout action) ...
  [[nodiscard]] double commanded_clutch_nm(std::int64_t now_ns) const;
  // ... and what the plant's clutch is asked for (a stuck actuator keeps its capacity).
  [[nodiscard]] double clutch_command_nm(std::int64_t now_ns) const;
  [[nodiscard]] int gear_command(std::int64_t now_ns) const;
  [[nodiscard]] model::TorqueIntervention intervention(std::int64_t now_ns) const;

  [[nodiscard]] can::CLU_ClutchStatus::Physical<double> clutch_status(
      std::int64_t now_ns, const model::PlantSensors& sensors) const;
  [[nodiscard]] can::GEA_GearStatus::Physical<double> gear_status(
      std::int64_t now_ns, const model::PlantSensors& sensors) const;
  [[nodiscard]] double read_speed_rpm(SpeedSensor sensor, double speed_rad_s);
  // Alive counter for the next frame of channel k (repeats the last one while frozen).
  [[nodiscard]] std::uint8_t take_counter(std::size_t k, bool frozen);
  // Sends or drops or delays a protected frame according to the message's faults.
  void dispatch(hal::CanFrame frame, const MessageFaults& fault, std::int64_t now_ns,
                std::vector<hal::CanFrame>& out);
  [[nodiscard]] MessageFaults message_faults(std::uint32_t frame_id) const;

  VehicleCanOptions options_;
  VehicleFaults faults_{};

  CommandSupervisor clutch_rx_;
  CommandSupervisor gear_rx_;
  CommandSupervisor engine_rx_;
  std::uint64_t ignored_ = 0;

  // The commands in force (last accepted), before timeouts and faults.
  double clutch_command_nm_ = 0.0;
  can::TCU_ClutchCommand::ClutchControlModeValue clutch_mode_ =
      can::TCU_ClutchCommand::ClutchControlModeValue::Hold;
  int gear_command_ = 0;
  can::TCU_GearCommand::GearActuatorRequestValue gear_request_ =
      can::TCU_GearCommand::GearActuatorRequestValue::Hold;
  model::TorqueIntervention intervention_{};

  double measured_clutch_nm_ = 0.0;  // last reported by the plant (initial condition first)
  double stuck_clutch_nm_ = 0.0;     // the capacity a stuck actuator keeps
  double slow_clutch_nm_ = 0.0;      // the command through a slow actuator's slew limit
  std::int64_t last_transmit_ns_ = 0;
  int reported_gear_ = 0;      // the gear engaged in the last sensors transmit() saw (0: none)
  int stuck_gear_ = 0;         // the gear a stuck actuator keeps
  int last_engaged_gear_ = 0;  // the gear being left while disengaging

  TxChannels tx_;
  std::multimap<std::int64_t, hal::CanFrame> delayed_;  // by release time, FIFO among equals
  std::array<SpeedSensorChannel, kSpeedSensorCount> speed_channels_;
};

}  // namespace flyshift::plant
