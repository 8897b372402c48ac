// The fault matrix (README "Degraded modes") over vcan: flyshift-tcu and flyshift-plant in
// lockstep, each row a fault, the TCU's reaction judged from the recording of the bus (the
// plant's, or candump's where it must agree with it frame for frame) against the README's
// table, and the plant's safety invariants at every step (flyshift-plant's exit status; in
// lockstep they include the TCU's TX schedule: every message within its cycle + 1 step).
//
// FaultReaction: one row a test case (a User-Mode Linux boot each). FaultMatrix: the rows
// that need a bus (a babbling node, the TCU controller's bus-off) and the plant's actuator
// faults through flyshift-plant's switches, one after the other in one boot.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "flyshift/hal/socketcan_bus.hpp"
#include "hil_processes.hpp"
#include "hil_run.hpp"
#include "tick_node.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hil_test {
namespace {

using vcan_test::vcan0;

// A row's other node on the bus.
enum class Node : std::uint8_t {
  none,     // the fault is flyshift-plant's --fault SPEC
  babbler,  // foreign ids at 100 % bus load from step 500 to 2800, the whole 1 -> 2 shift
  bus_off,  // the TCU controller's CAN_ERR_BUSOFF after tick 1500, CAN_ERR_RESTARTED after 1700
};

struct Reaction {
  const char* spec;        // --fault SPEC; for a row with a node, what it does
  int mode;                // the least severe mode the TCU must report after the fault
  const char* fault_flag;  // a TCU_Faults flag it must set, or nullptr
  bool recovers;           // back to Normal by the end (the fault is transient)
  bool shift_completes;    // the 1 -> 2 shift still ends in gear 2
  bool candump;            // judged from candump's recording (else from the plant's)
  const char* t_end = "2";
  const char* strategy = "max_power";
  // The README's deadline from the fault to the mode, ms; the wire adds the status cycle
  // (20 ms) and two steps. -1: a message's timeout (three cycles of 10 ms).
  int deadline_ms = -1;
  Node node = Node::none;
};

void PrintTo(const Reaction& r, std::ostream* os) {
  *os << r.spec;
}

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

// TCU_Status.TcuOperatingMode: 0 Init, 1 Normal, 2 Degraded, 3 LimpHome, 4 SafeState.
constexpr int kNormal = 1;
constexpr int kLimpHome = 3;

int severity(int mode) {
  return mode == 0 ? -1 : mode - 1;  // Normal 0, Degraded 1, LimpHome 2, SafeState 3
}

// What a row measured: the steps (ms) of the fault, of the first TCU_Status in the mode
// the row demands, and of the first Normal one after a transient fault.
struct RowFigures {
  std::int64_t fault_step = -1;
  std::int64_t reached_step = -1;
  std::int64_t recovered_step = -1;
  std::string notes;
};

// The step a fault spec starts at ("...@1.5" -> 1500; none: 0).
std::int64_t start_step(const std::string& spec) {
  const std::size_t at = spec.find('@');
  if (at == std::string::npos) return 0;
  return std::llround(std::strtod(spec.c_str() + at + 1, nullptr) * 1000.0);
}

// The counter after `label` in a report ("12 foreign frames": number_before(text, " foreign
// frames")); -1 when absent.
long long number_before(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  if (at == std::string::npos) return -1;
  std::size_t begin = at;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(text[begin - 1])) != 0)
    --begin;
  return begin == at ? -1 : std::stoll(text.substr(begin, at - begin));
}

// The step of flyshift-tcu's first event-log line from `after_step` on holding every one of
// `words` ("flyshift-tcu: t=1.501 s: mode LimpHome, ..., bus bus-off"); -1: none.
std::int64_t event_step(const std::string& log, const std::vector<std::string>& words,
                        std::int64_t after_step) {
  std::size_t at = 0;
  while ((at = log.find("flyshift-tcu: t=", at)) != std::string::npos) {
    const std::size_t end = log.find('\n', at);
    const std::string line = log.substr(at, end - at);
    at = end;
    const std::int64_t step = std::llround(std::strtod(line.c_str() + 16, nullptr) * 1000.0);
    if (step < after_step) continue;
    if (std::all_of(words.begin(), words.end(),
                    [&](const std::string& w) { return line.find(w) != std::string::npos; }))
      return step;
  }
  return -1;
}

// The babbling node's window: it stops 200 steps before the end of the row's run, so that
// what it sent (the thread may trail the ticks by some steps when the host is busy) has
// reached both processes before they stop.
constexpr std::uint32_t kBabbleFromStep = 500;
constexpr std::uint32_t kBabbleUntilStep = 2800;
// At most this many ticks' frames at once (4.5 frames a tick): 72, against the 256 frames
// flyshift-tcu holds for one lockstep step.
constexpr std::size_t kCatchUpTicks = 16;

