// The TCU on a bus (tcu_port.hpp) over an in-process MemoryBus: the lockstep protocol (the
// step's frames, then the acknowledgement, frames partitioned by the ticks), the real-time
// step, restamping, what never reaches the controller, and no heap use while stepping. The
// same TCU stepped directly with the same frames is the reference: the port must add and
// lose nothing.
#include "flyshift/tcu_linux/tcu_port.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <deque>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "../common/vehicle_frames.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/hal/memory_bus.hpp"
#include "flyshift/tcu_linux/status.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// Counts allocations while g_counting is set (memory from malloc, so free() is the match).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return ::operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {

namespace firmware = flyshift::firmware;
namespace hal = flyshift::hal;
namespace can = flyshift::can;
namespace hil = flyshift::can::hil;
namespace tcu_linux = flyshift::tcu_linux;
using flyshift::tcu_test::VehicleFrames;

constexpr std::int64_t kRealtimeStamp = 1'700'000'000'000'000'000;  // CLOCK_REALTIME-like
// The bench's two clocks as read_kernel_clocks() reads the real ones: CLOCK_REALTIME ahead by
// kRealtimeStamp, the loop's clock at g_bench_drained_ns once a step has drained the socket.
std::int64_t g_bench_drained_ns = 0;
tcu_linux::ClockReading bench_clocks() {
  return {g_bench_drained_ns, kRealtimeStamp};
}

hal::CanFrame tick_frame(std::uint32_t k, std::uint16_t period_us = 1000) {
  hal::CanFrame frame{};
  frame.id = hil::HIL_Tick::kFrameId;
  frame.length = static_cast<std::uint8_t>(hil::HIL_Tick::kLengthBytes);
  hil::HIL_Tick::Physical<double> tick{};
  tick.HilStepCounter = k;
  tick.HilStepPeriod_us = period_us;
  EXPECT_TRUE(hil::HIL_Tick::pack(tick, frame.payload()).frame_done());
  return frame;
}

std::string status_of(const firmware::TcuDiagnostics<double>& diagnostics) {
  tcu_linux::StatusText text{};
  tcu_linux::format_status(diagnostics, text);
  return text.data();
}

bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.flags == b.flags && a.length == b.length &&
         std::equal(a.payload().begin(), a.payload().end(), b.payload().begin());
}

// The plant's end of the bus and a reference TCU stepped directly.
struct Bench {
  Bench() {
    EXPECT_TRUE(tcu->configure(firmware::Calibration<double>{}).ok());
    EXPECT_TRUE(reference->configure(firmware::Calibration<double>{}).ok());
  }
  hal::MemoryBus bus;
  hal::StaticMemoryBusNode<512> plant{bus};
  hal::StaticMemoryBusNode<512> tcu_node{bus};
  std::unique_ptr<firmware::Tcu<double>> tcu = std::make_unique<firmware::Tcu<double>>();
  std::unique_ptr<firmware::Tcu<double>> reference = std::make_unique<firmware::Tcu<double>>();
  tcu_linux::TcuPort port{*tcu, tcu_node};
  VehicleFrames vehicle;

  // Sends the vehicle frames of step k stamped with another clock; returns them as the
  // reference TCU must see them (stamped with the step's time).
  std::vector<hal::CanFrame> send_vehicle_frames(std::uint32_t k, std::int64_t now_ns) {
    std::vector<hal::CanFrame> frames;
    vehicle.frames_at(k, frames);
    for (hal::CanFrame& frame : frames) {
      frame.timestamp_ns = kRealtimeStamp + now_ns;
      EXPECT_EQ(plant.send(frame), hal::SendStatus::kSent);
      frame.timestamp_ns = now_ns;
    }
    return frames;
  }

  std::vector<hal::CanFrame> reference_step(std::int64_t now_ns,
                                            const std::vector<hal::CanFrame>& frames) {
    std::vector<hal::CanFrame> out(firmware::kMaxTxFramesPerStep);
    out.resize(reference->step(now_ns, frames, out));
    return out;
  }

