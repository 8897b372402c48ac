// Unit conversions used at the model's boundary (inside, everything is SI).
#pragma once

#include <numbers>

namespace flyshift::model {

inline constexpr double kRadPerSecPerRpm = 2.0 * std::numbers::pi / 60.0;
inline constexpr double kMetresPerSecPerKmh = 1.0 / 3.6;

[[nodiscard]] constexpr double rpm_to_rad_s(double rpm) {
  return rpm * kRadPerSecPerRpm;
}
[[nodiscard]] constexpr double rad_s_to_rpm(double rad_s) {
  return rad_s / kRadPerSecPerRpm;
}
[[nodiscard]] constexpr double kmh_to_m_s(double kmh) {
  return kmh * kMetresPerSecPerKmh;
}
[[nodiscard]] constexpr double m_s_to_kmh(double m_s) {
  return m_s / kMetresPerSecPerKmh;
}

}  // namespace flyshift::model
