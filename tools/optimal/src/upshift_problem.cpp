#include "flyshift/optimal/upshift_problem.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/model/driveline.hpp"
#include "flyshift/model/engine.hpp"
#include "flyshift/model/plant.hpp"
#include "flyshift/model/road_load.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::optimal {

namespace {

// Scaled units of the decision variables (O(1) values for the finite differences).
constexpr double kSpeedScale_rad_s = 100.0;
constexpr double kTorqueScale_nm = 100.0;
constexpr double kRateScale_nm_s = 1000.0;
constexpr double kMinEngineRpm = 1000.0;
constexpr double kMaxPhaseS = 1.5;
constexpr double kMinSlipPhaseS = 0.05;
// The release: from the torque the locked clutch carries to open takes the actuator ~15 ms
// at the paper's shift point; it may take longer (the engine torque rising meanwhile).
constexpr double kMinReleaseS = 0.005;
constexpr double kMaxReleaseS = 0.5;
// The unload: the capacity from its hold value down to the torque the clutch carries, locked
// (the actuator's rate makes it ~0.1 s from 400 N m).
constexpr double kMinUnloadS = 0.001;
constexpr double kMaxUnloadS = 0.5;

enum PhaseIndex : int {
  kUnload = 0,
  kRelease = 1,
  kRatioChange = 2,
  kEngagement = 3,
  kPhaseCount = 4
};

// The plant's equations for one phase: the project's model, not a re-derivation.
struct PhaseModel {
  model::DrivelineEquations equations;
  model::RoadLoad road;
  model::EngineParameters engine;
  double tau = 0.0;  // 0: neutral, clutch open
  bool slipping = false;
  Eigen::Matrix2d inverse_mass = Eigen::Matrix2d::Identity();
  bool locked = false;  // the clutch locked in gear tau: one degree of freedom, w_e = tau w_l

  struct Point {
    Eigen::Vector2d w_dot;
    double T_l_nm = 0.0;
    double T_out_nm = 0.0;
    double T_out_rate_nm_s = 0.0;
    double slip_rad_s = 0.0;
    double T_cl_nm = 0.0;
  };

  Point at(double w_e, double w_l, double T_e, double c, double T_e_rate, double c_rate) const {
    Point p;
    const double w_f = equations.flywheel_speed_rad_s(w_e, w_l);  // eq. 6
    const double L_f = equations.spin_loss_nm(w_f);               // eq. 14
    p.T_l_nm = road.torque_nm(w_l);                               // eq. 1
    if (locked) {
      // Eq. 26: the locked driveline's torque and inertia on the secondary shaft; the clutch
      // carries what the engine row needs, without slip (no friction work).
      const double J = equations.locked_inertia_kg_m2(tau);
      const double w_l_dot = equations.locked_torque_nm(tau, T_e, p.T_l_nm, L_f) / J;
      p.w_dot = Eigen::Vector2d(tau * w_l_dot, w_l_dot);
      p.T_out_nm = equations.J_l * w_l_dot + p.T_l_nm;
      const double per_nm = (equations.locked_torque_nm(tau, T_e + 1.0, p.T_l_nm, L_f) -
                             equations.locked_torque_nm(tau, T_e, p.T_l_nm, L_f)) /
                            J;
      p.T_out_rate_nm_s = equations.J_l * per_nm * T_e_rate;
      p.T_cl_nm = equations.locked_clutch_torque_nm(tau, T_e, L_f, w_l_dot);
      static_cast<void>(c);
      static_cast<void>(c_rate);
      return p;
    }
    p.T_cl_nm = slipping ? c : 0.0;
    p.w_dot = inverse_mass * equations.slipping_forces(tau, T_e, p.T_cl_nm, p.T_l_nm, L_f);
    p.T_out_nm = equations.J_l * p.w_dot(1) + p.T_l_nm;
    // b is linear in T_e (1, 0) and T_cl (-1, tau): the controls' share of dT_out/dt.
    const Eigen::Vector2d b_rate(T_e_rate - (slipping ? c_rate : 0.0),
                                 slipping ? tau * c_rate : 0.0);
    p.T_out_rate_nm_s = equations.J_l * (inverse_mass * b_rate)(1);
    p.slip_rad_s = slipping ? w_e - tau * w_l : 0.0;
    return p;
  }
};

PhaseModel phase_model(const model::PlantConfiguration& configuration, int phase, double tau) {
  const model::DrivelineEquations equations(configuration.driveline, configuration.vehicle);
  PhaseModel pm{equations,
                model::RoadLoad(configuration.vehicle, configuration.slope),
                configuration.engine,
                tau,
                phase == kRelease || phase == kEngagement,
                equations.slipping_mass_matrix(tau).inverse(),
                phase == kUnload};
  return pm;
}

double torque_upper_nm(const model::EngineParameters& engine, double request_max_nm, double w_e) {
  return std::min(request_max_nm, model::full_load_torque_nm(engine, w_e));
}
double torque_lower_nm(const model::EngineParameters& engine, double request_min_nm, double w_e) {
  return std::max(request_min_nm, model::drag_torque_nm(engine, w_e));
}

}  // namespace

