// 100 000 frames in a burst: every frame is either received or counted as dropped, by the
// receiver (SO_RXQ_OVFL) or the sender (tx_dropped after the ENOBUFS retry policy).
#include <gtest/gtest.h>
#include <poll.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <iostream>
#include <thread>

#include "flyshift/hal/socketcan_bus.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hal {
namespace {

constexpr std::uint32_t kBurstFrames = 100'000;
constexpr std::uint32_t kBurstId = 0x100;
constexpr std::uint32_t kMarkerId = 0x7FF;

CanFrame sequence_frame(std::uint32_t sequence) {
  const std::array<std::uint8_t, 4> bytes{
      static_cast<std::uint8_t>(sequence), static_cast<std::uint8_t>(sequence >> 8U),
      static_cast<std::uint8_t>(sequence >> 16U), static_cast<std::uint8_t>(sequence >> 24U)};
  return CanFrame::classic(kBurstId, bytes);
}

std::uint32_t sequence_of(const CanFrame& frame) {
  return static_cast<std::uint32_t>(frame.data[0]) |
         (static_cast<std::uint32_t>(frame.data[1]) << 8U) |
         (static_cast<std::uint32_t>(frame.data[2]) << 16U) |
         (static_cast<std::uint32_t>(frame.data[3]) << 24U);
}

struct Tally {
  std::uint64_t received = 0;
  std::uint64_t out_of_order = 0;
  std::int64_t last_sequence = -1;

  void count(const CanFrame& frame) {
    const auto sequence = static_cast<std::int64_t>(sequence_of(frame));
    if (sequence <= last_sequence || sequence >= kBurstFrames) {
      ++out_of_order;
    }
    last_sequence = sequence;
    ++received;
  }
};

// Receives everything queued right now.
void drain(SocketCanBus& bus, Tally& tally) {
  CanFrame frame;
  while (bus.receive(frame) == ReceiveStatus::kReceived) {
    if (frame.id == kBurstId) {
      tally.count(frame);
    }
  }
}

// The marker is sent into an empty queue, so it cannot be dropped; the SO_RXQ_OVFL count it
// arrives with covers every drop of the burst.
void receive_marker(SocketCanBus& receiver, SocketCanBus& sender) {
  ASSERT_EQ(sender.send(CanFrame::classic(kMarkerId, {})), SendStatus::kSent);
  pollfd readable{receiver.native_handle(), POLLIN, 0};
  ASSERT_GT(::poll(&readable, 1, 10'000), 0) << "marker frame lost";
  CanFrame frame;
  ASSERT_EQ(receiver.receive(frame), ReceiveStatus::kReceived);
  ASSERT_EQ(frame.id, kMarkerId);
}

void expect_every_frame_accounted_for(const SocketCanBus& sender, const SocketCanBus& receiver,
                                      const Tally& tally) {
  const BusCounters tx = sender.counters();
  const BusCounters rx = receiver.counters();
  const std::uint64_t sent_burst = tx.tx_frames - 1;  // minus the marker
  EXPECT_EQ(sent_burst + tx.tx_dropped, kBurstFrames);
  EXPECT_EQ(tally.received + rx.rx_dropped, sent_burst)
      << "received " << tally.received << ", dropped " << rx.rx_dropped;
  EXPECT_EQ(tally.out_of_order, 0U);
  std::cout << "burst: sent " << sent_burst << " (tx retries " << tx.tx_retries << ", tx dropped "
            << tx.tx_dropped << "), received " << tally.received << ", rx dropped " << rx.rx_dropped
            << "\n";
}

TEST(Burst, OverflowingReceiverCountsEveryDrop) {
  SocketCanBus sender;
  SocketCanBus receiver;
  SocketCanOptions small_buffer;
  small_buffer.receive_buffer_bytes = 4096;  // the kernel's minimum, roughly: forces drops
  ASSERT_EQ(sender.open(vcan_test::vcan0()), OpenStatus::kOk) << sender.last_error();
  ASSERT_EQ(receiver.open(vcan_test::vcan0(), small_buffer), OpenStatus::kOk);
  for (std::uint32_t i = 0; i < kBurstFrames; ++i) {
    const SendStatus status = sender.send(sequence_frame(i));
    ASSERT_TRUE(status == SendStatus::kSent || status == SendStatus::kTxBufferFull)
        << sender.last_error();
  }
  Tally tally;
  drain(receiver, tally);
  receive_marker(receiver, sender);
  expect_every_frame_accounted_for(sender, receiver, tally);
  EXPECT_GT(receiver.counters().rx_dropped, 0U) << "the drop path was not exercised";
}

TEST(Burst, ConcurrentReceiverAccountsForEveryFrame) {
  SocketCanBus sender;
  SocketCanBus receiver;
  ASSERT_EQ(sender.open(vcan_test::vcan0()), OpenStatus::kOk) << sender.last_error();
  ASSERT_EQ(receiver.open(vcan_test::vcan0()), OpenStatus::kOk);
  std::atomic<bool> burst_done{false};
  std::atomic<bool> drained{false};
  Tally tally;
  std::thread reader([&] {
    pollfd readable{receiver.native_handle(), POLLIN, 0};
    while (!burst_done.load(std::memory_order_acquire)) {
      if (::poll(&readable, 1, 50) > 0) {
        drain(receiver, tally);
      }
    }
    drain(receiver, tally);  // the sender has finished: what is not queued now was dropped
    drained.store(true, std::memory_order_release);
  });
  for (std::uint32_t i = 0; i < kBurstFrames; ++i) {
    const SendStatus status = sender.send(sequence_frame(i));
    ASSERT_TRUE(status == SendStatus::kSent || status == SendStatus::kTxBufferFull)
        << sender.last_error();
  }
  burst_done.store(true, std::memory_order_release);
  reader.join();
  ASSERT_TRUE(drained.load(std::memory_order_acquire));
  receive_marker(receiver, sender);
  expect_every_frame_accounted_for(sender, receiver, tally);
}

}  // namespace
}  // namespace flyshift::hal
