// Every value of a calibration, visited in one fixed order: the scalars of
// kCalibrationParameters (table order), then the gear ratios, the pedal breakpoints, the
// shift maps and the clutch curve, then the non-scalar settings. For code that must see
// them all without naming them: converting a calibration to another scalar type, and
// writing it to or reading it from a byte stream (the PIL input vector).
#pragma once

#include <cstddef>
#include <type_traits>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/calibration_table.hpp"

namespace flyshift::firmware {

template <typename Calibration>
struct CalibrationScalar;
template <typename Scalar>
struct CalibrationScalar<Calibration<Scalar>> {
  using type = Scalar;
};
template <typename Scalar>
struct CalibrationScalar<const Calibration<Scalar>> {
  using type = Scalar;
};

// Calls visit(a.x, b.x, ...) for every value x of the calibrations, which may differ in
// their scalar type (then the scalars come as different types at the same call).
template <typename Visitor, typename... Calibrations>
constexpr void for_each_calibration_value(Visitor&& visit, Calibrations&... calibrations) {
  constexpr std::size_t kScalars = kCalibrationParameters<double>.size();
  for (std::size_t k = 0; k < kScalars; ++k) {
    visit((calibrations.*
           (kCalibrationParameters<typename CalibrationScalar<Calibrations>::type>[k].member))...);
  }
  for (std::size_t g = 0; g < static_cast<std::size_t>(kGearCount); ++g) {
    visit(calibrations.gear_ratios[g]...);
  }
  for (std::size_t k = 0; k < kPedalBreakpoints; ++k)
    visit(calibrations.pedal_breakpoints[k]...);
  for (std::size_t g = 0; g + 1 < static_cast<std::size_t>(kGearCount); ++g) {
    for (std::size_t k = 0; k < kPedalBreakpoints; ++k) {
      visit(calibrations.upshift_kmh[g][k]...);
      visit(calibrations.downshift_kmh[g][k]...);
    }
  }
  for (std::size_t k = 0; k < kClutchCurvePoints; ++k) {
    visit(calibrations.clutch_curve_capacity_nm[k]...);
    visit(calibrations.clutch_curve_position_pct[k]...);
  }
  visit(calibrations.has_planetary...);
  visit(calibrations.schedule_mode...);
  visit(calibrations.strategy...);
  visit(calibrations.max_auto_gear...);
}

// The calibration in another scalar type: each scalar rounded once, from_double(to_double).
template <typename To, typename From>
[[nodiscard]] constexpr Calibration<To> calibration_cast(const Calibration<From>& from) {
  Calibration<To> to{};
  for_each_calibration_value(
      [](auto& out, const auto& in) {
        using Out = std::remove_cvref_t<decltype(out)>;
        if constexpr (std::is_same_v<Out, To> &&
                      std::is_same_v<std::remove_cvref_t<decltype(in)>, From>) {
          out = from_double<To>(to_double(in));
        } else {
          out = in;
        }
      },
      to, from);
  return to;
}

}  // namespace flyshift::firmware