UpshiftStart paper_shift_point(const model::PlantConfiguration& configuration, int from_gear,
                               double upshift_rpm, double tvo) {
  UpshiftStart s;
  s.from_gear = from_gear;
  s.w_e_rad_s = model::rpm_to_rad_s(upshift_rpm);
  s.w_l_rad_s =
      s.w_e_rad_s / configuration.driveline.gear_ratios[static_cast<std::size_t>(from_gear - 1)];
  s.T_e_nm = model::map_torque_nm(configuration.engine, s.w_e_rad_s, tvo);
  return s;
}

UpshiftProblem::UpshiftProblem(const model::PlantConfiguration& configuration,
                               const UpshiftStart& start, const UpshiftWeights& weights,
                               const UpshiftSettings& settings)
    : configuration_(configuration), start_(start), weights_(weights), settings_(settings) {
  const firmware::Calibration<double> calibration{};
  const auto& ratios = configuration.driveline.gear_ratios;
  tau_old_ = ratios[static_cast<std::size_t>(start.from_gear - 1)];
  tau_new_ = ratios[static_cast<std::size_t>(start.from_gear)];
  const model::DrivelineEquations equations(configuration.driveline, configuration.vehicle);
  const model::RoadLoad road(configuration.vehicle, configuration.slope);

  // The gear must leave, be synchronised and go in while the clutch is open: the
  // synchroniser brings the primary shaft from tau_old w_l to tau_new w_l.
  const auto& gear = configuration.gear;
  const double sync_s = gear.ideal_synchroniser ? 0.0
                                                : equations.J_p * (tau_old_ - tau_new_) *
                                                      start.w_l_rad_s / gear.synchroniser_torque_nm;
  open_min_s_ = gear.disengage_time_s + sync_s + gear.engage_time_s;

  // Output torque locked in the old gear (eq. 26): the reference of the gap.
  {
    const double w_f = equations.flywheel_speed_rad_s(start.w_e_rad_s, start.w_l_rad_s);
    const double L_f = equations.spin_loss_nm(w_f);
    const double T_l = road.torque_nm(start.w_l_rad_s);
    const double w_l_dot = equations.locked_torque_nm(tau_old_, start.T_e_nm, T_l, L_f) /
                           equations.locked_inertia_kg_m2(tau_old_);
    T_out0_nm_ = equations.J_l * w_l_dot + T_l;
    // Where the release starts: the capacity at the torque the locked clutch carries (eq. 26;
    // the TCU lowers the hold capacity to it without a slip), so the slip starts at zero.
    c0_nm_ = std::max(0.0, equations.locked_clutch_torque_nm(tau_old_, start.T_e_nm, L_f, w_l_dot));
  }
  // The clutch starts at its hold capacity (as the TCU holds it in Drive) and comes down at
  // the actuator's rate; unload_from_hold false: at the torque it carries (a pre-release).
  c_start_nm_ =
      settings.unload_from_hold ? std::max(c0_nm_, calibration.clutch_hold_capacity_nm) : c0_nm_;

  const double request_min_nm = calibration.engine_request_min_nm;
  const double request_max_nm = calibration.engine_request_max_nm;
  const double range_nm = request_max_nm - request_min_nm;
  const double rise_nm_s = range_nm / configuration.engine.torque_time_constant_s;
  const double fall_nm_s = range_nm / configuration.engine.fast_torque_time_constant_s;
  const double capacity_max_nm = calibration.clutch_hold_capacity_nm;
  const double capacity_rate_nm_s = calibration.clutch_actuator_rate_nm_s;

  ShootingProblem problem;
  problem.state_count = 4;
  problem.control_count = 2;
  problem.initial_state =
      Eigen::Vector4d(start.w_e_rad_s / kSpeedScale_rad_s, start.w_l_rad_s / kSpeedScale_rad_s,
                      start.T_e_nm / kTorqueScale_nm, c_start_nm_ / kTorqueScale_nm);
  problem.time_weight = weights.time_per_s;
  problem.rk4_substeps = 2;
  const double T0 = T_out0_nm_;
  const UpshiftWeights w = weights;
  const model::EngineParameters engine = configuration.engine;

  for (int p = 0; p < kPhaseCount; ++p) {
    const PhaseModel pm = phase_model(configuration, p, phase_ratio(p));
    Phase phase;
    const bool short_phase = p == kUnload || p == kRelease;
    phase.intervals = short_phase ? settings.release_intervals : settings.intervals_per_phase;
    const std::array<double, kPhaseCount> min_s{kMinUnloadS, kMinReleaseS, open_min_s_,
                                                kMinSlipPhaseS};
    const std::array<double, kPhaseCount> max_s{kMaxUnloadS, kMaxReleaseS, kMaxPhaseS, kMaxPhaseS};
    phase.duration_min_s = min_s[static_cast<std::size_t>(p)];
    phase.duration_max_s = max_s[static_cast<std::size_t>(p)];
    phase.dynamics = [pm, T0, w](const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                 Eigen::VectorXd& x_dot) {
      const double T_e_rate = u(0) * kRateScale_nm_s;
      const double c_rate = u(1) * kRateScale_nm_s;
      const PhaseModel::Point pt =
          pm.at(x(0) * kSpeedScale_rad_s, x(1) * kSpeedScale_rad_s, x(2) * kTorqueScale_nm,
                x(3) * kTorqueScale_nm, T_e_rate, c_rate);
      x_dot.resize(4);
      x_dot << pt.w_dot(0) / kSpeedScale_rad_s, pt.w_dot(1) / kSpeedScale_rad_s,
          T_e_rate / kTorqueScale_nm, c_rate / kTorqueScale_nm;
      const double shortfall = std::max(0.0, T0 - pt.T_out_nm) / T0;
      const double rate = pt.T_out_rate_nm_s / T0;
      return w.gap * shortfall * shortfall + w.energy_per_kj * pt.T_cl_nm * pt.slip_rad_s / 1000.0 +
             w.jerk * rate * rate;
    };
    const bool open = p == kRatioChange;
    phase.control_lower = Eigen::Vector2d(-fall_nm_s / kRateScale_nm_s,
                                          open ? 0.0 : -capacity_rate_nm_s / kRateScale_nm_s);
    phase.control_upper = Eigen::Vector2d(rise_nm_s / kRateScale_nm_s,
                                          open ? 0.0 : capacity_rate_nm_s / kRateScale_nm_s);
    phase.state_lower = Eigen::Vector4d(model::rpm_to_rad_s(kMinEngineRpm) / kSpeedScale_rad_s, 0.0,
                                        request_min_nm / kTorqueScale_nm, 0.0);
    phase.state_upper = Eigen::Vector4d(
        model::rpm_to_rad_s(engine.fuel_cut_rpm) / kSpeedScale_rad_s, kInfinity,
        request_max_nm / kTorqueScale_nm, open ? 0.0 : capacity_max_nm / kTorqueScale_nm);
    // Engine torque within the map at the node's speed; in the engagement the slip >= 0;
    // with a gap limit, the output torque at or above (1 - max_gap_depth) T_out0.
    const bool gap_limited = std::isfinite(settings.max_gap_depth);
    const double T_out_min_nm = (1.0 - settings.max_gap_depth) * T0;
    // While unloading, the capacity at or above what the clutch carries (it stays locked).
    const int clutch_row = open ? -1 : 2;
    const int gap_row = gap_limited ? (open ? 2 : 3) : -1;
    phase.path.count = 2 + (open ? 0 : 1) + (gap_limited ? 1 : 0);
    phase.path.function = [engine, request_min_nm, request_max_nm, pm, clutch_row, gap_row,
                           T_out_min_nm,
                           count = phase.path.count](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
      const double w_e = x(0) * kSpeedScale_rad_s;
      const double w_l = x(1) * kSpeedScale_rad_s;
      const double T_e = x(2) * kTorqueScale_nm;
      const double c = x(3) * kTorqueScale_nm;
      g.resize(count);
      g(0) = (T_e - torque_upper_nm(engine, request_max_nm, w_e)) / kTorqueScale_nm;
      g(1) = (T_e - torque_lower_nm(engine, request_min_nm, w_e)) / kTorqueScale_nm;
      if (clutch_row >= 0 || gap_row >= 0) {
        const PhaseModel::Point pt = pm.at(w_e, w_l, T_e, c, 0.0, 0.0);
        if (clutch_row >= 0) {
          g(clutch_row) = pm.locked ? (c - pt.T_cl_nm) / kTorqueScale_nm
                                    : (w_e - pm.tau * w_l) / kSpeedScale_rad_s;
        }
        if (gap_row >= 0) g(gap_row) = (pt.T_out_nm - T_out_min_nm) / kTorqueScale_nm;
      }
    };
    phase.path.lower = Eigen::Vector4d(-kInfinity, 0.0, 0.0, 0.0).head(phase.path.count);
    phase.path.upper = Eigen::Vector4d(0.0, kInfinity, kInfinity, kInfinity).head(phase.path.count);
    problem.phases.push_back(phase);
  }
  // Synchronism, and a capacity that holds the locked clutch without a torque step.
  const double tau = tau_new_;
  problem.terminal.count = 2;
  problem.terminal.function = [equations, road, tau](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    const double w_e = x(0) * kSpeedScale_rad_s;
    const double w_l = x(1) * kSpeedScale_rad_s;
    const double T_e = x(2) * kTorqueScale_nm;
    const double L_f = equations.spin_loss_nm(equations.flywheel_speed_rad_s(w_e, w_l));
    const double w_l_dot = equations.locked_torque_nm(tau, T_e, road.torque_nm(w_l), L_f) /
                           equations.locked_inertia_kg_m2(tau);
    const double T_lock = equations.locked_clutch_torque_nm(tau, T_e, L_f, w_l_dot);
    g.resize(2);
    g << (w_e - tau * w_l) / kSpeedScale_rad_s, (x(3) * kTorqueScale_nm - T_lock) / kTorqueScale_nm;
  };
  problem.terminal.lower = Eigen::Vector2d(0.0, 0.0);
  problem.terminal.upper = Eigen::Vector2d(0.0, settings.max_lockup_step_nm / kTorqueScale_nm);
  shooting_ = std::make_unique<MultipleShooting>(std::move(problem));
}

