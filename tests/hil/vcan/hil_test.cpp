// HIL on vcan: flyshift-tcu and flyshift-plant as two processes talking only through the
// kernel's SocketCAN, compared with in-process SIL (flyshift-sim closed-loop), with
// python-can and can-utils' candump on the same bus as independent participants.
//
// Each test case runs in its own User-Mode Linux here (tools/vcan/run-with-vcan), one CPU:
// every process of a test shares it, and a system call costs tens to hundreds of
// microseconds (more when the host is busy). The lockstep runs are deterministic however
// slow that makes them; the real-time ones check that the run had real time before they
// judge its figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "hil_processes.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hil_test {
namespace {

using vcan_test::vcan0;

const std::string kPlant = FLYSHIFT_HIL_PLANT;
const std::string kTcu = FLYSHIFT_HIL_TCU;
const std::string kSim = FLYSHIFT_HIL_SIM;
const std::string kUpshift = std::string(FLYSHIFT_HIL_SCENARIOS) + "/upshift.toml";
const std::string kShort = std::string(FLYSHIFT_HIL_DATA) + "/upshift_short.toml";
constexpr std::int64_t kStepNs = 1'000'000;

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "-" + info->name();
  std::replace(name.begin(), name.end(), '/', '-');
  return name;
}

// A test's directory, the calibration file for its scenario and its TCU.
class HilRun {
 public:
  // `options`: scenario overrides (--strategy S) for the calibration and every plant run.
  explicit HilRun(const std::string& scenario, std::vector<std::string> options = {})
      : scenario_(scenario), options_(std::move(options)), dir_(scratch_dir(test_name())) {
    EXPECT_FALSE(dir_.empty());
    std::vector<std::string> argv{kPlant, scenario_, "--write-calibration",
                                  path("calibration.toml")};
    argv.insert(argv.end(), options_.begin(), options_.end());
    const Output written = run(argv);
    EXPECT_EQ(written.status, 0) << written.text;
  }

  [[nodiscard]] std::string path(const std::string& file) const { return dir_ + "/" + file; }
  [[nodiscard]] const std::string& scenario() const { return scenario_; }

