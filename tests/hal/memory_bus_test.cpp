#include "flyshift/hal/memory_bus.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>

namespace flyshift::hal {
namespace {

constexpr std::array<std::uint8_t, 3> kBytes{0x11, 0x22, 0x33};

TEST(MemoryBus, FansOutToEveryOtherNodeButNotTheSender) {
  MemoryBus bus;
  StaticMemoryBusNode<4> a(bus);
  StaticMemoryBusNode<4> b(bus);
  StaticMemoryBusNode<4> c(bus);
  EXPECT_EQ(bus.node_count(), 3U);

  ASSERT_EQ(a.send(CanFrame::classic(0x100, kBytes)), SendStatus::kSent);
  CanFrame frame;
  ASSERT_EQ(b.receive(frame), ReceiveStatus::kReceived);
  EXPECT_TRUE(frame.same_content(CanFrame::classic(0x100, kBytes)));
  ASSERT_EQ(c.receive(frame), ReceiveStatus::kReceived);
  EXPECT_EQ(a.receive(frame), ReceiveStatus::kEmpty);
  EXPECT_EQ(a.counters().tx_frames, 1U);
  EXPECT_EQ(b.counters().rx_frames, 1U);
}

TEST(MemoryBus, KeepsOrderPerReceiver) {
  MemoryBus bus;
  StaticMemoryBusNode<8> sender(bus);
  StaticMemoryBusNode<8> receiver(bus);
  for (std::uint32_t id = 1; id <= 5; ++id) {
    ASSERT_EQ(sender.send(CanFrame::classic(id, kBytes)), SendStatus::kSent);
  }
  CanFrame frame;
  for (std::uint32_t id = 1; id <= 5; ++id) {
    ASSERT_EQ(receiver.receive(frame), ReceiveStatus::kReceived);
    EXPECT_EQ(frame.id, id);
  }
}

TEST(MemoryBus, FiltersPerNode) {
  MemoryBus bus;
  StaticMemoryBusNode<4> sender(bus);
  StaticMemoryBusNode<4> only_0x200(bus);
  StaticMemoryBusNode<4> nothing(bus);
  const std::array<CanFilter, 1> filters{CanFilter::exact(0x200)};
  ASSERT_EQ(only_0x200.set_filters(filters), FilterStatus::kOk);
  ASSERT_EQ(nothing.set_filters({}), FilterStatus::kOk);

  ASSERT_EQ(sender.send(CanFrame::classic(0x100, kBytes)), SendStatus::kSent);
  ASSERT_EQ(sender.send(CanFrame::classic(0x200, kBytes)), SendStatus::kSent);
  CanFrame frame;
  ASSERT_EQ(only_0x200.receive(frame), ReceiveStatus::kReceived);
  EXPECT_EQ(frame.id, 0x200U);
  EXPECT_EQ(only_0x200.receive(frame), ReceiveStatus::kEmpty);
  EXPECT_EQ(nothing.receive(frame), ReceiveStatus::kEmpty);
  EXPECT_EQ(nothing.counters().rx_dropped, 0U);  // filtered is not dropped
}

TEST(MemoryBus, RefusesMoreFiltersThanItKeeps) {
  MemoryBus bus;
  StaticMemoryBusNode<1> node(bus);
  std::array<CanFilter, kMaxCanFilters + 1> filters{};
  EXPECT_EQ(node.set_filters(filters), FilterStatus::kTooManyFilters);
}

TEST(MemoryBus, CountsEveryFrameAFullQueueDrops) {
  MemoryBus bus;
  StaticMemoryBusNode<4> sender(bus);
  StaticMemoryBusNode<3> slow(bus);
  for (std::uint32_t id = 0; id < 10; ++id) {
    ASSERT_EQ(sender.send(CanFrame::classic(id, kBytes)), SendStatus::kSent);
  }
  EXPECT_EQ(slow.pending(), 3U);
  EXPECT_EQ(slow.counters().rx_dropped, 7U);
  CanFrame frame;
  ASSERT_EQ(slow.receive(frame), ReceiveStatus::kReceived);
  EXPECT_EQ(frame.id, 0U);  // the oldest frames are kept, the newest dropped, as in a socket
}

TEST(MemoryBus, StampsFramesWithItsClock) {
  SimulatedClock clock(5'000);
  MemoryBus bus(&clock);
  StaticMemoryBusNode<2> a(bus);
  StaticMemoryBusNode<2> b(bus);
  ASSERT_EQ(a.send(CanFrame::classic(0x1, kBytes)), SendStatus::kSent);
  ASSERT_TRUE(clock.advance_ns(1'000));
  ASSERT_EQ(a.send(CanFrame::classic(0x2, kBytes)), SendStatus::kSent);
  CanFrame frame;
  ASSERT_EQ(b.receive(frame), ReceiveStatus::kReceived);
  EXPECT_EQ(frame.timestamp_ns, 5'000);
  ASSERT_EQ(b.receive(frame), ReceiveStatus::kReceived);
  EXPECT_EQ(frame.timestamp_ns, 6'000);
}

TEST(MemoryBus, RejectsInvalidFramesAndFdOnAClassicBus) {
  MemoryBus classic_bus(nullptr, false);
  StaticMemoryBusNode<2> node(classic_bus);
  EXPECT_FALSE(node.supports_fd());
  EXPECT_EQ(node.send(CanFrame::classic(0x800, kBytes)), SendStatus::kInvalidFrame);
  EXPECT_EQ(node.send(CanFrame::fd(0x100, kBytes)), SendStatus::kFdNotSupported);
  EXPECT_EQ(node.counters().tx_frames, 0U);
}

TEST(MemoryBus, CarriesFdFrames) {
  MemoryBus bus;
  StaticMemoryBusNode<2> a(bus);
  StaticMemoryBusNode<2> b(bus);
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(i);
  }
  const CanFrame sent = CanFrame::fd(0x1234567, bytes, true, true);
  ASSERT_EQ(a.send(sent), SendStatus::kSent);
  CanFrame got;
  ASSERT_EQ(b.receive(got), ReceiveStatus::kReceived);
  EXPECT_TRUE(got.same_content(sent));
}

TEST(MemoryBus, ErrorFramesDriveTheBusStateAndReachReceivers) {
  MemoryBus bus;
  StaticMemoryBusNode<2> node(bus);
  std::array<CanFilter, 1> filters{CanFilter::exact(0x7)};
  ASSERT_EQ(node.set_filters(filters), FilterStatus::kOk);
  CanFrame bus_off;
  bus_off.id = can_error::kBusOff;
  bus_off.length = 8;
  bus.inject_error_frame(bus_off);
  EXPECT_EQ(node.state(), BusState::kBusOff);
  EXPECT_EQ(node.counters().bus_off_events, 1U);
  EXPECT_EQ(node.send(CanFrame::classic(0x1, kBytes)), SendStatus::kBusOff);
  CanFrame frame;
  ASSERT_EQ(node.receive(frame), ReceiveStatus::kReceived);  // filters do not stop it
  EXPECT_TRUE(frame.is_error());

  CanFrame restarted;
  restarted.id = can_error::kRestarted;
  restarted.length = 8;
  bus.inject_error_frame(restarted);
  EXPECT_EQ(node.state(), BusState::kRestarted);
  EXPECT_EQ(node.send(CanFrame::classic(0x1, kBytes)), SendStatus::kSent);
}

TEST(MemoryBus, StateFollowsErrorFramesEvenWhenTheQueueIsFull) {
  MemoryBus bus;
  StaticMemoryBusNode<1> sender(bus);
  StaticMemoryBusNode<1> receiver(bus);
  ASSERT_EQ(sender.send(CanFrame::classic(0x1, kBytes)), SendStatus::kSent);
  CanFrame passive;
  passive.id = can_error::kController;
  passive.length = 8;
  passive.data[1] = can_error::kCtrlTxPassive;
  bus.inject_error_frame(passive);
  EXPECT_EQ(receiver.state(), BusState::kErrorPassive);
  EXPECT_EQ(receiver.counters().rx_dropped, 1U);
}

TEST(MemoryBus, NodesDetachCleanlyInAnyOrder) {
  MemoryBus bus;
  StaticMemoryBusNode<2> first(bus);
  {
    StaticMemoryBusNode<2> middle(bus);
    StaticMemoryBusNode<2> last(bus);
    EXPECT_EQ(bus.node_count(), 3U);
  }
  EXPECT_EQ(bus.node_count(), 1U);
  StaticMemoryBusNode<2> again(bus);
  ASSERT_EQ(first.send(CanFrame::classic(0x1, kBytes)), SendStatus::kSent);
  EXPECT_EQ(again.pending(), 1U);
}

TEST(MemoryBus, NodeOutlivingItsBusRefusesToSend) {
  auto bus = std::make_unique<MemoryBus>();
  StaticMemoryBusNode<2> node(*bus);
  bus.reset();
  EXPECT_EQ(node.send(CanFrame::classic(0x1, kBytes)), SendStatus::kIoError);
}

}  // namespace
}  // namespace flyshift::hal