double UpshiftProblem::phase_ratio(int phase) const {
  if (phase == kUnload || phase == kRelease) return tau_old_;
  return phase == kRatioChange ? 0.0 : tau_new_;
}

Eigen::VectorXd UpshiftProblem::guess(double T_e_target_nm) const {
  // The unload: the capacity from its start to the torque the clutch carries at 90 % of the
  // actuator's rate. The release: the capacity ramps to zero at a quarter of the actuator's
  // rate, the engine torque held. The ratio change: the engine torque ramps to the target,
  // integrated through the open-clutch dynamics. The engagement: the states move linearly to
  // synchronism while the capacity ramps.
  const ShootingProblem& p = shooting_->problem();
  const int n = settings_.intervals_per_phase;
  const int n_release = settings_.release_intervals;
  const firmware::Calibration<double> calibration{};
  Trajectory t;
  const double release_guess_s =
      std::clamp(c0_nm_ / (0.25 * calibration.clutch_actuator_rate_nm_s), 0.02, kMaxReleaseS);
  const double slip_guess_s = 0.4;
  const double unload_guess_s =
      std::max(kMinUnloadS, (c_start_nm_ - c0_nm_) / (0.9 * calibration.clutch_actuator_rate_nm_s));
  t.phase_duration_s = {unload_guess_s, release_guess_s, open_min_s_, slip_guess_s};
  Eigen::VectorXd x = p.initial_state;
  auto integrate_phase = [&](int phase, int intervals, const Eigen::Vector2d& u,
                             double duration_s) {
    for (int k = 0; k < intervals; ++k) {
      t.x.push_back(x);
      t.u.emplace_back(u);
      Eigen::VectorXd next(4);
      static_cast<void>(shooting_->integrate(phase, x, u, duration_s, next));
      x = next;
    }
  };
  integrate_phase(kUnload, n_release,
                  Eigen::Vector2d(0.0, -(c_start_nm_ - c0_nm_) / unload_guess_s / kRateScale_nm_s),
                  unload_guess_s);
  x(3) = c0_nm_ / kTorqueScale_nm;  // where the slip starts (within rounding of the RK4 end)
  integrate_phase(kRelease, n_release,
                  Eigen::Vector2d(0.0, -c0_nm_ / release_guess_s / kRateScale_nm_s),
                  release_guess_s);
  x(3) = 0.0;  // open (the RK4 end is within rounding of it)
  const double T_e_now_nm = x(2) * kTorqueScale_nm;
  const double T_e_rate =
      std::clamp((T_e_target_nm - T_e_now_nm) / open_min_s_, -2000.0, 2000.0) / kRateScale_nm_s;
  integrate_phase(kRatioChange, n, Eigen::Vector2d(T_e_rate, 0.0), open_min_s_);
  const Eigen::Vector4d x_open = x;
  Eigen::Vector4d x_end = x_open;
  x_end(0) = tau_new_ * x_open(1);
  x_end(3) = std::max(0.5, x_open(2) * 1.2);
  for (int k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    t.x.emplace_back(Eigen::VectorXd((1.0 - s) * x_open + s * x_end));
    t.u.emplace_back(
        Eigen::Vector2d(0.0, (x_end(3) * kTorqueScale_nm / slip_guess_s) / kRateScale_nm_s));
  }
  t.u.pop_back();  // one control per interval; the last node has none
  return shooting_->pack(t);
}

