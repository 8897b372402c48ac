// SocketCanBus against independent clients on the same vcan: can-utils (cansend,
// candump -L) and python-can (socketcan interface), in both directions.
#include <gtest/gtest.h>
#include <poll.h>

#include <array>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "flyshift/hal/socketcan_bus.hpp"
#include "vcan_environment.hpp"

namespace flyshift::hal {
namespace {

using vcan_test::ChildProcess;
using vcan_test::vcan0;

ReceiveStatus receive_waiting(SocketCanBus& bus, CanFrame& frame) {
  pollfd readable{bus.native_handle(), POLLIN, 0};
  if (::poll(&readable, 1, 10'000) <= 0) {
    return ReceiveStatus::kEmpty;
  }
  return bus.receive(frame);
}

std::vector<CanFrame> test_frames() {
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);
  }
  return {CanFrame::classic(0x123, std::span(bytes).first(4)),
          CanFrame::classic(0x000, {}),
          CanFrame::classic(0x1ABCDEF0, std::span(bytes).first(8), true),
          CanFrame::remote(0x321, 3),
          CanFrame::fd(0x456, std::span(bytes).first(12)),
          CanFrame::fd(0x1F000001, std::span(bytes).first(64), true, true)};
}

// The candump text of a frame (without timestamp and interface), e.g. "123#11223344".
std::string candump_body(const CanFrame& frame) {
  std::array<char, 256> buffer{};
  const std::size_t n = format_candump_line(frame, "x", buffer);
  const std::string line(buffer.data(), n);
  return line.substr(line.find(" x ") + 3, line.size() - line.find(" x ") - 4);
}

TEST(CanUtils, CansendFramesReachSocketCanBus) {
  SocketCanBus bus;
  ASSERT_EQ(bus.open(vcan0()), OpenStatus::kOk) << bus.last_error();
  for (const CanFrame& frame : test_frames()) {
    std::string output;
    const std::string body = candump_body(frame);
    ASSERT_EQ(vcan_test::run_command({"cansend", vcan0(), body}, output), 0)
        << "cansend " << body << ": " << output;
    CanFrame got;
    ASSERT_EQ(receive_waiting(bus, got), ReceiveStatus::kReceived) << body;
    EXPECT_TRUE(got.same_content(frame)) << body << " arrived as " << candump_body(got);
  }
}

TEST(CanUtils, CandumpRecordsWhatSocketCanBusSends) {
  SocketCanBus bus;
  ASSERT_EQ(bus.open(vcan0()), OpenStatus::kOk) << bus.last_error();
  ChildProcess candump({"candump", "-L", vcan0()});
  ASSERT_TRUE(candump.started());
  // candump says nothing when it is ready: send probes until it echoes one.
  std::string line;
  bool ready = false;
  for (int attempt = 0; attempt < 200 && !ready; ++attempt) {
    ASSERT_EQ(bus.send(CanFrame::classic(0x7F0, {})), SendStatus::kSent);
    ready = candump.read_line(line, 100);
  }
  ASSERT_TRUE(ready) << "candump never printed a frame";
  const std::vector<CanFrame> frames = test_frames();
  for (const CanFrame& frame : frames) {
    ASSERT_EQ(bus.send(frame), SendStatus::kSent);
  }
  std::size_t matched = 0;
  while (matched < frames.size() && candump.read_line(line)) {
    CanFrame parsed;
    CandumpLineInfo info;
    CandumpLineError error;
    ASSERT_EQ(parse_candump_line(line, parsed, info, error), CandumpLineKind::kFrame)
        << line << ": column " << error.column << ": " << error.reason;
    if (parsed.id == 0x7F0 && !parsed.is_extended()) {
      continue;  // a late probe
    }
    EXPECT_EQ(info.interface, vcan0());
    EXPECT_TRUE(parsed.same_content(frames[matched])) << line;
    ++matched;
  }
  EXPECT_EQ(matched, frames.size());
}

// python-can's view of a frame, as python_can_peer.py writes it.
std::string peer_text(const CanFrame& frame) {
  std::ostringstream text;
  text << std::uppercase << std::hex << frame.id << ':';
  if (frame.is_extended()) {
    text << 'x';
  }
  if (frame.is_fd()) {
    text << 'f';
  }
  if (frame.has(CanFlag::kBrs)) {
    text << 'b';
  }
  if (frame.is_rtr()) {
    text << "r:" << std::dec << int{frame.length};
    return text.str();
  }
  text << ':';
  for (const std::uint8_t byte : frame.payload()) {
    constexpr std::array<char, 16> kHex{'0', '1', '2', '3', '4', '5', '6', '7',
                                        '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};
    text << kHex[byte >> 4U] << kHex[byte & 0xFU];
  }
  return text.str();
}

TEST(PythonCan, ReceivesWhatSocketCanBusSends) {
  SocketCanBus bus;
  ASSERT_EQ(bus.open(vcan0()), OpenStatus::kOk) << bus.last_error();
  const std::vector<CanFrame> frames = test_frames();
  ChildProcess peer({vcan_test::kSystemPython, FLYSHIFT_PYTHON_CAN_PEER, "receive", vcan0(),
                     std::to_string(frames.size())});
  ASSERT_TRUE(peer.started());
  std::string line;
  ASSERT_TRUE(peer.read_line(line, 60'000)) << "python-can peer did not start";
  ASSERT_EQ(line, "ready");
  for (const CanFrame& frame : frames) {
    ASSERT_EQ(bus.send(frame), SendStatus::kSent);
  }
  for (const CanFrame& frame : frames) {
    ASSERT_TRUE(peer.read_line(line, 60'000));
    EXPECT_EQ(line, peer_text(frame));
  }
  EXPECT_EQ(peer.wait(), 0);
}

TEST(PythonCan, SendsWhatSocketCanBusReceives) {
  SocketCanBus bus;
  ASSERT_EQ(bus.open(vcan0()), OpenStatus::kOk) << bus.last_error();
  const std::vector<CanFrame> frames = test_frames();
  std::vector<std::string> argv{vcan_test::kSystemPython, FLYSHIFT_PYTHON_CAN_PEER, "send",
                                vcan0()};
  for (const CanFrame& frame : frames) {
    argv.push_back(peer_text(frame));
  }
  std::string output;
  ASSERT_EQ(vcan_test::run_command(argv, output), 0) << output;
  for (const CanFrame& frame : frames) {
    CanFrame got;
    ASSERT_EQ(receive_waiting(bus, got), ReceiveStatus::kReceived) << peer_text(frame);
    EXPECT_TRUE(got.same_content(frame)) << peer_text(frame) << " arrived as " << peer_text(got);
  }
}

}  // namespace
}  // namespace flyshift::hal
