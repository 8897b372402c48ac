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
