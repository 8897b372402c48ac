// Vehicle speed and road-load torque on the secondary shaft (paper eq. 1).
#pragma once

#include "flyshift/model/configuration.hpp"

namespace flyshift::model {

class RoadLoad {
 public:
  RoadLoad(const VehicleParameters& vehicle, double slope);

  // Vehicle speed from the secondary-shaft speed: V = w_l R / tau_f.
  [[nodiscard]] double vehicle_speed_m_s(double w_l_rad_s) const {
    return w_l_rad_s * metres_per_rad_;
  }
  // Eq. 1: T_l = [F_0 + F_2 V^2 + m g sin(arctan delta)] R / tau_f, with rolling and air
  // resistance opposing the motion in either direction.
  // Service brakes add `brake_force_n`, opposing the motion with the same fade.
  [[nodiscard]] double torque_nm(double w_l_rad_s, double brake_force_n = 0.0) const;
  [[nodiscard]] double grade_torque_nm() const { return grade_force_n_ * metres_per_rad_; }
  // A new road slope (rise/run) from now on: a road profile, a scenario's slope change.
  void set_slope(double slope);

 private:
  VehicleParameters vehicle_;
  double metres_per_rad_ = 0.0;  // R / tau_f
  double grade_force_n_ = 0.0;   // m g sin(arctan delta), computed once
};

}  // namespace flyshift::model
