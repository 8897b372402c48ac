// HIL on vcan: flyshift-tcu and flyshift-plant as two processes talking only through the
// kernel's SocketCAN, compared with in-process SIL (flyshift-sim closed-loop), with
// python-can and can-utils' candump on the same bus as independent participants.
//
// The fault matrix over vcan is in fault_matrix_test.cpp.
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
#include "hil_run.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hil_test {
namespace {

using vcan_test::vcan0;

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
// 0.5 % of its periods (a host too busy for UML), or the transport lost messages in a way
// that changes the shifts, the run is not judged. Under UML a stall of a few tens of ms makes
// the TCU see a message time out (LimpHome), which SIL's run did not have. The TCU's own event
// log tells (every step's mode, unlike the plant's 20-ms samples of TCU_Status, which miss a
// LimpHome shorter than that), with the shift phase it began in. In Drive, in the clutch
// engagement and in the torque restore the TCU rides through such a blip (clutch held, the
// shift over as without it: the fault matrix's ecu_data_lost_30ms_in_engagement and
// _in_torque_restore rows), so those runs are judged; one that began in another phase aborts
// the shift, which then ends up to 40 ms late (the _in_release and _in_neutral rows), as does
// one that outlasts the engagement's hold (the event log says "aborted: feedback_lost"). Such a
// run is repeated once; when the second is disturbed too, the test is skipped, loudly.
struct RealTimeRun {
  Output plant;
  Output tcu;
  std::string disturbed;  // why the run is not judged (empty: judged)
};

RealTimeRun run_real_time(const std::string& scenario, double periods, const std::string& t_end) {
  HilRun hil(scenario);
  RealTimeRun r;
  // --rt-priority 0: SCHED_FIFO on UML's single CPU would starve the plant whenever the TCU
  // runs late. The event log: a line a change of mode, first fault, gear or abort.
  auto tcu = hil.start_tcu({"--rt-priority", "0"}, true);
  r.plant = hil.plant({"--t-end", t_end, "--record", hil.path("hil.log")});
  r.tcu = tcu->stop();
  std::cout << r.plant.text << r.tcu.text;
  const Timing timing = timing_of(r.plant.text, r.tcu.text);
  const double plant_lost = static_cast<double>(timing.plant_skipped) / periods;
  const double tcu_lost = timing.tcu_steps == 0 ? 1.0
                                                : static_cast<double>(timing.tcu_skipped) /
                                                      static_cast<double>(timing.tcu_steps);
  std::ostringstream why;
  if (plant_lost > 0.005 || tcu_lost > 0.005) {
    why << "no real time: the plant integrated " << timing.plant_skipped << " of " << periods
        << " periods without frames, the TCU skipped " << timing.tcu_skipped
        << " periods; the host is too busy for real time under User-Mode Linux";
  } else {
    std::istringstream log(r.tcu.text);
    for (std::string line; std::getline(log, line);) {
      if (line.rfind("flyshift-tcu: t=", 0) != 0) continue;
      const bool limp = line.find(": mode LimpHome") != std::string::npos;
      const bool rides_through = line.find("phase Drive") != std::string::npos ||
                                 line.find("phase ClutchEngage") != std::string::npos ||
                                 line.find("phase TorqueRestore") != std::string::npos;
      // An abort for another cause (a phase timeout) or a SafeState is the TCU's own doing:
      // judged (and failed).
      if ((limp && !rides_through) || line.find("aborted: feedback_lost") != std::string::npos) {
        why << "the transport lost messages mid-shift (" << line
            << "); the figures cannot be compared with SIL's";
        break;
      }
    }
  }
  r.disturbed = why.str();
  return r;
}

TEST(RealTime, UpShiftFiguresWithinToleranceOfSil) {
  const bool one_cpu = std::thread::hardware_concurrency() == 1;
  const std::string scenario =
      one_cpu ? std::string(FLYSHIFT_HIL_DATA) + "/upshift_4ms.toml" : kUpshift;
  const double periods = one_cpu ? 6000.0 : 24000.0;
  const std::string t_end = "24";
  const Output sil = run({kSim, "closed-loop", scenario, "--no-baseline", "--t-end", t_end});
  ASSERT_EQ(sil.status, 0) << sil.text;
  RealTimeRun attempt = run_real_time(scenario, periods, t_end);
  if (!attempt.disturbed.empty()) {
    std::cout << "== not judged, run again: " << attempt.disturbed << "\n";
    attempt = run_real_time(scenario, periods, t_end);
  }
  if (!attempt.disturbed.empty())
    GTEST_SKIP() << "twice not judged; the second: " << attempt.disturbed;
  const Output& plant = attempt.plant;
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