Eigen::VectorXd UpshiftProblem::default_guess() const {
  return guess(start_.T_e_nm);
}

Eigen::VectorXd UpshiftProblem::torque_cut_guess() const {
  return guess(model::drag_torque_nm(configuration_.engine, start_.w_e_rad_s));
}

UpshiftResult UpshiftProblem::solve(const Eigen::VectorXd* warm_start) const {
  auto solve_from = [this](Eigen::VectorXd z) {
    const InteriorPointReport report = solve_interior_point(shooting_->nlp(), z, settings_.solver);
    UpshiftResult result = evaluate(z);
    result.report = report;
    result.cost = report.cost;
    return result;
  };
  if (warm_start != nullptr) return solve_from(*warm_start);
  // Two starts: the torque held, then, should the interior point stall there (a restoration
  // that ends at a local minimum of the infeasibility), the torque cut. Both are physical
  // shifts, so a failure from both says the problem, not the start, is the trouble.
  UpshiftResult held = solve_from(default_guess());
  if (held.report.converged) return held;
  UpshiftResult cut = solve_from(torque_cut_guess());
  cut.report.iterations += held.report.iterations;
  return cut.report.converged ? cut : held;
}

UpshiftResult UpshiftProblem::evaluate(const Eigen::VectorXd& decision) const {
  UpshiftResult r;
  r.decision = decision;
  r.T_out_before_nm = T_out0_nm_;
  const Trajectory t = shooting_->unpack(decision);
  r.unload_s = t.phase_duration_s[kUnload];
  r.release_s = t.phase_duration_s[kRelease];
  r.open_s = t.phase_duration_s[kRatioChange];
  r.slip_s = t.phase_duration_s[kEngagement];
  r.duration_s = r.unload_s + r.release_s + r.open_s + r.slip_s;
  const model::DrivelineEquations equations(configuration_.driveline, configuration_.vehicle);
  // Fine resimulation at 1 ms with the optimal controls (RK4 of the same equations).
  constexpr double kSample_s = 1e-3;
  double time_s = 0.0;
  double min_T_out = T_out0_nm_;
  Eigen::VectorXd x = t.x.front();
  const auto intervals = static_cast<int>(t.x.size()) - 1;
  for (int k = 0; k < intervals; ++k) {
    const int phase = t.phase[static_cast<std::size_t>(k)];
    const int phase_intervals =
        shooting_->problem().phases[static_cast<std::size_t>(phase)].intervals;
    const double h = t.phase_duration_s[static_cast<std::size_t>(phase)] / phase_intervals;
    const int steps = std::max(1, static_cast<int>(std::ceil(h / kSample_s)));
    const PhaseModel pm = phase_model(configuration_, phase, phase_ratio(phase));
    const Eigen::VectorXd u = t.u[static_cast<std::size_t>(k)];
    x = t.x[static_cast<std::size_t>(k)];  // restart at the node: the defects are ~0
    for (int s = 0; s < steps; ++s) {
      const double dt = h / steps;
      const PhaseModel::Point pt =
          pm.at(x(0) * kSpeedScale_rad_s, x(1) * kSpeedScale_rad_s, x(2) * kTorqueScale_nm,
                x(3) * kTorqueScale_nm, u(0) * kRateScale_nm_s, u(1) * kRateScale_nm_s);
      UpshiftSample sample;
      sample.t_s = time_s;
      sample.phase = phase;
      sample.w_e_rad_s = x(0) * kSpeedScale_rad_s;
      sample.w_l_rad_s = x(1) * kSpeedScale_rad_s;
      sample.w_f_rad_s = equations.flywheel_speed_rad_s(sample.w_e_rad_s, sample.w_l_rad_s);
      sample.T_e_nm = x(2) * kTorqueScale_nm;
      sample.T_cl_nm = pt.T_cl_nm;
      sample.T_out_nm = pt.T_out_nm;
      sample.slip_rad_s = pt.slip_rad_s;
      r.samples.push_back(sample);
      const double shortfall = std::max(0.0, T_out0_nm_ - pt.T_out_nm) / T_out0_nm_;
      r.gap_integral_s += shortfall * shortfall * dt;
      if (pt.T_out_nm < 0.9 * T_out0_nm_) r.gap_length_s += dt;
      min_T_out = std::min(min_T_out, pt.T_out_nm);
      r.clutch_energy_j += pt.T_cl_nm * pt.slip_rad_s * dt;
      const double rate = pt.T_out_rate_nm_s / T_out0_nm_;
      r.jerk_integral += rate * rate * dt;
      Eigen::VectorXd next(4);
      // One RK4 step of dt through the shooting's integrator (one interval of length dt).
      // integrate() covers duration / intervals: pass dt * intervals for one step of dt.
      static_cast<void>(shooting_->integrate(phase, x, u, dt * phase_intervals, next));
      x = next;
      time_s += dt;
    }
  }
  r.gap_depth_pct = 100.0 * std::max(0.0, T_out0_nm_ - min_T_out) / T_out0_nm_;
  return r;
}

