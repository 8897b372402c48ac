// The front's two epsilon-constraint bounds (front.hpp): the least clutch energy for a gap
// depth, and the least depth for a clutch energy.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coarse_settings.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/optimal/front.hpp"

namespace flyshift::optimal {
namespace {

using test::coarse;

// The gap limit holds at the nodes; between them (the fine resimulation) the depth may pass
// it by the little the output torque sags within an interval: at most 1.5 points here.
TEST(LeastEnergyForGap, KeepsTheGapAndCostsNoMoreThanAnyWeightedPointWithinIt) {
  const auto config = model::fat_configuration();
  for (const int from : {1, 2}) {
    const UpshiftStart start = paper_shift_point(config, from);
    const UpshiftResult bound = least_energy_for_gap(config, start, coarse(), 0.15);
    ASSERT_TRUE(bound.report.converged) << from;
    EXPECT_LE(bound.gap_depth_pct, 15.0 + 1.5) << from;
    EXPECT_NEAR(bound.samples.back().slip_rad_s, 0.0, 1.0) << from;
    // Every weighted-sum optimum whose gap is within 15 % costs at least the bound's energy.
    int within = 0;
    for (const auto& p :
         sweep_front(config, start, UpshiftWeights{}, coarse(), {0.02, 0.05, 0.1, 0.2, 0.5})) {
      ASSERT_TRUE(p.result.report.converged);
      if (p.result.gap_depth_pct > 15.0) continue;
      ++within;
      EXPECT_LE(bound.clutch_energy_j, p.result.clutch_energy_j * 1.001)
          << from << " w_E " << p.energy_weight_per_kj;
    }
    EXPECT_GE(within, 1) << from << ": no weighted point to compare with";
  }
}

// Allowing a deeper gap never costs more energy: the least energy falls with the depth.
TEST(LeastEnergyForGap, FallsAsTheAllowedDepthGrows) {
  const auto config = model::fat_configuration();
  const UpshiftStart start = paper_shift_point(config, 1);
  double last_j = kInfinity;
  for (const double depth : {0.05, 0.15, 0.4, 1.0}) {
    const UpshiftResult r = least_energy_for_gap(config, start, coarse(), depth);
    ASSERT_TRUE(r.report.converged) << depth;
    EXPECT_LE(r.clutch_energy_j, last_j * 1.001) << depth;
    last_j = r.clutch_energy_j;
  }
}

// The least depth at an energy between the extremes: its least energy is within the energy,
// and a depth `resolution` shallower needs more (the bisection's bracket).
TEST(LeastGapForEnergy, BracketsTheDepthWhoseLeastEnergyMeetsTheBudget) {
  const auto config = model::fat_configuration();
  const UpshiftStart start = paper_shift_point(config, 1);
  const double budget_j = 17000.0;
  const LeastGap g = least_gap_for_energy(config, start, coarse(), budget_j, 0.02);
  ASSERT_TRUE(g.found);
  EXPECT_LE(g.optimum.clutch_energy_j, budget_j);
  EXPECT_GT(g.depth, 0.02);
  EXPECT_LT(g.depth, 1.0);
  const UpshiftResult shallower = least_energy_for_gap(config, start, coarse(), g.depth - 0.02);
  EXPECT_TRUE(!shallower.report.converged || shallower.clutch_energy_j > budget_j)
      << "depth " << g.depth - 0.02 << " costs " << shallower.clutch_energy_j;
  EXPECT_GE(g.solves, 5);
}

// A budget below what any shift within the limits needs: nothing found, and said so.
TEST(LeastGapForEnergy, ReportsNothingBelowTheLeastEnergyOfAnyShift) {
  const auto config = model::fat_configuration();
  const LeastGap g =
      least_gap_for_energy(config, paper_shift_point(config, 1), coarse(), 100.0, 0.05);
  EXPECT_FALSE(g.found);
  EXPECT_EQ(g.solves, 1);
}

// A shift against the front: at each converged point's weights its cost over the optimum's,
// the smallest excess and where; points that did not converge do not count.
TEST(NearestOnFront, TakesTheSmallestExcessOverTheConvergedPoints) {
  auto point = [](double w_E, double duration_s, double energy_j, bool converged) {
    FrontPoint p;
    p.energy_weight_per_kj = w_E;
    p.result.duration_s = duration_s;
    p.result.clutch_energy_j = energy_j;
    p.result.report.converged = converged;
    return p;
  };
  UpshiftWeights weights;
  weights.gap = 0.0;
  weights.jerk = 0.0;  // cost = duration + w_E energy / kJ
  const std::vector<FrontPoint> front{point(0.1, 1.0, 20000.0, true),   // optimum 3.0
                                      point(1.0, 2.0, 10000.0, true),   // optimum 12.0
                                      point(2.0, 1.0, 1000.0, false)};  // not converged
  const UpshiftCostTerms shift{1.5, 0.0, 15000.0, 0.0};
  // At 0.1: 1.5 + 1.5 = 3.0, 0 % over; at 1.0: 1.5 + 15 = 16.5, 37.5 % over.
  const NearestPoint n = nearest_on_front(shift, front, weights);
  EXPECT_DOUBLE_EQ(n.energy_weight_per_kj, 0.1);
  EXPECT_NEAR(n.cost_excess_pct, 0.0, 1e-12);
  const UpshiftCostTerms hot{1.0, 0.0, 30000.0, 0.0};  // 4.0 (33 %) and 31.0 (158 %)
  EXPECT_NEAR(nearest_on_front(hot, front, weights).cost_excess_pct, 100.0 / 3.0, 1e-9);
  EXPECT_TRUE(std::isinf(nearest_on_front(shift, {front[2]}, weights).cost_excess_pct));
}

}  // namespace
}  // namespace flyshift::optimal
