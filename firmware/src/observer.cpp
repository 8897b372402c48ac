#include "flyshift/firmware/observer.hpp"

#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::firmware {

template <typename Scalar>
void FatObserver<Scalar>::configure(const Calibration<Scalar>& calibration) {
  c_ = calibration;
  ratios_ = calibration.gear_ratios;
  const Scalar J_f = calibration.has_planetary ? calibration.J_f_kg_m2 : Scalar{};
  const Scalar alpha_p = calibration.has_planetary ? calibration.alpha_p : Scalar{};
  const Scalar alpha_s = calibration.has_planetary ? calibration.alpha_s : Scalar{};
  c_.J_f_kg_m2 = J_f;
  c_.alpha_p = alpha_p;
  c_.alpha_s = alpha_s;
  a_ = calibration.J_1_kg_m2 + alpha_p * alpha_p * J_f;
  cpl_ = alpha_p * alpha_s * J_f;
  d_ = calibration.J_l_kg_m2 + alpha_s * alpha_s * J_f;
  k_f_ = calibration.has_planetary ? calibration.k_f_n_m_s2 : Scalar{};
  road_n_to_nm_ = calibration.wheel_radius_m / calibration.final_drive_ratio;
  grade_force_per_sine_n_ = calibration.mass_kg * from_double<Scalar>(9.81);
  grade_torque_limit_nm_ = grade_force_per_sine_n_ * road_n_to_nm_;  // sin(theta) = 1
  engine_bias_limit_nm_ = calibration.engine_request_max_nm;
  clutch_correction_limit_nm_ = from_double<Scalar>(2.0) * calibration.clutch_hold_capacity_nm;
  const Scalar one = from_double<Scalar>(1.0);
  for (int gear = 0; gear <= kGearCount; ++gear) {
    GearModel& m = gear_models_[static_cast<std::size_t>(gear)];
    m.tau = gear_ratio(gear);
    m.lever = alpha_p * m.tau - alpha_s;
    m.J_locked = (calibration.J_1_kg_m2 + calibration.J_p_kg_m2) * m.tau * m.tau +
                 calibration.J_l_kg_m2 + J_f * m.lever * m.lever;
    m.m11 = d_ + m.tau * m.tau * calibration.J_p_kg_m2;
    m.inv_det = one / (a_ * m.m11 - cpl_ * cpl_);
    m.ls_weight = one / (one + m.tau * m.tau);
    // T_cl enters b as (-1, tau): w_e' gains (-m11 + cpl tau) / det, w_l' (-cpl + a tau) / det.
    m.slip_rate_per_nm =
        (-m.m11 + from_double<Scalar>(2.0) * cpl_ * m.tau - a_ * m.tau * m.tau) * m.inv_det;
  }
  reset();
}

template <typename Scalar>
void FatObserver<Scalar>::reset() {
  estimates_ = ObserverEstimates<Scalar>{};
  have_last_ = false;
  time_since_start_s_ = Scalar{};
}

template <typename Scalar>
Scalar FatObserver<Scalar>::blend(Scalar bandwidth, Scalar dt) const {
  const Scalar x = bandwidth * dt;
  return x / (from_double<Scalar>(1.0) + x);
}

template <typename Scalar>
Scalar FatObserver<Scalar>::known_road_load_nm(Scalar w_l_rad_s) const {
  const Scalar v = w_l_rad_s * road_n_to_nm_;  // m/s
  // Rolling resistance fades out near standstill (as the plant's does, 0.05 m/s).
  const Scalar fade =
      clamp_of(v / from_double<Scalar>(0.05), from_double<Scalar>(-1.0), from_double<Scalar>(1.0));
  return (c_.coastdown_f0_n * fade + c_.coastdown_f2_n_s2_m2 * v * abs_of(v)) * road_n_to_nm_;
}

