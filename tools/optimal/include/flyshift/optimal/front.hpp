// The Pareto front of one up shift (issue 14, item 1): clutch energy against torque-gap depth
// and duration, two ways.
//   - The weighted sums: the optimum for each clutch-energy weight w_E (the other weights
//     fixed). Each point is Pareto-optimal for its weights; the sweep traces the front's
//     convex part.
//   - The epsilon constraints, for the two numbers the paper leaves open: the least clutch
//     energy that keeps the gap to a given depth (the gap as a constraint at the nodes, the
//     clutch energy as the cost), and the least gap depth for a given clutch energy (the
//     smallest depth whose least energy is within it, by bisection: the least energy falls
//     as the allowed depth grows).
#pragma once

#include <vector>

#include "flyshift/model/configuration.hpp"
#include "flyshift/optimal/strategy_shifts.hpp"
#include "flyshift/optimal/upshift_problem.hpp"

namespace flyshift::optimal {

struct FrontPoint {
  double energy_weight_per_kj = 0.0;
  UpshiftResult result;
};

[[nodiscard]] std::vector<FrontPoint> sweep_front(const model::PlantConfiguration& configuration,
                                                  const UpshiftStart& start,
                                                  const UpshiftWeights& weights,
                                                  const UpshiftSettings& settings,
                                                  const std::vector<double>& energy_weights);

// The weights of the epsilon-constraint problems: the clutch energy is the cost; a small
// time weight (0.05 per s against 1 per kJ) and the jerk weight keep the problem from
// stretching the shift to the phases' longest duration for a few joules.
[[nodiscard]] UpshiftWeights least_energy_weights();

// The least clutch energy that keeps the gap's depth to `max_gap_depth` (a fraction).
// result.report.converged is false when no shift within the actuators' limits does.
[[nodiscard]] UpshiftResult least_energy_for_gap(const model::PlantConfiguration& configuration,
                                                 const UpshiftStart& start,
                                                 const UpshiftSettings& settings,
                                                 double max_gap_depth);

struct LeastGap {
  bool found = false;     // some depth in [0, 2] is reachable with the energy
  double depth = 0.0;     // the least depth found (fraction), within `resolution`
  UpshiftResult optimum;  // the least-energy shift at that depth
  int solves = 0;
};

// The least gap depth whose least clutch energy is at most `clutch_energy_j`, bisected on
// the depth in [0, 2] (a depth past 1: the output torque reverses, the drive brakes the car)
// to `resolution`.
[[nodiscard]] LeastGap least_gap_for_energy(const model::PlantConfiguration& configuration,
                                            const UpshiftStart& start,
                                            const UpshiftSettings& settings, double clutch_energy_j,
                                            double resolution = 0.01);

// A shift's cost against the front's: at each converged point's weights, the shift's cost
// over the optimum's; the smallest excess, and the clutch-energy weight it is found at (where
// the shift sits nearest the front). Infinite when no point converged.
struct NearestPoint {
  double energy_weight_per_kj = 0.0;
  double cost_excess_pct = 0.0;
};

[[nodiscard]] NearestPoint nearest_on_front(const UpshiftCostTerms& terms,
                                            const std::vector<FrontPoint>& front,
                                            const UpshiftWeights& weights);

// The clutch-energy weights of the default front: flyshift-optimal's, and the closed-loop
// report's.
[[nodiscard]] std::vector<double> default_energy_weights();

}  // namespace flyshift::optimal
