// flyshift-tcu as a user runs it, without a CAN bus: bad arguments, a bad calibration file,
// an interface that is not there. Each gives one clear message and its exit status
// (2: the interface, 3: the calibration, 1: inconsistent options; CLI11's own otherwise).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/run_command.hpp"

namespace flyshift {
namespace {

namespace fs = std::filesystem;

using test_support::CommandResult;

CommandResult run(const std::string& arguments) {
  return test_support::run_command(FLYSHIFT_TCU_EXE, arguments);
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class TcuCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("flyshift-tcu-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }
  fs::path dir_;
};

// An interface name no machine has (the calibration is read before the interface opens).
constexpr const char* kNoInterface = "--can fsnone0";

TEST_F(TcuCli, HelpListsTheOptions) {
  const CommandResult r = run("--help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* option : {"--can", "--calibration", "--lockstep", "--lockstep-timeout",
                             "--rate-hz", "--duration", "--rt-priority", "--quiet"}) {
    EXPECT_TRUE(contains(r.output, option)) << option << "\n" << r.output;
  }
}

TEST_F(TcuCli, TheInterfaceIsRequired) {
  const CommandResult r = run("--lockstep");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--can is required")) << r.output;
}

TEST_F(TcuCli, UnknownOptionsAndBadValuesAreRefused) {
  CommandResult r = run("--can vcan0 --speed 3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--speed")) << r.output;

  r = run("--can vcan0 --rate-hz 20");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--rate-hz")) << r.output;

  r = run("--can vcan0 --rate-hz fast");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--rate-hz")) << r.output;

  r = run("--can vcan0 --duration 0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--duration")) << r.output;

  r = run("--can vcan0 --rt-priority 120");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "--rt-priority")) << r.output;
}

TEST_F(TcuCli, RealTimeOptionsDoNotGoWithLockstep) {
  CommandResult r = run("--can vcan0 --lockstep --rate-hz 1000");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "excludes")) << r.output;

  r = run("--can vcan0 --lockstep-timeout 2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.output, "requires --lockstep")) << r.output;
}

TEST_F(TcuCli, ARateOtherThanTheCalibrationsStepIsRefused) {
  const CommandResult r = run(std::string(kNoInterface) + " --rate-hz 500");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output,
                       "flyshift-tcu: error: --rate-hz 500 is a 2 ms step, the "
                       "calibration's step_s is 0.001 s"))
      << r.output;
  // Agreeing with the calibration, the rate is accepted (and the interface is next).
  const std::string calibration = write("slow.toml", "step_s = 0.002\n");
  const CommandResult agreed =
      run(std::string(kNoInterface) + " --rate-hz 500 --calibration " + calibration);
  EXPECT_EQ(agreed.exit_code, 2) << agreed.output;
}

TEST_F(TcuCli, ABadCalibrationFileIsLocatedAndExitsWithThree) {
  const std::string path = write("bad.toml", "mass_kg = 1200\nJ_f_kg_m2 = \"half\"\n");
  const CommandResult r = run(std::string(kNoInterface) + " --calibration " + path);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_EQ(r.output, "flyshift-tcu: error: " + path +
                          ":2:13: 'J_f_kg_m2': expected a number, not a string\n");
}

TEST_F(TcuCli, TheTcusOwnCalibrationCheckExitsWithThree) {
  const std::string path = write("inconsistent.toml", "upshift_rpm = 2000\ndownshift_rpm = 2500\n");
  const CommandResult r = run(std::string(kNoInterface) + " --calibration " + path);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_TRUE(contains(r.output, path + ":2:1: 'downshift_rpm': rejected by the TCU's calibration "
                                        "check"))
      << r.output;
}

TEST_F(TcuCli, AMissingCalibrationFileExitsWithThree) {
  const std::string path = (dir_ / "absent.toml").string();
  const CommandResult r = run(std::string(kNoInterface) + " --calibration " + path);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_EQ(r.output, "flyshift-tcu: error: " + path +
                          ": cannot read the file (No such file or directory)\n");
}

TEST_F(TcuCli, TheShippedCalibrationIsAccepted) {
  const CommandResult r =
      run(std::string(kNoInterface) + " --calibration " + FLYSHIFT_TCU_DEFAULT_CALIBRATION);
  EXPECT_EQ(r.exit_code, 2) << r.output;  // the calibration passes; the interface is missing
}

TEST_F(TcuCli, PrintCalibrationGivesAFileThatReadsBackTheSame) {
  const std::string given = write("given.toml", "mass_kg = 1300\nstrategy = \"comfort\"\n");
  const CommandResult printed = run("--print-calibration --calibration " + given);
  ASSERT_EQ(printed.exit_code, 0) << printed.output;
  EXPECT_TRUE(contains(printed.output, "\nmass_kg = 1300.0  # kg")) << printed.output;
  EXPECT_TRUE(contains(printed.output, "\nstrategy = \"comfort\"\n")) << printed.output;
  EXPECT_TRUE(contains(printed.output, "\nJ_f_kg_m2 = 0.5  # kg m^2")) << printed.output;
  const std::string complete = write("complete.toml", printed.output);
  const CommandResult again = run("--print-calibration --calibration " + complete);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(again.output, printed.output);
}

TEST_F(TcuCli, AMissingInterfaceIsAClearErrorWithTwo) {
  const CommandResult r = run(kNoInterface);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // A kernel with SocketCAN says the interface is not there; one without (this machine,
  // outside UML) says that first. Both name the interface. (tests/tcu/vcan checks the
  // missing and the down interface where SocketCAN exists.)
  EXPECT_TRUE(contains(r.output, "flyshift-tcu: error: fsnone0: no such CAN interface") ||
              contains(r.output, "flyshift-tcu: error: fsnone0: this kernel has no SocketCAN"))
      << r.output;
}

TEST_F(TcuCli, ABadInterfaceNameIsAClearErrorWithTwo) {
  const CommandResult r = run("--can an-interface-name-too-long");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "bad interface name")) << r.output;
}

}  // namespace
}  // namespace flyshift