UpshiftReplay UpshiftProblem::replay_open_loop(const UpshiftResult& result, double settle_s) const {
  UpshiftReplay replay;
  const Trajectory t = shooting_->unpack(result.decision);
  const double horizon_s = t.t_s.back();
  const double unload_end_s = t.phase_duration_s[kUnload];
  const double release_end_s = unload_end_s + t.phase_duration_s[kRelease];
  const double open_end_s = release_end_s + t.phase_duration_s[kRatioChange];
  const firmware::Calibration<double> calibration{};

  model::PlantConfiguration configuration = configuration_;
  configuration.ideal_actuators = true;
  model::Plant plant(configuration);
  // Locked in the old gear at the shift point; the throttle that gives the start's torque
  // (the "set" intervention overrides it from the first step on).
  const model::EngineParameters& engine = configuration.engine;
  const double drag = model::drag_torque_nm(engine, start_.w_e_rad_s);
  const double full = model::full_load_torque_nm(engine, start_.w_e_rad_s);
  model::InitialCondition initial;
  initial.gear = start_.from_gear;
  initial.v_kmh = model::m_s_to_kmh(start_.w_l_rad_s * configuration.vehicle.wheel_radius_m /
                                    configuration.vehicle.final_drive_ratio);
  initial.tvo = std::clamp((start_.T_e_nm - drag) / (full - drag), 0.0, 1.0);
  initial.clutch_capacity_nm = calibration.clutch_hold_capacity_nm;
  plant.reset(initial);

  // The optimal controls at time s: T_e and c are states with piecewise-constant rates.
  auto controls_at = [&](double s, double& T_e_nm, double& c_nm) {
    const double clamped = std::min(s, horizon_s);
    const std::size_t last = t.x.size() - 2;  // the last interval
    std::size_t kk = 0;
    while (kk < last && t.t_s[kk + 1] <= clamped)
      ++kk;
    const double into_s = clamped - t.t_s[kk];
    T_e_nm =
        (t.x[kk](2) + t.u[kk](0) * kRateScale_nm_s / kTorqueScale_nm * into_s) * kTorqueScale_nm;
    c_nm = (t.x[kk](3) + t.u[kk](1) * kRateScale_nm_s / kTorqueScale_nm * into_s) * kTorqueScale_nm;
  };

  const double dt = configuration.step_s;
  const double metres_per_rad =
      configuration.vehicle.wheel_radius_m / configuration.vehicle.final_drive_ratio;
  const model::DrivelineEquations equations(configuration.driveline, configuration.vehicle);
  const auto steps = static_cast<long long>(std::ceil((horizon_s + settle_s) / dt));
  const long long sample_every = std::max(1LL, std::llround(1e-3 / dt));
  const double clutch_loss_start_j = plant.output().truth.energy.clutch_loss_j;
  double min_T_out = result.T_out_before_nm;
  replay.min_engine_rpm = kInfinity;
  replay.max_engine_rpm = 0.0;
  replay.min_engagement_slip_rad_s = kInfinity;
  std::size_t next_node = 1;
  model::PlantTruth previous = plant.output().truth;
  for (long long step = 0; step < steps; ++step) {
    const double now_s = static_cast<double>(step) * dt;
    double T_e_nm = 0.0;
    double c_nm = 0.0;
    controls_at(now_s + 0.5 * dt, T_e_nm, c_nm);  // the midpoint of the step
    model::PlantInputs inputs;
    inputs.tvo = initial.tvo;
    const double mid_s = now_s + 0.5 * dt;
    int phase_now = kEngagement;
    if (mid_s < unload_end_s) {
      phase_now = kUnload;
    } else if (mid_s < release_end_s) {
      phase_now = kRelease;
    } else if (mid_s < open_end_s) {
      phase_now = kRatioChange;
    }
    inputs.gear_command =
        phase_now == kRatioChange
            ? 0
            : (phase_now == kEngagement ? start_.from_gear + 1 : start_.from_gear);
    inputs.clutch_capacity_command_nm = phase_now == kRatioChange ? 0.0 : c_nm;
    inputs.intervention = {model::InterventionMode::set, T_e_nm, false};
    const model::PlantTruth& truth = plant.step(inputs).truth;
    const double end_s = now_s + dt;

    replay.max_engine_torque_error_nm =
        std::max(replay.max_engine_torque_error_nm, std::abs(truth.T_e_nm - T_e_nm));
    const double rpm = model::rad_s_to_rpm(truth.speeds.w_e_rad_s);
    replay.min_engine_rpm = std::min(replay.min_engine_rpm, rpm);
    replay.max_engine_rpm = std::max(replay.max_engine_rpm, rpm);
    replay.fuel_cut = replay.fuel_cut || truth.fuel_cut;
    const bool locked = truth.clutch_state == model::ClutchState::locked;
    const double slip = truth.speeds.w_e_rad_s - truth.speeds.w_p_rad_s;
    const double T_out = equations.J_l * truth.a_m_s2 / metres_per_rad + truth.T_l_nm;
    if (end_s <= horizon_s + 0.5 * dt) {
      min_T_out = std::min(min_T_out, T_out);
      replay.clutch_energy_j = truth.energy.clutch_loss_j - clutch_loss_start_j;
      replay.slip_at_end_rad_s = slip;
    }
    if (phase_now == kEngagement && replay.lock_time_s < 0.0) {
      if (locked) {
        replay.lock_time_s = end_s;
        replay.stays_locked = true;
      } else {
        replay.min_engagement_slip_rad_s = std::min(replay.min_engagement_slip_rad_s, slip);
      }
    } else if (replay.lock_time_s >= 0.0 && !locked) {
      replay.stays_locked = false;
    }
    // The nodes passed in this step: the plant's speeds interpolated to the node's time.
    while (next_node < t.t_s.size() && t.t_s[next_node] <= end_s) {
      const double s = (t.t_s[next_node] - now_s) / dt;
      const double w_e =
          previous.speeds.w_e_rad_s + s * (truth.speeds.w_e_rad_s - previous.speeds.w_e_rad_s);
      const double w_l =
          previous.speeds.w_l_rad_s + s * (truth.speeds.w_l_rad_s - previous.speeds.w_l_rad_s);
      // A phase's nodes from its start on (the boundary node with the phase it begins).
      const auto phase = static_cast<std::size_t>(t.phase[next_node]);
      replay.max_engine_speed_error_rad_s[phase] =
          std::max(replay.max_engine_speed_error_rad_s[phase],
                   std::abs(w_e - t.x[next_node](0) * kSpeedScale_rad_s));
      replay.max_output_speed_error_rad_s[phase] =
          std::max(replay.max_output_speed_error_rad_s[phase],
                   std::abs(w_l - t.x[next_node](1) * kSpeedScale_rad_s));
      ++next_node;
    }
    if ((step + 1) % sample_every == 0) {
      UpshiftSample sample;
      sample.t_s = end_s;
      sample.phase = phase_now;
      sample.w_e_rad_s = truth.speeds.w_e_rad_s;
      sample.w_l_rad_s = truth.speeds.w_l_rad_s;
      sample.w_f_rad_s = truth.w_f_rad_s;
      sample.T_e_nm = truth.T_e_nm;
      sample.T_cl_nm = truth.T_cl_nm;
      sample.T_out_nm = T_out;
      sample.slip_rad_s = slip;
      replay.samples.push_back(sample);
    }
    previous = truth;
  }
  replay.gap_depth_pct =
      100.0 * std::max(0.0, result.T_out_before_nm - min_T_out) / result.T_out_before_nm;
  return replay;
}

}  // namespace flyshift::optimal