template <typename Scalar>
void FatObserver<Scalar>::predict_slipping(Scalar w_e, Scalar w_l, Scalar T_e, Scalar T_cl,
                                           int gear, Scalar& w_e_dot, Scalar& w_l_dot) const {
  // M w' = b (eqs. 11-20) solved in closed form for the 2x2 system.
  const GearModel& m = model_of(gear);
  const Scalar w_f = c_.alpha_p * w_e - c_.alpha_s * w_l;
  const Scalar L_f = spin_loss_nm(w_f);
  const Scalar T_l = known_road_load_nm(w_l) + estimates_.T_grade_nm;
  const Scalar b0 = T_e + estimates_.dT_e_nm - T_cl - c_.alpha_p * L_f;
  const Scalar b1 = m.tau * T_cl - T_l + c_.alpha_s * L_f;
  w_e_dot = (m.m11 * b0 + cpl_ * b1) * m.inv_det;
  w_l_dot = (cpl_ * b0 + a_ * b1) * m.inv_det;
}

template <typename Scalar>
SlipDynamics<Scalar> FatObserver<Scalar>::slip_dynamics(Scalar w_e, Scalar w_l, Scalar T_e,
                                                        int gear) const {
  Scalar w_e_dot{};
  Scalar w_l_dot{};
  predict_slipping(w_e, w_l, T_e, Scalar{}, gear, w_e_dot, w_l_dot);
  const GearModel& m = model_of(gear);
  return {w_e_dot - m.tau * w_l_dot, m.slip_rate_per_nm};
}

