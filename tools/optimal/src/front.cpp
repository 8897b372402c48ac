#include "flyshift/optimal/front.hpp"

#include <limits>

namespace flyshift::optimal {

namespace {
constexpr double kMaxDepth = 2.0;
}  // namespace

std::vector<FrontPoint> sweep_front(const model::PlantConfiguration& configuration,
                                    const UpshiftStart& start, const UpshiftWeights& weights,
                                    const UpshiftSettings& settings,
                                    const std::vector<double>& energy_weights) {
  std::vector<FrontPoint> front;
  for (const double w_E : energy_weights) {
    UpshiftWeights w = weights;
    w.energy_per_kj = w_E;
    // Each point from the same default guess: an interior point warm-started at a previous
    // optimum starts against its bounds.
    const UpshiftProblem problem(configuration, start, w, settings);
    front.push_back({w_E, problem.solve()});
  }
  return front;
}

UpshiftWeights least_energy_weights() {
  UpshiftWeights w;
  w.time_per_s = 0.05;
  w.gap = 0.0;
  w.energy_per_kj = 1.0;
  return w;
}

UpshiftResult least_energy_for_gap(const model::PlantConfiguration& configuration,
                                   const UpshiftStart& start, const UpshiftSettings& settings,
                                   double max_gap_depth) {
  UpshiftSettings s = settings;
  s.max_gap_depth = max_gap_depth;
  const UpshiftProblem problem(configuration, start, least_energy_weights(), s);
  return problem.solve();
}

LeastGap least_gap_for_energy(const model::PlantConfiguration& configuration,
                              const UpshiftStart& start, const UpshiftSettings& settings,
                              double clutch_energy_j, double resolution) {
  LeastGap best;
  auto within = [&](double depth, UpshiftResult& result) {
    result = least_energy_for_gap(configuration, start, settings, depth);
    ++best.solves;
    return result.report.converged && result.clutch_energy_j <= clutch_energy_j;
  };
  UpshiftResult result;
  // Up to twice the torque before the shift: past 100 % the drive brakes the car (the engine
  // and the flywheel slowed through the planetary while the clutch is open), which is where
  // the least energies of min_slip's kind of shift lie.
  double high = kMaxDepth;
  if (!within(high, result)) return best;
  best = {true, high, result, best.solves};
  double low = 0.0;
  while (high - low > resolution) {
    const double mid = 0.5 * (low + high);
    if (within(mid, result)) {
      high = mid;
      best.found = true;
      best.depth = mid;
      best.optimum = result;
    } else {
      low = mid;
    }
  }
  return best;
}

NearestPoint nearest_on_front(const UpshiftCostTerms& terms, const std::vector<FrontPoint>& front,
                              const UpshiftWeights& weights) {
  NearestPoint best{0.0, std::numeric_limits<double>::infinity()};
  for (const FrontPoint& p : front) {
    if (!p.result.report.converged) continue;
    UpshiftWeights w = weights;
    w.energy_per_kj = p.energy_weight_per_kj;
    const double optimum = upshift_cost(cost_terms(p.result), w);
    const double excess = 100.0 * (upshift_cost(terms, w) - optimum) / optimum;
    if (excess < best.cost_excess_pct) best = {p.energy_weight_per_kj, excess};
  }
  return best;
}

std::vector<double> default_energy_weights() {
  return {0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0};
}

}  // namespace flyshift::optimal
