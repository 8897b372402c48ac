// What every HIL test on vcan shares: the programs under test, the scenarios, a test's
// directory with the calibration flyshift-tcu gets (HilRun), candump on the bus, and the
// candump -L logs read back.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hil_processes.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hil_test {

inline const std::string kPlant = FLYSHIFT_HIL_PLANT;
inline const std::string kTcu = FLYSHIFT_HIL_TCU;
inline const std::string kSim = FLYSHIFT_HIL_SIM;
inline const std::string kUpshift = std::string(FLYSHIFT_HIL_SCENARIOS) + "/upshift.toml";
inline const std::string kShort = std::string(FLYSHIFT_HIL_DATA) + "/upshift_short.toml";
inline constexpr std::int64_t kStepNs = 1'000'000;

// "Suite-Case" of the running test, '/' replaced (a directory name).
[[nodiscard]] std::string test_name();

// A test's directory, the calibration file for its scenario and its TCU.
class HilRun {
 public:
  // `options`: scenario overrides (--strategy S) for the calibration and every plant run.
  // `name`: the directory's name (default: the test's).
  explicit HilRun(const std::string& scenario, std::vector<std::string> options = {},
                  const std::string& name = {});

  [[nodiscard]] std::string path(const std::string& file) const { return dir_ + "/" + file; }
  [[nodiscard]] const std::string& scenario() const { return scenario_; }

  // flyshift-tcu on the bus, ready; --quiet unless `event_log` (its line per change of mode,
  // fault, gear or bus state).
  [[nodiscard]] std::unique_ptr<Background> start_tcu(std::vector<std::string> extra = {},
                                                      bool event_log = false) const;
  [[nodiscard]] Output plant(std::vector<std::string> extra) const;

 private:
  std::string scenario_;
  std::vector<std::string> options_;
  std::string dir_;
};

// candump -L of the bus (`interface`, vcan0() by default) into a file, listening before it
// returns; with a receive buffer of 8 MB, and DROPCOUNT lines should it lose frames all the same.
[[nodiscard]] std::unique_ptr<Background> start_candump(
    const std::string& file, const std::string& interface = vcan_test::vcan0());

// A candump -L log; a malformed line or an empty log fails the test.
[[nodiscard]] std::vector<LoggedFrame> load(const std::string& path);

}  // namespace flyshift::hil_test
