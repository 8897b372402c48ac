// Speed plausibility: which speed sensor disagrees with the others (README "Degraded
// modes"). Two residuals tie the measured speeds together:
//
//   gear        w_p - tau(g) w_l         while a gear g is reported engaged (the primary
//                                        shaft is geared to the output whatever the clutch)
//   kinematic   w_f - (alpha_p w_e - alpha_s w_l)   with the planetary (eq. 6), always
//
// Each is bad beyond tolerance + ratio |expected|, clearly good below half that. The output
// speed is in both, the primary only in the first, the flywheel (and the engine, which the
// ECU's own plausibility covers) only in the second; so
//
//   one bad, the other not clearly good   the output sensor
//   gear bad, kinematic clearly good      the primary sensor
//   gear clearly good, kinematic bad      the flywheel sensor
//   gear bad, no kinematic (no planetary car): primary or output, not told apart
//
// A kinematic residual alone (in neutral) is attributed to nobody. A suspect is judged
// implausible once a leaky count (bad steps +2, good ones -1) reaches twice the steps of
// speed_plausibility_time_s: a steady fault takes that time, noise bad more than a third
// of the time is caught too (bad one step in three balances: +2 -1 -1). The verdicts latch until
// reset: a sensor that lied once is not trusted again in this drive.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
struct SpeedPlausibilityInputs {
  Scalar w_e_rad_s{};
  Scalar w_p_rad_s{};
  Scalar w_l_rad_s{};
  Scalar w_f_measured_rad_s{};
  Scalar w_f_kinematic_rad_s{};  // alpha_p w_e - alpha_s w_l (the observer's)
  int engaged_gear = 0;
  bool engine_valid = false;
  bool primary_valid = false;
  bool output_valid = false;
  bool flywheel_valid = false;
};

struct SpeedPlausibilityVerdict {
  bool output_implausible = false;
  bool primary_implausible = false;
  bool flywheel_implausible = false;
  bool unattributed = false;  // no planetary: primary or output
  [[nodiscard]] constexpr bool any() const {
    return output_implausible || primary_implausible || flywheel_implausible || unattributed;
  }
};

template <typename Scalar>
class SpeedPlausibility {
 public:
  void configure(const Calibration<Scalar>& c) {
    has_planetary_ = c.has_planetary;
    gear_ratios_ = c.gear_ratios;
    tolerance_rad_s_ = c.speed_plausibility_tolerance_rad_s;
    tolerance_ratio_ = c.speed_plausibility_tolerance_ratio;
    const double steps = to_double(c.speed_plausibility_time_s) / to_double(c.step_s);
    limit_ = 2 * max_of(static_cast<int>(std::lround(steps)), 1);
    reset();
  }
  void reset() {
    counts_ = {};
    verdict_ = {};
  }

  const SpeedPlausibilityVerdict& update(const SpeedPlausibilityInputs<Scalar>& in) {
    // Each residual over its tolerance: above 1 bad, below 1/2 clearly good; between, a
    // residual is ambiguous and blames nobody (a growing output error reaches the two
    // tolerances at different times; it must not be taken for the other sensor's).
    Scalar gear_q{};
    bool gear_checked = false;
    if (in.engaged_gear >= 1 && in.engaged_gear <= kGearCount && in.primary_valid &&
        in.output_valid) {
      const Scalar expected =
          gear_ratios_[static_cast<std::size_t>(in.engaged_gear - 1)] * in.w_l_rad_s;
      gear_checked = true;
      gear_q = quotient(in.w_p_rad_s, expected);
    }
    Scalar kinematic_q{};
    bool kinematic_checked = false;
    if (has_planetary_ && in.flywheel_valid && in.engine_valid && in.output_valid) {
      kinematic_checked = true;
      kinematic_q = quotient(in.w_f_measured_rad_s, in.w_f_kinematic_rad_s);
    }
    const Scalar one = from_double<Scalar>(1.0);
    const Scalar half = from_double<Scalar>(0.5);
    const bool gear_bad = gear_checked && one < gear_q;
    const bool gear_good = gear_checked && gear_q < half;
    const bool kinematic_bad = kinematic_checked && one < kinematic_q;
    const bool kinematic_good = kinematic_checked && kinematic_q < half;
    const bool output = (gear_bad && kinematic_checked && !kinematic_good) ||
                        (kinematic_bad && gear_checked && !gear_good);
    const bool primary = gear_bad && kinematic_good;
    const bool flywheel = kinematic_bad && gear_good;
    const bool unattributed = gear_bad && !has_planetary_;
    verdict_.output_implausible = count(counts_.output, output) || verdict_.output_implausible;
    verdict_.primary_implausible = count(counts_.primary, primary) || verdict_.primary_implausible;
    verdict_.flywheel_implausible =
        count(counts_.flywheel, flywheel) || verdict_.flywheel_implausible;
    verdict_.unattributed = count(counts_.unattributed, unattributed) || verdict_.unattributed;
    return verdict_;
  }

  [[nodiscard]] const SpeedPlausibilityVerdict& verdict() const { return verdict_; }

 private:
  struct Counts {
    int output = 0;
    int primary = 0;
    int flywheel = 0;
    int unattributed = 0;
  };

  // |measured - expected| over the tolerance at `expected`.
  [[nodiscard]] Scalar quotient(Scalar measured, Scalar expected) const {
    const Scalar tolerance = tolerance_rad_s_ + tolerance_ratio_ * abs_of(expected);
    return abs_of(measured - expected) / tolerance;
  }
  // The leaky count of one suspect; true once it reaches the limit.
  [[nodiscard]] bool count(int& n, bool suspect) const {
    n = suspect ? min_of(n + 2, limit_) : max_of(n - 1, 0);
    return n >= limit_;
  }

  bool has_planetary_ = true;
  std::array<Scalar, kGearCount> gear_ratios_{};
  Scalar tolerance_rad_s_{};
  Scalar tolerance_ratio_{};
  int limit_ = 100;
  Counts counts_{};
  SpeedPlausibilityVerdict verdict_{};
};

}  // namespace flyshift::firmware
