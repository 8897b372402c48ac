#include "flyshift/model/driveline.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace flyshift::model {

namespace {
double sign_of(double value) {
  return value < 0.0 ? -1.0 : 1.0;
}
// Slip below this is zero: far under what 0.1 ms of any torque in this car produces.
constexpr double kZeroSlip_rad_s = 1e-12;
constexpr int kMaxEventsPerStep = 8;
}  // namespace

// ---------------------------------------------------------------------------------------
// Equations in the paper's form.

DrivelineEquations::DrivelineEquations(const DrivelineParameters& driveline,
                                       const VehicleParameters& vehicle)
    : coefficients(design_coefficients(driveline, vehicle)),
      alpha_p(coefficients.alpha_p),
      alpha_s(coefficients.alpha_s),
      J_1(driveline.J_1_kg_m2),
      J_f(driveline.has_planetary ? driveline.J_f_kg_m2 : 0.0),
      J_p(driveline.J_p_kg_m2),
      J_l(coefficients.J_l),
      k_f(driveline.has_planetary ? driveline.k_f_n_m_s2 : 0.0) {}

double DrivelineEquations::spin_loss_nm(double w_f_rad_s) const {
  return k_f * w_f_rad_s * std::abs(w_f_rad_s);
}

Eigen::Matrix2d DrivelineEquations::slipping_mass_matrix(double tau) const {
  Eigen::Matrix2d M;
  M << J_1 + alpha_p * alpha_p * J_f, -alpha_p * alpha_s * J_f,  //
      -alpha_p * alpha_s * J_f, J_l + alpha_s * alpha_s * J_f + tau * tau * J_p;
  return M;
}

Eigen::Vector2d DrivelineEquations::slipping_forces(double tau, double T_e_nm, double T_cl_nm,
                                                    double T_l_nm, double L_f_nm) const {
  return {T_e_nm - T_cl_nm - alpha_p * L_f_nm, tau * T_cl_nm - T_l_nm + alpha_s * L_f_nm};
}

double DrivelineEquations::locked_inertia_kg_m2(double tau) const {
  const double lever = alpha_p * tau - alpha_s;  // = alpha_p (tau - i_star), eq. 25
  return (J_1 + J_p) * tau * tau + J_l + J_f * lever * lever;
}

double DrivelineEquations::locked_torque_nm(double tau, double T_e_nm, double T_l_nm,
                                            double L_f_nm) const {
  // Eq. 26; with L_f = k_f w_f|w_f| and w_f = alpha_p (tau - i_star) w_l this is the paper's
  // alpha_p^3 k_f |tau - i_star|^3 w_l^2 term, with its sign kept for either sign of w_f.
  return tau * T_e_nm - T_l_nm - (alpha_p * tau - alpha_s) * L_f_nm;
}

double DrivelineEquations::locked_clutch_torque_nm(double tau, double T_e_nm, double L_f_nm,
                                                   double w_l_dot) const {
  // Engine row of M w' = b solved for T_cl, with w_e' = tau w_l'.
  return T_e_nm - alpha_p * L_f_nm - (J_1 + alpha_p * alpha_p * J_f) * tau * w_l_dot +
         alpha_p * alpha_s * J_f * w_l_dot;
}

double DrivelineEquations::kinetic_energy_j(const DrivelineSpeeds& w) const {
  const double w_f = flywheel_speed_rad_s(w.w_e_rad_s, w.w_l_rad_s);
  return 0.5 * (J_1 * w.w_e_rad_s * w.w_e_rad_s + J_p * w.w_p_rad_s * w.w_p_rad_s +
                J_l * w.w_l_rad_s * w.w_l_rad_s + J_f * w_f * w_f);
}

// ---------------------------------------------------------------------------------------
// The integrator.

Driveline::Driveline(const PlantConfiguration& configuration)
    : equations_(configuration.driveline, configuration.vehicle),
      road_load_(configuration.vehicle, configuration.slope),
      open_threshold_nm_(configuration.clutch.open_threshold_nm),
      synchroniser_torque_nm_(configuration.gear.synchroniser_torque_nm) {
  const auto& q = equations_;
  // Kinetic energy 1/2 w^T M w in (w_e, w_p, w_l), flywheel included through eq. 6.
  mass_matrix_ << q.J_1 + q.alpha_p * q.alpha_p * q.J_f, 0.0, -q.alpha_p * q.alpha_s * q.J_f,  //
      0.0, q.J_p, 0.0,                                                                         //
      -q.alpha_p * q.alpha_s * q.J_f, 0.0, q.J_l + q.alpha_s * q.alpha_s * q.J_f;
}

