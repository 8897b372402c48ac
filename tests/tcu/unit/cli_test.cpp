// flyshift-tcu as a user runs it, without a CAN bus: bad arguments, a bad calibration file,
// an interface that is not there. Each gives one clear message and its exit status
// (2: the interface, 3: the calibration, 1: inconsistent options; CLI11's own otherwise).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/bad_input.hpp"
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

// The bad-input catalogue (issue 8): every kind of bad file and value a user can hand
// flyshift-tcu gives one message that names the file (and line) or the option, a non-zero
// exit and no crash, before any interface is opened. (An empty calibration file is not bad
// input: it is the default calibration, documented in the README.)
TEST_F(TcuCli, BadInputCatalogue) {
  const std::string shipped = test_support::read_file(FLYSHIFT_TCU_DEFAULT_CALIBRATION);
  ASSERT_GT(shipped.size(), 200U);
  struct BadCase {
    const char* what;
    std::string arguments;
    std::string named;  // what the message must name
    int exit_code;
  };
  const std::string no_interface = std::string(kNoInterface) + " ";
  const std::string missing = (dir_ / "absent.toml").string();
  const std::string garbage = write("garbage.toml", test_support::binary_garbage());
  const std::string wide = write("utf16.toml", test_support::utf16_le(shipped.substr(0, 400)));
  // Cut after the '=' of a key past the middle: a file cut at a line's end, or in a comment,
  // is a valid (shorter) calibration, and where the middle falls moves with every key added.
  const std::string truncated =
      write("truncated.toml", shipped.substr(0, shipped.find('=', shipped.size() / 2) + 1));
  const std::string huge = write("huge.toml", "upshift_rpm = 1e300\n");
  const std::string not_a_number = write("nan.toml", "mass_kg = nan\n");
  const std::string negative = write("negative.toml", "mass_kg = -1200.0\n");
  const std::vector<BadCase> cases{
      {"missing calibration", no_interface + "--calibration " + missing, missing + ":", 3},
      {"a directory", no_interface + "--calibration " + dir_.string(), dir_.string(), 3},
      {"binary garbage", no_interface + "--calibration " + garbage, garbage + ":1:", 3},
      {"UTF-16", no_interface + "--calibration " + wide, wide + ":1:", 3},
      {"truncated", no_interface + "--calibration " + truncated, truncated + ":", 3},
      {"absurd number", no_interface + "--calibration " + huge, huge + ":1:", 3},
      {"not a number", no_interface + "--calibration " + not_a_number, not_a_number + ":1:", 3},
      {"negative mass", no_interface + "--calibration " + negative, negative + ":1:", 3},
      {"unknown option", no_interface + "--frobnicate", "--frobnicate", -2},
      {"rate not a number", no_interface + "--rate-hz 1e300", "--rate-hz", -2},
      {"negative duration", no_interface + "--duration -5", "--duration", -2},
      {"absurd priority", no_interface + "--rt-priority 99999", "--rt-priority", -2},
      {"lockstep timeout not a number", no_interface + "--lockstep --lockstep-timeout soon",
       "--lockstep-timeout", -2},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    const CommandResult r = run(c.arguments);
    // -2: CLI11's own exit code for a bad option, whatever it is, but never 0 or a crash.
    if (c.exit_code >= 0) {
      EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
    } else {
      EXPECT_GT(r.exit_code, 0) << r.output;
    }
    EXPECT_NE(r.exit_code, -1) << "killed by a signal:\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.named)) << r.output;
    // One message, not a cascade (CLI11 adds one line pointing at --help).
    EXPECT_LE(std::count(r.output.begin(), r.output.end(), '\n'), 2) << r.output;
    EXPECT_FALSE(contains(r.output, "fsnone0")) << "the interface was tried:\n" << r.output;
  }
}

}  // namespace
}  // namespace flyshift
