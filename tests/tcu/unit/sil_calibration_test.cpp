// The shipped calibration against the SIL runner's calibration of the same car
// (tools/sim build_calibration: the car's data taken from the plant model, the manoeuvre's
// [tcu] and [driver] settings). They differ exactly where default.toml's header says.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"

namespace {

namespace firmware = flyshift::firmware;
using Calibration = firmware::Calibration<double>;

Calibration shipped() {
  const auto result = flyshift::tcu_linux::load_calibration_file(FLYSHIFT_TCU_DEFAULT_CALIBRATION);
  EXPECT_TRUE(std::holds_alternative<flyshift::tcu_linux::LoadedCalibration>(result));
  return std::get<flyshift::tcu_linux::LoadedCalibration>(result).calibration;
}

Calibration sil(const std::string& scenario_file, bool baseline) {
  auto scenario = flyshift::scenario::load_scenario(scenario_file);
  EXPECT_TRUE(scenario.ok()) << scenario.error().message();
  flyshift::scenario::Scenario s = scenario.value();
  if (baseline) s.config = "mt";
  auto configuration = flyshift::scenario::build_configuration(s);
  EXPECT_TRUE(configuration.ok()) << configuration.error().message();
  auto calibration = flyshift::sim::build_calibration(s, configuration.value(), baseline);
  EXPECT_TRUE(calibration.ok()) << calibration.error().message();
  return calibration.value();
}

// The names of the members in which two calibrations differ (relative 1e-9 for scalars).
std::set<std::string> differences(const Calibration& a, const Calibration& b) {
  std::set<std::string> names;
  for (const auto& p : firmware::kCalibrationParameters<double>) {
    const double x = a.*p.member;
    const double y = b.*p.member;
    if (std::abs(x - y) > 1e-9 * std::max(std::abs(x), std::abs(y))) names.emplace(p.name);
  }
  if (a.has_planetary != b.has_planetary) names.emplace("has_planetary");
  if (a.gear_ratios != b.gear_ratios) names.emplace("gear_ratios");
  if (a.schedule_mode != b.schedule_mode) names.emplace("schedule");
  if (a.pedal_breakpoints != b.pedal_breakpoints) names.emplace("pedal_breakpoints");
  if (a.upshift_kmh != b.upshift_kmh) names.emplace("upshift_kmh");
  if (a.downshift_kmh != b.downshift_kmh) names.emplace("downshift_kmh");
  if (a.max_auto_gear != b.max_auto_gear) names.emplace("max_auto_gear");
  if (a.strategy != b.strategy) names.emplace("strategy");
  if (a.clutch_curve_capacity_nm != b.clutch_curve_capacity_nm) names.emplace("clutch_curve");
  if (a.clutch_curve_position_pct != b.clutch_curve_position_pct) names.emplace("clutch_curve");
  return names;
}

TEST(ShippedCalibration, IsSilsCalibrationOfThePapersCarButForTheManoeuvresSettings) {
  const Calibration sil_fat = sil(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml", false);
  EXPECT_EQ(differences(shipped(), sil_fat), (std::set<std::string>{"schedule", "max_auto_gear"}));
  // J_l_kg_m2: the same eq. 1 value, the shipped one rounded to 11 digits.
  EXPECT_NEAR(shipped().J_l_kg_m2, sil_fat.J_l_kg_m2, 1e-10);
}

TEST(ShippedCalibration, TheBaselineDiffersByItsStrategyAndTheMissingPlanetary) {
  const Calibration sil_mt = sil(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml", true);
  EXPECT_EQ(differences(shipped(), sil_mt),
            (std::set<std::string>{"schedule", "max_auto_gear", "strategy", "has_planetary",
                                   "J_f_kg_m2", "k_f_n_m_s2", "alpha_p", "alpha_s"}));
  EXPECT_EQ(sil_mt.strategy, firmware::ShiftStrategy::amt_baseline);
  EXPECT_FALSE(sil_mt.has_planetary);
  EXPECT_EQ(sil_mt.J_f_kg_m2, 0.0);
  EXPECT_EQ(sil_mt.k_f_n_m_s2, 0.0);
  EXPECT_EQ(sil_mt.alpha_p, 0.0);
  EXPECT_EQ(sil_mt.alpha_s, 0.0);
}

}  // namespace
