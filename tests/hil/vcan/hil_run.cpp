#include "hil_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "vcan_environment.hpp"

namespace flyshift::hil_test {

using vcan_test::vcan0;

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "-" + info->name();
  std::replace(name.begin(), name.end(), '/', '-');
  return name;
}

HilRun::HilRun(const std::string& scenario, std::vector<std::string> options,
               const std::string& name)
    : scenario_(scenario),
      options_(std::move(options)),
      dir_(scratch_dir(name.empty() ? test_name() : name)) {
  EXPECT_FALSE(dir_.empty());
  std::vector<std::string> argv{kPlant, scenario_, "--write-calibration", path("calibration.toml")};
  argv.insert(argv.end(), options_.begin(), options_.end());
  const Output written = run(argv);
  EXPECT_EQ(written.status, 0) << written.text;
}

std::unique_ptr<Background> HilRun::start_tcu(std::vector<std::string> extra,
                                              bool event_log) const {
  std::vector<std::string> argv{kTcu, "--can", vcan0(), "--calibration", path("calibration.toml")};
  if (!event_log) argv.emplace_back("--quiet");
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto tcu = std::make_unique<Background>(argv);
  EXPECT_TRUE(tcu->wait_for("ready on", 60'000)) << tcu->output_so_far();
  return tcu;
}

Output HilRun::plant(std::vector<std::string> extra) const {
  std::vector<std::string> argv{kPlant, scenario_, "--can", vcan0()};
  argv.insert(argv.end(), options_.begin(), options_.end());
  argv.insert(argv.end(), extra.begin(), extra.end());
  return run(argv);
}

std::unique_ptr<Background> start_candump(const std::string& file, const std::string& interface) {
  auto candump = std::make_unique<Background>(
      std::vector<std::string>{"candump", "-L", "-d", "-r", "8388608", interface}, file);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const Output sent = run({"cansend", interface, "7F0#"});
    EXPECT_EQ(sent.status, 0) << sent.text;
    if (candump->wait_for("7F0#", 300)) return candump;
  }
  ADD_FAILURE() << "candump never printed a probe frame: " << candump->output_so_far();
  return candump;
}

std::vector<LoggedFrame> load(const std::string& path) {
  std::vector<std::string> errors;
  std::vector<LoggedFrame> log = read_candump(path, errors);
  EXPECT_TRUE(errors.empty()) << errors.front();
  EXPECT_FALSE(log.empty()) << path;
  return log;
}

}  // namespace flyshift::hil_test