void Driveline::reset(const DrivelineSpeeds& speeds, double gear_ratio, ClutchState clutch) {
  speeds_ = speeds;
  tau_ = gear_ratio;
  tau_sync_ = 0.0;
  synchronised_ = false;
  clutch_ = clutch;
  slip_direction_ = sign_of(speeds.w_e_rad_s - speeds.w_p_rad_s);
  sync_direction_ = 1.0;
  last_clutch_torque_nm_ = 0.0;
  last_w_l_dot_ = 0.0;
  energy_ = DrivelineEnergy{};
  double ignored_loss_j = 0.0;
  project_onto_constraints(&ignored_loss_j);
}

double Driveline::flywheel_energy_j() const {
  const double w_f = flywheel_speed_rad_s();
  return 0.5 * equations_.J_f * w_f * w_f;
}

void Driveline::set_gear_mesh(double engaged_ratio, double synchronising_ratio) {
  if (engaged_ratio > 0.0) {
    const bool was_held = constrained_ratio() == engaged_ratio;
    tau_ = engaged_ratio;
    tau_sync_ = 0.0;
    synchronised_ = false;
    if (!was_held) project_onto_constraints(&energy_.synchroniser_loss_j);
    return;
  }
  tau_ = 0.0;
  if (synchronising_ratio <= 0.0) {
    tau_sync_ = 0.0;
    synchronised_ = false;
    return;
  }
  if (tau_sync_ != synchronising_ratio) {
    tau_sync_ = synchronising_ratio;
    synchronised_ = false;
    sync_direction_ = sign_of(tau_sync_ * speeds_.w_l_rad_s - speeds_.w_p_rad_s);
  }
}

Driveline::Frictions Driveline::frictions(const Eigen::Vector3d& w, double capacity_nm) const {
  Frictions f;
  f.clutch_locked = clutch_ == ClutchState::locked;
  if (clutch_ == ClutchState::slipping) f.T_cl_nm = slip_direction_ * capacity_nm;
  if (tau_ == 0.0 && tau_sync_ > 0.0 && !synchronised_) {
    f.T_syn_nm = sync_direction_ * synchroniser_torque_nm_;
  }
  static_cast<void>(w);
  return f;
}

Driveline::Derivative Driveline::derivative(const Eigen::Vector3d& w, double T_e_nm,
                                            const Frictions& f) const {
  const auto& q = equations_;
  Derivative d;
  d.w_f_rad_s = q.flywheel_speed_rad_s(w(0), w(2));
  d.L_f_nm = q.spin_loss_nm(d.w_f_rad_s);
  d.T_l_nm = road_load_.torque_nm(w(2), brake_force_n_);
  const double ratio = constrained_ratio();
  const TopologyCache& topology = topology_for(ratio, f.clutch_locked);
  if (ratio > 0.0) {
    if (f.clutch_locked) {  // eq. 26
      const double w_l_dot =
          q.locked_torque_nm(ratio, T_e_nm, d.T_l_nm, d.L_f_nm) * topology.inverse_locked_inertia;
      d.w_dot << ratio * w_l_dot, ratio * w_l_dot, w_l_dot;
      d.locked_clutch_torque_nm = q.locked_clutch_torque_nm(ratio, T_e_nm, d.L_f_nm, w_l_dot);
    } else {  // M w' = b, eqs. 11-20
      const Eigen::Vector2d x = topology.inverse_mass_matrix *
                                q.slipping_forces(ratio, T_e_nm, f.T_cl_nm, d.T_l_nm, d.L_f_nm);
      d.w_dot << x(0), ratio * x(1), x(1);
    }
    return d;
  }
  // Neutral: the synchroniser's torque T_syn acts on the primary shaft, and its reaction
  // tau_sync T_syn on the secondary shaft (an extra load there).
  const double T_l_total = d.T_l_nm + tau_sync_ * f.T_syn_nm;
  if (f.clutch_locked) {  // primary shaft turns with the engine
    const Eigen::Vector2d x = topology.inverse_mass_matrix *
                              q.slipping_forces(0.0, T_e_nm + f.T_syn_nm, 0.0, T_l_total, d.L_f_nm);
    d.w_dot << x(0), x(0), x(1);
    d.locked_clutch_torque_nm = q.J_p * x(0) - f.T_syn_nm;  // primary row: J_p w_p' = T_cl + T_syn
  } else {
    const Eigen::Vector2d x = topology.inverse_mass_matrix *
                              q.slipping_forces(0.0, T_e_nm, f.T_cl_nm, T_l_total, d.L_f_nm);
    d.w_dot << x(0), (f.T_cl_nm + f.T_syn_nm) / q.J_p, x(1);
  }
  return d;
}