  std::vector<hal::CanFrame> received_by_plant() {
    std::vector<hal::CanFrame> frames;
    hal::CanFrame frame{};
    while (plant.receive(frame) == hal::ReceiveStatus::kReceived) {
      if (!frame.is_error()) frames.push_back(frame);
    }
    return frames;
  }
};

void expect_step_then_ack(const std::vector<hal::CanFrame>& got,
                          const std::vector<hal::CanFrame>& expected, std::uint32_t k) {
  ASSERT_EQ(got.size(), expected.size() + 1) << "step " << k;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(same_frame(got[i], expected[i])) << "step " << k << " frame " << i;
  }
  const hal::CanFrame& ack = got.back();
  ASSERT_EQ(ack.id, hil::HIL_TickAck::kFrameId) << "step " << k;
  hil::HIL_TickAck::Physical<double> echo{};
  ASSERT_TRUE(hil::HIL_TickAck::unpack(ack.payload(), echo).frame_done());
  EXPECT_EQ(echo.HilStepCounterEcho, k);
}

TEST(Lockstep, EachTickGivesTheStepsFramesThenTheAckAsTheTcuSteppedDirectly) {
  Bench bench;
  tcu_linux::LockstepSession session(bench.port);
  for (std::uint32_t k = 0; k < 3000; ++k) {
    const auto now_ns = static_cast<std::int64_t>(k) * 1'000'000;
    const std::vector<hal::CanFrame> frames = bench.send_vehicle_frames(k, now_ns);
    ASSERT_EQ(bench.plant.send(tick_frame(k)), hal::SendStatus::kSent);
    ASSERT_EQ(session.service(), 1U);
    expect_step_then_ack(bench.received_by_plant(), bench.reference_step(now_ns, frames), k);
    if (HasFailure()) return;
  }
  EXPECT_EQ(bench.tcu->diagnostics().mode, firmware::OperatingMode::normal)
      << status_of(bench.tcu->diagnostics());
  EXPECT_EQ(bench.tcu->diagnostics().signals.engaged_gear, 2);
  EXPECT_EQ(bench.tcu->diagnostics().timing_faults, 0U);
  EXPECT_EQ(bench.tcu->diagnostics().foreign_frames, 0U);
  EXPECT_EQ(session.counters().ticks, 3000U);
  EXPECT_EQ(session.counters().tick_gaps, 0U);
  EXPECT_EQ(session.last_step_ns(), 2'999'000'000);
  EXPECT_EQ(bench.port.stats().send_failures, 0U);
}

TEST(Lockstep, SeveralTicksInOneReadAreStepsInOrderWithTheirOwnFrames) {
  Bench bench;
  tcu_linux::LockstepSession session(bench.port);
  std::vector<std::vector<hal::CanFrame>> expected;
  for (std::uint32_t k = 0; k < 20; ++k) {
    const auto now_ns = static_cast<std::int64_t>(k) * 1'000'000;
    expected.push_back(bench.reference_step(now_ns, bench.send_vehicle_frames(k, now_ns)));
    ASSERT_EQ(bench.plant.send(tick_frame(k)), hal::SendStatus::kSent);
  }
  EXPECT_EQ(session.service(), 20U);
  const std::vector<hal::CanFrame> got = bench.received_by_plant();
  std::size_t at = 0;
  for (std::uint32_t k = 0; k < 20; ++k) {
    const std::size_t n = expected[k].size() + 1;
    ASSERT_LE(at + n, got.size());
    expect_step_then_ack({got.begin() + static_cast<std::ptrdiff_t>(at),
                          got.begin() + static_cast<std::ptrdiff_t>(at + n)},
                         expected[k], k);
    at += n;
  }
  EXPECT_EQ(at, got.size());
}

TEST(Lockstep, FramesWaitForTheirTickAndHilFramesNeverReachTheController) {
  Bench bench;
  tcu_linux::LockstepSession session(bench.port);
  const std::vector<hal::CanFrame> frames = bench.send_vehicle_frames(0, 5'000'000);
  EXPECT_EQ(session.service(), 0U);  // no tick yet: nothing runs, nothing is sent
  EXPECT_EQ(session.pending(), frames.size());
  EXPECT_TRUE(bench.received_by_plant().empty());
  EXPECT_FALSE(session.seen_tick());

  hal::CanFrame status{};  // HIL_ScenarioStatus: simulator traffic
  status.id = hil::HIL_ScenarioStatus::kFrameId;
  status.length = static_cast<std::uint8_t>(hil::HIL_ScenarioStatus::kLengthBytes);
  ASSERT_EQ(bench.plant.send(status), hal::SendStatus::kSent);
  ASSERT_EQ(bench.plant.send(tick_frame(5)), hal::SendStatus::kSent);
  EXPECT_EQ(session.service(), 1U);
  expect_step_then_ack(bench.received_by_plant(), bench.reference_step(5'000'000, frames), 5);
  EXPECT_EQ(bench.tcu->diagnostics().foreign_frames, 0U);
  EXPECT_EQ(bench.port.stats().hil_frames, 2U);
  EXPECT_EQ(bench.port.stats().error_frames, 0U);
  EXPECT_EQ(bench.port.stats().frames_received, frames.size());
  EXPECT_EQ(session.counters().first_tick, 5U);
}

hal::CanFrame error_frame(std::uint32_t error_class) {
  hal::CanFrame error{};
  error.set(hal::CanFlag::kError);
  error.id = error_class;
  error.length = 8;
  return error;
}

// A bus as the TCU's SocketCanBus sees vcan: it hands out every frame queued, error frames
// among them (SocketCanBus subscribes every error class), and accepts every send whatever
// the error frames said (vcan has no controller to go bus-off).
class VcanLikeBus final : public hal::CanBus {
 public:
  hal::SendStatus send(const hal::CanFrame& frame) override {
    sent.push_back(frame);
    return hal::SendStatus::kSent;
  }
  hal::ReceiveStatus receive(hal::CanFrame& frame) override {
    if (queued.empty()) return hal::ReceiveStatus::kEmpty;
    frame = queued.front();
    queued.pop_front();
    if (frame.is_error()) tracker.apply(frame);
    return hal::ReceiveStatus::kReceived;
  }
  hal::FilterStatus set_filters(std::span<const hal::CanFilter>) override {
    return hal::FilterStatus::kOk;
  }
  [[nodiscard]] hal::BusState state() const override { return tracker.state(); }
  [[nodiscard]] hal::BusCounters counters() const override { return {}; }
  [[nodiscard]] bool supports_fd() const override { return true; }

  std::deque<hal::CanFrame> queued;
  std::vector<hal::CanFrame> sent;
  hal::BusStateTracker tracker;
};

// The controller's own reports, as SIL's TCU node gets them (sim::ClosedLoopHooks::
// tcu_controller): bus-off at step 1500, restarted at 1700, between the vehicle frames of a
// step. The TCU must step as the one stepped directly with the same frames, the error
// frames among them: LimpHome at once, Normal again after the restart. `run_step(port,
// bus, k, now_ns)` runs step k of one of the loops.
template <typename Run>
void check_bus_off_and_restart(Run run_step) {
  VcanLikeBus bus;
  auto tcu = std::make_unique<firmware::Tcu<double>>();
  auto reference = std::make_unique<firmware::Tcu<double>>();
  ASSERT_TRUE(tcu->configure(firmware::Calibration<double>{}).ok());
  ASSERT_TRUE(reference->configure(firmware::Calibration<double>{}).ok());
  tcu_linux::TcuPort port(*tcu, bus);
  VehicleFrames vehicle;
  for (std::uint32_t k = 0; k < 2200; ++k) {
    const auto now_ns = static_cast<std::int64_t>(k) * 1'000'000;
    std::vector<hal::CanFrame> frames;
    vehicle.frames_at(k, frames);
    std::vector<hal::CanFrame> expected;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (i == frames.size() / 2 && (k == 1500 || k == 1700)) {
        expected.push_back(
            error_frame(k == 1500 ? hal::can_error::kBusOff : hal::can_error::kRestarted));
        bus.queued.push_back(expected.back());
        bus.queued.back().timestamp_ns = kRealtimeStamp + now_ns;
        expected.back().timestamp_ns = now_ns;
      }
      expected.push_back(frames[i]);
      bus.queued.push_back(frames[i]);
      bus.queued.back().timestamp_ns = kRealtimeStamp + now_ns;
    }
    std::vector<hal::CanFrame> reference_out(firmware::kMaxTxFramesPerStep);
    reference_out.resize(reference->step(now_ns, expected, reference_out));
    bus.sent.clear();
    run_step(port, bus, k, now_ns);
    std::vector<hal::CanFrame> got = bus.sent;
    got.erase(std::remove_if(got.begin(), got.end(),
                             [](const hal::CanFrame& f) { return tcu_linux::is_hil_frame(f); }),
              got.end());
    ASSERT_EQ(got.size(), reference_out.size()) << "step " << k;
    for (std::size_t i = 0; i < got.size(); ++i)
      ASSERT_TRUE(same_frame(got[i], reference_out[i])) << "step " << k << " frame " << i;
    const firmware::TcuDiagnostics<double>& d = tcu->diagnostics();
    if (k == 1499) {
      EXPECT_EQ(d.mode, firmware::OperatingMode::normal) << status_of(d);
    }
    if (k == 1500) {
      EXPECT_EQ(d.bus_state, hal::BusState::kBusOff);
      EXPECT_EQ(d.mode, firmware::OperatingMode::limp_home) << status_of(d);
      EXPECT_NE(status_of(d).find(", bus bus-off"), std::string::npos) << status_of(d);
    }
    if (k == 1699) {
      EXPECT_EQ(d.mode, firmware::OperatingMode::limp_home) << status_of(d);
    }
    if (k == 1700) {
      EXPECT_EQ(d.bus_state, hal::BusState::kRestarted);
    }
  }
  const firmware::TcuDiagnostics<double>& d = tcu->diagnostics();
  EXPECT_EQ(d.mode, firmware::OperatingMode::normal) << status_of(d);
  EXPECT_EQ(d.bus_off_events, 1U);
  EXPECT_EQ(port.stats().error_frames, 2U);
  EXPECT_EQ(reference->diagnostics().mode, firmware::OperatingMode::normal);
}

