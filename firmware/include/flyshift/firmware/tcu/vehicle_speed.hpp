// The vehicle's speed from the output shaft's: w_l r_w / i_fd, in km/h (signed: negative
// when rolling back). The selector's plausibility, the scheduler and TCU_Status read it.
#pragma once

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
[[nodiscard]] constexpr Scalar vehicle_speed_kmh(Scalar w_l_rad_s,
                                                 const Calibration<Scalar>& calibration) {
  return w_l_rad_s * calibration.wheel_radius_m / calibration.final_drive_ratio *
         from_double<Scalar>(3.6);
}

}  // namespace flyshift::firmware
