// The optimal up shift on the plant model: converged, synchronised, feasible, start-free.
#include <gtest/gtest.h>

#include <cstdlib>

#include "flyshift/model/configuration.hpp"
#include "flyshift/optimal/upshift_problem.hpp"

namespace flyshift::optimal {
namespace {

UpshiftSettings coarse() {
  UpshiftSettings s;
  s.intervals_per_phase = 8;
  s.solver.verbose = std::getenv("FLYSHIFT_OPTIMAL_VERBOSE") != nullptr;
  return s;
}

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

}  // namespace
}  // namespace flyshift::optimal