TEST(Lockstep, TheControllersErrorFramesReachTheTcuAsInSil) {
  std::unique_ptr<tcu_linux::LockstepSession> session;
  check_bus_off_and_restart(
      [&](tcu_linux::TcuPort& port, VcanLikeBus& bus, std::uint32_t k, std::int64_t) {
        if (!session) session = std::make_unique<tcu_linux::LockstepSession>(port);
        bus.queued.push_back(tick_frame(k));
        ASSERT_EQ(session->service(), 1U);
      });
}

TEST(Realtime, TheControllersErrorFramesReachTheTcuAsInSil) {
  std::unique_ptr<tcu_linux::RealtimeStepper> stepper;
  check_bus_off_and_restart(
      [&](tcu_linux::TcuPort& port, VcanLikeBus&, std::uint32_t, std::int64_t now_ns) {
        if (!stepper) stepper = std::make_unique<tcu_linux::RealtimeStepper>(port, &bench_clocks);
        stepper->step(now_ns);
      });
}

// A flood of foreign frames fills the step's buffer: the bus-off behind it still arrives,
// in the place of the newest data frame.
TEST(Lockstep, AFloodDoesNotHideABusOff) {
  VcanLikeBus bus;
  auto tcu = std::make_unique<firmware::Tcu<double>>();
  ASSERT_TRUE(tcu->configure(firmware::Calibration<double>{}).ok());
  tcu_linux::TcuPort port(*tcu, bus);
  tcu_linux::LockstepSession session(port);
  hal::CanFrame foreign{};
  foreign.id = 0x5AA;
  foreign.length = 1;
  for (std::size_t i = 0; i < tcu_linux::kRxFramesPerStep + 5; ++i)
    bus.queued.push_back(foreign);
  bus.queued.push_back(error_frame(hal::can_error::kBusOff));
  EXPECT_EQ(session.service(), 0U);
  EXPECT_EQ(session.pending(), tcu_linux::kRxFramesPerStep);
  EXPECT_EQ(port.stats().rx_buffer_full, 6U);  // 5 data frames, and the one that made room
  bus.queued.push_back(tick_frame(0));
  EXPECT_EQ(session.service(), 1U);
  EXPECT_EQ(tcu->diagnostics().bus_state, hal::BusState::kBusOff);
  EXPECT_EQ(tcu->diagnostics().bus_off_events, 1U);
  EXPECT_EQ(tcu->diagnostics().foreign_frames, tcu_linux::kRxFramesPerStep - 1);
  EXPECT_EQ(port.stats().error_frames, 1U);
}

