// flyshift-tcu in real time on vcan: a plant played by this test sends the vehicle frames
// every millisecond; the TCU steps on its own clock, reaches Normal, sends its messages at
// their cycle times, and prints deadline misses and wake-up jitter when it ends (after
// --duration, or on SIGTERM). Also: the errors for a missing and for a down interface.
// Timing figures under User-Mode Linux are what UML gives (ptrace'd system calls); the test
// checks the mechanics and prints the figures, it does not judge them.
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "../common/vehicle_frames.hpp"
#include "tcu_process.hpp"
#include "vcan_environment.hpp"

namespace flyshift::tcu_test {
namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::int64_t monotonic_ns() {
  timespec now{};
  static_cast<void>(::clock_gettime(CLOCK_MONOTONIC, &now));
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// Sends the vehicle's frames for `seconds`, those of `batch_ms` at a time, and counts what
// comes back by identifier. (Under UML a system call costs tens of microseconds: a plant
// waking every millisecond takes much of the one CPU from the TCU.)
std::map<std::uint32_t, int> drive(hal::SocketCanBus& plant, double seconds,
                                   std::uint32_t batch_ms) {
  std::map<std::uint32_t, int> received;
  VehicleFrames vehicle;
  std::vector<hal::CanFrame> frames;
  const std::int64_t start = monotonic_ns();
  const auto steps = static_cast<std::uint32_t>(seconds * 1000.0);
  for (std::uint32_t k = 0; k < steps; k += batch_ms) {
    const std::int64_t deadline = start + static_cast<std::int64_t>(k) * 1'000'000;
    const timespec wake{static_cast<time_t>(deadline / 1'000'000'000),
                        static_cast<long>(deadline % 1'000'000'000)};
    static_cast<void>(::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr));
    frames.clear();
    for (std::uint32_t j = k; j < k + batch_ms; ++j)
      vehicle.frames_at(j, frames);
    for (const hal::CanFrame& frame : frames)
      static_cast<void>(plant.send(frame));
    hal::CanFrame got{};
    while (plant.receive(got) == hal::ReceiveStatus::kReceived) {
      if (!got.is_error()) ++received[got.id];
    }
  }
  return received;
}

int count(const std::map<std::uint32_t, int>& received, std::uint32_t id) {
  const auto found = received.find(id);
  return found == received.end() ? 0 : found->second;
}

// At a rate User-Mode Linux sustains (250 Hz: a step costs it a few hundred microseconds of
// system calls), with the calibration's step to match: the TCU reaches Normal on the
// vehicle's frames and keeps its messages coming.
TEST(Realtime, StepsOnItsClockReachesNormalAndReportsJitter) {
  const std::string calibration = (std::filesystem::temp_directory_path() /
                                   ("flyshift-tcu-250hz-" + std::to_string(::getpid()) + ".toml"))
                                      .string();
  std::ofstream(calibration) << "step_s = 0.004\n";
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  TcuProcess tcu({"--can", vcan_test::vcan0(), "--rate-hz", "250", "--calibration", calibration,
                  "--duration", "4"});
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
  const std::map<std::uint32_t, int> received = drive(plant, 4.5, 4);
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  std::filesystem::remove(calibration);
  std::cout << tcu.output();
  const std::string& out = tcu.output();
  EXPECT_TRUE(contains(out, "ready on " + vcan_test::vcan0() + " (real time, 250 Hz)")) << out;
  EXPECT_TRUE(contains(out, "flyshift-tcu: 4 s done after ")) << out;
  EXPECT_TRUE(contains(out, "deadline misses       : ")) << out;
  EXPECT_TRUE(contains(out, "wake-up lateness      : min ")) << out;
  EXPECT_TRUE(contains(out, "heap allocations      : 0 while stepping")) << out;
  EXPECT_TRUE(contains(out, " 0 frames stamped in its future")) << out;
  // Normal once the vehicle's messages are all there (the event log). Whether it stays there
  // depends on the host: on a loaded one UML may hold the plant longer than three cycles.
  // A step late by more than half a period is reported (StepTiming) for a second, without a
  // change of mode: Normal with no fault, or with that report alone.
  EXPECT_TRUE(contains(out, "s: mode Normal, gear 2, phase Drive, faults 0") ||
              contains(out, "s: mode Normal, gear 2, phase Drive, faults 1 (first: StepTiming"))
      << out;
  EXPECT_TRUE(contains(out, "last status           : mode ")) << out;
  // TCU_ClutchCommand every step (its 2-ms cycle is shorter than the 4-ms step), TCU_Status
  // every 20 ms: 1000 and 200 in 4 s; at least a quarter of them, however late UML is.
  EXPECT_GE(count(received, 0x080), 250);
  EXPECT_GE(count(received, 0x200), 50);
}

// The default 1 kHz, on the normal scheduler (under UML a SCHED_FIFO TCU that cannot keep
// 1 kHz would starve the plant and this test), stopped by SIGTERM: the statistics and the
// last status. The misses and the jitter are UML's, printed as seen.
TEST(Realtime, SigtermStopsWithTheStatisticsAndTheLastStatus) {
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  TcuProcess tcu({"--can", vcan_test::vcan0(), "--rt-priority", "0", "--quiet"});
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
  static_cast<void>(drive(plant, 2.0, 5));
  tcu.stop();
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  std::cout << tcu.output();
  const std::string& out = tcu.output();
  EXPECT_TRUE(contains(out, "ready on " + vcan_test::vcan0() + " (real time, 1000 Hz)")) << out;
  EXPECT_TRUE(contains(out, "flyshift-tcu: stopped by SIGTERM after ")) << out;
  EXPECT_TRUE(contains(out, "deadline misses       : ")) << out;
  EXPECT_TRUE(contains(out, "wake-up lateness      : min ")) << out;
  EXPECT_TRUE(contains(out, "heap allocations      : 0 while stepping")) << out;
  EXPECT_TRUE(contains(out, "last status           : mode ")) << out;
  EXPECT_FALSE(contains(out, "t=0.000 s")) << out;  // --quiet: no event log
}

TEST(Realtime, AMissingInterfaceIsAClearError) {
  TcuProcess tcu({"--can", "fsnone0"});
  EXPECT_FALSE(tcu.wait_ready());
  EXPECT_EQ(tcu.finish(), 2) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(),
                       "flyshift-tcu: error: fsnone0: no such CAN interface (for a virtual one: "
                       "ip link add dev fsnone0 type vcan && ip link set up fsnone0)"))
      << tcu.output();
}

TEST(Realtime, ADownInterfaceIsAClearError) {
  TcuProcess tcu({"--can", vcan_test::vcan_down(), "--lockstep"});
  EXPECT_FALSE(tcu.wait_ready());
  EXPECT_EQ(tcu.finish(), 2) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "flyshift-tcu: error: " + vcan_test::vcan_down() +
                                         ": interface is down (ip link set up " +
                                         vcan_test::vcan_down() + ")"))
      << tcu.output();
}

TEST(Realtime, ANetworkInterfaceThatIsNotCanIsAClearError) {
  TcuProcess tcu({"--can", "lo"});
  EXPECT_FALSE(tcu.wait_ready());
  EXPECT_EQ(tcu.finish(), 2) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "flyshift-tcu: error: lo: not a CAN interface"))
      << tcu.output();
}

}  // namespace
}  // namespace flyshift::tcu_test
