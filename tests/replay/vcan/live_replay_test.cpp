// flyshift-replay on a real (virtual) bus, in one User-Mode Linux boot:
// - a lockstep HIL recording (flyshift-tcu and flyshift-plant as two processes on vcan,
//   flyshift-plant --record) replays with every TCU frame matching bit for bit;
// - live replay onto vcan is received by can-utils' candump complete and in order, never
//   ahead of the log's timing (absolute scheduling), with speed factor, loops, interface
//   mapping and gap cutting, and its timing error reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "flyshift/hal/can_log_reader.hpp"
#include "hil_run.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hil_test {
namespace {

using vcan_test::vcan0;
using vcan_test::vcan1;

const std::string kReplay = FLYSHIFT_REPLAY_EXE;
const std::string kScenario = FLYSHIFT_REPLAY_SCENARIO;

std::string test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return scratch_dir(std::string("replay-") + info->test_suite_name() + "-" + info->name());
}

// Every frame of a log (any format the HAL reads), probe frames (7F0) left out.
std::vector<hal::CanFrame> frames_of(const std::string& path) {
  hal::CanLogReader log(path);
  EXPECT_TRUE(log.ok()) << log.open_error();
  std::vector<hal::CanFrame> frames;
  hal::CandumpRecord record;
  while (log.next(record)) {
    if (record.frame.id != 0x7F0U || record.frame.is_extended()) frames.push_back(record.frame);
  }
  EXPECT_EQ(log.error_count(), 0U);
  return frames;
}

double span_s(const std::vector<hal::CanFrame>& frames) {
  if (frames.size() < 2) return 0.0;
  return static_cast<double>(frames.back().timestamp_ns - frames.front().timestamp_ns) * 1e-9;
}

void expect_same_sequence(const std::vector<hal::CanFrame>& received,
                          const std::vector<hal::CanFrame>& sent) {
  ASSERT_EQ(received.size(), sent.size());
  for (std::size_t k = 0; k < sent.size(); ++k) {
    ASSERT_TRUE(received[k].same_content(sent[k]))
        << "frame " << k << ": " << frame_text(received[k]) << " instead of "
        << frame_text(sent[k]);
  }
}

// "timing error : p50 12.0 us  p99 80.0 us  max 300.0 us" -> p99 in us.
double p99_us(const std::string& report) {
  const std::regex pattern(
      R"(timing error\s*: p50 ([0-9.]+) us\s+p99 ([0-9.]+) us\s+max ([0-9.]+) us)");
  std::smatch match;
  EXPECT_TRUE(std::regex_search(report, match, pattern)) << report;
  return match.empty() ? -1.0 : std::stod(match[2]);
}