const Driveline::TopologyCache& Driveline::topology_for(double ratio, bool clutch_locked) const {
  // The mass matrix depends only on the topology, which changes a few times per shift:
  // invert it then, not at every evaluation.
  if (!topology_.valid || topology_.ratio != ratio || topology_.clutch_locked != clutch_locked) {
    const auto& q = equations_;
    topology_.valid = true;
    topology_.ratio = ratio;
    topology_.clutch_locked = clutch_locked;
    Eigen::Matrix2d M = q.slipping_mass_matrix(ratio);
    if (ratio == 0.0 && clutch_locked) M(0, 0) += q.J_p;  // neutral: primary on the engine
    topology_.inverse_mass_matrix = M.inverse();
    topology_.inverse_locked_inertia = ratio > 0.0 ? 1.0 / q.locked_inertia_kg_m2(ratio) : 0.0;
  }
  return topology_;
}

Driveline::Increment Driveline::integrate(const Eigen::Vector3d& w0, double T_e_nm,
                                          const Frictions& f, double h) const {
  const Derivative d0 = derivative(w0, T_e_nm, f);
  const Eigen::Vector3d predicted = w0 + h * d0.w_dot;
  const Derivative d1 = derivative(predicted, T_e_nm, f);
  Increment inc;
  inc.w = w0 + 0.5 * h * (d0.w_dot + d1.w_dot);
  if (f.clutch_locked) {
    // Lock-up keeps w_e = w_p exactly; Heun preserves it, this removes round-off drift.
    inc.w(1) = inc.w(0);
  }
  // Energies by the trapezoidal rule; the speed-dependent powers are taken at the
  // predictor's end point, which Heun's corrector already paid for.
  const double slip0 = w0(0) - w0(1);
  const double slip1 = inc.w(0) - inc.w(1);
  const double sync0 = tau_sync_ * w0(2) - w0(1);
  const double sync1 = tau_sync_ * inc.w(2) - inc.w(1);
  inc.energy.engine_work_j = T_e_nm * 0.5 * (w0(0) + inc.w(0)) * h;
  inc.energy.clutch_loss_j = f.T_cl_nm * 0.5 * (slip0 + slip1) * h;
  inc.energy.synchroniser_loss_j = f.T_syn_nm * 0.5 * (sync0 + sync1) * h;
  inc.energy.flywheel_loss_j = 0.5 * (d0.L_f_nm * d0.w_f_rad_s + d1.L_f_nm * d1.w_f_rad_s) * h;
  inc.energy.road_load_work_j = 0.5 * (d0.T_l_nm * w0(2) + d1.T_l_nm * predicted(2)) * h;
  inc.clutch_torque_nm =
      f.clutch_locked ? 0.5 * (d0.locked_clutch_torque_nm + d1.locked_clutch_torque_nm) : f.T_cl_nm;
  return inc;
}

bool Driveline::clutch_locked_torque_fits(double T_e_nm, double capacity_nm,
                                          double* required_nm) const {
  Frictions locked;
  locked.clutch_locked = true;
  if (tau_ == 0.0 && tau_sync_ > 0.0 && !synchronised_) {
    locked.T_syn_nm = sync_direction_ * synchroniser_torque_nm_;
  }
  const Eigen::Vector3d w(speeds_.w_e_rad_s, speeds_.w_p_rad_s, speeds_.w_l_rad_s);
  *required_nm = derivative(w, T_e_nm, locked).locked_clutch_torque_nm;
  return std::abs(*required_nm) <= capacity_nm;
}

void Driveline::update_clutch_state(double T_e_nm, double capacity_nm) {
  if (capacity_nm < open_threshold_nm_) {
    clutch_ = ClutchState::open;
    return;
  }
  const double slip = speeds_.w_e_rad_s - speeds_.w_p_rad_s;
  double required_nm = 0.0;
  switch (clutch_) {
    case ClutchState::open:
      clutch_ = ClutchState::slipping;
      if (std::abs(slip) > kZeroSlip_rad_s) {
        slip_direction_ = sign_of(slip);
        break;
      }
      [[fallthrough]];
    case ClutchState::slipping:
      if (std::abs(slip) > kZeroSlip_rad_s) break;
      if (clutch_locked_torque_fits(T_e_nm, capacity_nm, &required_nm)) {
        clutch_ = ClutchState::locked;
      } else {
        slip_direction_ = sign_of(required_nm);
      }
      break;
    case ClutchState::locked:
      if (!clutch_locked_torque_fits(T_e_nm, capacity_nm, &required_nm)) {
        clutch_ = ClutchState::slipping;  // break-away, in the direction the torque pushes
        slip_direction_ = sign_of(required_nm);
      }
      break;
  }
}

