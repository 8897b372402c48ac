#include "flyshift/plant/speed_sensor_channel.hpp"

#include <cmath>
#include <numbers>

namespace flyshift::plant {

void SpeedSensorChannel::reset() {
  generator_.seed(seed_);
  stuck_rpm_.reset();
}

double SpeedSensorChannel::read(double speed_rpm, const SpeedSensorFault& fault) {
  if (fault.stuck) {
    if (!stuck_rpm_.has_value()) stuck_rpm_ = speed_rpm;
    return *stuck_rpm_;
  }
  stuck_rpm_.reset();
  speed_rpm *= fault.gain;
  if (fault.noise_rpm > 0.0) return speed_rpm + fault.noise_rpm * standard_normal();
  return speed_rpm;
}

double SpeedSensorChannel::standard_normal() {
  // 53-bit uniforms: u1 in (0, 1] (log defined), u2 in [0, 1).
  constexpr double kScale = 0x1.0p-53;
  const double u1 = 1.0 - static_cast<double>(generator_() >> 11U) * kScale;
  const double u2 = static_cast<double>(generator_() >> 11U) * kScale;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace flyshift::plant
