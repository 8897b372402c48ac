// What the TCU knows of the vehicle after decoding and conditioning the received frames:
// engineering units of the firmware (rad/s, N m, 0..1), each group with its validity.
#pragma once

#include <cstdint>

namespace flyshift::firmware {

enum class Selector : std::uint8_t {
  park = 0,
  reverse = 1,
  neutral = 2,
  drive = 3,
  manual = 4,
  unknown = 7
};

template <typename Scalar>
struct VehicleSignals {
  // ECU_EngineData
  Scalar w_e_rad_s{};
  Scalar T_e_nm{};
  Scalar T_driver_nm{};
  bool engine_running = false;
  bool engine_speed_valid = false;
  bool engine_torque_valid = false;
  // ECU_EngineStatus
  bool intervention_active = false;
  std::uint8_t engine_fault_state = 7;  // the DBC's EngineFaultState (7: not available)
  Scalar pedal{};                       // 0..1
  Scalar T_e_max_nm{};
  // Speed sensors
  Scalar w_p_rad_s{};
  Scalar w_l_rad_s{};
  Scalar w_f_measured_rad_s{};
  bool primary_speed_valid = false;
  bool output_speed_valid = false;
  bool flywheel_speed_valid = false;
  // CLU_ClutchStatus
  Scalar clutch_capacity_nm{};
  Scalar clutch_position_pct{};
  bool clutch_fault = false;
  // GEA_GearStatus
  int engaged_gear = 0;  // 0: neutral or moving
  bool gear_neutral = false;
  bool gear_synchronising = false;
  bool gear_fault = false;
  bool gear_report_valid = false;  // a gear number the box has (1..5, or 0 in neutral)
  // DRV_DriverControls
  Selector selector = Selector::unknown;
  bool kickdown = false;
  bool paddle_up = false;
  bool paddle_down = false;
  bool brake_switch = false;
  Scalar brake_bar{};
};

}  // namespace flyshift::firmware
