// What the driver does: the selector lever, paddles, kickdown, brake and the accelerator
// pedal. The driver-controls node reports all of it on DRV_DriverControls; the pedal also
// drives the plant's throttle (the ECU's drive-by-wire follows the pedal).
#pragma once

#include <cstdint>

namespace flyshift::plant {

// Selector lever positions, numbered as the DBC's SelectorPosition value table.
enum class Selector : std::uint8_t { park = 0, reverse = 1, neutral = 2, drive = 3, manual = 4 };

struct DriverControls {
  Selector selector = Selector::drive;
  bool paddle_up = false;
  bool paddle_down = false;
  bool kickdown = false;
  bool brake_switch = false;
  double brake_pressure_bar = 0.0;  // 0..200 on the wire (saturated beyond)
  double tvo = 0.0;                 // pedal / throttle opening 0..1 (clamped, NaN -> 0)
};

}  // namespace flyshift::plant