TEST(Lockstep, GapsPeriodChangesAndMalformedTicksAreCounted) {
  Bench bench;
  tcu_linux::LockstepSession session(bench.port);
  for (const std::uint32_t k : {0U, 1U, 3U, 4U}) {
    ASSERT_EQ(bench.plant.send(tick_frame(k)), hal::SendStatus::kSent);
  }
  ASSERT_EQ(bench.plant.send(tick_frame(5, 2000)), hal::SendStatus::kSent);
  hal::CanFrame short_tick = tick_frame(6);
  short_tick.length = 4;
  ASSERT_EQ(bench.plant.send(short_tick), hal::SendStatus::kSent);
  EXPECT_EQ(session.service(), 5U);
  EXPECT_EQ(session.counters().ticks, 5U);
  EXPECT_EQ(session.counters().tick_gaps, 1U);
  EXPECT_EQ(session.counters().period_changes, 1U);
  EXPECT_EQ(session.counters().malformed_ticks, 1U);
  EXPECT_EQ(session.counters().last_tick, 5U);
  EXPECT_EQ(session.last_step_ns(), 10'000'000);  // 5 * 2000 us
  std::size_t acks = 0;
  for (const hal::CanFrame& frame : bench.received_by_plant())
    acks += frame.id == hil::HIL_TickAck::kFrameId ? 1U : 0U;
  EXPECT_EQ(acks, 5U);  // none for the malformed tick
}

