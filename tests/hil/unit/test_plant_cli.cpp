// flyshift-plant's command line on the host (no CAN needed): the calibration it writes for
// flyshift-tcu is SIL's to the last bit, and bad input is a located error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "child_process.hpp"
#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"
#include "support/bad_input.hpp"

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

// The bad-input catalogue (issue 8): every kind of bad scenario file and option value gives
// one message naming the file (and line) or the option, a non-zero exit and no crash, and
// leaves what the run would write - the candump recording, the CSV, the calibration file -
// as it was: an earlier output is not destroyed and no partial one is left.
TEST(PlantCli, BadInputCatalogue) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("flyshift-plant-bad-input-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto write = [&dir](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return (dir / name).string();
  };

  const std::string up = kScenarios + "/closed_loop/upshift.toml";
  const std::string scenario = test_support::read_file(up);
  ASSERT_GT(scenario.size(), 200U);
  const std::string missing = (dir / "absent.toml").string();
  const std::string empty = write("empty.toml", "");
  const std::string garbage = write("garbage.toml", test_support::binary_garbage());
  const std::string wide = write("utf16.toml", test_support::utf16_le(scenario.substr(0, 400)));
  const std::string truncated = write("truncated.toml", scenario.substr(0, scenario.size() / 3));
  std::string absurd = scenario;
  const std::size_t v0 = absurd.find("v0_kmh = 10.0");
  ASSERT_NE(v0, std::string::npos);
  absurd.replace(v0, 13, "v0_kmh = 1e300");
  const std::string huge = write("huge.toml", absurd);
  const std::string record = write("earlier.log", "(0.000000) vcan0 123#00\n");
  const std::string csv = write("earlier.csv", "t_s\n0\n");
  const std::string calibration = write("earlier-calibration.toml", "mass_kg = 1300.0\n");
  const std::vector<std::string> outputs{"--record", record, "--out", csv};

  struct BadCase {
    const char* what;
    std::vector<std::string> arguments;
    std::string named;  // what the message must name
  };
  const std::vector<BadCase> cases{
      {"missing scenario", {missing, "--can", "vcan0"}, missing},
      {"a directory", {dir.string(), "--can", "vcan0"}, dir.string()},
      {"empty scenario", {empty, "--can", "vcan0"}, empty},
      {"binary garbage", {garbage, "--can", "vcan0"}, garbage},
      {"UTF-16", {wide, "--can", "vcan0"}, wide},
      {"truncated", {truncated, "--can", "vcan0"}, truncated},
      {"absurd number", {huge, "--can", "vcan0"}, huge + ":7:"},
      {"unknown option", {up, "--can", "vcan0", "--frobnicate"}, "--frobnicate"},
      {"absurd --t-end", {up, "--can", "vcan0", "--t-end", "1e300"}, "--t-end"},
      {"--slope not a number", {up, "--can", "vcan0", "--slope", "steep"}, "--slope"},
      {"negative --step-ms", {up, "--can", "vcan0", "--step-ms", "-1"}, "--step-ms"},
      {"--tick-timeout-ms not a number",
       {up, "--can", "vcan0", "--lockstep", "--tick-timeout-ms", "soon"},
       "--tick-timeout-ms"},
      {"calibration from a garbage scenario",
       {garbage, "--write-calibration", calibration},
       garbage},
      {"calibration from a truncated scenario",
       {truncated, "--write-calibration", calibration},
       truncated},
  };
  const std::set<fs::path> before{fs::directory_iterator(dir), fs::directory_iterator()};
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    std::vector<std::string> argv{kPlant};
    argv.insert(argv.end(), c.arguments.begin(), c.arguments.end());
    const bool writes_calibration =
        std::find(argv.begin(), argv.end(), "--write-calibration") != argv.end();
    if (!writes_calibration) argv.insert(argv.end(), outputs.begin(), outputs.end());
    const Result r = run(argv);
    EXPECT_GT(r.status, 0) << "a non-zero exit, not a crash (-1):\n" << r.output;
    EXPECT_NE(r.output.find(c.named), std::string::npos) << r.output;
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 3) << r.output;
    EXPECT_EQ(test_support::read_file(record), "(0.000000) vcan0 123#00\n");
    EXPECT_EQ(test_support::read_file(csv), "t_s\n0\n");
    EXPECT_EQ(test_support::read_file(calibration), "mass_kg = 1300.0\n");
    const std::set<fs::path> after{fs::directory_iterator(dir), fs::directory_iterator()};
    EXPECT_EQ(after, before) << "a file was left behind or removed";
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace flyshift::plant::hil