// candump's lines so far reach `lines` (it may lag behind the sender), at most 20 s.
void wait_for_lines(Background& candump, std::size_t lines) {
  for (int i = 0; i < 400 && candump.lines() < lines; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// One User-Mode Linux boot for both (each costs seconds; lockstep costs one per step).
TEST(ReplayOnVcan, HilRecordingReplaysBitForBitAndLiveReplayArrivesCompleteInOrder) {
  const auto started = std::chrono::steady_clock::now();
  const auto seconds_since_start = [&started] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  const std::string dir = test_dir();
  const std::string calibration = dir + "/calibration.toml";
  const Output written = run({FLYSHIFT_HIL_PLANT, kScenario, "--write-calibration", calibration});
  ASSERT_EQ(written.status, 0) << written.text;

  // 1. A lockstep HIL recording, 0.4 s: the TCU from Init through its start-up into Normal.
  {
    Background tcu({FLYSHIFT_HIL_TCU, "--can", vcan0(), "--calibration", calibration, "--quiet",
                    "--lockstep"});
    ASSERT_TRUE(tcu.wait_for("ready on", 60'000)) << tcu.output_so_far();
    const Output plant = run({FLYSHIFT_HIL_PLANT, kScenario, "--can", vcan0(), "--lockstep",
                              "--t-end", "0.4", "--record", dir + "/hil.log", "--quiet"});
    const Output tcu_out = tcu.stop();
    ASSERT_EQ(plant.status, 0) << plant.text << tcu_out.text;
    const Output replayed = run({kReplay, dir + "/hil.log", "--calibration", calibration});
    EXPECT_EQ(replayed.status, 0) << replayed.text;
    EXPECT_NE(replayed.text.find("PASS"), std::string::npos) << replayed.text;
    // The recording's HIL frames (a tick and an acknowledgement every step) were left out.
    const std::regex hil(R"((\d+) from the TCU, (\d+) HIL)");
    std::smatch match;
    ASSERT_TRUE(std::regex_search(replayed.text, match, hil)) << replayed.text;
    EXPECT_GT(std::stoul(match[1]), 300U);
    EXPECT_GE(std::stoul(match[2]), 2U * 399U);
    // With another calibration (shifting up from 4500 rpm, which the car is beyond) it fails.
    std::ifstream original(calibration);
    std::ofstream what_if(dir + "/what-if.toml");
    for (std::string line; std::getline(original, line);) {
      what_if << (line.starts_with("upshift_rpm = ") ? "upshift_rpm = 4500.0" : line) << '\n';
    }
    what_if.close();
    const Output diverged =
        run({kReplay, dir + "/hil.log", "--calibration", dir + "/what-if.toml"});
    EXPECT_EQ(diverged.status, 1) << diverged.text;
    std::printf("HIL recording replayed in UML (%.1f s into the test):\n%s", seconds_since_start(),
                replayed.text.c_str());
  }

  // 2. Live: 0.3 s of a SIL log as recorded, then twice at four times the speed onto the
  // other interface with a 60 s gap cut to 10 ms. candump gets every frame, in order, and
  // never earlier than the log's timing allows. UML's system calls are slow (and the host
  // shared), so how late frames come is reported, not judged.
  const Output sil = run({FLYSHIFT_HIL_SIM, "closed-loop", kScenario, "--no-baseline", "--quiet",
                          "--t-end", "0.3", "--candump", dir + "/sil.log"});
  ASSERT_EQ(sil.status, 0) << sil.text;
  const std::vector<hal::CanFrame> log = frames_of(dir + "/sil.log");
  ASSERT_GT(log.size(), 500U);
  {
    auto candump = start_candump(dir + "/rx1.log", vcan0());
    const std::size_t probes = candump->lines();
    const Output played = run({kReplay, dir + "/sil.log", "--live", vcan0()});
    wait_for_lines(*candump, probes + log.size());
    candump->stop();
    ASSERT_EQ(played.status, 0) << played.text;
    const std::vector<hal::CanFrame> received = frames_of(dir + "/rx1.log");
    expect_same_sequence(received, log);
    EXPECT_GE(span_s(received), 0.98 * span_s(log)) << "frames went out ahead of their time";
    EXPECT_NE(played.text.find("frames sent        : " + std::to_string(log.size())),
              std::string::npos)
        << played.text;
    EXPECT_GE(p99_us(played.text), 0.0);
    std::printf("live replay in UML:\n%s", played.text.c_str());
  }
  {
    std::string all;
    std::array<char, 256> text{};
    for (std::size_t k = 0; k < log.size(); ++k) {
      hal::CanFrame frame = log[k];
      if (k >= log.size() / 2) frame.timestamp_ns += 60'000'000'000;
      const std::size_t n = hal::format_candump_line(frame, "can7", text);
      all.append(text.data(), n);
    }
    std::ofstream(dir + "/gap.log", std::ios::binary) << all;
  }
  auto candump = start_candump(dir + "/rx2.log", vcan1());
  const std::size_t probes = candump->lines();
  const Output played =
      run({kReplay, dir + "/gap.log", "--live", vcan0(), "--map", "can7=" + vcan1(), "--speed", "4",
           "--loop", "2", "--max-gap", "0.01"});
  wait_for_lines(*candump, probes + 2 * log.size());
  candump->stop();
  ASSERT_EQ(played.status, 0) << played.text;
  const std::vector<hal::CanFrame> received = frames_of(dir + "/rx2.log");
  std::vector<hal::CanFrame> twice = log;
  twice.insert(twice.end(), log.begin(), log.end());
  expect_same_sequence(received, twice);
  EXPECT_GE(span_s(received), 0.98 * 2.0 * span_s(log) / 4.0);
  EXPECT_LT(span_s(received), 30.0);  // the 60 s gap was cut (twice)
  EXPECT_NE(played.text.find("gaps cut           : 2"), std::string::npos) << played.text;
  EXPECT_GE(p99_us(played.text), 0.0);
  std::printf("live replay x4, 2 loops, mapped, gap cut, in UML (%.1f s into the test):\n%s",
              seconds_since_start(), played.text.c_str());
}

}  // namespace
}  // namespace flyshift::hil_test
