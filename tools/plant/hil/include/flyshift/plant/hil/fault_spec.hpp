// Fault injection from the command line: `flyshift-plant --fault SPEC` (any number of times).
// A spec names one fault of the simulated vehicle (plant::VehicleFaults) and when it acts:
//
//   SPEC     := FAULT [ "@" START [ "-" END ] ]        active from START (default 0) until
//                                                       END (default: the end of the run)
//   FAULT    := "drop:" MESSAGE                        not sent (its alive counter still
//                                                       advances: the frames are lost)
//             | "delay:" MESSAGE ":" N "ms"            sent N ms (1..10000) late
//             | "freeze-counter:" MESSAGE              the alive counter stops
//             | "corrupt-crc:" MESSAGE                 CRC byte inverted
//             | "out-of-range:" MESSAGE                one signal beyond its DBC range, E2E
//                                                       correct (CLU_ClutchStatus capacity,
//                                                       ECU_EngineStatus pedal,
//                                                       DRV_DriverControls brake pressure)
//             | "stuck-clutch" [ ":silent" ]           the clutch actuator stops moving (and
//                                                       says so, unless silent)
//             | "slow-clutch:" X "Nm/s"                the clutch actuator slews at most X
//                                                       N m/s (0 < X <= 100000), unreported
//             | "ecu-ignores-torque"                   the ECU neither obeys nor acknowledges
//                                                       torque requests
//             | "stuck-gear"                           the gear actuator stops moving the fork
//                                                       (the gear or neutral stays), unreported
//             | "gear-fails-to-engage"                 it disengages but cannot engage a gear
//             | "gear-reports-two-gears"               GEA_GearStatus: a gear and neutral at once
//             | "selector-override:" POSITION          DRV_DriverControls reports POSITION
//                                                       instead of the driver's selector
//             | "stuck-sensor:" SENSOR                 the sensor repeats its last reading
//             | "noisy-sensor:" SENSOR ":" X "rpm"     zero-mean Gaussian noise, sigma X > 0
//             | "sensor-gain:" SENSOR ":" X "%"        reads X % of the speed (0 < X <= 1000;
//                                                       a wrong tooth count, a slipping wheel)
//   MESSAGE  := a message the plant sends, by its DBC name (any letter case):
//               CLU_ClutchStatus ECU_EngineData SPD_PrimarySpeed GEA_GearStatus
//               ECU_EngineStatus SPD_OutputSpeed SPD_FlywheelSpeed DRV_DriverControls
//   SENSOR   := engine | primary | output | flywheel
//   POSITION := P | R | N | D | M | NotAvailable (the DBC's names, any letter case) or the
//               raw value 0..7 (5 and 6 are undefined)
//   START, END := a decimal number of seconds of simulated time, optionally with the unit
//               "s" or "ms" (5.6, 5.6s, 5600ms); END > START
//
// Examples: drop:ECU_EngineData@5.6   delay:SPD_OutputSpeed:20ms@3-4.5   stuck-clutch@6
//           noisy-sensor:output:2rpm@5   corrupt-crc:GEA_GearStatus@4   slow-clutch:300Nm/s@0.5
//           sensor-gain:output:130%@0.5   selector-override:R@1.5   gear-reports-two-gears@1.5
//
// A fault acts from the first control step at or after START (before the step's frames are
// sent, as SIL's before_step hook) and is cleared at the first step at or after END.
// Several specs combine (two faults of one message both act; of two slow clutches the slower
// acts, two gains on one sensor multiply, of two selector overrides the later spec's acts).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "flyshift/plant/vehicle_faults.hpp"

namespace flyshift::plant::hil {

enum class FaultKind : std::uint8_t {
  drop,
  delay,
  freeze_counter,
  corrupt_crc,
  stuck_clutch,
  ecu_ignores_torque,
  stuck_sensor,
  noisy_sensor,
  out_of_range,
  slow_clutch,
  stuck_gear,
  gear_fails_to_engage,
  gear_reports_two_gears,
  sensor_gain,
  selector_override,
};

struct FaultSpec {
  FaultKind kind = FaultKind::drop;
  std::uint32_t frame_id = 0;  // message faults
  std::uint32_t delay_ms = 0;  // delay
  bool silent = false;         // stuck-clutch:silent (the actuator does not report it)
  SpeedSensor sensor = SpeedSensor::engine;
  double noise_rpm = 0.0;
  double gain = 1.0;                    // sensor-gain, as a factor (130 % -> 1.3)
  double clutch_slew_limit_nm_s = 0.0;  // slow-clutch
  int selector_position = -1;           // selector-override, the raw value 0..7
  std::int64_t start_ns = 0;
  std::optional<std::int64_t> end_ns;  // none: until the end of the run
  std::string text;                    // the spec as given
};

struct FaultSpecError {
  std::size_t column = 0;  // 1-based column in the spec of the offending character
  std::string reason;
};

[[nodiscard]] std::variant<FaultSpec, FaultSpecError> parse_fault_spec(std::string_view text);

// "--fault 'TEXT': column C: REASON" followed by the spec and a caret under column C.
[[nodiscard]] std::string format_fault_spec_error(std::string_view text,
                                                  const FaultSpecError& error);

// The DBC name of a message the plant sends; empty for any other id.
[[nodiscard]] std::string_view plant_message_name(std::uint32_t frame_id);

// The specs of a run, applied step by step.
class FaultTimeline {
 public:
  FaultTimeline() = default;
  explicit FaultTimeline(std::vector<FaultSpec> specs) : specs_(std::move(specs)) {}

  [[nodiscard]] bool empty() const { return specs_.empty(); }
  [[nodiscard]] std::span<const FaultSpec> specs() const { return specs_; }

  // The faults in force at now_ns (every spec with start <= now < end, combined).
  [[nodiscard]] VehicleFaults faults_at(std::int64_t now_ns) const;
  // True when the set of specs in force at now_ns differs from the one at the last call
  // (the first call: when any is in force).
  [[nodiscard]] bool changes_at(std::int64_t now_ns);

 private:
  [[nodiscard]] bool active(const FaultSpec& spec, std::int64_t now_ns) const;

  std::vector<FaultSpec> specs_;
  std::vector<bool> last_active_;
};

}  // namespace flyshift::plant::hil