template <typename Scalar>
const ObserverEstimates<Scalar>& FatObserver<Scalar>::update(const ObserverInputs<Scalar>& in,
                                                             ObserverTopology topology) {
  ObserverEstimates<Scalar>& e = estimates_;
  e.topology = topology;
  e.w_f_rad_s = c_.alpha_p * in.w_e_rad_s - c_.alpha_s * in.w_l_rad_s;  // eq. 6
  e.E_f_j = from_double<Scalar>(0.5) * c_.J_f_kg_m2 * e.w_f_rad_s * e.w_f_rad_s;
  e.ratio_i = in.w_l_rad_s > from_double<Scalar>(1.0) ? in.w_e_rad_s / in.w_l_rad_s : Scalar{};
  if (topology == ObserverTopology::slipping) {
    // Between updates the clutch torque follows the reported capacity (the model part).
    const Scalar slip = in.w_e_rad_s - in.w_p_rad_s;
    e.T_cl_nm = (slip < Scalar{} ? -in.clutch_capacity_nm : in.clutch_capacity_nm) + e.dT_cl_nm;
  }
  if (!in.speeds_fresh) return e;
  if (!have_last_ || !(in.dt_since_sample_s > Scalar{})) {
    last_w_e_ = in.w_e_rad_s;
    last_w_l_ = in.w_l_rad_s;
    have_last_ = true;
    return e;
  }
  const Scalar dt = in.dt_since_sample_s;
  // The estimates count as converged after a second of updates (of samples, not of steps: an
  // observer that had no sample for a while has learnt nothing meanwhile). The time saturates
  // there, so that it neither stops advancing (float, after hours) nor overflows a narrow Q
  // format.
  const Scalar valid_after_s = from_double<Scalar>(1.0);
  time_since_start_s_ = min_of(time_since_start_s_ + dt, valid_after_s + dt);
  const Scalar half = from_double<Scalar>(0.5);
  e.w_e_dot_rad_s2 = (in.w_e_rad_s - last_w_e_) / dt;
  e.w_l_dot_rad_s2 = (in.w_l_rad_s - last_w_l_) / dt;
  // The model is evaluated at the interval's mid-point, where the difference quotient is
  // the derivative to second order.
  const Scalar w_e = half * (in.w_e_rad_s + last_w_e_);
  const Scalar w_l = half * (in.w_l_rad_s + last_w_l_);
  last_w_e_ = in.w_e_rad_s;
  last_w_l_ = in.w_l_rad_s;

  const Scalar w_f = c_.alpha_p * w_e - c_.alpha_s * w_l;
  const Scalar L_f = spin_loss_nm(w_f);
  const Scalar T_known = known_road_load_nm(w_l);
  const Scalar T_e = in.T_e_reported_nm + e.dT_e_nm;
  const GearModel& model = model_of(in.gear);
  const Scalar tau = model.tau;
  const Scalar grade_gain = blend(c_.observer_grade_bandwidth_rad_s, dt);
  const Scalar bias_gain = blend(c_.observer_engine_bias_bandwidth_rad_s, dt);
  const Scalar clutch_gain = blend(c_.observer_clutch_bandwidth_rad_s, dt);
  const Scalar w_e_dot = e.w_e_dot_rad_s2;
  const Scalar w_l_dot = e.w_l_dot_rad_s2;
  // Engine row residual: a w_e' - c w_l' - (T_e - alpha_p L_f) = -T_cl (+ bias error).
  const Scalar engine_row = a_ * w_e_dot - cpl_ * w_l_dot - (T_e - c_.alpha_p * L_f);

  switch (topology) {
    case ObserverTopology::locked: {
      if (in.gear == 0) break;
      const Scalar u = tau * T_e - T_known - model.lever * L_f;  // eq. 26 without the grade
      const Scalar grade_seen = u - model.J_locked * w_l_dot;
      e.T_grade_nm += grade_gain * (grade_seen - e.T_grade_nm);
      e.T_cl_nm = T_e - c_.alpha_p * L_f - a_ * tau * w_l_dot + cpl_ * w_l_dot;
      break;
    }
    case ObserverTopology::open: {
      // T_cl = 0 is known: each row isolates one unknown.
      e.dT_e_nm += bias_gain * engine_row;
      if (in.gear != 0) {
        const Scalar load_row =
            -cpl_ * w_e_dot + model.m11 * w_l_dot - (-T_known - e.T_grade_nm + c_.alpha_s * L_f);
        e.T_grade_nm += grade_gain * (-load_row);
      }
      e.T_cl_nm = Scalar{};
      e.dT_cl_nm = Scalar{};
      break;
    }
    case ObserverTopology::slipping: {
      if (in.gear == 0) break;
      const Scalar load_row =
          -cpl_ * w_e_dot + model.m11 * w_l_dot - (-T_known - e.T_grade_nm + c_.alpha_s * L_f);
      // Rows see -T_cl and tau T_cl: least squares over both.
      const Scalar measured = (tau * load_row - engine_row) * model.ls_weight;
      const Scalar slip = in.w_e_rad_s - in.w_p_rad_s;
      const Scalar predicted = slip < Scalar{} ? -in.clutch_capacity_nm : in.clutch_capacity_nm;
      e.dT_cl_nm += clutch_gain * (measured - predicted - e.dT_cl_nm);
      e.T_cl_nm = predicted + e.dT_cl_nm;
      break;
    }
    case ObserverTopology::neutral:
      // The synchroniser's reaction on the secondary shaft is not measured: hold the grade.
      e.dT_e_nm += bias_gain * engine_row;
      e.T_cl_nm = Scalar{};
      break;
  }
  const Scalar T_grade_per_sine = grade_force_per_sine_n_ * road_n_to_nm_;
  const Scalar sine = clamp_of(e.T_grade_nm / T_grade_per_sine, from_double<Scalar>(-0.9),
                               from_double<Scalar>(0.9));
  e.grade_pct = from_double<Scalar>(100.0) * sine / sqrt_of(from_double<Scalar>(1.0) - sine * sine);
  e.T_l_nm = T_known + e.T_grade_nm;
  e.valid = time_since_start_s_ > valid_after_s;
  // One comparison each, false for NaN too.
  e.diverged = !(abs_of(e.T_grade_nm) <= grade_torque_limit_nm_) ||
               !(abs_of(e.dT_e_nm) <= engine_bias_limit_nm_) ||
               !(abs_of(e.dT_cl_nm) <= clutch_correction_limit_nm_);
  return e;
}

// Final, never deleted through its interface (observer.hpp): no virtual destructor.
template class FatObserver<double>;  // NOLINT(cppcoreguidelines-virtual-class-destructor)
template class FatObserver<float>;   // NOLINT(cppcoreguidelines-virtual-class-destructor)
template class FatObserver<Q40_24>;  // NOLINT(cppcoreguidelines-virtual-class-destructor)

}  // namespace flyshift::firmware
