#include "flyshift/optimal/strategy_shifts.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <map>
#include <utility>

#include "flyshift/model/driveline.hpp"
#include "flyshift/sim/closed_loop.hpp"

namespace flyshift::optimal {

double upshift_cost(const UpshiftCostTerms& terms, const UpshiftWeights& weights) {
  return weights.time_per_s * terms.duration_s + weights.gap * terms.gap_integral_s +
         weights.energy_per_kj * terms.clutch_energy_j / 1000.0 +
         weights.jerk * terms.jerk_integral;
}

UpshiftCostTerms cost_terms(const UpshiftResult& optimum) {
  return {optimum.duration_s, optimum.gap_integral_s, optimum.clutch_energy_j,
          optimum.jerk_integral};
}

namespace {

// What the closed loop is sampled at: fine enough for the gap integral and the output
// torque's rate, coarse enough to keep a 40-s run's record small.
constexpr double kSampleS = 1e-3;

struct Sample {
  double t_s = 0.0;
  double w_e_rad_s = 0.0;
  double w_l_rad_s = 0.0;
  double T_e_nm = 0.0;
  double T_out_nm = 0.0;
};

// The shift's cost terms over [start_s, end_s] from the 1-ms record, with the simulator's
// torque before the shift as T_out0 (the same reference as its gap depth).
UpshiftCostTerms terms_of(const sim::ShiftRecord& shift, const std::vector<Sample>& samples) {
  UpshiftCostTerms terms;
  terms.duration_s = shift.end_s - shift.start_s;
  terms.clutch_energy_j = shift.clutch_energy_j;
  const double T0 = shift.output_torque_before_nm;
  if (!(T0 > 0.0)) return terms;
  const Sample* previous = nullptr;
  for (const Sample& s : samples) {
    if (s.t_s <= shift.start_s || s.t_s > shift.end_s) continue;
    if (previous != nullptr) {
      const double dt = s.t_s - previous->t_s;
      const double shortfall = std::max(0.0, T0 - s.T_out_nm) / T0;
      const double rate = (s.T_out_nm - previous->T_out_nm) / dt / T0;
      terms.gap_integral_s += shortfall * shortfall * dt;
      terms.jerk_integral += rate * rate * dt;
    }
    previous = &s;
  }
  return terms;
}

}  // namespace

scenario::Result<StrategyRun> run_strategy(const scenario::Scenario& scenario,
                                           const std::string& strategy) {
  const bool baseline = strategy == "amt_baseline";
  if (!baseline && strategy != "max_power" && strategy != "min_slip" && strategy != "comfort") {
    return scenario::InputError{
        scenario.name, 0, 0, "strategy",
        "'" + strategy + "' is not one of max_power, min_slip, comfort, amt_baseline"};
  }
  scenario::Scenario variant = scenario;
  if (!variant.tcu) variant.tcu = scenario::TcuSettings{};
  if (baseline) {
    variant.config = "mt";
  } else {
    variant.tcu->strategy = strategy;
  }
  variant.tcu->compare_baseline = false;
  auto configuration = scenario::build_configuration(variant);
  if (!configuration.ok()) return configuration.error();
  auto calibration = sim::build_calibration(variant, configuration.value(), baseline);
  if (!calibration.ok()) return calibration.error();

  const model::DrivelineEquations equations(configuration.value().driveline,
                                            configuration.value().vehicle);
  const double metres_per_rad = configuration.value().vehicle.wheel_radius_m /
                                configuration.value().vehicle.final_drive_ratio;
  std::vector<Sample> samples;
  double next_sample_s = 0.0;
  sim::ClosedLoopHooks hooks;
  hooks.sink = [&](const sim::StepView& view) {
    const model::PlantTruth& truth = view.output.truth;
    if (truth.t_s + 1e-12 < next_sample_s) return;
    next_sample_s = truth.t_s + kSampleS;
    samples.push_back({truth.t_s, truth.speeds.w_e_rad_s, truth.speeds.w_l_rad_s, truth.T_e_nm,
                       equations.J_l * truth.a_m_s2 / metres_per_rad + truth.T_l_nm});
  };
  const sim::ClosedLoopResult result =
      sim::run_closed_loop(variant, configuration.value(), calibration.value(), hooks);

  StrategyRun run;
  run.strategy = strategy;
  if (const auto t = result.summary.time_10_to_100_s()) run.time_10_to_100_s = *t;
  std::map<int, int> occurrences;
  if (samples.empty()) return run;
  for (const sim::ShiftRecord& shift : result.summary.shifts) {
    if (shift.to_gear != shift.from_gear + 1 || shift.from_gear < 1) continue;
    // The state where the shift starts: the last sample at or before its start.
    const auto after = std::upper_bound(samples.begin(), samples.end(), shift.start_s,
                                        [](double t_s, const Sample& s) { return t_s < s.t_s; });
    const Sample& at = after == samples.begin() ? samples.front() : *std::prev(after);
    StrategyShift s;
    s.start = {shift.from_gear, at.w_e_rad_s, at.w_l_rad_s, at.T_e_nm};
    s.record = shift;
    s.terms = terms_of(shift, samples);
    s.occurrence = occurrences[shift.from_gear]++;
    run.upshifts.push_back(s);
  }
  return run;
}

}  // namespace flyshift::optimal
