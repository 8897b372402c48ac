// The paper's manoeuvres produce the summary the issue asks for, with the physics the
// paper describes: the FAT down shift has no torque gap, the manual one has.
#include <gtest/gtest.h>

#include "flyshift/sim/open_loop.hpp"

namespace flyshift::sim {
namespace {

ManoeuvreSummary run(const std::string& name) {
  auto loaded = scenario::load_scenario(std::string(FLYSHIFT_SCENARIO_DIR) + "/" + name + ".toml");
  EXPECT_TRUE(loaded.ok());
  auto configuration = scenario::build_configuration(loaded.value());
  EXPECT_TRUE(configuration.ok());
  return run_open_loop(loaded.value(), configuration.value(), nullptr);
}

TEST(Manoeuvres, DownshiftFatFillsTheTorqueGapAndMtDoesNot) {
  const ManoeuvreSummary fat = run("downshift_fat");
  const ManoeuvreSummary mt = run("downshift_mt");
  ASSERT_EQ(fat.shifts.size(), 1U);
  ASSERT_EQ(mt.shifts.size(), 1U);
  EXPECT_EQ(fat.shifts[0].from_gear, 5);
  EXPECT_EQ(fat.shifts[0].to_gear, 4);
  // The FAT keeps pulling through the shift: its acceleration never drops below where it
  // was (Fig. 10); the manual car's dips by more than 1 m/s^2.
  EXPECT_GE(fat.shifts[0].min_acceleration_m_s2, fat.shifts[0].acceleration_before_m_s2 - 0.05);
  EXPECT_LT(mt.shifts[0].min_acceleration_m_s2, mt.shifts[0].acceleration_before_m_s2 - 1.0);
}

TEST(Manoeuvres, UpshiftsReachHundredAndShiftUpToFourth) {
  for (const char* name : {"upshift_fat", "upshift_mt"}) {
    const ManoeuvreSummary s = run(name);
    ASSERT_TRUE(s.time_10_to_100_s().has_value()) << name;
    EXPECT_GT(*s.time_10_to_100_s(), 10.0) << name;
    EXPECT_LT(*s.time_10_to_100_s(), 40.0) << name;
    ASSERT_EQ(s.shifts.size(), 3U) << name;
    for (std::size_t k = 0; k < s.shifts.size(); ++k) {
      EXPECT_EQ(s.shifts[k].from_gear, static_cast<int>(k) + 1) << name;
      EXPECT_EQ(s.shifts[k].to_gear, static_cast<int>(k) + 2) << name;
      EXPECT_GT(s.shifts[k].clutch_energy_j, 0.0) << name;
    }
    // With the pedal held the FAT driveline stays coupled through the planetary: its
    // acceleration stays positive in the 1-2 shift, the manual car's goes negative.
    if (std::string(name) == "upshift_fat") {
      EXPECT_GT(s.shifts[0].min_acceleration_m_s2, 0.0);
    } else {
      EXPECT_LT(s.shifts[0].min_acceleration_m_s2, 0.0);
    }
  }
}

}  // namespace
}  // namespace flyshift::sim
