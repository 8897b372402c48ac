// Scenario and input-table parsing: bad input is located (file, line, key) and explained.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "flyshift/scenario/input_schedule.hpp"
#include "flyshift/scenario/scenario.hpp"

namespace flyshift::scenario {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "flyshift-scenario-tests";
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

const char* kHeader = R"([scenario]
name = "t"
config = "fat"
v0_kmh = 20.0
gear0 = 2
t_end_s = 1.0
)";

TEST(ScenarioFile, ShippedScenariosLoad) {
  for (const char* name : {"upshift_fat", "upshift_mt", "downshift_fat", "downshift_mt"}) {
    const auto s = load_scenario(std::string(FLYSHIFT_SCENARIO_DIR) + "/" + name + ".toml");
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_TRUE(s.value().driver.has_value());
    EXPECT_TRUE(build_configuration(s.value()).ok());
  }
}

TEST(ScenarioFile, MissingKeyIsNamed) {
  const auto s =
      load_scenario(write_temp("missing.toml", "[scenario]\nname = \"x\"\nconfig = \"fat\"\n"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().key, "scenario.v0_kmh");
  EXPECT_NE(s.error().message().find("required key is missing"), std::string::npos);
}

TEST(ScenarioFile, UnknownKeyIsLocated) {
  const auto s = load_scenario(write_temp("unknown.toml", std::string(kHeader) + "gear00 = 3\n"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().key, "scenario.gear00");
  EXPECT_EQ(s.error().line, 7U);
  EXPECT_NE(s.error().message().find("unknown.toml:7"), std::string::npos) << s.error().message();
}

TEST(ScenarioFile, TimeGoingBackwardsPointsAtItsRow) {
  const std::string text = std::string(kHeader) +
                           "[[inputs]]\nt_s = 0.0\ntvo = 0.1\nclutch_capacity_nm = 400\ngear = 2\n"
                           "[[inputs]]\nt_s = 1.0\ntvo = 0.1\nclutch_capacity_nm = 400\ngear = 2\n"
                           "[[inputs]]\nt_s = 0.5\ntvo = 0.1\nclutch_capacity_nm = 400\ngear = 2\n";
  const auto s = load_scenario(write_temp("backwards.toml", text));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().key, "t_s");
  EXPECT_EQ(s.error().line, 17U);
  EXPECT_NE(s.error().reason.find("does not increase"), std::string::npos);
}

TEST(ScenarioFile, GearOutOfRangeAndNegativeCapacityAreRejected) {
  const auto gear = load_scenario(write_temp(
      "gear.toml", std::string(kHeader) +
                       "[[inputs]]\nt_s = 0.0\ntvo = 0.1\nclutch_capacity_nm = 400\ngear = 7\n"));
  ASSERT_FALSE(gear.ok());
  EXPECT_EQ(gear.error().key, "inputs.gear");
  EXPECT_EQ(gear.error().line, 11U);
  const auto capacity = load_scenario(
      write_temp("capacity.toml",
                 std::string(kHeader) +
                     "[[inputs]]\nt_s = 0.0\ntvo = 0.1\nclutch_capacity_nm = -5\ngear = 1\n"));
  ASSERT_FALSE(capacity.ok());
  EXPECT_EQ(capacity.error().key, "inputs.clutch_capacity_nm");
  EXPECT_EQ(capacity.error().line, 10U);
  EXPECT_NE(capacity.error().reason.find("out of range"), std::string::npos);
}

TEST(ScenarioFile, SyntaxErrorAndMissingFileAreReported) {
  const auto syntax = load_scenario(write_temp("syntax.toml", "[scenario\nname = 1\n"));
  ASSERT_FALSE(syntax.ok());
  EXPECT_EQ(syntax.error().line, 1U);
  const auto missing = load_scenario("/nonexistent/flyshift.toml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message().find("/nonexistent/flyshift.toml"), std::string::npos);
}

TEST(ScenarioFile, ParametersOverrideAndUnknownOnesAreRejected) {
  const auto good = load_scenario(
      write_temp("params.toml",
                 std::string(kHeader) + "[driver]\n[parameters]\n\"driveline.J_f_kg_m2\" = 0.8\n"));
  ASSERT_TRUE(good.ok()) << good.error().message();
  const auto configuration = build_configuration(good.value());
  ASSERT_TRUE(configuration.ok());
  EXPECT_EQ(configuration.value().driveline.J_f_kg_m2, 0.8);
  const auto bad = load_scenario(
      write_temp("params_bad.toml",
                 std::string(kHeader) + "[driver]\n[parameters]\n\"driveline.J_x\" = 0.8\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().key, "parameters.driveline.J_x");
  EXPECT_EQ(bad.error().line, 9U);
}

TEST(InputsCsv, ParsesAndInterpolates) {
  const auto rows = load_inputs_csv(
      write_temp("ok.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,0.0,400,1\n1.0,1.0,0,2\n"));
  ASSERT_TRUE(rows.ok()) << rows.error().message();
  InputSchedule schedule(rows.value());
  const model::PlantInputs mid = schedule.at(0.25);
  EXPECT_DOUBLE_EQ(mid.tvo, 0.25);
  EXPECT_DOUBLE_EQ(mid.clutch_capacity_command_nm, 300.0);
  EXPECT_EQ(mid.gear_command, 1);  // the gear is a step, not interpolated
  EXPECT_EQ(schedule.at(1.0).gear_command, 2);
  EXPECT_DOUBLE_EQ(schedule.at(5.0).tvo, 1.0);  // held after the last row
}

TEST(InputsCsv, BadRowsAreLocated) {
  const auto backwards = load_inputs_csv(
      write_temp("back.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,0,400,1\n2,0,400,1\n1,0,400,1\n"));
  ASSERT_FALSE(backwards.ok());
  EXPECT_EQ(backwards.error().line, 4U);
  EXPECT_EQ(backwards.error().key, "t_s");
  const auto garbage =
      load_inputs_csv(write_temp("garbage.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,x,400,1\n"));
  ASSERT_FALSE(garbage.ok());
  EXPECT_EQ(garbage.error().line, 2U);
  EXPECT_EQ(garbage.error().column, 2U);
  const auto short_row =
      load_inputs_csv(write_temp("short.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,0,400\n"));
  ASSERT_FALSE(short_row.ok());
  EXPECT_NE(short_row.error().reason.find("expected 4 fields"), std::string::npos);
  const auto no_gear =
      load_inputs_csv(write_temp("nogear.csv", "t_s,tvo,clutch_capacity_nm\n0,0,400\n"));
  ASSERT_FALSE(no_gear.ok());
  EXPECT_EQ(no_gear.error().key, "gear");
  const auto empty = load_inputs_csv(write_temp("empty.csv", ""));
  ASSERT_FALSE(empty.ok());
  const auto negative =
      load_inputs_csv(write_temp("neg.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,0,-1,1\n"));
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().key, "clutch_capacity_nm");
  EXPECT_EQ(negative.error().line, 2U);
}

}  // namespace
}  // namespace flyshift::scenario
