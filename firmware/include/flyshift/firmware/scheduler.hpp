// Shift scheduler: which gear the car should be in (DESIGN.md §2). Speed maps against pedal
// with hysteresis, or the paper's rpm rule; kickdown; manual mode with over-rev and lugging
// protection; a grade hold from the observer; inhibits.
#pragma once

#include "flyshift/firmware/calibration.hpp"

namespace flyshift::firmware {

template <typename Scalar>
struct SchedulerInputs {
  int gear = 0;  // engaged gear (0: neutral)
  Scalar v_kmh{};
  Scalar pedal{};  // 0..1
  Scalar engine_rpm{};
  Scalar grade_pct{};
  Scalar brake_bar{};
  Scalar time_since_last_shift_s{};
  bool manual = false;
  bool paddle_up = false;  // rising edges
  bool paddle_down = false;
  bool kickdown = false;
  bool shifts_allowed = true;  // false in degraded modes, with a shift running, ...
};

template <typename Scalar>
class ShiftScheduler {
 public:
  void configure(const Calibration<Scalar>& calibration) { c_ = calibration; }
  // The gear to shift to; the engaged gear when no shift is wanted.
  [[nodiscard]] int target(const SchedulerInputs<Scalar>& in) const;

 private:
  [[nodiscard]] Scalar rpm_in(int gear, const SchedulerInputs<Scalar>& in) const;
  Calibration<Scalar> c_{};
};

template <typename Scalar>
Scalar ShiftScheduler<Scalar>::rpm_in(int gear, const SchedulerInputs<Scalar>& in) const {
  const auto ratio = [&](int g) { return c_.gear_ratios[static_cast<std::size_t>(g - 1)]; };
  return in.engine_rpm * ratio(gear) / ratio(in.gear);
}

template <typename Scalar>
int ShiftScheduler<Scalar>::target(const SchedulerInputs<Scalar>& in) const {
  const int g = in.gear;
  if (g < 1 || g > kGearCount || !in.shifts_allowed) return g;
  if (c_.hard_braking_bar < in.brake_bar) return g;
  const bool can_up = g < kGearCount;
  const bool can_down = g > 1;
  // Protection overrides everything but the inhibits: never over-rev, never lug.
  if (can_up && c_.max_engine_rpm < in.engine_rpm) return g + 1;
  if (in.manual) {
    if (in.paddle_up && can_up && !(rpm_in(g + 1, in) < c_.lugging_rpm)) return g + 1;
    if (in.paddle_down && can_down && !(c_.max_engine_rpm < rpm_in(g - 1, in))) return g - 1;
    if (can_down && in.engine_rpm < c_.lugging_rpm) return g - 1;
    return g;
  }
  if (in.kickdown && can_down && !(c_.max_engine_rpm < rpm_in(g - 1, in))) return g - 1;
  if (in.time_since_last_shift_s < c_.min_time_between_shifts_s) return g;
  const bool uphill_hold = c_.grade_hold_pct < in.grade_pct;
  const bool up_allowed = can_up && g < c_.max_auto_gear && !uphill_hold;
  if (c_.schedule_mode == ScheduleMode::rpm_rule) {
    if (up_allowed && !(in.engine_rpm < c_.upshift_rpm)) return g + 1;
    if (can_down && !(c_.downshift_rpm < in.engine_rpm)) return g - 1;
    return g;
  }
  const auto row = [](int gear) { return static_cast<std::size_t>(gear - 1); };
  if (up_allowed &&
      !(in.v_kmh < interpolate(c_.pedal_breakpoints, c_.upshift_kmh[row(g)], in.pedal))) {
    return g + 1;
  }
  if (can_down &&
      !(interpolate(c_.pedal_breakpoints, c_.downshift_kmh[row(g - 1)], in.pedal) < in.v_kmh)) {
    return g - 1;
  }
  return g;
}

}  // namespace flyshift::firmware