TEST(Lockstep, StepsAllocateNothing) {
  Bench bench;
  tcu_linux::LockstepSession session(bench.port);
  long allocations = 0;
  for (std::uint32_t k = 0; k < 2000; ++k) {
    static_cast<void>(bench.send_vehicle_frames(k, static_cast<std::int64_t>(k) * 1'000'000));
    ASSERT_EQ(bench.plant.send(tick_frame(k)), hal::SendStatus::kSent);
    g_allocations = 0;
    g_counting = true;
    const std::size_t steps = session.service();
    g_counting = false;
    allocations += g_allocations.load();
    ASSERT_EQ(steps, 1U);
    static_cast<void>(bench.received_by_plant());
  }
  EXPECT_EQ(allocations, 0);
}

TEST(Realtime, AStepTakesEveryPendingFrameStampedWithItsTime) {
  Bench bench;
  tcu_linux::RealtimeStepper stepper(bench.port, &bench_clocks);
  for (std::uint32_t k = 0; k < 1000; ++k) {
    const std::int64_t now_ns = 123'000'000'000 + static_cast<std::int64_t>(k) * 1'000'000;
    const std::vector<hal::CanFrame> frames = bench.send_vehicle_frames(k, now_ns);
    g_allocations = 0;
    g_counting = true;
    stepper.step(now_ns);
    g_counting = false;
    ASSERT_EQ(g_allocations.load(), 0) << "step " << k;
    const std::vector<hal::CanFrame> expected = bench.reference_step(now_ns, frames);
    const std::vector<hal::CanFrame> got = bench.received_by_plant();
    ASSERT_EQ(got.size(), expected.size()) << "step " << k;
    for (std::size_t i = 0; i < got.size(); ++i)
      EXPECT_TRUE(same_frame(got[i], expected[i])) << "step " << k;
  }
  EXPECT_EQ(bench.tcu->diagnostics().mode, firmware::OperatingMode::normal)
      << status_of(bench.tcu->diagnostics());
  EXPECT_EQ(bench.tcu->diagnostics().rx[0].from_the_future, 0U);
}