// A babbling node's frame n: 8 bytes on identifiers outside the contract, half of them of
// a higher priority than any on the bus (0x001..0x00F), half 0x600..0x6FF.
hal::CanFrame babble(std::uint32_t n) {
  hal::CanFrame frame{};
  frame.id = n % 2 == 0 ? 0x001U + (n / 2) % 15U : 0x600U + ((n / 2) & 0xFFU);
  frame.length = 8;
  for (std::size_t k = 0; k < 8; ++k)
    frame.data[k] = static_cast<std::uint8_t>(n * 31U + k);
  return frame;
}

// One row: the TCU and, with the row's fault, the plant in lockstep on the short up shift
// (the 1 -> 2 shift from 1.0 s to 2.8 s), judged against the README's table.
void run_row(const Reaction& r, const std::string& name, RowFigures& figures) {
  HilRun hil(kShort, {"--strategy", r.strategy}, name);
  std::unique_ptr<Background> candump;
  if (r.candump) candump = start_candump(hil.path("candump.log"));
  auto tcu = hil.start_tcu({"--lockstep"}, r.node == Node::bus_off);

  // The row's node. 100 % of 500 kbit/s: an 8-byte standard frame takes at least 111 bits
  // (without stuffing), 4504 frames/s; the babbler sends 5 and 4 frames after alternate
  // ticks, 4500 a second of simulated time.
  std::atomic<std::uint64_t> node_sent{0};
  std::atomic<std::uint64_t> node_refused{0};
  std::atomic<std::uint64_t> node_late_ticks{0};  // the babbler's ticks skipped: it was late
  std::unique_ptr<TickNode> node;
  if (r.node == Node::babbler) {
    node = std::make_unique<TickNode>(
        vcan0(), [&](std::uint32_t k, std::size_t queued, hal::SocketCanBus& bus) {
          if (k < kBabbleFromStep || k >= kBabbleUntilStep) return;
          // Late by many ticks (a busy host, or UML's one CPU): those ticks' frames, sent at
          // once, would be more than 100 % of the bus between two steps and overflow what a
          // lockstep step holds; a late node catches up on the last kCatchUpTicks only.
          if (queued >= kCatchUpTicks) {
            ++node_late_ticks;
            return;
          }
          for (std::uint32_t i = 0; i < (k % 2 == 0 ? 5U : 4U); ++i) {
            const hal::SendStatus sent = bus.send(babble(static_cast<std::uint32_t>(node_sent)));
            ++(sent == hal::SendStatus::kSent ? node_sent : node_refused);
          }
        });
  } else if (r.node == Node::bus_off) {
    node = std::make_unique<TickNode>(
        vcan0(), [&](std::uint32_t k, std::size_t /*queued*/, hal::SocketCanBus& bus) {
          if (k != 1500 && k != 1700) return;
          hal::CanFrame error{};
          error.set(hal::CanFlag::kError);
          error.id = k == 1500 ? hal::can_error::kBusOff : hal::can_error::kRestarted;
          error.length = 8;
          ++(bus.send(error) == hal::SendStatus::kSent ? node_sent : node_refused);
        });
  }
  if (node) {
    ASSERT_TRUE(node->error().empty()) << node->error();
  }
  std::vector<std::string> plant_args{"--lockstep", "--t-end", r.t_end, "--record",
                                      hil.path("hil.log")};
  if (r.node == Node::none) plant_args.insert(plant_args.end(), {"--fault", r.spec});
  const Output plant = hil.plant(plant_args);
  if (node) node->stop();
  const Output tcu_out = tcu->stop();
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

  // When the fault struck. The controller's error frames are in the plant's log, stamped
  // with the step in which the plant read them: the TCU stepped with them in that step or
  // the next (both sockets get vcan's frames in one order).
  std::int64_t restart_step = -1;
  figures.fault_step = start_step(r.spec);
  if (r.node == Node::babbler) figures.fault_step = kBabbleFromStep;
  if (r.node == Node::bus_off) {
    figures.fault_step = -1;
    for (const LoggedFrame& f : own) {
      if (!f.frame.is_error()) continue;
      const std::int64_t step = f.timestamp_ns / kStepNs;
      if (f.frame.id == hal::can_error::kBusOff) figures.fault_step = step;
      if (f.frame.id == hal::can_error::kRestarted) restart_step = step;
    }
    ASSERT_GE(figures.fault_step, 1500) << "no bus-off error frame in the plant's log";
    ASSERT_GT(restart_step, figures.fault_step) << "no restart after the bus-off";
  }

  const TcuTimeline t = timeline_of(steps_by_tick(recorded));
  const std::int64_t fault_step = figures.fault_step;
  const int deadline_ms = r.deadline_ms < 0 ? 3 * 10 : r.deadline_ms;
  const std::int64_t deadline = fault_step + deadline_ms + 20 + 2;
  int worst_after = kNormal;
  for (const auto& [step, mode] : t.modes) {
    if (step < fault_step) {
      if (step > 100) {
        EXPECT_EQ(mode, kNormal) << "Normal before the fault, step " << step;
      }
      continue;
    }
    if (severity(mode) > severity(worst_after)) worst_after = mode;
    if (figures.reached_step < 0 && severity(mode) >= severity(r.mode)) figures.reached_step = step;
    if (r.mode != kNormal && figures.recovered_step < 0 && mode == kNormal &&
        step > std::max(fault_step, restart_step) && figures.reached_step >= 0) {
      figures.recovered_step = step;
    }
  }
  EXPECT_GE(severity(worst_after), severity(r.mode))
      << "worst mode after the fault " << worst_after;
  if (r.mode != kNormal) {
    EXPECT_GE(figures.reached_step, fault_step);
    EXPECT_LE(figures.reached_step, deadline) << "the deadline is " << deadline_ms << " ms";
  } else {
    EXPECT_EQ(worst_after, kNormal) << "the TCU stays Normal";
  }
  if (r.fault_flag != nullptr) {
    bool seen = false;
    for (const auto& [step, m] : t.faults)
      seen = seen || (step >= fault_step && flag_set(m, r.fault_flag));
    EXPECT_TRUE(seen) << r.fault_flag << " never set\n" << plant.text;
  } else if (r.mode == kNormal) {
    for (const auto& [step, m] : t.faults)
      EXPECT_EQ(m.ActiveFaultCount, 0U) << "no fault at step " << step;
  }
  ASSERT_FALSE(t.modes.empty());
  if (r.recovers) {
    EXPECT_EQ(t.modes.back().second, kNormal) << "Normal again at the end";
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

  if (r.node == Node::babbler) {
    // Every tick of the window the babbler was in time for had its frames (4.5 a tick on
    // average), all of them reached both processes, none was lost, and the TCU counted
    // them as foreign. Its own frames on time: the plant's tx_timing invariant, in lockstep.
    // The babbler skips the ticks it is more than kCatchUpTicks late for, so that a busy
    // host cannot turn it into bursts beyond 100 % bus load (UML has one CPU for the TCU,
    // the plant and this node); at least half the window must have been served.
    const std::uint64_t window = kBabbleUntilStep - kBabbleFromStep;
    const std::uint64_t expected = node_sent.load();
    EXPECT_EQ(node_refused.load(), 0U);
    EXPECT_LE(node_late_ticks.load(), window / 2) << "the babbler was late for most ticks";
    EXPECT_GE(expected, (window - node_late_ticks.load()) * 4) << "the babbler missed ticks";
    const long long to_plant = number_before(plant.text, " from other nodes");
    const long long to_tcu = number_before(tcu_out.text, " foreign frames");
    EXPECT_EQ(to_plant, static_cast<long long>(expected)) << plant.text;
    EXPECT_EQ(to_tcu, static_cast<long long>(expected)) << tcu_out.text;
    EXPECT_EQ(number_before(plant.text, " lost in the socket"), 0) << plant.text;
    EXPECT_EQ(tcu_out.text.find("receive buffer full"), std::string::npos) << tcu_out.text;
    std::array<char, 160> notes{};
    std::snprintf(notes.data(), notes.size(),
                  "%llu foreign frames, %.0f a second; %lld counted by the TCU; %llu ticks late",
                  static_cast<unsigned long long>(node_sent.load()),
                  static_cast<double>(node_sent.load()) / (static_cast<double>(window) * 1e-3),
                  to_tcu, static_cast<unsigned long long>(node_late_ticks.load()));
    figures.notes = notes.data();
  }
  if (r.node == Node::bus_off) {
    // flyshift-tcu's own account: LimpHome with the bus-off, in the step it got the error
    // frame; Normal again once restarted, as soon as its messages are usable.
    EXPECT_EQ(node_refused.load(), 0U);
    const std::int64_t limp = event_step(tcu_out.text, {"mode LimpHome", "bus bus-off"}, 0);
    EXPECT_GE(limp, fault_step) << tcu_out.text;
    EXPECT_LE(limp, fault_step + 1) << tcu_out.text;
    const std::int64_t normal = event_step(tcu_out.text, {"mode Normal", "bus restarted"}, limp);
    EXPECT_GE(normal, restart_step) << tcu_out.text;
    EXPECT_NE(tcu_out.text.find("1 bus-off events (bus restarted)"), std::string::npos)
        << tcu_out.text;
    for (const char* flag : {"FaultEcuComms", "FaultClutchComms", "FaultGearComms",
                             "FaultSpeedSensors", "FaultDriverComms"}) {
      bool seen = false;
      for (const auto& [step, m] : t.faults)
        seen = seen || (step >= fault_step && step <= restart_step + 20 && flag_set(m, flag));
      EXPECT_TRUE(seen) << flag << " not set while bus-off";
    }
    figures.notes = "bus-off in step " + std::to_string(fault_step) + ", restarted in " +
                    std::to_string(restart_step) + "; flyshift-tcu: LimpHome in step " +
                    std::to_string(limp) + ", Normal in " + std::to_string(normal);
  }
}

class FaultReaction : public ::testing::TestWithParam<Reaction> {};

// The fault at 1.5 s, mid-shift, unless the spec says otherwise; 2 s in all unless the case
// needs longer. Message faults are found stale after three cycles, and the mode shows in
// the next TCU_Status (every 20 ms): expected within 3 cycles + 20 ms + 2 steps of the
// fault. Two of the cases are judged from what candump -L recorded, which must be the
// plant's own recording frame for frame.
TEST_P(FaultReaction, AsTheReadmesTableSays) {
  RowFigures figures;
  run_row(GetParam(), test_name(), figures);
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
        // Output speed: found implausible once the stuck reading has drifted from the
        // others; the output speed is required, so LimpHome (README: 900 ms).
        Reaction{"stuck-sensor:output@1.5", 3, "FaultSpeedSensors", false, false, false, "3",
                 "max_power", 900},
        Reaction{"noisy-sensor:output:2rpm@0", 1, nullptr, true, true, false, "3"},
        // min_slip asks the ECU for torque during the shift (max_power up shifts do not).
        Reaction{"ecu-ignores-torque@0", 1, nullptr, true, true, false, "4", "min_slip"}),
    [](const ::testing::TestParamInfo<Reaction>& param) {
      std::string name = param.param.spec;
      for (char& c : name)
        if (std::isalnum(static_cast<unsigned char>(c)) == 0) c = '_';
      return name;
    });

