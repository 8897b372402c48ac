// Fault switches of the simulated vehicle, settable at any time (VehicleCanAdapter::
// set_faults). Message faults act on the frames the plant sends; the others on the
// actuators, the ECU and the speed sensors behind them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>

namespace flyshift::plant {

struct MessageFaults {
  bool drop = false;                  // not sent (its alive counter still advances: lost)
  std::uint32_t delay_ms = 0;         // sent this much later than due, with the old content
  bool freeze_alive_counter = false;  // the counter stops: every frame repeats the last one
  bool corrupt_crc = false;           // CRC8 byte inverted after protection
  // One signal sent beyond its DBC range, E2E-correct (its raw field at the raw maximum):
  // CLU_ClutchStatus capacity 819 N m, ECU_EngineStatus pedal 102.3 %, DRV_DriverControls
  // brake 204.75 bar. The other messages have no raw value outside their range.
  bool out_of_range = false;
};

enum class SpeedSensor : std::uint8_t {
  engine,    // the ECU's crank speed (ECU_EngineData)
  primary,   // SPD_PrimarySpeed
  output,    // SPD_OutputSpeed
  flywheel,  // SPD_FlywheelSpeed
};
inline constexpr std::size_t kSpeedSensorCount = 4;

struct SpeedSensorFault {
  bool stuck = false;      // reports the value it read when it stuck, quality still Valid
  double noise_rpm = 0.0;  // standard deviation of zero-mean Gaussian noise (seeded), >= 0
  double gain = 1.0;       // reads gain x speed (a wrong tooth count, a slipping wheel); > 0
};

struct VehicleFaults {
  // By frame id of a message the plant sends (e.g. can::ECU_EngineData::kFrameId).
  std::map<std::uint32_t, MessageFaults> messages;
  // The clutch actuator no longer moves: the capacity stays at the measured value of the
  // moment the fault is set (the last one transmit() saw), whatever the commands.
  bool clutch_stuck = false;
  // A stuck actuator says so (state Fault, ClutchFaultActive, code Stuck); false: it
  // reports as if it were healthy, and only the measured capacity betrays it.
  bool clutch_stuck_reported = true;
  // A slow clutch actuator: the capacity command reaches the clutch through this slew
  // limit (N m/s); 0: healthy. Reported as healthy (the measured capacity betrays it).
  double clutch_slew_limit_nm_s = 0.0;
  // The gear actuator no longer moves the selector fork: the gear engaged (or neutral) at
  // the moment stays, whatever the commands; reported as healthy.
  bool gear_stuck = false;
  // The gear actuator disengages but cannot engage a gear (synchroniser or fork broken):
  // from neutral it stays in neutral; reported as healthy.
  bool gear_fails_to_engage = false;
  // GEA_GearStatus reports two positions at once: a gear engaged and GearNeutral set.
  bool gear_reports_two_gears = false;
  // DRV_DriverControls reports this SelectorPosition value (0..7, the DBC's table)
  // instead of the driver's; -1: the driver's.
  int selector_override = -1;
  // The ECU neither obeys nor acknowledges TCU_EngineRequest (TorqueInterventionActive 0).
  bool ecu_ignores_torque_requests = false;
  std::array<SpeedSensorFault, kSpeedSensorCount> speed_sensors{};

  [[nodiscard]] SpeedSensorFault& speed_sensor(SpeedSensor sensor) {
    return speed_sensors[static_cast<std::size_t>(sensor)];
  }
  [[nodiscard]] const SpeedSensorFault& speed_sensor(SpeedSensor sensor) const {
    return speed_sensors[static_cast<std::size_t>(sensor)];
  }
};

}  // namespace flyshift::plant
