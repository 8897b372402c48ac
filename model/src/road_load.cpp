#include "flyshift/model/road_load.hpp"

#include <algorithm>
#include <cmath>

namespace flyshift::model {

RoadLoad::RoadLoad(const VehicleParameters& vehicle, double slope)
    : vehicle_(vehicle),
      metres_per_rad_(vehicle.wheel_radius_m / vehicle.final_drive_ratio),
      grade_force_n_(vehicle.mass_kg * kGravity_m_s2 * std::sin(std::atan(slope))) {}

void RoadLoad::set_slope(double slope) {
  grade_force_n_ = vehicle_.mass_kg * kGravity_m_s2 * std::sin(std::atan(slope));
}

double RoadLoad::torque_nm(double w_l_rad_s, double brake_force_n) const {
  const double speed_m_s = vehicle_speed_m_s(w_l_rad_s);
  const double rolling = (vehicle_.coastdown_f0_n + brake_force_n) *
                         std::clamp(speed_m_s / vehicle_.rolling_resistance_fade_m_s, -1.0, 1.0);
  const double aero = vehicle_.coastdown_f2_n_s2_m2 * speed_m_s * std::abs(speed_m_s);
  return (rolling + aero + grade_force_n_) * metres_per_rad_;
}

}  // namespace flyshift::model
