// The optimal up shift i -> i+1 of the FAT on the plant model's equations (issue 14, item 1).
//
// Four phases, multiple-shot (multiple_shooting.hpp), solved by the interior-point method:
//   u. unload, old gear tau_old, clutch locked (1-DOF, eq. 26): the capacity comes down from
//      its hold value (as the TCU holds the clutch in Drive) at the actuator's rate to the
//      torque the clutch carries, staying at or above it; the engine torque free.
//   0. release, old gear tau_old, clutch slipping: M w' = b with T_cl = capacity c (eqs.
//      11-20 via model::DrivelineEquations), from c = the torque the locked clutch carries
//      (eq. 26: the slip starts at zero) down to c = 0. The engine torque may rise meanwhile,
//      so the planetary's path carries more when the clutch lets go.
//   1. ratio change, clutch open, gearbox in neutral: 2-DOF M w' = b with T_cl = 0 (tau = 0:
//      the primary shaft is free). It lasts at least the gear actuator's disengage +
//      synchronise + engage time at these speeds.
//   2. engagement, new gear tau, clutch slipping, ending in synchronism: slip = 0 and c
//      between the torque the locked clutch must carry (eq. 26 with the engine row,
//      DrivelineEquations::locked_clutch_torque_nm) and that plus max_lockup_step_nm, so the
//      clutch locks without a torque step.
// While the clutch slips, the slip w_e - tau w_l is kept >= 0 at the nodes, so the friction's
// sign is fixed. The shift's duration is the three phases' (as tools/sim measures a shift:
// from the clutch command's first fall to the lock-up).
//
// States (w_e, w_l, T_e, c) and controls (dT_e/dt, dc/dt): engine torque and capacity are
// states, so their rate limits are bounds on the controls. Limits: T_e within
// [max(drag(w_e), request_min), min(full_load(w_e), request_max)] (engine map and the
// ECU's intervention limits, calibration.hpp); dT_e/dt within [-range/tau_fast,
// range/tau_slow] (the ECU's torque lags as their fastest slopes); c in [0, hold capacity]
// at the actuator's rate; w_e within [1000, fuel cut] rpm.
//
// Cost J = w_t T + w_gap int (max(0, T_out0 - T_out) / T_out0)^2 dt + w_E E_slip / 1 kJ
//          + w_jerk int (dT_out/dt / T_out0)^2 dt,
// with T_out = J_l w_l' + T_l the torque delivered to the vehicle (as tools/sim measures it),
// T_out0 its value locked in the old gear before the shift. The gap is the squared positive
// part: squared so that the depth the driver feels weighs more than a long shallow dip (and
// the cost is C1 for the Newton method); positive part so that a surge above the torque
// before the shift is not rewarded as "filling" (the jerk term prices it). The jerk term is
// the output torque's rate as the controls drive it (J_l [M^-1 db/du u]_2), a proxy of the
// vehicle's jerk that leaves out the slow change of the speeds.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "flyshift/model/configuration.hpp"
#include "flyshift/optimal/interior_point.hpp"
#include "flyshift/optimal/multiple_shooting.hpp"

