// The clutch engagement's slip profile and slip loop: a unit of the shift sequencer, which
// calls it in its clutch_engage phase (shift_transitions.hpp).
//
// The slip s = w_e - tau w_l follows a quintic from its value s0 and rate v0 at the start to
// rest a little beyond synchronism, -d:
//   s(p) = -d + (s0 + d) h(p) + v0 T g(p),  p = t / T,
//   h(p) = 1 - p^3 (10 - 15 p + 6 p^2),  g(p) = p (1 + 3 p) (1 - p)^3.
// The first derivative starts at v0 (the clutch torque continues from what it was, no step)
// with zero curvature, and the first and second derivatives vanish at the end: the clutch
// torque settles on the locking torque with zero slope, and the slip's derivative vanishes
// with the slip (lock-up without lurch; a zero end slope also leaves nothing for the
// actuator's lag to smear). The small overshoot d makes the slip cross zero, at the
// calibrated lock-up slip rate, so that the clutch locks. The duration T is the calibrated
// one, longer when the driveline model (eqs. 11-20) says the clutch cannot close the slip that
// fast. A PI loop on the slip corrects the model's error around the profile's rate.
#pragma once

#include "flyshift/firmware/driveline_model.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
class EngagementProfile {
 public:
  struct Plan {
    Scalar slip_rad_s{};               // s0: the slip in the new gear at the start
    Scalar duration_s{};               // the calibrated profile duration
    Scalar longest_duration_s{};       // the engagement's timeout: T never beyond it
    Scalar usable_capacity_nm{};       // the capacity the steepest rate may take
    Scalar capacity_now_nm{};          // the clutch's reported capacity now
    Scalar lockup_slip_rate_rad_s2{};  // the slip's rate as it crosses zero
    SlipDynamics<Scalar> dynamics{};   // s' = a + b T_cl now (driveline model)
  };
  // The profile's slip and slip rate at a time of the engagement.
  struct Reference {
    Scalar progress{};          // t / T, in [0, 1]
    Scalar slip_rad_s{};        // s(t)
    Scalar slip_rate_rad_s2{};  // s'(t + lead)
  };

  void begin(const Plan& plan) {
    const Scalar one = from_double<Scalar>(1.0);
    slip_start_rad_s_ = plan.slip_rad_s;
    duration_s_ = plan.duration_s;
    // Time the closing with the model's prediction: the profile's steepest slip rate
    // (1.875 s0 / T at mid-way) must be reachable with the usable capacity.
    const Scalar a = plan.dynamics.rate_without_clutch_rad_s2;
    const Scalar b = plan.dynamics.rate_per_nm;
    const Scalar sign = slip_start_rad_s_ < Scalar{} ? -one : one;
    const Scalar reachable_rate =
        -(a + b * sign * plan.usable_capacity_nm) * sign;  // slip decay rate, > 0 if reachable
    if (Scalar{} < reachable_rate) {
      const Scalar needed = from_double<Scalar>(1.875) * abs_of(slip_start_rad_s_) / reachable_rate;
      duration_s_ = max_of(duration_s_, min_of(needed, plan.longest_duration_s));
    }
    // The profile starts at the slip's present rate, predicted with the present capacity (so
    // the first command is the capacity the clutch has: no step), limited to twice the mean
    // closing rate either way.
    const Scalar abs_s0 = max_of(abs_of(slip_start_rad_s_), from_double<Scalar>(0.1));
    const Scalar rate_now = a + b * sign * plan.capacity_now_nm;
    const Scalar limit = from_double<Scalar>(2.0) * abs_s0;
    start_rate_term_rad_s_ = clamp_of(rate_now * duration_s_, -limit, limit);
    // The overshoot d: near p = 1 the profile is 10 s_e q^3 (q = 1 - p, s_e = s0 + d +
    // 0.4 v0 T), so it crosses zero where q^3 = d / (10 s_e), at the rate 30 s_e q^2 / T:
    // d = 10 s_e (r T / (30 s_e))^(3/2), with s_e ~ s0 + 0.4 v0 T (d is a fraction of an rpm).
    const Scalar s_e =
        max_of(abs_of(slip_start_rad_s_ + from_double<Scalar>(0.4) * start_rate_term_rad_s_),
               from_double<Scalar>(0.1));
    const Scalar x =
        min_of(plan.lockup_slip_rate_rad_s2 * duration_s_ / (from_double<Scalar>(30.0) * s_e),
               from_double<Scalar>(0.5));
    overshoot_rad_s_ = sign * from_double<Scalar>(10.0) * s_e * x * sqrt_of(x);
    error_integral_ = Scalar{};
  }

