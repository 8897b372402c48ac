// flyshift-plant's command line on the host (no CAN needed): the calibration it writes for
// flyshift-tcu is SIL's to the last bit, and bad input is a located error.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <variant>

#include "child_process.hpp"
#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"

namespace flyshift::plant::hil {
namespace {

const std::string kPlant = FLYSHIFT_PLANT_EXE;
const std::string kScenarios = FLYSHIFT_SCENARIO_DIR;

struct Result {
  int status = -1;
  std::string output;
};
Result run(const std::vector<std::string>& argv) {
  Result r;
  r.status = vcan_test::run_command(argv, r.output);
  return r;
}

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

firmware::Calibration<double> sil_calibration(const std::string& file) {
  auto loaded = scenario::load_scenario(file);
  EXPECT_TRUE(loaded.ok()) << loaded.error().message();
  auto configuration = scenario::build_configuration(loaded.value());
  EXPECT_TRUE(configuration.ok());
  auto calibration = sim::build_calibration(loaded.value(), configuration.value(), false);
  EXPECT_TRUE(calibration.ok());
  return calibration.value();
}

TEST(PlantCli, TheCalibrationItWritesIsSilsBitForBit) {
  for (const char* name : {"closed_loop/upshift.toml", "closed_loop/downshift.toml"}) {
    const std::string scenario = kScenarios + "/" + name;
    const std::string path = ::testing::TempDir() + "/hil-calibration.toml";
    const Result written = run({kPlant, scenario, "--write-calibration", path});
    ASSERT_EQ(written.status, 0) << written.output;
    const tcu_linux::CalibrationResult loaded = tcu_linux::load_calibration_file(path);
    if (const auto* error = std::get_if<tcu_linux::CalibrationFileError>(&loaded)) {
      FAIL() << error->message();
    }
    const firmware::Calibration<double>& back =
        std::get<tcu_linux::LoadedCalibration>(loaded).calibration;
    const firmware::Calibration<double> sil = sil_calibration(scenario);
    for (const auto& parameter : firmware::kCalibrationParameters<double>) {
      EXPECT_TRUE(same_bits(back.*parameter.member, sil.*parameter.member))
          << name << ": " << parameter.name << " " << back.*parameter.member << " vs "
          << sil.*parameter.member;
    }
    EXPECT_EQ(back.strategy, sil.strategy);
    EXPECT_EQ(back.schedule_mode, sil.schedule_mode);
    EXPECT_EQ(back.max_auto_gear, sil.max_auto_gear);
    EXPECT_EQ(back.has_planetary, sil.has_planetary);
    EXPECT_TRUE(same_bits(back.gear_ratios, sil.gear_ratios));
    EXPECT_TRUE(same_bits(back.upshift_kmh, sil.upshift_kmh));
    EXPECT_TRUE(same_bits(back.downshift_kmh, sil.downshift_kmh));
    EXPECT_TRUE(same_bits(back.clutch_curve_capacity_nm, sil.clutch_curve_capacity_nm));
  }
}

TEST(PlantCli, ABadFaultSpecIsLocated) {
  const Result r =
      run({kPlant, kScenarios + "/closed_loop/upshift.toml", "--can", "vcan0", "--fault",
           "drop:ECU_EngineData@5.6", "--fault", "delay:SPD_OutputSpeed:20@3"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("flyshift-plant: error: --fault 'delay:SPD_OutputSpeed:20@3': column "
                          "25: missing unit: write the delay as Nms\n"
                          "    delay:SPD_OutputSpeed:20@3\n"
                          "                            ^"),
            std::string::npos)
      << r.output;
}

TEST(PlantCli, OtherBadInput) {
  const std::string up = kScenarios + "/closed_loop/upshift.toml";
  Result r = run({kPlant, up});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--can IFACE is required"), std::string::npos) << r.output;

  r = run({kPlant, up, "--can", "nosuchcan7"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("flyshift-plant: error: nosuchcan7"), std::string::npos) << r.output;

  r = run({kPlant, kScenarios + "/upshift_mt.toml", "--can", "vcan0"});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("the HIL plant runs the FAT car"), std::string::npos) << r.output;

  r = run({kPlant, up, "--can", "vcan0", "--strategy", "fastest"});
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--strategy"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace flyshift::plant::hil