namespace flyshift::optimal {

struct UpshiftStart {
  int from_gear = 1;
  double w_e_rad_s = 0.0;
  double w_l_rad_s = 0.0;
  double T_e_nm = 0.0;
};

// The paper's up-shift test at its shift point (§4): gear `from_gear` locked, engine at
// upshift_rpm, engine torque the map's at `tvo` (steady throttle), flat road.
[[nodiscard]] UpshiftStart paper_shift_point(const model::PlantConfiguration& configuration,
                                             int from_gear, double upshift_rpm = 5000.0,
                                             double tvo = 0.7);

struct UpshiftWeights {
  double time_per_s = 1.0;
  double gap = 10.0;
  double energy_per_kj = 0.1;
  double jerk = 1e-4;
};

struct UpshiftSettings {
  int intervals_per_phase = 12;  // of the ratio change and of the engagement
  int release_intervals = 4;     // of the unload and of the release
  // The clutch starts at its hold capacity (true: as the TCU holds it in Drive) or at the
  // torque it carries (false: what a pre-release in Drive would give).
  bool unload_from_hold = true;
  double max_lockup_step_nm = 20.0;
  // The epsilon-constraint form of the front: finite, the output torque is kept at or above
  // (1 - max_gap_depth) T_out0 at every node (between nodes the fine resimulation judges it).
  double max_gap_depth = kInfinity;
  InteriorPointOptions solver{};
};

struct UpshiftSample {
  double t_s = 0.0;
  int phase = 0;  // 0 unload (locked), 1 release (slipping), 2 ratio change (open), 3 engagement
  double w_e_rad_s = 0.0;
  double w_l_rad_s = 0.0;
  double w_f_rad_s = 0.0;
  double T_e_nm = 0.0;
  double T_cl_nm = 0.0;
  double T_out_nm = 0.0;
  double slip_rad_s = 0.0;
};

struct UpshiftResult {
  InteriorPointReport report;
  Eigen::VectorXd decision;  // for warm starts
  double cost = 0.0;
  double T_out_before_nm = 0.0;
  double unload_s = 0.0;   // the capacity comes down to what the locked clutch carries
  double release_s = 0.0;  // phase 0: the old gear's clutch releases
  double open_s = 0.0;     // phase 1: the ratio changes, clutch open
  double slip_s = 0.0;     // phase 2: the new gear's clutch slips to lock-up
  double duration_s = 0.0;
  double gap_depth_pct = 0.0;    // max shortfall / T_out0 on a fine resimulation
  double gap_length_s = 0.0;     // time below 90 % of T_out0
  double gap_integral_s = 0.0;   // int (shortfall / T_out0)^2 dt
  double clutch_energy_j = 0.0;  // int T_cl slip dt
  double jerk_integral = 0.0;
  std::vector<UpshiftSample> samples;  // fine resimulation, 1 ms
};

// The optimum replayed open loop through model::Plant (the project's integrator, clutch
// state machine, ECU and gear sequence, not the transcription's RK4) with ideal actuators
// (the paper's assumptions, §2.3): the engine torque by a "set" intervention following the
// optimal T_e(t), the clutch capacity command the optimal c(t), the gear command neutral
// over the ratio change and the new gear from the engagement on; after the optimal horizon
// T, the last capacity and torque are held for `settle_s`. Samples every 1 ms.
struct UpshiftReplay {
  std::vector<UpshiftSample> samples;
  // Plant against optimum at the shooting nodes (plant speeds interpolated to the node's
  // time): the largest differences over the unload [0], the release [1], the ratio change [2]
  // and the engagement [3] (a phase's nodes from its first on). The transcription leaves out what
  // the plant's ideal synchroniser does as the new gear goes in: the primary shaft's momentum J_p
  // (tau_old - tau_new) w_l passes to the vehicle, a step in w_l (about 0.75 rad/s, 0.6 %, on the
  // paper's 1-2) that the engagement's errors carry.
  std::array<double, 4> max_engine_speed_error_rad_s{};
  std::array<double, 4> max_output_speed_error_rad_s{};
  // Largest |engine torque the plant's ECU delivered - the set torque| (non-zero where the
  // ECU clamps the request to drag or full load: a torque bound violated between nodes).
  double max_engine_torque_error_nm = 0.0;
  double min_engine_rpm = 0.0;
  double max_engine_rpm = 0.0;
  bool fuel_cut = false;
  double min_engagement_slip_rad_s = 0.0;  // w_e - w_p over the engagement, before lock-up
  double slip_at_end_rad_s = 0.0;          // at T
  double lock_time_s = -1.0;               // the clutch locks (from the shift's start; -1 never)
  bool stays_locked = false;               // from lock-up to the end of the settle time
  double clutch_energy_j = 0.0;            // the plant's clutch friction work over [0, T]
  double gap_depth_pct = 0.0;              // plant's output torque over [0, T] (as tools/sim)
};

class UpshiftProblem {
 public:
  UpshiftProblem(const model::PlantConfiguration& configuration, const UpshiftStart& start,
                 const UpshiftWeights& weights, const UpshiftSettings& settings);

  // Solves from the default guess (clutch closed at a ramp, engine torque held) or from a
  // previous decision vector of the same grid.
  [[nodiscard]] UpshiftResult solve(const Eigen::VectorXd* warm_start = nullptr) const;
  // The alternative start: engine torque cut to drag (the min_slip idea), for the test that
  // the optimum does not depend on the start.
  [[nodiscard]] Eigen::VectorXd torque_cut_guess() const;
  [[nodiscard]] Eigen::VectorXd default_guess() const;
  // Replays an optimum (solve()'s result) open loop through model::Plant.
  [[nodiscard]] UpshiftReplay replay_open_loop(const UpshiftResult& result,
                                               double settle_s = 0.2) const;
  [[nodiscard]] double minimum_open_time_s() const { return open_min_s_; }
  [[nodiscard]] double new_gear_ratio() const { return tau_new_; }

 private:
  [[nodiscard]] Eigen::VectorXd guess(double T_e_target_nm) const;
  [[nodiscard]] double phase_ratio(int phase) const;  // tau_old, 0 (neutral), tau_new
  [[nodiscard]] UpshiftResult evaluate(const Eigen::VectorXd& decision) const;

  model::PlantConfiguration configuration_;
  UpshiftStart start_;
  UpshiftWeights weights_;
  UpshiftSettings settings_;
  double tau_old_ = 0.0;
  double tau_new_ = 0.0;
  double open_min_s_ = 0.0;
  double T_out0_nm_ = 0.0;
  double c0_nm_ = 0.0;       // the capacity the slip starts from: the locked clutch's torque
  double c_start_nm_ = 0.0;  // the capacity at the start (hold, or c0_nm_)
  std::unique_ptr<MultipleShooting> shooting_;
};

}  // namespace flyshift::optimal
