// flyshift-sim as a user runs it: bad input gives one located message, a non-zero exit,
// no partial CSV, and an earlier output file survives.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/run_command.hpp"

namespace flyshift {
namespace {

namespace fs = std::filesystem;

using test_support::CommandResult;

CommandResult run(const std::string& arguments) {
  return test_support::run_command(FLYSHIFT_SIM_EXE, arguments);
}

class SimCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("flyshift-sim-cli-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }
  [[nodiscard]] std::size_t files_in_dir() const {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

const char* kGood = R"([scenario]
name = "cli"
config = "fat"
v0_kmh = 30.0
gear0 = 2
t_end_s = 0.5

[[inputs]]
t_s = 0.0
tvo = 0.4
clutch_capacity_nm = 400
gear = 2
)";

TEST_F(SimCli, GoodScenarioWritesCsvWithTheDocumentedColumns) {
  const std::string scenario = write("good.toml", kGood);
  const std::string out = (dir_ / "out.csv").string();
  const CommandResult r = run("open-loop " + scenario + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream csv(out);
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(
      header.rfind("t_s,w_e_rad_s,w_p_rad_s,w_l_rad_s,w_f_rad_s,v_kmh,a_m_s2,gear,clutch_state,"
                   "T_e_nm,T_cl_nm,T_l_nm,E_f_j",
                   0),
      0U)
      << header;
  int rows = 0;
  for (std::string line; std::getline(csv, line);)
    ++rows;
  EXPECT_EQ(rows, 501);           // t = 0 and every millisecond to 0.5 s
  EXPECT_EQ(files_in_dir(), 2U);  // scenario and output: no temporary left
}

struct BadCase {
  const char* name;
  std::string text;
  std::string expected;  // in the message
};

TEST_F(SimCli, BadScenariosAreLocatedAndLeaveNoOutput) {
  const std::string base = kGood;
  const BadCase cases[] = {
      {"missing", "[scenario]\nname = \"x\"\nconfig = \"fat\"\ngear0 = 1\nt_end_s = 1.0\n",
       "missing.toml:1: 'scenario.v0_kmh': required key is missing"},
      {"unknown", base + "colour = \"red\"\n", "unknown.toml:13:10: 'inputs.colour': unknown key"},
      {"backwards",
       base + "[[inputs]]\nt_s = 0.2\ntvo = 0.4\nclutch_capacity_nm = 400\ngear = 2\n"
              "[[inputs]]\nt_s = 0.1\ntvo = 0.4\nclutch_capacity_nm = 400\ngear = 2\n",
       "backwards.toml:18: 't_s': time does not increase"},
      {"gear", base + "[[inputs]]\nt_s = 0.2\ntvo = 0.4\nclutch_capacity_nm = 400\ngear = 9\n",
       "gear.toml:17:8: 'inputs.gear': value 9 out of range [0, 5]"},
      {"capacity", base + "[[inputs]]\nt_s = 0.2\ntvo = 0.4\nclutch_capacity_nm = -1\ngear = 2\n",
       "capacity.toml:16:22: 'inputs.clutch_capacity_nm': value -1 out of range"},
      {"config",
       std::string(
           "[scenario]\nname = \"x\"\nconfig = \"cvt\"\nv0_kmh = 1\ngear0 = 1\nt_end_s = 1\n"),
       "config.toml:3:10: 'scenario.config': 'cvt' is not fat or mt"},
      {"binary",
       std::string("\x7f"
                   "ELF\x01\x02\x00\x00garbage",
                   15),
       "binary.toml:1"},
      {"empty", "", "empty.toml:1: 'scenario': a [scenario] table is required"},
  };
  for (const BadCase& c : cases) {
    const std::string scenario = write(std::string(c.name) + ".toml", c.text);
    const std::string fresh = (dir_ / (std::string(c.name) + ".csv")).string();
    const CommandResult r = run("open-loop " + scenario + " --out " + fresh);
    EXPECT_NE(r.exit_code, 0) << c.name;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find("error"), std::string::npos) << c.name;
    EXPECT_FALSE(fs::exists(fresh)) << c.name;
    // An earlier output of the same name survives the failed run unchanged.
    const std::string earlier = write(std::string(c.name) + "-earlier.csv", "earlier results\n");
    EXPECT_NE(run("open-loop " + scenario + " --out " + earlier).exit_code, 0) << c.name;
    std::ifstream previous(earlier);
    std::stringstream content;
    content << previous.rdbuf();
    EXPECT_EQ(content.str(), "earlier results\n") << c.name;
  }
  // Only the scenario files and the earlier outputs remain: no partial or temporary output.
  EXPECT_EQ(files_in_dir(), 2 * std::size(cases));
}

TEST_F(SimCli, FailedRunKeepsAnEarlierOutputFile) {
  const std::string out = write("previous.csv", "earlier results\n");
  const std::string inputs = write(
      "inputs.csv", "t_s,tvo,clutch_capacity_nm,gear\n0,0.5,400,2\n0.5,0.5,400,2\n0.4,0.5,400,2\n");
  const CommandResult r =
      run("open-loop " + write("good.toml", kGood) + " --inputs " + inputs + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("inputs.csv:4: 't_s': time does not increase"), std::string::npos)
      << r.output;
  std::ifstream previous(out);
  std::stringstream content;
  content << previous.rdbuf();
  EXPECT_EQ(content.str(), "earlier results\n");
}

TEST_F(SimCli, BadCommandLinesAreRefusedClearly) {
  const std::string scenario = write("good.toml", kGood);
  const CommandResult unknown = run("open-loop " + scenario + " --frobnicate");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("frobnicate"), std::string::npos) << unknown.output;
  const CommandResult missing = run("open-loop /nonexistent/x.toml");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("/nonexistent/x.toml"), std::string::npos) << missing.output;
  const CommandResult slope = run("open-loop " + scenario + " --slope 5");
  EXPECT_NE(slope.exit_code, 0);
  EXPECT_NE(slope.output.find("--slope"), std::string::npos) << slope.output;
  const CommandResult config = run("open-loop " + scenario + " --config cvt");
  EXPECT_NE(config.exit_code, 0);
  const CommandResult none = run("");
  EXPECT_NE(none.exit_code, 0);
}

TEST_F(SimCli, FlagsOverrideTheScenario) {
  const std::string scenario = write("good.toml", kGood);
  const std::string out = (dir_ / "mt.csv").string();
  const CommandResult r = run(
      "open-loop " + scenario +
      " --config mt --v0-kmh 50 --gear0 3 --dt 0.0002 --t-end 0.2 --ideal-actuators --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(mt, ideal actuators)"), std::string::npos) << r.output;
  std::ifstream csv(out);
  std::string header;
  std::string first;
  std::getline(csv, header);
  std::getline(csv, first);
  // At t = 0: 50 km/h; the MT has no flywheel (w_f = 0); gear 3 engaged.
  std::stringstream fields(first);
  std::string field;
  std::vector<std::string> values;
  while (std::getline(fields, field, ','))
    values.push_back(field);
  ASSERT_GE(values.size(), 9U);
  EXPECT_EQ(values[4], "0");
  EXPECT_NEAR(std::stod(values[5]), 50.0, 1e-6);
  EXPECT_EQ(values[7], "3");
}