// The kernel's receive stamps (the bench's CLOCK_REALTIME) reach the firmware on the loop's
// clock, so that its supervision judges them: a frame that waited more than three cycles is
// a delayed copy (replayed); one that arrived after the step woke but before the socket was
// drained (a stall between the two) counts as received at the step; one stamped after the
// socket was drained is not believed (from the future). The port used to overwrite every
// stamp with the step's time, and neither check ever saw a frame.
TEST(Realtime, KernelStampsAreMovedOntoTheLoopsClockAndJudged) {
  Bench bench;
  tcu_linux::RealtimeStepper stepper(bench.port, &bench_clocks);
  const auto ecu_data = [&bench](std::uint32_t k, std::int64_t stamp_ns) {
    std::vector<hal::CanFrame> frames;
    bench.vehicle.frames_at(k, frames);
    for (hal::CanFrame& frame : frames) {
      frame.timestamp_ns = kRealtimeStamp + stamp_ns;
      if (frame.id == can::ECU_EngineData::kFrameId) {
        EXPECT_EQ(bench.plant.send(frame), hal::SendStatus::kSent);
      }
    }
  };
  const auto engine = [&bench] { return bench.tcu->diagnostics().rx[0]; };
  std::int64_t now_ns = 50'000'000'000;
  g_bench_drained_ns = now_ns;
  ecu_data(0, now_ns - 1'000'000);  // 1 ms before the step: accepted
  stepper.step(now_ns);
  EXPECT_EQ(engine().accepted, 1U);
  now_ns += 5'000'000;
  g_bench_drained_ns = now_ns;
  ecu_data(5, now_ns - 20'000'000);  // waited 20 ms, beyond 3 x 5 ms: a delayed copy
  stepper.step(now_ns);
  EXPECT_EQ(engine().replayed, 1U);
  now_ns += 5'000'000;
  g_bench_drained_ns = now_ns + 6'000'000;  // the step stalled 6 ms before it read the socket
  ecu_data(10, now_ns + 5'000'000);         // arrived during the stall
  stepper.step(now_ns);
  EXPECT_EQ(engine().accepted, 2U);
  now_ns += 5'000'000;
  g_bench_drained_ns = now_ns;
  ecu_data(15, now_ns + 50'000'000);  // 50 ms after the socket was read: not believed
  stepper.step(now_ns);
  EXPECT_EQ(engine().from_the_future, 1U);
  g_bench_drained_ns = 0;
}

TEST(Realtime, TicksOnTheBusAreNotTheControllers) {
  Bench bench;
  tcu_linux::RealtimeStepper stepper(bench.port, &bench_clocks);
  ASSERT_EQ(bench.plant.send(tick_frame(1)), hal::SendStatus::kSent);
  stepper.step(1'000'000);
  EXPECT_EQ(bench.tcu->diagnostics().foreign_frames, 0U);
  EXPECT_EQ(bench.port.stats().hil_frames, 1U);
}

TEST(Realtime, AFullReceiveBufferLeavesTheRestForTheNextStep) {
  Bench bench;
  tcu_linux::RealtimeStepper stepper(bench.port, &bench_clocks);
  hal::CanFrame foreign{};
  foreign.id = 0x5AA;
  foreign.length = 1;
  for (std::size_t i = 0; i < tcu_linux::kRxFramesPerStep + 10; ++i)
    ASSERT_EQ(bench.plant.send(foreign), hal::SendStatus::kSent);
  stepper.step(1'000'000);
  EXPECT_EQ(bench.port.stats().rx_buffer_full, 1U);
  EXPECT_EQ(bench.tcu_node.pending(), 10U);
  stepper.step(2'000'000);
  EXPECT_EQ(bench.tcu_node.pending(), 0U);
  EXPECT_EQ(bench.port.stats().frames_received, tcu_linux::kRxFramesPerStep + 10);
}

}  // namespace