  // The profile at `time_s` into the engagement, its rate read `lead_s` ahead (the clutch's
  // capacity lags its command by about the actuator's time constant: the command leads the
  // profile, and the clutch delivers it on time).
  [[nodiscard]] Reference reference(Scalar time_s, Scalar lead_s) const {
    const Scalar one = from_double<Scalar>(1.0);
    Reference r{};
    r.progress = clamp_of(time_s / duration_s_, Scalar{}, one);
    const Scalar p = r.progress;
    const Scalar span = slip_start_rad_s_ + overshoot_rad_s_;
    const Scalar v0T = start_rate_term_rad_s_;
    const Scalar p2 = p * p;
    const Scalar q = one - p;
    const Scalar h = one - p2 * p *
                               (from_double<Scalar>(10.0) - from_double<Scalar>(15.0) * p +
                                from_double<Scalar>(6.0) * p2);
    const Scalar g = p * (one + from_double<Scalar>(3.0) * p) * q * q * q;
    r.slip_rad_s = span * h + v0T * g - overshoot_rad_s_;
    // h' = -30 p^2 (1 - p)^2, g' = (1 - p)^2 (1 + 2 p - 15 p^2).
    const Scalar ahead = clamp_of((time_s + lead_s) / duration_s_, Scalar{}, one);
    const Scalar q_ahead = one - ahead;
    const Scalar h_dot = -from_double<Scalar>(30.0) * ahead * ahead * q_ahead * q_ahead;
    const Scalar g_dot =
        q_ahead * q_ahead *
        (one + from_double<Scalar>(2.0) * ahead - from_double<Scalar>(15.0) * ahead * ahead);
    r.slip_rate_rad_s2 = (span * h_dot + v0T * g_dot) / duration_s_;
    return r;
  }

  // The slip rate wanted of the clutch for the measured slip: the profile's rate and a PI on
  // the slip's error. The model behind the feed-forward is off by a few rad/s^2, which a
  // proportional loop alone turns into a standing slip offset that never reaches
  // synchronism. Integral gain k^2 / 4: the error dynamics' two poles at -k / 2. One call a
  // control step (the integral advances by step_s).
  [[nodiscard]] Scalar wanted_slip_rate(const Reference& reference, Scalar slip_rad_s,
                                        Scalar gain_1_s, Scalar step_s) {
    const Scalar slip_error = reference.slip_rad_s - slip_rad_s;
    error_integral_ += slip_error * step_s;
    return reference.slip_rate_rad_s2 + gain_1_s * slip_error +
           from_double<Scalar>(0.25) * gain_1_s * gain_1_s * error_integral_;
  }

  [[nodiscard]] Scalar slip_start_rad_s() const { return slip_start_rad_s_; }
  [[nodiscard]] Scalar duration_s() const { return duration_s_; }
  [[nodiscard]] Scalar overshoot_rad_s() const { return overshoot_rad_s_; }
  [[nodiscard]] Scalar start_rate_term_rad_s() const { return start_rate_term_rad_s_; }

 private:
  Scalar slip_start_rad_s_{};
  Scalar duration_s_{};
  Scalar overshoot_rad_s_{};        // d: the profile's target beyond synchronism
  Scalar start_rate_term_rad_s_{};  // v0 T: the initial slip rate times the duration
  Scalar error_integral_{};         // the slip loop's integral state (rad)
};

}  // namespace flyshift::firmware