// --bound: the FAT's up shifts beside their optimal-control bound. The 1-2 of the gap-filling
// calibration within 8 s: its row, with the least energy for its gap below what it takes and
// its cost above the optimum's (a shift cannot beat its bound).
TEST_F(SimCli, BoundSetsEachUpShiftBesideTheOptimum) {
  const CommandResult r = run(std::string("closed-loop ") + FLYSHIFT_SCENARIO_DIR +
                              "/closed_loop/upshift_fill.toml --no-baseline --t-end 8 --bound");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto at = r.output.find("  1 -> 2  ", r.output.find("bound (optimal control"));
  ASSERT_NE(at, std::string::npos) << r.output;
  std::istringstream row(r.output.substr(at + 10));
  double least_kj = 0.0;
  double energy_over_pct = 0.0;
  double nearest_w_E = 0.0;
  double cost_over_pct = 0.0;
  row >> least_kj >> energy_over_pct >> nearest_w_E >> cost_over_pct;
  ASSERT_FALSE(row.fail()) << r.output.substr(at);
  EXPECT_GT(least_kj, 5.0);
  EXPECT_GT(energy_over_pct, 0.0);
  EXPECT_GT(nearest_w_E, 0.0);
  EXPECT_GT(cost_over_pct, 0.0);
  EXPECT_LT(cost_over_pct, 50.0);
}

}  // namespace
}  // namespace flyshift