void Driveline::project_onto_constraints(double* loss_j) {
  // Constraint rows C w = 0: the locked clutch (w_e - w_p) and the meshed gear (w_p - r w_l).
  Eigen::Matrix<double, 2, 3> C = Eigen::Matrix<double, 2, 3>::Zero();
  int rows = 0;
  if (clutch_ == ClutchState::locked) C.row(rows++) << 1.0, -1.0, 0.0;
  const double ratio = constrained_ratio();
  if (ratio > 0.0) C.row(rows++) << 0.0, 1.0, -ratio;
  if (rows == 0) return;

  Eigen::Vector3d w(speeds_.w_e_rad_s, speeds_.w_p_rad_s, speeds_.w_l_rad_s);
  const double energy_before = kinetic_energy_j();
  const Eigen::Matrix3d M_inv = mass_matrix_.inverse();
  // Inelastic impulse: w+ = w - M^-1 C^T (C M^-1 C^T)^-1 C w keeps the momentum that the
  // constraints do not absorb, and so loses the least energy.
  if (rows == 1) {
    const Eigen::RowVector3d c = C.row(0);
    const double s = c * M_inv * c.transpose();
    w -= M_inv * c.transpose() * ((c * w) / s);
  } else {
    const Eigen::Matrix2d S = C * M_inv * C.transpose();
    w -= M_inv * C.transpose() * (S.inverse() * (C * w));
  }
  speeds_ = {w(0), w(1), w(2)};
  if (clutch_ == ClutchState::locked) speeds_.w_p_rad_s = speeds_.w_e_rad_s;
  *loss_j += energy_before - kinetic_energy_j();
}

void Driveline::step(const DrivelineLoads& loads, double dt_s) {
  brake_force_n_ = std::max(loads.brake_force_n, 0.0);
  update_clutch_state(loads.T_e_nm, loads.clutch_capacity_nm);
  const double w_l_start = speeds_.w_l_rad_s;
  double remaining_s = dt_s;
  double clutch_impulse_nm_s = 0.0;
  for (int event = 0; event < kMaxEventsPerStep && remaining_s > 0.0; ++event) {
    const Eigen::Vector3d w0(speeds_.w_e_rad_s, speeds_.w_p_rad_s, speeds_.w_l_rad_s);
    const Frictions f = frictions(w0, loads.clutch_capacity_nm);
    Increment inc = integrate(w0, loads.T_e_nm, f, remaining_s);

    // Find the first sign change of a friction's slip within the step (linear location).
    double fraction = 1.0;
    bool clutch_event = false;
    bool sync_event = false;
    if (clutch_ == ClutchState::slipping) {
      const double s0 = slip_direction_ * (w0(0) - w0(1));
      const double s1 = slip_direction_ * (inc.w(0) - inc.w(1));
      if (s0 > 0.0 && s1 <= 0.0) {
        fraction = s0 / (s0 - s1);
        clutch_event = true;
      }
    }
    if (f.T_syn_nm != 0.0) {
      const double e0 = sync_direction_ * (tau_sync_ * w0(2) - w0(1));
      const double e1 = sync_direction_ * (tau_sync_ * inc.w(2) - inc.w(1));
      if (e0 <= 0.0) {
        sync_event = true;  // already there
        fraction = 0.0;
        clutch_event = false;
      } else if (e1 <= 0.0 && e0 / (e0 - e1) < fraction) {
        fraction = e0 / (e0 - e1);
        sync_event = true;
        clutch_event = false;
      }
    }
    const double h = fraction * remaining_s;
    if (fraction < 1.0) inc = integrate(w0, loads.T_e_nm, f, h);
    speeds_ = {inc.w(0), inc.w(1), inc.w(2)};
    energy_.engine_work_j += inc.energy.engine_work_j;
    energy_.clutch_loss_j += inc.energy.clutch_loss_j;
    energy_.synchroniser_loss_j += inc.energy.synchroniser_loss_j;
    energy_.flywheel_loss_j += inc.energy.flywheel_loss_j;
    energy_.road_load_work_j += inc.energy.road_load_work_j;
    clutch_impulse_nm_s += inc.clutch_torque_nm * h;
    remaining_s -= h;

    if (clutch_event) {
      // Slip reached zero: stick if the clutch can carry the torque, else slip the other way.
      double required_nm = 0.0;
      clutch_ = ClutchState::locked;
      project_onto_constraints(&energy_.clutch_loss_j);
      clutch_ = ClutchState::slipping;
      if (clutch_locked_torque_fits(loads.T_e_nm, loads.clutch_capacity_nm, &required_nm)) {
        clutch_ = ClutchState::locked;
      } else {
        slip_direction_ = sign_of(required_nm);
      }
    }
    if (sync_event) {
      synchronised_ = true;
      project_onto_constraints(&energy_.synchroniser_loss_j);
    }
    if (!clutch_event && !sync_event) break;
  }
  last_clutch_torque_nm_ = clutch_impulse_nm_s / dt_s;
  last_w_l_dot_ = (speeds_.w_l_rad_s - w_l_start) / dt_s;
}

}  // namespace flyshift::model
