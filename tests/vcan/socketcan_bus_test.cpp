// SocketCanBus against the kernel's vcan: two of our buses on one interface, filters, FD,
// remote frames, self-reception, error frames, timestamps, bad interfaces.
#include "flyshift/hal/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "child_process.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hal {
namespace {

using vcan_test::vcan0;

// Waits (poll, bounded so that a lost frame fails instead of hanging) for the next frame.
ReceiveStatus receive_waiting(SocketCanBus& bus, CanFrame& frame, int give_up_ms = 10'000) {
  pollfd readable{bus.native_handle(), POLLIN, 0};
  if (::poll(&readable, 1, give_up_ms) <= 0) {
    return ReceiveStatus::kEmpty;
  }
  return bus.receive(frame);
}

class SocketCanBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(a_.open(vcan0()), OpenStatus::kOk) << a_.last_error();
    ASSERT_EQ(b_.open(vcan0()), OpenStatus::kOk) << b_.last_error();
  }
  SocketCanBus a_;
  SocketCanBus b_;
};

TEST_F(SocketCanBusTest, ClassicFramesTravelBothWays) {
  constexpr std::array<std::uint8_t, 8> kBytes{1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<CanFrame> frames = {
      CanFrame::classic(0x123, kBytes), CanFrame::classic(0x000, {}),
      CanFrame::classic(0x1ABCDEF0, std::span(kBytes).first(3), true), CanFrame::remote(0x7FF, 4),
      CanFrame::remote(0x1FFFFFFF, 0, true)};
  for (const CanFrame& sent : frames) {
    ASSERT_EQ(a_.send(sent), SendStatus::kSent) << a_.last_error();
    CanFrame got;
    ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
    EXPECT_TRUE(got.same_content(sent)) << "id " << sent.id;
    ASSERT_EQ(b_.send(sent), SendStatus::kSent);
    ASSERT_EQ(receive_waiting(a_, got), ReceiveStatus::kReceived);
    EXPECT_TRUE(got.same_content(sent));
  }
  EXPECT_EQ(a_.counters().tx_frames, frames.size());
  EXPECT_EQ(b_.counters().rx_frames, frames.size());
}

TEST_F(SocketCanBusTest, FdFramesWithEveryLengthWhenTheMtuAllows) {
  ASSERT_TRUE(a_.supports_fd()) << "vcan MTU is not CANFD_MTU";
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(0xA0 + i);
  }
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    CanFrame sent = CanFrame::fd(0x300U + dlc, std::span(bytes).first(fd_dlc_to_length(dlc)),
                                 dlc % 2 == 0, dlc % 3 == 0);
    sent.set(CanFlag::kEsi, dlc % 5 == 0);
    ASSERT_EQ(a_.send(sent), SendStatus::kSent) << a_.last_error();
    CanFrame got;
    ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
    EXPECT_TRUE(got.same_content(sent)) << "dlc " << int{dlc};
  }
}

TEST(SocketCanBus, FdIsRefusedWhenDisabled) {
  SocketCanBus classic;
  SocketCanOptions options;
  options.enable_fd = false;
  ASSERT_EQ(classic.open(vcan0(), options), OpenStatus::kOk) << classic.last_error();
  EXPECT_FALSE(classic.supports_fd());
  EXPECT_EQ(classic.send(CanFrame::fd(0x1, {})), SendStatus::kFdNotSupported);
  EXPECT_EQ(classic.send(CanFrame::classic(0x800, {})), SendStatus::kInvalidFrame);
}

