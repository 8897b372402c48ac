// Host cost of the firmware's step: ns per Tcu::step, median and maximum over the paper's
// up-shift manoeuvre (I -> IV, closed loop). The frames the TCU received in a SIL run are
// recorded once, then replayed into a fresh TCU with every step timed on its own, so the
// figures are the step's alone (no plant, no bus). Counters: step_ns_median, step_ns_max,
// step_ns_p99 (per scalar type).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/sim/closed_loop.hpp"

namespace flyshift::sim {
namespace {

struct Recording {
  firmware::Calibration<double> calibration{};
  std::vector<std::int64_t> now_ns;
  std::vector<std::vector<hal::CanFrame>> received;
};

const Recording& recording() {
  static const Recording recorded = [] {
    Recording r;
    auto loaded = scenario::load_scenario(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml");
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.error().message().c_str());
      std::exit(1);
    }
    const scenario::Scenario& s = loaded.value();
    auto configuration = scenario::build_configuration(s);
    auto calibration = build_calibration(s, configuration.value(), false);
    r.calibration = calibration.value();
    ClosedLoopHooks hooks;
    hooks.sink = [&](const StepView& view) {
      r.now_ns.push_back(view.now_ns);
      r.received.emplace_back(view.received.begin(), view.received.end());
    };
    static_cast<void>(run_closed_loop(s, configuration.value(), r.calibration, hooks));
    return r;
  }();
  return recorded;
}

template <typename Scalar>
firmware::Calibration<Scalar> convert(const firmware::Calibration<double>& c) {
  if constexpr (std::is_same_v<Scalar, double>) {
    return c;
  } else {
    firmware::Calibration<Scalar> out{};
    for (const auto& parameter : firmware::kCalibrationParameters<Scalar>) {
      for (const auto& source : firmware::kCalibrationParameters<double>) {
        if (source.name == parameter.name)
          out.*parameter.member = firmware::from_double<Scalar>(c.*source.member);
      }
    }
    out.has_planetary = c.has_planetary;
    for (std::size_t g = 0; g < c.gear_ratios.size(); ++g)
      out.gear_ratios[g] = firmware::from_double<Scalar>(c.gear_ratios[g]);
    out.schedule_mode = c.schedule_mode;
    out.strategy = c.strategy;
    out.max_auto_gear = c.max_auto_gear;
    return out;
  }
}

template <typename Scalar>
void BM_TcuStepUpshiftManoeuvre(benchmark::State& state) {
  const Recording& r = recording();
  std::vector<double> step_ns(r.now_ns.size());
  std::vector<hal::CanFrame> sent(firmware::kMaxTxFramesPerStep);
  const firmware::Calibration<Scalar> calibration = convert<Scalar>(r.calibration);
  auto tcu = std::make_unique<firmware::Tcu<Scalar>>();
  for (auto _ : state) {
    static_cast<void>(tcu->configure(calibration));
    for (std::size_t k = 0; k < r.now_ns.size(); ++k) {
      const auto start = std::chrono::steady_clock::now();
      const std::size_t n = tcu->step(r.now_ns[k], r.received[k], sent);
      const auto stop = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(n);
      step_ns[k] = static_cast<double>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(stop - start).count());
    }
  }
  std::sort(step_ns.begin(), step_ns.end());
  state.counters["steps"] = static_cast<double>(step_ns.size());
  state.counters["step_ns_median"] = step_ns[step_ns.size() / 2];
  state.counters["step_ns_p99"] = step_ns[step_ns.size() * 99 / 100];
  state.counters["step_ns_max"] = step_ns.back();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(step_ns.size()));
}
BENCHMARK_TEMPLATE(BM_TcuStepUpshiftManoeuvre, double)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_TcuStepUpshiftManoeuvre, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_TcuStepUpshiftManoeuvre, firmware::Q40_24)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace flyshift::sim

BENCHMARK_MAIN();
