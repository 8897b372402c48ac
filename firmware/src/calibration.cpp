#include "flyshift/firmware/calibration.hpp"

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::firmware {

template <typename Scalar>
CalibrationCheck validate(const Calibration<Scalar>& c) {
  for (const auto& parameter : kCalibrationParameters<Scalar>) {
    const double value = to_double(c.*parameter.member);
    // NaN fails both comparisons and is rejected with the rest.
    if (!(value >= parameter.minimum && value <= parameter.maximum)) {
      return {CalibrationStatus::out_of_range, parameter.name, "outside its documented limits"};
    }
  }
  for (int g = 0; g < kGearCount; ++g) {
    const Scalar ratio = c.gear_ratios[static_cast<std::size_t>(g)];
    if (!(ratio > from_double<Scalar>(0.3) && ratio < from_double<Scalar>(8.0))) {
      return {CalibrationStatus::out_of_range, "gear_ratios", "a ratio outside (0.3, 8)"};
    }
    if (g > 0 && !(ratio < c.gear_ratios[static_cast<std::size_t>(g - 1)])) {
      return {CalibrationStatus::map_not_monotonic, "gear_ratios", "ratios must fall gear by gear"};
    }
  }
  for (std::size_t k = 1; k < kPedalBreakpoints; ++k) {
    if (!(c.pedal_breakpoints[k - 1] < c.pedal_breakpoints[k])) {
      return {CalibrationStatus::map_not_monotonic, "pedal_breakpoints",
              "breakpoints must increase"};
    }
  }
  if (c.pedal_breakpoints[0] < Scalar{} ||
      from_double<Scalar>(1.0) < c.pedal_breakpoints[kPedalBreakpoints - 1]) {
    return {CalibrationStatus::out_of_range, "pedal_breakpoints", "pedal is 0..1"};
  }
  for (std::size_t g = 0; g + 1 < static_cast<std::size_t>(kGearCount); ++g) {
    for (std::size_t k = 0; k < kPedalBreakpoints; ++k) {
      const Scalar up = c.upshift_kmh[g][k];
      const Scalar down = c.downshift_kmh[g][k];
      if (!(up > Scalar{} && down > Scalar{} && up < from_double<Scalar>(300.0))) {
        return {CalibrationStatus::out_of_range, "upshift_kmh/downshift_kmh",
                "speeds in (0, 300) km/h"};
      }
      if (k > 0 && (up < c.upshift_kmh[g][k - 1] || down < c.downshift_kmh[g][k - 1])) {
        return {CalibrationStatus::map_not_monotonic, "upshift_kmh/downshift_kmh",
                "shift speeds must not fall as the pedal rises"};
      }
      if (up - down < c.min_hysteresis_kmh) {
        return {CalibrationStatus::inverted_hysteresis, "downshift_kmh",
                "a down-shift speed not below its up-shift speed by min_hysteresis_kmh"};
      }
      if (g > 0 && c.upshift_kmh[g][k] < c.upshift_kmh[g - 1][k]) {
        return {CalibrationStatus::map_not_monotonic, "upshift_kmh",
                "higher gears must shift up later"};
      }
    }
  }
  for (std::size_t k = 1; k < kClutchCurvePoints; ++k) {
    if (!(c.clutch_curve_capacity_nm[k - 1] < c.clutch_curve_capacity_nm[k]) ||
        !(c.clutch_curve_position_pct[k] < c.clutch_curve_position_pct[k - 1])) {
      return {CalibrationStatus::curve_not_monotonic, "clutch_curve",
              "capacity must rise as the release position falls"};
    }
  }
  if (c.clutch_curve_capacity_nm[kClutchCurvePoints - 1] < c.clutch_hold_capacity_nm) {
    return {CalibrationStatus::inconsistent, "clutch_hold_capacity_nm",
            "beyond the clutch characteristic"};
  }
  if (c.max_auto_gear < 1 || c.max_auto_gear > kGearCount) {
    return {CalibrationStatus::out_of_range, "max_auto_gear", "1 to 5"};
  }
  if (!(c.downshift_rpm < c.upshift_rpm)) {
    return {CalibrationStatus::inverted_hysteresis, "downshift_rpm", "must be below upshift_rpm"};
  }
  if (!(c.lugging_rpm < c.max_engine_rpm)) {
    return {CalibrationStatus::inconsistent, "lugging_rpm", "must be below max_engine_rpm"};
  }
  if (c.has_planetary && !(c.alpha_p > Scalar{} && c.alpha_s > Scalar{})) {
    return {CalibrationStatus::inconsistent, "alpha_p/alpha_s", "a planetary needs both positive"};
  }
  if (!(c.engine_request_min_nm < c.engine_request_max_nm)) {
    return {CalibrationStatus::inconsistent, "engine_request_min_nm", "must be below the maximum"};
  }
  if (c.ratio_change_timeout_s < c.ratio_change_time_s) {
    return {CalibrationStatus::inconsistent, "ratio_change_time_s",
            "must not exceed ratio_change_timeout_s"};
  }
  if (!(c.stall_protect_rpm < c.launch_engage_rpm)) {
    return {CalibrationStatus::inconsistent, "stall_protect_rpm",
            "must be below launch_engage_rpm"};
  }
  return {};
}

template CalibrationCheck validate(const Calibration<double>&);
template CalibrationCheck validate(const Calibration<float>&);
template CalibrationCheck validate(const Calibration<Q40_24>&);

}  // namespace flyshift::firmware
