// The solver and the transcription on problems whose optimum is known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "flyshift/optimal/interior_point.hpp"
#include "flyshift/optimal/multiple_shooting.hpp"

namespace flyshift::optimal {
namespace {

// Double integrator p'' = a from rest at 0 to rest at 1.
ShootingProblem double_integrator(int intervals, double duration_min_s, double duration_max_s,
                                  double a_max, bool energy_cost, double time_weight) {
  ShootingProblem problem;
  problem.state_count = 2;
  problem.control_count = 1;
  problem.initial_state = Eigen::Vector2d(0.0, 0.0);
  Phase phase;
  phase.intervals = intervals;
  phase.duration_min_s = duration_min_s;
  phase.duration_max_s = duration_max_s;
  phase.dynamics = [energy_cost](const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                 Eigen::VectorXd& x_dot) {
    x_dot.resize(2);
    x_dot << x(1), u(0);
    return energy_cost ? u(0) * u(0) : 0.0;
  };
  phase.control_lower = Eigen::VectorXd::Constant(1, -a_max);
  phase.control_upper = Eigen::VectorXd::Constant(1, a_max);
  phase.state_lower = Eigen::VectorXd::Constant(2, -kInfinity);
  phase.state_upper = Eigen::VectorXd::Constant(2, kInfinity);
  problem.phases.push_back(phase);
  problem.terminal.count = 2;
  problem.terminal.function = [](const Eigen::VectorXd& x, Eigen::VectorXd& g) { g = x; };
  problem.terminal.lower = Eigen::Vector2d(1.0, 0.0);
  problem.terminal.upper = Eigen::Vector2d(1.0, 0.0);
  problem.time_weight = time_weight;
  return problem;
}

Trajectory resting_guess(const MultipleShooting& shooting, double duration_s) {
  Trajectory guess;
  guess.phase_duration_s = {duration_s};
  for (int k = 0; k < shooting.node_count(); ++k) {
    guess.x.emplace_back(Eigen::Vector2d::Zero());
    guess.u.emplace_back(Eigen::VectorXd::Zero(1));
  }
  return guess;
}

// Minimum energy, fixed T = 1: a(t) = 6 - 12 t, integral of a^2 = 12. With the control
// held over each of N intervals the discrete optimum is the projection of 6 - 12t on the
// piecewise constants, whose cost is 12 (1 - 1/N^2) / ... within 1/N^2 of 12.
TEST(InteriorPoint, MinimumEnergyDoubleIntegratorMatchesTheAnalyticControl) {
  constexpr int kIntervals = 20;
  const MultipleShooting shooting(double_integrator(kIntervals, 1.0, 1.0, kInfinity, true, 0.0));
  Eigen::VectorXd z = shooting.pack(resting_guess(shooting, 1.0));
  const InteriorPointReport report = solve_interior_point(shooting.nlp(), z, {});
  ASSERT_TRUE(report.converged) << "dual " << report.dual_infeasibility << " primal "
                                << report.primal_infeasibility;
  EXPECT_NEAR(report.cost, 12.0, 12.0 * 2.0 / (kIntervals * kIntervals));
  const Trajectory t = shooting.unpack(z);
  for (int k = 0; k < kIntervals; ++k) {
    const double mid = (k + 0.5) / kIntervals;
    EXPECT_NEAR(t.u[static_cast<std::size_t>(k)](0), 6.0 - 12.0 * mid, 0.05) << "interval " << k;
  }
  EXPECT_NEAR(t.x.back()(0), 1.0, 1e-6);
  EXPECT_NEAR(t.x.back()(1), 0.0, 1e-6);
}

// Minimum time with |a| <= 1: bang-bang, +1 for 1 s then -1 for 1 s, T* = 2. An even grid
// can hold the switch exactly, so the discrete optimum is the continuous one.
TEST(InteriorPoint, TimeOptimalDoubleIntegratorIsBangBang) {
  constexpr int kIntervals = 10;
  const MultipleShooting shooting(double_integrator(kIntervals, 0.1, 10.0, 1.0, false, 1.0));
  Eigen::VectorXd z = shooting.pack(resting_guess(shooting, 4.0));
  InteriorPointOptions options;
  options.tolerance = 1e-8;
  options.verbose = std::getenv("FLYSHIFT_OPTIMAL_VERBOSE") != nullptr;
  const InteriorPointReport report = solve_interior_point(shooting.nlp(), z, options);
  ASSERT_TRUE(report.converged);
  const Trajectory t = shooting.unpack(z);
  EXPECT_NEAR(t.phase_duration_s[0], 2.0, 1e-4);
  for (int k = 0; k < kIntervals; ++k) {
    EXPECT_NEAR(t.u[static_cast<std::size_t>(k)](0), k < kIntervals / 2 ? 1.0 : -1.0, 1e-3)
        << "interval " << k;
  }
}

// Different starts reach the same optimum.
TEST(InteriorPoint, ConvergesToTheSameOptimumFromDifferentStarts) {
  const MultipleShooting shooting(double_integrator(10, 0.1, 10.0, 1.0, false, 1.0));
  double durations[3] = {};
  const double starts_s[3] = {0.5, 2.5, 8.0};
  for (int i = 0; i < 3; ++i) {
    Trajectory guess = resting_guess(shooting, starts_s[i]);
    for (int k = 0; k < shooting.node_count(); ++k) {
      guess.u[static_cast<std::size_t>(k)](0) = i == 1 ? -0.5 : 0.3;  // deliberately wrong
    }
    Eigen::VectorXd z = shooting.pack(guess);
    const InteriorPointReport report = solve_interior_point(shooting.nlp(), z, {});
    ASSERT_TRUE(report.converged) << "start " << starts_s[i];
    durations[i] = shooting.unpack(z).phase_duration_s[0];
  }
  EXPECT_NEAR(durations[0], 2.0, 1e-3);
  EXPECT_NEAR(durations[1], 2.0, 1e-3);
  EXPECT_NEAR(durations[2], 2.0, 1e-3);
}

// Wächter & Biegler's counter-example ("Failure of global convergence for a class of
// interior point methods", Math. Program. 88, 2000): min x1 s.t. x1^2 - x2 - 1 = 0,
// x1 - x3 - 1/2 = 0, x2, x3 >= 0, from (-2, 1, 1). Newton steps that keep x2, x3 > 0 and
// satisfy the linearised constraints do not exist near the start, so a line search on
// any merit function stalls at an infeasible point; the filter method's restoration phase
// leaves it. The optimum is (1, 0, 1/2).
TEST(InteriorPoint, SolvesWaechterBieglerCounterExampleThroughRestoration) {
  BlockNlp nlp;
  nlp.lower = Eigen::Vector3d(-kInfinity, 0.0, 0.0);
  nlp.upper = Eigen::Vector3d::Constant(kInfinity);
  Block block;
  block.variables = {0, 1, 2};
  block.nonlinear_count = 1;
  block.constraint_count = 2;
  block.evaluate = [](const Eigen::VectorXd& z, Eigen::VectorXd& c) {
    c << z(0) * z(0) - z(1) - 1.0, z(0) - z(2) - 0.5;
    return z(0);
  };
  nlp.blocks.push_back(block);
  Eigen::VectorXd x = Eigen::Vector3d(-2.0, 1.0, 1.0);
  InteriorPointOptions options;
  options.verbose = std::getenv("FLYSHIFT_OPTIMAL_VERBOSE") != nullptr;
  const InteriorPointReport report = solve_interior_point(nlp, x, options);
  ASSERT_TRUE(report.converged) << "primal " << report.primal_infeasibility << " after "
                                << report.iterations;
  EXPECT_GT(report.restoration_iterations, 0);
  EXPECT_NEAR(x(0), 1.0, 1e-6);
  EXPECT_NEAR(x(1), 0.0, 1e-6);
  EXPECT_NEAR(x(2), 0.5, 1e-6);
}

// An infeasible problem (the end cannot be reached in the allowed time) is not reported
// as converged: the test that the convergence check can fail.
TEST(InteriorPoint, DoesNotReportConvergenceOnAnInfeasibleProblem) {
  const MultipleShooting shooting(double_integrator(10, 0.5, 1.0, 1.0, false, 1.0));
  Eigen::VectorXd z = shooting.pack(resting_guess(shooting, 1.0));
  InteriorPointOptions options;
  options.max_iterations = 60;
  const InteriorPointReport report = solve_interior_point(shooting.nlp(), z, options);
  EXPECT_FALSE(report.converged);
  EXPECT_GT(report.primal_infeasibility, 1e-3);
}

}  // namespace
}  // namespace flyshift::optimal
