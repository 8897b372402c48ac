// flyshift-tcu --lockstep on vcan against a plant played by this test with a raw
// SocketCanBus: hand-built vehicle frames (generated codecs, E2E-protected), then HIL_Tick(k).
// The TCU must answer every tick with the frames of that step, in order, then
// HIL_TickAck(k), and those frames must be exactly what the same firmware gives when stepped
// in-process with the same frames at k * 1 ms (as SIL does): deterministic whatever the
// host scheduler does.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "../common/vehicle_frames.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "tcu_process.hpp"
#include "vcan_environment.hpp"

namespace flyshift::tcu_test {
namespace {

namespace hil = can::hil;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Plays `steps` steps against a running lockstep TCU; returns every frame the TCU sent.
// Fails the test at the first difference from the in-process reference.
std::vector<hal::CanFrame> play(hal::SocketCanBus& plant, std::uint32_t steps,
                                VehicleFrames vehicle = {}) {
  auto reference = std::make_unique<firmware::Tcu<double>>();
  EXPECT_TRUE(reference->configure(firmware::Calibration<double>{}).ok());
  std::vector<hal::CanFrame> all;
  std::vector<hal::CanFrame> frames;
  std::vector<hal::CanFrame> expected(firmware::kMaxTxFramesPerStep);
  for (std::uint32_t k = 0; k < steps; ++k) {
    const auto now_ns = static_cast<std::int64_t>(k) * 1'000'000;
    frames.clear();
    vehicle.frames_at(k, frames);
    for (const hal::CanFrame& frame : frames) {
      EXPECT_EQ(plant.send(frame), hal::SendStatus::kSent) << plant.last_error();
    }
    EXPECT_EQ(plant.send(tick_frame(k)), hal::SendStatus::kSent) << plant.last_error();

    for (hal::CanFrame& frame : frames)
      frame.timestamp_ns = now_ns;
    expected.resize(firmware::kMaxTxFramesPerStep);
    expected.resize(reference->step(now_ns, frames, expected));

    for (std::size_t i = 0;; ++i) {
      hal::CanFrame got{};
      if (!receive_within(plant, got, 5'000)) {
        ADD_FAILURE() << "step " << k << ": no frame " << i << " from the TCU within 5 s";
        return all;
      }
      if (got.id == hil::HIL_TickAck::kFrameId) {
        hil::HIL_TickAck::Physical<double> ack{};
        EXPECT_TRUE(hil::HIL_TickAck::unpack(got.payload(), ack).frame_done());
        EXPECT_EQ(ack.HilStepCounterEcho, k);
        EXPECT_EQ(i, expected.size()) << "step " << k << ": the ack came after " << i
                                      << " frames, the step has " << expected.size();
        break;
      }
      all.push_back(got);
      if (i >= expected.size() || !same_frame(got, expected[i])) {
        ADD_FAILURE() << "step " << k << ": frame " << i << " (id 0x" << std::hex << got.id
                      << ") is not the in-process TCU's";
        return all;
      }
    }
    if (::testing::Test::HasFailure()) return all;
  }
  return all;
}

std::vector<std::string> lockstep_arguments(const std::string& timeout_s) {
  return {"--can",
          vcan_test::vcan0(),
          "--lockstep",
          "--lockstep-timeout",
          timeout_s,
          "--calibration",
          FLYSHIFT_TCU_DEFAULT_CALIBRATION};
}

TEST(Lockstep, EveryTickIsAnsweredWithTheInProcessTcusFramesThenTheAck) {
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  TcuProcess tcu(lockstep_arguments("1"));
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();

  const std::vector<hal::CanFrame> sent = play(plant, 3000);
  EXPECT_FALSE(sent.empty());
  // No tick for 1 s: the TCU ends by itself, cleanly, and says what it did.
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  std::cout << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "no HIL_Tick for 1 s: stopping after 3000 lockstep steps"))
      << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "ticks                 : 0 to 2999, period 1000 us, 0 gaps"))
      << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "heap allocations      : 0 while stepping")) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "0 timing faults, 0 foreign frames")) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "last status           : mode Normal, gear 2"))
      << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "t=0.000 s: mode Normal, gear 2")) << tcu.output();
}

TEST(Lockstep, TwoRunsGiveTheSameFramesAndAFaultIsReportedTheSameWay) {
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  VehicleFrames vehicle;
  vehicle.drop_engine_data_from_ms = 600;  // the ECU goes silent: LimpHome after 3 cycles
  std::vector<std::vector<hal::CanFrame>> runs;
  std::vector<std::string> outputs;
  for (int run = 0; run < 2; ++run) {
    TcuProcess tcu(lockstep_arguments("0.5"));
    ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
    runs.push_back(play(plant, 1000, vehicle));
    ASSERT_FALSE(::testing::Test::HasFailure());
    EXPECT_EQ(tcu.finish(), 0) << tcu.output();
    outputs.push_back(tcu.output());
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i)
    EXPECT_TRUE(same_frame(runs[0][i], runs[1][i])) << "frame " << i;
  for (const std::string& output : outputs) {
    EXPECT_TRUE(contains(output, "mode LimpHome")) << output;
    EXPECT_TRUE(contains(output, "EcuMessageLost")) << output;
  }
}

TEST(Lockstep, SigtermBeforeAnyTickStopsCleanly) {
  TcuProcess tcu(lockstep_arguments("5"));
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
  tcu.stop();
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "flyshift-tcu: stopped by SIGTERM after 0 lockstep steps"))
      << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "last status           : mode Init")) << tcu.output();
}

TEST(Lockstep, SigtermBetweenTicksStopsCleanly) {
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  TcuProcess tcu(lockstep_arguments("30"));
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
  static_cast<void>(play(plant, 50));
  tcu.stop();
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "stopped by SIGTERM after 50 lockstep steps")) << tcu.output();
}

TEST(Lockstep, DurationEndsTheRunInSimulatedTime) {
  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  std::vector<std::string> arguments = lockstep_arguments("30");
  arguments.insert(arguments.end(), {"--duration", "0.2", "--quiet"});
  TcuProcess tcu(arguments);
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();
  static_cast<void>(play(plant, 201));  // steps 0 .. 200: t = 0.2 s is the last
  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "0.2 s of simulated time done after 201 lockstep steps"))
      << tcu.output();
  EXPECT_FALSE(contains(tcu.output(), "t=0.000 s")) << tcu.output();  // --quiet: no event log
}

}  // namespace
}  // namespace flyshift::tcu_test