  // flyshift-tcu on the bus, ready.
  [[nodiscard]] std::unique_ptr<Background> start_tcu(std::vector<std::string> extra = {}) const {
    std::vector<std::string> argv{
        kTcu, "--can", vcan0(), "--calibration", path("calibration.toml"), "--quiet"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto tcu = std::make_unique<Background>(argv);
    EXPECT_TRUE(tcu->wait_for("ready on", 60'000)) << tcu->output_so_far();
    return tcu;
  }

  [[nodiscard]] Output plant(std::vector<std::string> extra) const {
    std::vector<std::string> argv{kPlant, scenario_, "--can", vcan0()};
    argv.insert(argv.end(), options_.begin(), options_.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run(argv);
  }

 private:
  std::string scenario_;
  std::vector<std::string> options_;
  std::string dir_;
};

// candump -L of the bus into a file, listening before it returns; with a receive buffer of
// 8 MB, and DROPCOUNT lines should it lose frames all the same.
std::unique_ptr<Background> start_candump(const std::string& file) {
  auto candump = std::make_unique<Background>(
      std::vector<std::string>{"candump", "-L", "-d", "-r", "8388608", vcan0()}, file);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const Output sent = run({"cansend", vcan0(), "7F0#"});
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

// ---- Lockstep: SIL's TCU frames, bit for bit ------------------------------------------

// The up-shift test through its first shift (1 -> 2 from 5.5 s, about 1.9 s long): the
// whole scenario would take minutes of UML time in lockstep.
TEST(Lockstep, TcuFramesAreSilsBitForBit) {
  HilRun hil(kUpshift);
  const std::string t_end = "7.6";
  const Output sil = run({kSim, "closed-loop", kUpshift, "--no-baseline", "--t-end", t_end,
                          "--candump", hil.path("sil.log"), "--out", hil.path("sil.csv")});
  ASSERT_EQ(sil.status, 0) << sil.text;

  auto tcu = hil.start_tcu({"--lockstep"});
  const Output plant = hil.plant({"--lockstep", "--t-end", t_end, "--record", hil.path("hil.log"),
                                  "--out", hil.path("hil.csv")});
  const Output tcu_out = tcu->stop();
  ASSERT_EQ(plant.status, 0) << plant.text;
  EXPECT_EQ(tcu_out.status, 0) << tcu_out.text;
  EXPECT_NE(tcu_out.text.find("heap allocations      : 0 while stepping"), std::string::npos)
      << tcu_out.text;

  const auto sil_steps = steps_by_timestamp(load(hil.path("sil.log")), kStepNs);
  const std::vector<LoggedFrame> hil_log = load(hil.path("hil.log"));
  const auto hil_steps = steps_by_tick(hil_log);
  ASSERT_EQ(hil_steps.size(), 7600U) << "a tick for every step";
  ASSERT_EQ(hil_steps.rbegin()->first, 7599);
  std::size_t tcu_frames = 0;
  const std::vector<hal::CanFrame> none;
  for (const auto& [step, hil_frames] : hil_steps) {
    const auto found = sil_steps.find(step);
    const std::vector<hal::CanFrame>& sil_frames = found == sil_steps.end() ? none : found->second;
    std::vector<std::string> a;
    std::vector<std::string> b;
    for (const hal::CanFrame& f : sil_frames)
      if (is_tcu_id(f.id)) a.push_back(frame_text(f));
    for (const hal::CanFrame& f : hil_frames)
      if (is_tcu_id(f.id)) b.push_back(frame_text(f));
    ASSERT_EQ(a, b) << "TCU frames of step " << step << " differ";
    tcu_frames += a.size();
    // The vehicle frames too: the same plant got the same commands.
    ASSERT_EQ(sil_frames.size(), hil_frames.size()) << "step " << step;
    for (std::size_t i = 0; i < sil_frames.size(); ++i)
      ASSERT_TRUE(sil_frames[i].same_content(hil_frames[i])) << "step " << step << " frame " << i;
  }
  EXPECT_GT(tcu_frames, 6000U);
  // The log's timestamps are the simulated time of the step.
  for (const LoggedFrame& f : hil_log)
    ASSERT_EQ(f.timestamp_ns % kStepNs, 0) << frame_text(f.frame);
  // The same plant, the same commands: the same manoeuvre summary, to the printed digit.
  EXPECT_EQ(summary_lines(plant.text), summary_lines(sil.text)) << plant.text << sil.text;
  EXPECT_EQ(report_figures(plant.text).shifts.size(), 1U) << plant.text;
  EXPECT_EQ(report_figures(plant.text).violations, 0U) << plant.text;

  // The trajectory: the same header, and the plant's columns identical row by row.
  std::ifstream sil_csv(hil.path("sil.csv"));
  std::ifstream hil_csv(hil.path("hil.csv"));
  std::string sil_line;
  std::string hil_line;
  std::size_t rows = 0;
  while (std::getline(sil_csv, sil_line)) {
    ASSERT_TRUE(std::getline(hil_csv, hil_line)) << "HIL trajectory ends at row " << rows;
    if (rows == 0) {
      EXPECT_EQ(sil_line, hil_line);
    } else {
      // Columns 1..20 are the plant's; the TCU's (from its frames in HIL) are quantised.
      std::size_t cut = 0;
      for (int comma = 0; comma < 20 && cut != std::string::npos; ++comma)
        cut = sil_line.find(',', cut + 1);
      ASSERT_EQ(sil_line.substr(0, cut), hil_line.substr(0, cut)) << "row " << rows;
    }
    ++rows;
  }
  EXPECT_GT(rows, 100U);
}

// ---- Lockstep: a TCU that stops answering ---------------------------------------------

TEST(Lockstep, ATimeoutNamesTheTcuMessagesThatDidNotCome) {
  HilRun hil(kShort);
  {
    const Output alone = hil.plant({"--lockstep", "--tick-timeout-ms", "300"});
    EXPECT_EQ(alone.status, 2) << alone.text;
    EXPECT_NE(alone.text.find("no HIL_TickAck for step 0"), std::string::npos) << alone.text;
    EXPECT_NE(alone.text.find("no TCU frame ever came"), std::string::npos) << alone.text;
  }
  // The TCU stops after 0.3 s of simulated time: the next step gets no answer, and the
  // report says when the TCU last spoke and which of its messages were due.
  auto tcu = hil.start_tcu({"--lockstep", "--duration", "0.3"});
  const Output plant = hil.plant({"--lockstep", "--tick-timeout-ms", "2000"});
  static_cast<void>(tcu->finish());
  EXPECT_EQ(plant.status, 2) << plant.text;
  EXPECT_NE(plant.text.find("no HIL_TickAck for step 3"), std::string::npos) << plant.text;
  EXPECT_NE(plant.text.find(") within 2000 ms; the TCU's last frame came in step 3"),
            std::string::npos)
      << plant.text;
  EXPECT_NE(plant.text.find("TCU frames of this step: none"), std::string::npos) << plant.text;
  // The report still comes, with what the TCU said until then.
  EXPECT_NE(plant.text.find("TCU status          : final mode Normal"), std::string::npos)
      << plant.text;
}

// The whole file (empty when it is not there yet). Through rdbuf(), not
// istreambuf_iterator: GCC 12 at -O3 reports a false -Wnull-dereference inside libstdc++'s
// streambuf for the iterator form.
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  if (in) text << in.rdbuf();
  return text.str();
}

// ---- SIGTERM: a clean end with a complete log ------------------------------------------

TEST(Lockstep, SigtermEndsTheRunWithTheReportAndACompleteLog) {
  HilRun hil(kUpshift);
  auto tcu = hil.start_tcu({"--lockstep"});
  Background plant({kPlant, hil.scenario(), "--can", vcan0(), "--lockstep", "--record",
                    hil.path("hil.log"), "--out", hil.path("hil.csv")});
  // Until the log has more than a flush's worth (100 steps) of frames.
  for (int i = 0; i < 600; ++i) {
    const std::string text = read_text(hil.path("hil.log"));
    if (std::count(text.begin(), text.end(), '\n') > 2000) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const Output out = plant.stop();
  static_cast<void>(tcu->stop());
  EXPECT_EQ(out.status, 130) << out.text;
  EXPECT_NE(out.text.find("interrupted         : stopped by a signal"), std::string::npos)
      << out.text;
  EXPECT_NE(out.text.find("safety invariants:"), std::string::npos) << out.text;
  // Every line complete: the last step's frames are all there, up to its ack.
  const std::string text = read_text(hil.path("hil.log"));
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const std::vector<LoggedFrame> frames = load(hil.path("hil.log"));
  EXPECT_EQ(frames.back().frame.id, 0x011U) << "the log ends with the last step's HIL_TickAck";
  std::ifstream csv(hil.path("hil.csv"));
  std::string header;
  EXPECT_TRUE(std::getline(csv, header)) << "the trajectory is committed on SIGTERM";
}

// ---- Fault injection: the TCU's reaction, from candump's recording ---------------------

struct Reaction {
  const char* spec;
  int mode;                // the least severe mode the TCU must report after the fault
  const char* fault_flag;  // a TCU_Faults flag it must set, or nullptr
  bool recovers;           // back to Normal by the end (the fault is transient)
  bool shift_completes;    // the 1 -> 2 shift still ends in gear 2
  bool candump;            // judged from candump's recording (else from the plant's)
  const char* t_end = "2";
  const char* strategy = "max_power";
};

void PrintTo(const Reaction& r, std::ostream* os) {
  *os << r.spec;
}

class FaultReaction : public ::testing::TestWithParam<Reaction> {};

// TCU_Status modes and TCU_Faults flags by step, from a lockstep log.
struct TcuTimeline {
  std::vector<std::pair<std::int64_t, int>> modes;  // step, TcuOperatingMode
  std::vector<std::pair<std::int64_t, can::TCU_Faults::Raw>> faults;
  std::vector<std::pair<std::int64_t, int>> gears;  // step, GearCurrent
  std::vector<std::int64_t> intervention_steps;     // TCU_EngineRequest with a request
};

TcuTimeline timeline_of(const std::map<std::int64_t, std::vector<hal::CanFrame>>& steps) {
  TcuTimeline t;
  for (const auto& [step, frames] : steps) {
    for (const hal::CanFrame& f : frames) {
      if (f.id == can::TCU_Status::kFrameId) {
        EXPECT_TRUE(can::TCU_Status::e2e_crc_ok(f.payload()));
        can::TCU_Status::Raw m{};
        EXPECT_TRUE(can::TCU_Status::unpack(f.payload(), m).frame_done());
        t.modes.emplace_back(step, m.TcuOperatingMode);
        t.gears.emplace_back(step, m.GearCurrent);
      } else if (f.id == can::TCU_Faults::kFrameId) {
        EXPECT_TRUE(can::TCU_Faults::e2e_crc_ok(f.payload()));
        can::TCU_Faults::Raw m{};
        EXPECT_TRUE(can::TCU_Faults::unpack(f.payload(), m).frame_done());
        t.faults.emplace_back(step, m);
      } else if (f.id == can::TCU_EngineRequest::kFrameId) {
        can::TCU_EngineRequest::Raw m{};
        EXPECT_TRUE(can::TCU_EngineRequest::unpack(f.payload(), m).frame_done());
        if (m.TorqueInterventionMode != 0) t.intervention_steps.push_back(step);
      }
    }
  }
  return t;
}

bool flag_set(const can::TCU_Faults::Raw& m, const std::string& name) {
  const std::vector<std::pair<const char*, std::uint8_t>> flags{
      {"FaultEcuComms", m.FaultEcuComms},         {"FaultClutchComms", m.FaultClutchComms},
      {"FaultGearComms", m.FaultGearComms},       {"FaultSpeedSensors", m.FaultSpeedSensors},
      {"FaultDriverComms", m.FaultDriverComms},   {"FaultClutchActuator", m.FaultClutchActuator},
      {"FaultGearActuator", m.FaultGearActuator}, {"FaultShiftTimeout", m.FaultShiftTimeout}};
  for (const auto& [flag, value] : flags)
    if (name == flag) return value != 0U;
  return false;
}

int severity(int mode) {
  return mode == 0 ? -1 : mode - 1;  // Normal 0, Degraded 1, LimpHome 2, SafeState 3
}

// The short up-shift (the 1 -> 2 shift from 1.0 s to 2.8 s), the fault at 1.5 s, mid-shift;
// 2 s in all unless the case needs longer. Message faults are found stale after three
// cycles, and the mode shows in the next TCU_Status (every 20 ms): expected within
// 3 cycles + 20 ms + 2 steps of the fault. Two of the cases are judged from what candump -L
// recorded, which must be the plant's own recording frame for frame.
TEST_P(FaultReaction, AsTheReadmesTableSays) {
  const Reaction& r = GetParam();
  HilRun hil(kShort, {"--strategy", r.strategy});
  std::unique_ptr<Background> candump;
  if (r.candump) candump = start_candump(hil.path("candump.log"));
  auto tcu = hil.start_tcu({"--lockstep"});
  const Output plant = hil.plant(
      {"--lockstep", "--t-end", r.t_end, "--fault", r.spec, "--record", hil.path("hil.log")});
  static_cast<void>(tcu->stop());
  // The safety invariants held throughout (the plant's exit status says so too).
  ASSERT_EQ(plant.status, 0) << plant.text;
  EXPECT_EQ(report_figures(plant.text).violations, 0U) << plant.text;

  const std::vector<LoggedFrame> own = load(hil.path("hil.log"));
  std::vector<LoggedFrame> recorded = own;
  if (r.candump) {
    // Under UML candump trails the run: let it write what its socket still holds.
    for (int i = 0; i < 1200 && candump->lines() < own.size(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    static_cast<void>(candump->stop());
    {
      std::ifstream file(hil.path("candump.log"));
      hal::CandumpReader reader(file);
      hal::CandumpRecord record;
      while (reader.next(record)) {
      }
      EXPECT_EQ(reader.dropped_frames(), 0U) << "candump lost frames (DROPCOUNT lines)";
    }
    recorded = load(hil.path("candump.log"));
    recorded.erase(std::remove_if(recorded.begin(), recorded.end(),
                                  [](const LoggedFrame& f) { return f.frame.id == 0x7F0; }),
                   recorded.end());
    ASSERT_EQ(recorded.size(), own.size());
    for (std::size_t i = 0; i < own.size(); ++i)
      ASSERT_TRUE(recorded[i].frame.same_content(own[i].frame))
          << "frame " << i << ": candump " << frame_text(recorded[i].frame) << ", plant "
          << frame_text(own[i].frame);
  }

  const TcuTimeline t = timeline_of(steps_by_tick(recorded));
  const std::int64_t fault_step = std::string(r.spec).find("@0") != std::string::npos ? 0 : 1500;
  const std::int64_t deadline = fault_step + 3 * 10 + 20 + 2;
  int worst_after = 1;
  std::int64_t reached_at = -1;
  for (const auto& [step, mode] : t.modes) {
    if (step < fault_step) {
      if (step > 100) {
        EXPECT_EQ(mode, 1) << "Normal before the fault, step " << step;
      }
      continue;
    }
    if (severity(mode) > severity(worst_after)) worst_after = mode;
    if (reached_at < 0 && severity(mode) >= severity(r.mode)) reached_at = step;
  }
  EXPECT_GE(severity(worst_after), severity(r.mode))
      << "worst mode after the fault " << worst_after;
  if (r.mode != 1) {
    EXPECT_GE(reached_at, fault_step);
    // Speed plausibility needs the stuck reading to drift away from the others first.
    if (std::string(r.spec).rfind("stuck-sensor", 0) != 0) {
      EXPECT_LE(reached_at, deadline);
    }
  } else {
    EXPECT_EQ(worst_after, 1) << "the TCU stays Normal";
  }
  if (r.fault_flag != nullptr) {
    bool seen = false;
    for (const auto& [step, m] : t.faults)
      seen = seen || (step >= fault_step && flag_set(m, r.fault_flag));
    EXPECT_TRUE(seen) << r.fault_flag << " never set\n" << plant.text;
  } else if (r.mode == 1) {
    for (const auto& [step, m] : t.faults)
      EXPECT_EQ(m.ActiveFaultCount, 0U) << "no fault at step " << step;
  }
  ASSERT_FALSE(t.modes.empty());
  if (r.recovers) {
    EXPECT_EQ(t.modes.back().second, 1) << "Normal again at the end";
  }
  if (r.shift_completes) {
    EXPECT_EQ(t.gears.back().second, 2) << "the shift ends in gear 2";
  }
  if (std::string(r.spec).rfind("ecu-ignores-torque", 0) == 0) {
    // The TCU asks, gets no acknowledgement within ack_timeout_s (60 ms) and shifts with
    // the clutch alone: its requests stop after the timeout.
    ASSERT_FALSE(t.intervention_steps.empty()) << plant.text;
    EXPECT_LE(t.intervention_steps.back() - t.intervention_steps.front(), 60 + 10 + 1);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lockstep, FaultReaction,
    ::testing::Values(
        Reaction{"drop:ECU_EngineData@1.5", 3, "FaultEcuComms", false, false, true},
        Reaction{"drop:ECU_EngineStatus@1.5", 2, "FaultEcuComms", false, false, false},
        Reaction{"drop:CLU_ClutchStatus@1.5", 3, "FaultClutchComms", false, false, false},
        Reaction{"drop:SPD_FlywheelSpeed@1.5", 2, "FaultSpeedSensors", false, false, false},
        Reaction{"drop:DRV_DriverControls@1.5", 2, "FaultDriverComms", false, false, false},
        Reaction{"corrupt-crc:GEA_GearStatus@1.5", 3, "FaultGearComms", false, false, true},
        Reaction{"freeze-counter:CLU_ClutchStatus@1.5", 3, "FaultClutchComms", false, false, false},
        // The delayed frames stop for 40 ms, then come again (old): LimpHome, then Normal.
        Reaction{"delay:SPD_OutputSpeed:40ms@1.5", 3, nullptr, true, false, false},
        Reaction{"stuck-clutch@1.5", 3, "FaultClutchActuator", false, false, false},
        // Found implausible once the stuck reading has drifted from the others (~0.6 s).
        Reaction{"stuck-sensor:output@1.5", 2, "FaultSpeedSensors", false, false, false, "3"},
        Reaction{"noisy-sensor:output:2rpm@0", 1, nullptr, true, true, false, "3"},
        // min_slip asks the ECU for torque during the shift (max_power up shifts do not).
        Reaction{"ecu-ignores-torque@0", 1, nullptr, true, true, false, "4", "min_slip"}),
    [](const ::testing::TestParamInfo<Reaction>& param) {
      std::string name = param.param.spec;
      for (char& c : name)
        if (std::isalnum(static_cast<unsigned char>(c)) == 0) c = '_';
      return name;
    });

// ---- python-can: a tester plays the driver ---------------------------------------------

// python-can and canmatrix (from can_dbc/flyshift.dbc) only: the tester sends
// DRV_DriverControls with the selector in Manual and, at 20 km/h, the up paddle; it decodes
// TCU_Status and waits for gear 2. The plant sends no driver controls (--external-driver).
// In lockstep: the tester's frames reach the TCU at its next tick, whatever the host does.
TEST(PythonCan, ADriverTestersPaddleShiftsTheTcu) {
  HilRun hil(kUpshift);
  Background tester({vcan_test::kSystemPython, FLYSHIFT_HIL_DRIVER_TESTER, vcan0(),
                     FLYSHIFT_HIL_DBC, "--paddle", "up", "--at-kmh", "20", "--timeout", "300"});
  ASSERT_TRUE(tester.wait_for("ready", 60'000)) << tester.output_so_far();
  auto tcu = hil.start_tcu({"--lockstep"});
  const Output plant = hil.plant({"--lockstep", "--t-end", "5.5", "--external-driver"});
  const Output python = tester.finish();
  static_cast<void>(tcu->stop());
  EXPECT_EQ(python.status, 0) << python.text;
  EXPECT_NE(python.text.find("paddle up in gear 1"), std::string::npos) << python.text;
  EXPECT_NE(python.text.find("shifted 1 -> 2"), std::string::npos) << python.text;
  ASSERT_EQ(plant.status, 0) << plant.text;
  const ReportFigures figures = report_figures(plant.text);
  ASSERT_FALSE(figures.shifts.empty()) << plant.text;
  EXPECT_EQ(figures.shifts.front().from, 1);
  EXPECT_EQ(figures.shifts.front().to, 2);
  // In Drive the rpm rule shifts at 5000 rpm (5.5 s); the paddle came at 20 km/h (~2 s).
  EXPECT_LT(figures.shifts.front().start_s, 4.0) << plant.text;
  EXPECT_NE(plant.text.find("from other nodes"), std::string::npos);
}

// ---- Real time --------------------------------------------------------------------------

struct Timing {
  long long plant_steps = 0;
  unsigned long long plant_skipped = 0;
  unsigned long long tcu_skipped = 0;
  unsigned long long tcu_steps = 0;
};

Timing timing_of(const std::string& plant, const std::string& tcu) {
  Timing t;
  const std::size_t at = plant.find("  plant               : ");
  if (at != std::string::npos)
    std::sscanf(plant.c_str() + at, "  plant               : %lld", &t.plant_steps);
  const std::size_t rt = plant.find("wake-ups later than a period (");
  if (rt != std::string::npos)
    std::sscanf(plant.c_str() + rt, "wake-ups later than a period (%llu", &t.plant_skipped);
  const std::size_t misses = tcu.find("deadline misses       : ");
  if (misses != std::string::npos) {
    unsigned long long m = 0;
    std::sscanf(tcu.c_str() + misses, "deadline misses       : %llu (%llu", &m, &t.tcu_skipped);
  }
  const std::size_t steps = tcu.find(" after ");
  if (steps != std::string::npos) std::sscanf(tcu.c_str() + steps, " after %llu", &t.tcu_steps);
  return t;
}

// The paper's up-shift test in real time against SIL, to 100 km/h (24 s). Under User-Mode
// Linux (one guest CPU) both processes step every 4 ms (tests/hil/data/upshift_4ms.toml, SIL
// at the same step), natively every 1 ms.
//
// Tolerance, and why. Real-time HIL differs from SIL in three ways: (1) transport: the
// plant applies a TCU command at its next step, after the TCU's step on its own clock (up to
// one step of phase between the two), so commands act one to two steps later than in SIL, and
// the TCU sees sensor frames up to a step older; (2) jitter: a late wake-up of either process
// shifts that by its lateness; (3) the two clocks drift apart by nothing measurable in 24 s.
// The shift schedule is an rpm threshold crossed at about 2000 rpm/s in first gear and
// 900 rpm/s in second: 8 ms move a shift's start by under 10 ms (allowed: 30 ms). A shift's phases
// are closed loops (slip, engine speed) whose timing a few ms of delay moves by a few ms each; the
// ~1.9-s shift lasts within 50 ms of SIL's. The acceleration between shifts is the same
// physics, so time 10 -> 100 km/h moves by the sum of the shifts' changes: 0.15 s (< 1 %
// of 22.9 s). Gears and the number of shifts must be the same.
//
// A run without real time is no test of that: when the plant or the TCU lost more than
// 0.5 % of its periods (a host too busy for UML), the test is skipped, loudly.
TEST(RealTime, UpShiftFiguresWithinToleranceOfSil) {
  const bool one_cpu = std::thread::hardware_concurrency() == 1;
  const std::string scenario =
      one_cpu ? std::string(FLYSHIFT_HIL_DATA) + "/upshift_4ms.toml" : kUpshift;
  const double periods = one_cpu ? 6000.0 : 24000.0;
  HilRun hil(scenario);
  const std::string t_end = "24";
  const Output sil = run({kSim, "closed-loop", scenario, "--no-baseline", "--t-end", t_end});
  ASSERT_EQ(sil.status, 0) << sil.text;
  // --rt-priority 0: SCHED_FIFO on UML's single CPU would starve the plant whenever the TCU
  // runs late.
  auto tcu = hil.start_tcu({"--rt-priority", "0"});
  const Output plant = hil.plant({"--t-end", t_end, "--record", hil.path("hil.log")});
  const Output tcu_out = tcu->stop();
  std::cout << plant.text << tcu_out.text;
  const Timing timing = timing_of(plant.text, tcu_out.text);
  const double plant_lost = static_cast<double>(timing.plant_skipped) / periods;
  const double tcu_lost = timing.tcu_steps == 0 ? 1.0
                                                : static_cast<double>(timing.tcu_skipped) /
                                                      static_cast<double>(timing.tcu_steps);
  if (plant_lost > 0.005 || tcu_lost > 0.005) {
    GTEST_SKIP() << "no real time here: the plant integrated " << timing.plant_skipped << " of "
                 << periods << " periods without frames, the TCU skipped " << timing.tcu_skipped
                 << " periods; the host is too busy for real time under User-Mode Linux";
  }
  EXPECT_EQ(plant.status, 0) << plant.text;
  const ReportFigures s = report_figures(sil.text);
  const ReportFigures h = report_figures(plant.text);
  ASSERT_TRUE(s.time_10_100_s.has_value()) << sil.text;
  ASSERT_TRUE(h.time_10_100_s.has_value()) << plant.text;
  EXPECT_NEAR(*h.time_10_100_s, *s.time_10_100_s, 0.15);
  ASSERT_EQ(h.shifts.size(), s.shifts.size()) << plant.text << sil.text;
  for (std::size_t i = 0; i < s.shifts.size(); ++i) {
    EXPECT_EQ(h.shifts[i].from, s.shifts[i].from);
    EXPECT_EQ(h.shifts[i].to, s.shifts[i].to);
    EXPECT_NEAR(h.shifts[i].start_s, s.shifts[i].start_s, 0.03) << "shift " << i;
    EXPECT_NEAR(h.shifts[i].duration_s, s.shifts[i].duration_s, 0.05) << "shift " << i;
  }
  EXPECT_EQ(h.violations, 0U) << plant.text;
}

}  // namespace
}  // namespace flyshift::hil_test
