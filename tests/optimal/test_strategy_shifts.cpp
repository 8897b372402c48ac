// The strategies' up shifts in the paper's closed-loop test (SIL), measured as the optimum is.
#include <gtest/gtest.h>

#include <string>

#include "flyshift/model/units.hpp"
#include "flyshift/optimal/front.hpp"
#include "flyshift/optimal/strategy_shifts.hpp"
#include "flyshift/scenario/scenario.hpp"

#ifndef FLYSHIFT_SCENARIO_DIR
#error "FLYSHIFT_SCENARIO_DIR must name tools/sim/scenarios/closed_loop"
#endif

namespace flyshift::optimal {
namespace {

scenario::Scenario upshift_test() {
  auto loaded = scenario::load_scenario(std::string(FLYSHIFT_SCENARIO_DIR) + "/upshift.toml");
  EXPECT_TRUE(loaded.ok());
  return loaded.value();
}

TEST(UpshiftCost, IsTheWeightedSumOfItsTerms) {
  const UpshiftCostTerms terms{1.5, 0.25, 20000.0, 300.0};
  const UpshiftWeights w{2.0, 10.0, 0.1, 1e-3};
  EXPECT_DOUBLE_EQ(upshift_cost(terms, w), 2.0 * 1.5 + 10.0 * 0.25 + 0.1 * 20.0 + 1e-3 * 300.0);
}

// max_power shifts I -> IV by the paper's rpm rule: three up shifts, each from the 5000-rpm
// shift point at TVO 0.7 (the state paper_shift_point assumes, to 30 rpm and 3 N m), its
// terms those of the simulator's record over the same window.
TEST(StrategyShifts, MaxPowerMakesThePaperTestsThreeUpShiftsFromItsShiftPoint) {
  const auto run = run_strategy(upshift_test(), "max_power");
  ASSERT_TRUE(run.ok()) << run.error().message();
  const StrategyRun& r = run.value();
  ASSERT_EQ(r.upshifts.size(), 3U);
  const auto config = model::fat_configuration();
  for (std::size_t i = 0; i < r.upshifts.size(); ++i) {
    const StrategyShift& s = r.upshifts[i];
    const UpshiftStart paper = paper_shift_point(config, static_cast<int>(i) + 1);
    EXPECT_EQ(s.start.from_gear, static_cast<int>(i) + 1);
    EXPECT_EQ(s.occurrence, 0);
    EXPECT_NEAR(model::rad_s_to_rpm(s.start.w_e_rad_s), 5000.0, 30.0) << i;
    EXPECT_NEAR(s.start.w_l_rad_s, paper.w_l_rad_s, 0.01 * paper.w_l_rad_s) << i;
    EXPECT_NEAR(s.start.T_e_nm, paper.T_e_nm, 3.0) << i;
    EXPECT_DOUBLE_EQ(s.terms.duration_s, s.record.end_s - s.record.start_s);
    EXPECT_DOUBLE_EQ(s.terms.clutch_energy_j, s.record.clutch_energy_j);
    EXPECT_GT(s.terms.clutch_energy_j, 1000.0) << i;
    EXPECT_GT(s.terms.jerk_integral, 0.0) << i;
  }
  EXPECT_GT(r.time_10_to_100_s, 15.0);
  EXPECT_LT(r.time_10_to_100_s, 30.0);
}

// A gap as deep as min_slip's (> 100 % on 1-2) shows in the gap term: more than a shallow
// gap of the same length could give, and more than max_power's.
TEST(StrategyShifts, DeepGapsWeighInTheGapTerm) {
  const auto max_power = run_strategy(upshift_test(), "max_power");
  const auto min_slip = run_strategy(upshift_test(), "min_slip");
  ASSERT_TRUE(max_power.ok() && min_slip.ok());
  const StrategyShift& deep = min_slip.value().upshifts.front();
  const StrategyShift& filled = max_power.value().upshifts.front();
  EXPECT_GT(deep.record.torque_gap_depth_pct, 100.0);
  EXPECT_GT(deep.terms.gap_integral_s, 0.5 * deep.record.torque_gap_length_s);
  EXPECT_GT(deep.terms.gap_integral_s, 10.0 * filled.terms.gap_integral_s);
}

// The AMT baseline runs on the mt car, as flyshift-sim runs it beside the FAT.
TEST(StrategyShifts, TheAmtBaselineRunsOnTheMtCar) {
  const auto run = run_strategy(upshift_test(), "amt_baseline");
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run.value().upshifts.size(), 3U);
  EXPECT_NEAR(run.value().upshifts.front().record.torque_gap_depth_pct, 100.0, 5.0);
}

TEST(StrategyShifts, AnUnknownStrategyIsAnErrorThatNamesIt) {
  const auto run = run_strategy(upshift_test(), "fastest");
  ASSERT_FALSE(run.ok());
  EXPECT_NE(run.error().message().find("'fastest'"), std::string::npos) << run.error().message();
  EXPECT_NE(run.error().message().find("amt_baseline"), std::string::npos);
}

}  // namespace
}  // namespace flyshift::optimal
