// The optimal up shift on the plant model: converged, synchronised, feasible, start-free.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "coarse_settings.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/model/driveline.hpp"
#include "flyshift/optimal/upshift_problem.hpp"

namespace flyshift::optimal {
namespace {

using test::coarse;

TEST(UpshiftProblem, OneToTwoConvergesToSynchronism) {
  const auto config = model::fat_configuration();
  const UpshiftProblem problem(config, paper_shift_point(config, 1), UpshiftWeights{}, coarse());
  const UpshiftResult r = problem.solve();
  ASSERT_TRUE(r.report.converged) << "dual " << r.report.dual_infeasibility << " primal "
                                  << r.report.primal_infeasibility << " after "
                                  << r.report.iterations;
  const UpshiftSample& last = r.samples.back();
  EXPECT_NEAR(last.slip_rad_s, 0.0, 1.0);
  EXPECT_GE(r.open_s, problem.minimum_open_time_s() - 1e-9);
  std::printf("1-2: T %.3f s (open %.3f) gap %.1f %% E %.1f kJ cost %.4f it %d\n", r.duration_s,
              r.open_s, r.gap_depth_pct, r.clutch_energy_j / 1000.0, r.cost, r.report.iterations);
}

// The optimum does not depend on the start: from the torque-cut guess (engine at drag) the
// solver reaches the cost it reaches from the torque-held guess.
TEST(UpshiftProblem, OneToTwoReachesTheSameOptimumFromATorqueCutStart) {
  const auto config = model::fat_configuration();
  const UpshiftProblem problem(config, paper_shift_point(config, 1), UpshiftWeights{}, coarse());
  const UpshiftResult held = problem.solve();
  const Eigen::VectorXd cut_guess = problem.torque_cut_guess();
  const UpshiftResult cut = problem.solve(&cut_guess);
  ASSERT_TRUE(held.report.converged);
  ASSERT_TRUE(cut.report.converged)
      << "dual " << cut.report.dual_infeasibility << " primal " << cut.report.primal_infeasibility
      << " after " << cut.report.iterations;
  EXPECT_NEAR(cut.cost, held.cost, 1e-3 * held.cost);
  EXPECT_NEAR(cut.clutch_energy_j, held.clutch_energy_j, 0.01 * held.clutch_energy_j);
}

// A sweep of the clutch-energy weight gives a front: energy falls and the gap grows as w_E
// rises (at optima of the weighted sum, E is non-increasing in w_E; with w_t and w_jerk
// small the gap is what the rest of the cost trades against it).
TEST(UpshiftProblem, EnergyWeightSweepOfTwoToThreeIsAMonotoneFront) {
  const auto config = model::fat_configuration();
  const UpshiftStart start = paper_shift_point(config, 2);
  double last_energy_j = kInfinity;
  double last_gap = -kInfinity;
  for (const double w_E : {0.05, 0.2, 1.0}) {
    UpshiftWeights w;
    w.energy_per_kj = w_E;
    const UpshiftResult r = UpshiftProblem(config, start, w, coarse()).solve();
    ASSERT_TRUE(r.report.converged) << "w_E " << w_E;
    EXPECT_LT(r.clutch_energy_j, last_energy_j) << "w_E " << w_E;
    EXPECT_GE(r.gap_integral_s, last_gap - 1e-6) << "w_E " << w_E;
    last_energy_j = r.clutch_energy_j;
    last_gap = r.gap_integral_s;
  }
}

// The optimum is feasible when replayed open loop through model::Plant with ideal
// actuators (replay_open_loop: engine torque by a "set" intervention, the capacity
// command, gear neutral then the new gear), for both shifts at both ends of the front.
// Tolerances: over the ratio change the plant (0.1 ms steps, its own integrator) and the
// transcription (RK4, 2 steps an interval, 8 intervals) agree at the nodes to 0.01 rad/s.
// As the new gear goes in, the plant's ideal synchroniser passes the primary shaft's
// momentum J_p (tau_old - tau_new) w_l to the vehicle, which the transcription leaves out:
// from there on w_l may differ by at most that momentum referred to the output shaft,
// tau_new J_p (tau_old - tau_new) w_l, over J_l (the vehicle alone; the flywheel's
// coupling only adds inertia) plus 0.02 rad/s, and w_e by tau_new times it
// plus 0.05 rad/s (locked, w_e = tau_new w_l). The ECU delivers the set torque within
// 0.5 N m (its drag and full-load clamps do not bite between nodes); the engine stays in
// [1000 rpm, fuel cut) without a fuel cut; over the engagement the slip does not reverse by
// more than 0.5 rad/s; the clutch locks at most 30 ms from T (the step in w_l brings the
// synchronism up to ~20 ms early on 1-2) and stays locked over the 0.2 s that follow; clutch energy
// within 3 % and gap depth within 2 points of the optimum's (its fine resimulation).
TEST(UpshiftProblem, OptimumIsFeasibleReplayedOpenLoopThroughThePlant) {
  const auto config = model::fat_configuration();
  for (const int from : {1, 2}) {
    for (const double w_E : {0.02, 2.0}) {
      UpshiftWeights w;
      w.energy_per_kj = w_E;
      const UpshiftProblem problem(config, paper_shift_point(config, from), w, coarse());
      const UpshiftResult r = problem.solve();
      ASSERT_TRUE(r.report.converged) << from << "-" << from + 1 << " w_E " << w_E;
      const UpshiftReplay p = problem.replay_open_loop(r);
      const std::string where =
          std::to_string(from) + "-" + std::to_string(from + 1) + " w_E " + std::to_string(w_E);
      const auto& ratios = config.driveline.gear_ratios;
      const double tau_old = ratios[static_cast<std::size_t>(from - 1)];
      const double tau_new = ratios[static_cast<std::size_t>(from)];
      const model::DrivelineEquations equations(config.driveline, config.vehicle);
      const double w_l0 = paper_shift_point(config, from).w_l_rad_s;
      const double jump_rad_s =
          equations.J_p * (tau_old - tau_new) * w_l0 * tau_new / equations.J_l;
      for (const std::size_t phase : {0U, 1U, 2U}) {
        EXPECT_LE(p.max_engine_speed_error_rad_s[phase], 0.01) << where << " phase " << phase;
        EXPECT_LE(p.max_output_speed_error_rad_s[phase], 0.01) << where << " phase " << phase;
      }
      EXPECT_LE(p.max_engine_speed_error_rad_s[3], tau_new * jump_rad_s + 0.05) << where;
      EXPECT_LE(p.max_output_speed_error_rad_s[3], jump_rad_s + 0.02) << where;
      EXPECT_LE(p.max_engine_torque_error_nm, 0.5) << where;
      EXPECT_GE(p.min_engine_rpm, 1000.0) << where;
      EXPECT_LT(p.max_engine_rpm, config.engine.fuel_cut_rpm) << where;
      EXPECT_FALSE(p.fuel_cut) << where;
      EXPECT_GE(p.min_engagement_slip_rad_s, -0.5) << where;
      ASSERT_GE(p.lock_time_s, 0.0) << where << ": the clutch never locks";
      EXPECT_NEAR(p.lock_time_s, r.duration_s, 0.03) << where;
      EXPECT_TRUE(p.stays_locked) << where;
      EXPECT_NEAR(p.clutch_energy_j, r.clutch_energy_j, 0.03 * r.clutch_energy_j) << where;
      EXPECT_NEAR(p.gap_depth_pct, r.gap_depth_pct, 2.0) << where;
      std::printf(
          "%s: node errors w_e %.4f/%.4f/%.4f/%.3f w_l %.4f/%.4f/%.4f/%.3f (jump %.3f) rad/s, "
          "T_e %.3f N m, "
          "rpm %.0f..%.0f, slip min %.3f end %.3f, lock %.4f of T %.4f s, "
          "E %.2f/%.2f kJ, gap %.1f/%.1f %%\n",
          where.c_str(), p.max_engine_speed_error_rad_s[0], p.max_engine_speed_error_rad_s[1],
          p.max_engine_speed_error_rad_s[2], p.max_engine_speed_error_rad_s[3],
          p.max_output_speed_error_rad_s[0], p.max_output_speed_error_rad_s[1],
          p.max_output_speed_error_rad_s[2], p.max_output_speed_error_rad_s[3], jump_rad_s,
          p.max_engine_torque_error_nm, p.min_engine_rpm, p.max_engine_rpm,
          p.min_engagement_slip_rad_s, p.slip_at_end_rad_s, p.lock_time_s, r.duration_s,
          p.clutch_energy_j / 1000.0, r.clutch_energy_j / 1000.0, p.gap_depth_pct, r.gap_depth_pct);
    }
  }
}

// Every point of `flyshift-optimal front --shift all` converges, on the coarse and on the
// tool's default grid, to the unchanged tolerances (1e-6 on each part of the optimality
// error), within the default iteration limit.
class FrontConvergence : public ::testing::TestWithParam<int> {};

TEST_P(FrontConvergence, EveryPointOfTheThreeShiftsConverges) {
  const auto config = model::fat_configuration();
  UpshiftSettings settings = coarse();
  settings.intervals_per_phase = GetParam();
  for (const int from : {1, 2, 3}) {
    const UpshiftStart start = paper_shift_point(config, from);
    for (const double w_E : {0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0}) {
      UpshiftWeights w;
      w.energy_per_kj = w_E;
      const UpshiftResult r = UpshiftProblem(config, start, w, settings).solve();
      EXPECT_TRUE(r.report.converged)
          << from << "-" << from + 1 << " w_E " << w_E << ": dual " << r.report.dual_infeasibility
          << " primal " << r.report.primal_infeasibility << " compl " << r.report.complementarity
          << " after " << r.report.iterations;
      EXPECT_LE(std::max({r.report.dual_infeasibility, r.report.primal_infeasibility,
                          r.report.complementarity}),
                1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Intervals, FrontConvergence, ::testing::Values(8, 16));

}  // namespace
}  // namespace flyshift::optimal