// An interface with the classic MTU: FD stays off although the options ask for it, FD
// frames are refused before they reach the kernel, classic frames travel.
TEST(SocketCanBus, FdIsOffWhenTheMtuIsClassic) {
  SocketCanBus sender;
  SocketCanBus receiver;
  ASSERT_EQ(sender.open(vcan_test::vcan_classic()), OpenStatus::kOk) << sender.last_error();
  ASSERT_EQ(receiver.open(vcan_test::vcan_classic()), OpenStatus::kOk) << receiver.last_error();
  EXPECT_FALSE(sender.supports_fd());
  const std::array<std::uint8_t, 12> bytes{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_EQ(sender.send(CanFrame::fd(0x42, bytes)), SendStatus::kFdNotSupported);
  const CanFrame classic = CanFrame::classic(0x43, std::span(bytes).first(8));
  ASSERT_EQ(sender.send(classic), SendStatus::kSent) << sender.last_error();
  CanFrame got;
  ASSERT_EQ(receive_waiting(receiver, got), ReceiveStatus::kReceived);
  EXPECT_TRUE(got.same_content(classic));
  EXPECT_FALSE(got.is_fd());
  EXPECT_EQ(receive_waiting(receiver, got, 200), ReceiveStatus::kEmpty);  // the FD frame never went
}

TEST_F(SocketCanBusTest, OwnFramesAreNotReceivedButOtherSocketsSeeThem) {
  ASSERT_EQ(a_.send(CanFrame::classic(0x10, {})), SendStatus::kSent);
  ASSERT_EQ(a_.send(CanFrame::classic(0x11, {})), SendStatus::kSent);
  CanFrame got;
  ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
  EXPECT_EQ(got.id, 0x10U);
  ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
  EXPECT_EQ(got.id, 0x11U);
  // b has received both, so both have passed the loopback: none reached a itself.
  EXPECT_EQ(a_.receive(got), ReceiveStatus::kEmpty);

  SocketCanBus echo;
  SocketCanOptions options;
  options.receive_own_messages = true;
  ASSERT_EQ(echo.open(vcan0(), options), OpenStatus::kOk);
  ASSERT_EQ(echo.send(CanFrame::classic(0x12, {})), SendStatus::kSent);
  ASSERT_EQ(receive_waiting(echo, got), ReceiveStatus::kReceived);
  EXPECT_EQ(got.id, 0x12U);
}

TEST_F(SocketCanBusTest, KernelFiltersPassOnlyWhatMatches) {
  const std::array<CanFilter, 3> filters{CanFilter::exact(0x100),
                                         CanFilter{0x200, 0x700, FrameFormat::kStandard, false},
                                         CanFilter::exact(0x18FEF100, true)};
  ASSERT_EQ(b_.set_filters(filters), FilterStatus::kOk) << b_.last_error();
  const std::vector<std::pair<CanFrame, bool>> cases = {
      {CanFrame::classic(0x100, {}), true},
      {CanFrame::classic(0x101, {}), false},
      {CanFrame::classic(0x2AB, {}), true},
      {CanFrame::classic(0x100, {}, true), false},
      {CanFrame::classic(0x18FEF100, {}, true), true},
      {CanFrame::classic(0x300, {}), false},
      {CanFrame::remote(0x100, 2), true}};
  for (const auto& [frame, _] : cases) {
    ASSERT_EQ(a_.send(frame), SendStatus::kSent);
  }
  ASSERT_EQ(a_.send(CanFrame::classic(0x100, {})), SendStatus::kSent);  // end marker
  std::vector<CanFrame> expected;
  for (const auto& [frame, passes] : cases) {
    if (passes) {
      expected.push_back(frame);
    }
  }
  expected.push_back(CanFrame::classic(0x100, {}));
  for (const CanFrame& want : expected) {
    CanFrame got;
    ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
    EXPECT_TRUE(got.same_content(want))
        << "expected id " << std::hex << want.id << " got " << got.id;
  }
  CanFrame extra;
  EXPECT_EQ(b_.receive(extra), ReceiveStatus::kEmpty);

  const std::array<CanFilter, 1> inverted{CanFilter{0x100, 0x7FF, FrameFormat::kStandard, true}};
  ASSERT_EQ(b_.set_filters(inverted), FilterStatus::kOk);
  ASSERT_EQ(a_.send(CanFrame::classic(0x100, {})), SendStatus::kSent);
  ASSERT_EQ(a_.send(CanFrame::classic(0x101, {})), SendStatus::kSent);
  CanFrame got;
  ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
  EXPECT_EQ(got.id, 0x101U);

  std::array<CanFilter, kMaxCanFilters + 1> too_many{};
  EXPECT_EQ(b_.set_filters(too_many), FilterStatus::kTooManyFilters);
}

TEST_F(SocketCanBusTest, EmptyFilterListReceivesNoDataFrames) {
  ASSERT_EQ(b_.set_filters({}), FilterStatus::kOk);
  SocketCanBus witness;
  ASSERT_EQ(witness.open(vcan0()), OpenStatus::kOk);
  ASSERT_EQ(a_.send(CanFrame::classic(0x55, {})), SendStatus::kSent);
  CanFrame got;
  ASSERT_EQ(receive_waiting(witness, got), ReceiveStatus::kReceived);  // it has been delivered
  EXPECT_EQ(b_.receive(got), ReceiveStatus::kEmpty);
}

// Error frames injected with a plain raw socket, as a CAN controller driver would report
// them. Finding: vcan forwards a frame with CAN_ERR_FLAG in can_id like any other; the
// sender needs no option (no CAN_RAW_ERR_FILTER, no privileges beyond opening the raw
// socket), and only receivers that subscribed the error class in CAN_RAW_ERR_FILTER get
// it; data filters (CAN_RAW_FILTER) do not apply to it.
class ErrorFrameInjector {
 public:
  explicit ErrorFrameInjector(const std::string& interface)
      : fd_(::socket(PF_CAN, SOCK_RAW, CAN_RAW)) {
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(::if_nametoindex(interface.c_str()));
    bound_ = fd_ >= 0 && address.can_ifindex > 0 &&
             ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  }
  ErrorFrameInjector(const ErrorFrameInjector&) = delete;
  ErrorFrameInjector& operator=(const ErrorFrameInjector&) = delete;
  ErrorFrameInjector(ErrorFrameInjector&&) = delete;
  ErrorFrameInjector& operator=(ErrorFrameInjector&&) = delete;
  ~ErrorFrameInjector() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  [[nodiscard]] bool ready() const { return bound_; }
  // Whether a frame is waiting on this socket (which has no CAN_RAW_ERR_FILTER).
  [[nodiscard]] bool has_pending_frame() const {
    can_frame frame{};
    return ::recv(fd_, &frame, sizeof frame, MSG_DONTWAIT) > 0;
  }
  [[nodiscard]] bool inject(canid_t error_class, std::array<std::uint8_t, 8> data = {}) const {
    can_frame frame{};
    frame.can_id = CAN_ERR_FLAG | error_class;
    frame.len = CAN_ERR_DLC;
    std::copy(data.begin(), data.end(), std::begin(frame.data));
    return ::write(fd_, &frame, sizeof frame) == static_cast<ssize_t>(sizeof frame);
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
};

TEST_F(SocketCanBusTest, ErrorFramesAreDecodedIntoTheBusState) {
  const ErrorFrameInjector injector(vcan0());
  const ErrorFrameInjector plain_listener(vcan0());
  ASSERT_TRUE(injector.ready());
  ASSERT_TRUE(plain_listener.ready());
  // Data filters must not hide error frames.
  const std::array<CanFilter, 1> only_0x7{CanFilter::exact(0x7)};
  ASSERT_EQ(b_.set_filters(only_0x7), FilterStatus::kOk);
  EXPECT_EQ(b_.state(), BusState::kErrorActive);

  struct Step {
    canid_t error_class;
    std::uint8_t controller;
    BusState expected;
  };
  const std::vector<Step> steps = {
      {CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING, BusState::kErrorWarning},
      {CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE, BusState::kErrorPassive},
      {CAN_ERR_BUSOFF, 0, BusState::kBusOff},
      {CAN_ERR_RESTARTED, 0, BusState::kRestarted},
      {CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE, BusState::kErrorActive},
      {CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW, BusState::kErrorActive},
  };
  for (const Step& step : steps) {
    std::array<std::uint8_t, 8> data{};
    data[1] = step.controller;
    ASSERT_TRUE(injector.inject(step.error_class, data));
    CanFrame got;
    ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
    EXPECT_TRUE(got.is_error());
    EXPECT_EQ(got.id, step.error_class);
    EXPECT_EQ(b_.state(), step.expected) << to_string(b_.state());
    // b has it, so delivery is done: a socket that did not subscribe errors got nothing.
    EXPECT_FALSE(plain_listener.has_pending_frame());
  }
  const BusCounters counters = b_.counters();
  EXPECT_EQ(counters.error_frames, steps.size());
  EXPECT_EQ(counters.bus_off_events, 1U);
  EXPECT_EQ(counters.restarts, 1U);
  EXPECT_EQ(counters.controller_overruns, 1U);

  // Our own send() of an error frame takes the same path.
  CanFrame bus_off;
  bus_off.set(CanFlag::kError);
  bus_off.id = can_error::kBusOff;
  bus_off.length = 8;
  ASSERT_EQ(a_.send(bus_off), SendStatus::kSent) << a_.last_error();
  CanFrame got;
  ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
  EXPECT_EQ(b_.state(), BusState::kBusOff);
}

TEST_F(SocketCanBusTest, KernelTimestampsNeverGoBackAndFollowTheWallClock) {
  timespec before{};
  ASSERT_EQ(clock_gettime(CLOCK_REALTIME, &before), 0);
  const std::int64_t before_ns = before.tv_sec * 1'000'000'000LL + before.tv_nsec;
  std::int64_t previous_ns = 0;
  for (std::uint32_t i = 0; i < 2000; ++i) {
    ASSERT_EQ(a_.send(CanFrame::classic(i & 0x7FFU, {})), SendStatus::kSent);
    CanFrame got;
    ASSERT_EQ(receive_waiting(b_, got), ReceiveStatus::kReceived);
    ASSERT_GE(got.timestamp_ns, previous_ns) << "frame " << i;
    previous_ns = got.timestamp_ns;
  }
  timespec after{};
  ASSERT_EQ(clock_gettime(CLOCK_REALTIME, &after), 0);
  const std::int64_t after_ns = after.tv_sec * 1'000'000'000LL + after.tv_nsec;
  // The kernel stamps with CLOCK_REALTIME: every stamp lies inside the test's own span.
  EXPECT_GE(previous_ns, before_ns);
  EXPECT_LE(previous_ns, after_ns);
}

TEST(SocketCanBus, MissingInterfaceGivesAClearError) {
  SocketCanBus bus;
  EXPECT_EQ(bus.open("nosuchcan0"), OpenStatus::kNoSuchInterface);
  EXPECT_NE(bus.last_error().find("nosuchcan0"), std::string::npos) << bus.last_error();
  EXPECT_NE(bus.last_error().find("no such CAN interface"), std::string::npos);
  EXPECT_FALSE(bus.is_open());
  EXPECT_EQ(bus.send(CanFrame::classic(1, {})), SendStatus::kIoError);
  CanFrame frame;
  EXPECT_EQ(bus.receive(frame), ReceiveStatus::kIoError);
}

TEST(SocketCanBus, InterfaceThatIsDownGivesAClearError) {
  SocketCanBus bus;
  const std::string down = vcan_test::vcan_down();
  EXPECT_EQ(bus.open(down), OpenStatus::kInterfaceDown) << bus.last_error();
  EXPECT_NE(bus.last_error().find(down + ": interface is down"), std::string::npos)
      << bus.last_error();
}

TEST(SocketCanBus, NonCanInterfaceAndBadNamesAreRefused) {
  SocketCanBus bus;
  EXPECT_EQ(bus.open("lo"), OpenStatus::kNotCanInterface) << bus.last_error();
  EXPECT_EQ(bus.open(""), OpenStatus::kBadInterfaceName);
  EXPECT_EQ(bus.open("a_name_longer_than_15"), OpenStatus::kBadInterfaceName);
}

// The interface going down under an open bus (a cable pulled, `ip link set down`): send()
// says so instead of failing silently, and works again once the link is back. Each test
// run has interfaces of its own (run-with-vcan), so this disturbs no other test.
TEST(SocketCanBus, InterfaceGoingDownIsReportedAndRecovers) {
  const std::string interface = vcan_test::vcan1();
  SocketCanBus bus;
  ASSERT_EQ(bus.open(interface), OpenStatus::kOk) << bus.last_error();
  std::string output;
  ASSERT_EQ(vcan_test::run_command({"ip", "link", "set", "down", interface}, output), 0) << output;
  // The kernel leaves the socket one pending ENETDOWN, reported by the next call...
  CanFrame frame;
  EXPECT_EQ(bus.receive(frame), ReceiveStatus::kIoError);
  EXPECT_NE(bus.last_error().find("Network is down"), std::string::npos) << bus.last_error();
  // ...and every send() while the link is down is refused as such.
  EXPECT_EQ(bus.send(CanFrame::classic(0x1, {})), SendStatus::kBusOff);
  EXPECT_NE(bus.last_error().find(interface + ": interface down"), std::string::npos)
      << bus.last_error();
  EXPECT_EQ(bus.send(CanFrame::classic(0x1, {})), SendStatus::kBusOff);
  ASSERT_EQ(vcan_test::run_command({"ip", "link", "set", "up", interface}, output), 0) << output;
  EXPECT_EQ(bus.receive(frame), ReceiveStatus::kEmpty) << bus.last_error();
  EXPECT_EQ(bus.send(CanFrame::classic(0x1, {})), SendStatus::kSent) << bus.last_error();
}

// The retry policy when the device queue is full. A plug qdisc (sch_plug) holds every frame
// until released, so the queue fills after `limit` bytes (5 classic frames of 16 bytes)
// and the kernel answers ENOBUFS: each refused frame is retried max_send_retries times,
// then returned as kTxBufferFull and counted. Receivers on the same host get exactly the
// frames send() accepted (the CAN core loops a frame back only once it is queued).
TEST(SocketCanBus, FullTransmitQueueIsRetriedThenCountedNeverLost) {
  const std::string interface = vcan_test::vcan1();
  std::string output;
  ASSERT_EQ(vcan_test::run_command(
                {"tc", "qdisc", "add", "dev", interface, "root", "plug", "limit", "80"}, output),
            0)
      << "cannot add a plug qdisc (tc, sch_plug): " << output;
  SocketCanOptions options;
  options.max_send_retries = 2;
  options.retry_wait_ns = 10'000;
  SocketCanBus sender;
  SocketCanBus receiver;
  ASSERT_EQ(sender.open(interface, options), OpenStatus::kOk) << sender.last_error();
  ASSERT_EQ(receiver.open(interface), OpenStatus::kOk) << receiver.last_error();

  constexpr int kAttempts = 12;
  int sent = 0;
  int refused = 0;
  for (int i = 0; i < kAttempts; ++i) {
    const SendStatus status = sender.send(CanFrame::classic(0x200, {}));
    if (status == SendStatus::kSent) {
      ++sent;
    } else {
      ASSERT_EQ(status, SendStatus::kTxBufferFull) << sender.last_error();
      ++refused;
    }
  }
  EXPECT_EQ(sent, 5);
  EXPECT_EQ(refused, kAttempts - 5);
  EXPECT_NE(sender.last_error().find("transmit queue full"), std::string::npos)
      << sender.last_error();
  const BusCounters tx = sender.counters();
  EXPECT_EQ(tx.tx_frames, static_cast<std::uint64_t>(sent));
  EXPECT_EQ(tx.tx_dropped, static_cast<std::uint64_t>(refused));
  EXPECT_EQ(tx.tx_retries, static_cast<std::uint64_t>(refused * options.max_send_retries));

  ASSERT_EQ(vcan_test::run_command({"tc", "qdisc", "del", "dev", interface, "root"}, output), 0)
      << output;
  ASSERT_EQ(sender.send(CanFrame::classic(0x7FF, {})), SendStatus::kSent) << sender.last_error();
  int received = 0;
  for (;;) {
    CanFrame frame;
    ASSERT_EQ(receive_waiting(receiver, frame), ReceiveStatus::kReceived);
    if (frame.id == 0x7FF) {
      break;
    }
    ++received;
  }
  EXPECT_EQ(received, sent);
}

TEST(SocketCanBus, InterfacesAreSeparateBuses) {
  SocketCanBus on0;
  SocketCanBus on1;
  SocketCanBus also_on0;
  ASSERT_EQ(on0.open(vcan0()), OpenStatus::kOk);
  ASSERT_EQ(on1.open(vcan_test::vcan1()), OpenStatus::kOk) << on1.last_error();
  ASSERT_EQ(also_on0.open(vcan0()), OpenStatus::kOk);
  ASSERT_EQ(on0.send(CanFrame::classic(0x42, {})), SendStatus::kSent);
  CanFrame got;
  ASSERT_EQ(receive_waiting(also_on0, got), ReceiveStatus::kReceived);
  EXPECT_EQ(on1.receive(got), ReceiveStatus::kEmpty);
}

}  // namespace
}  // namespace flyshift::hal