void print_row(const Reaction& r, const RowFigures& f) {
  std::cout << "  row: " << r.spec << ": fault in step " << f.fault_step;
  if (f.reached_step >= 0 && r.mode != kNormal)
    std::cout << ", mode " << r.mode << " on the wire after " << f.reached_step - f.fault_step
              << " ms";
  if (f.recovered_step >= 0) std::cout << ", Normal again in step " << f.recovered_step;
  if (!f.notes.empty()) std::cout << "; " << f.notes;
  std::cout << '\n';
}

// The rows that need a bus, and actuator faults through flyshift-plant's switches, in one
// User-Mode Linux boot (a boot costs seconds).
TEST(FaultMatrix, BusAndActuatorRowsOverVcan) {
  const std::vector<Reaction> rows{
      // README: ignored (counted as foreign); the shift completes.
      {"babbling node: 100 % bus load from 0.5 s to 2.8 s", kNormal, nullptr, true, true, false,
       "3", "max_power", 0, Node::babbler},
      // README: LimpHome at once (1 ms), Normal again when the messages are back.
      {"bus-off at 1.5 s, restarted at 1.7 s", kLimpHome, "FaultClutchComms", true, true, false,
       "3", "max_power", 1, Node::bus_off},
      // README: LimpHome, the last valid gear kept (21 ms).
      {"gear-reports-two-gears@1.5", kLimpHome, "FaultGearComms", false, false, false, "1.7",
       "max_power", 21},
      // README: LimpHome by the clutch tracking (900 ms).
      {"slow-clutch:300Nm/s@0.5", kLimpHome, "FaultClutchActuator", false, false, false, "1.6",
       "max_power", 900},
  };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE(rows[i].spec);
    RowFigures figures;
    const auto started = std::chrono::steady_clock::now();
    run_row(rows[i], test_name() + "-" + std::to_string(i), figures);
    print_row(rows[i], figures);
    std::cout << "    ("
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()
              << " s)\n";
  }
}

}  // namespace
}  // namespace flyshift::hil_test
