// The up shifts a shift strategy makes in a closed-loop scenario (SIL: the firmware against
// the plant, tools/sim), measured the way the optimum is (issue 14, items 1 and 3): where
// each shift starts (the state the optimal problem starts from), what the simulator's report
// says of it, and the terms of the optimal problem's cost, so that the strategy's cost at any
// weights can be set against the optimum's at the same weights.
#pragma once

#include <string>
#include <vector>

#include "flyshift/optimal/upshift_problem.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/manoeuvre_summary.hpp"

namespace flyshift::optimal {

// The cost terms of upshift_problem.hpp's J on a trajectory, with the same definitions:
// J = w_t duration + w_gap gap_integral + w_E energy / 1 kJ + w_jerk jerk_integral.
struct UpshiftCostTerms {
  double duration_s = 0.0;
  double gap_integral_s = 0.0;  // int (max(0, T_out0 - T_out) / T_out0)^2 dt
  double clutch_energy_j = 0.0;
  double jerk_integral = 0.0;  // int (dT_out/dt / T_out0)^2 dt
};

[[nodiscard]] double upshift_cost(const UpshiftCostTerms& terms, const UpshiftWeights& weights);
[[nodiscard]] UpshiftCostTerms cost_terms(const UpshiftResult& optimum);

struct StrategyShift {
  UpshiftStart start;       // the plant's state where the shift starts (ShiftRecord::start_s)
  sim::ShiftRecord record;  // the simulator's figures of the shift
  UpshiftCostTerms terms;   // from the shift's start to its lock-up
  int occurrence = 0;       // 0 for the first shift from_gear -> from_gear + 1 of the run, ...
};

struct StrategyRun {
  std::string strategy;  // max_power, min_slip, comfort, or amt_baseline (the mt car)
  std::vector<StrategyShift> upshifts;
  double time_10_to_100_s = -1.0;  // -1: not reached
};

// Runs `scenario` closed loop with `strategy` ("amt_baseline": the AMT baseline on the mt
// car, as flyshift-sim closed-loop runs it beside the FAT) and returns its up shifts by one
// gear. An error (a bad scenario, a strategy the calibration does not know) names the cause.
[[nodiscard]] scenario::Result<StrategyRun> run_strategy(const scenario::Scenario& scenario,
                                                         const std::string& strategy);

}  // namespace flyshift::optimal
