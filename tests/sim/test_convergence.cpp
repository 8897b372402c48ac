// Halving the step changes the up-shift manoeuvre's end state by less than 0.1 %.
#include <gtest/gtest.h>

#include <cmath>

#include "flyshift/model/units.hpp"
#include "flyshift/sim/open_loop.hpp"

namespace flyshift::sim {
namespace {

struct EndState {
  model::PlantTruth truth{};
};

EndState run_upshift(const std::string& file, double dt_s) {
  auto loaded = scenario::load_scenario(file);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message());
  scenario::Scenario s = loaded.value();
  s.dt_s = dt_s;
  s.t_end_s = 30.0;  // through the 1-2 and 2-3 shifts, ending in a steady 3rd gear
  s.stop_at_kmh.reset();
  auto configuration = scenario::build_configuration(s);
  EXPECT_TRUE(configuration.ok());
  EndState end;
  const ManoeuvreSummary summary = run_open_loop(
      s, configuration.value(),
      [&](const model::PlantOutput& out, const model::PlantInputs&) { end.truth = out.truth; });
  EXPECT_EQ(summary.shifts.size(), 2U);
  return end;
}

void expect_converged(const std::string& name) {
  const std::string file = std::string(FLYSHIFT_SCENARIO_DIR) + "/" + name + ".toml";
  const EndState coarse = run_upshift(file, 1e-4);
  const EndState fine = run_upshift(file, 5e-5);
  const auto relative = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_NEAR(coarse.truth.t_s, fine.truth.t_s, 1e-9);
  EXPECT_LT(relative(coarse.truth.v_m_s, fine.truth.v_m_s), 1e-3) << name;
  EXPECT_LT(relative(coarse.truth.speeds.w_e_rad_s, fine.truth.speeds.w_e_rad_s), 1e-3) << name;
  EXPECT_LT(relative(coarse.truth.energy.clutch_loss_j, fine.truth.energy.clutch_loss_j), 1e-3)
      << name;
  EXPECT_LT(relative(coarse.truth.energy.engine_work_j, fine.truth.energy.engine_work_j), 1e-3)
      << name;
  if (std::abs(fine.truth.w_f_rad_s) > 1.0) {
    EXPECT_LT(relative(coarse.truth.w_f_rad_s, fine.truth.w_f_rad_s), 1e-3) << name;
  }
}

TEST(Convergence, UpshiftFatEndStateWithinPointOnePercentWhenStepHalved) {
  expect_converged("upshift_fat");
}
TEST(Convergence, UpshiftMtEndStateWithinPointOnePercentWhenStepHalved) {
  expect_converged("upshift_mt");
}

}  // namespace
}  // namespace flyshift::sim
