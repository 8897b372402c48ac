// The Vector ASC line parser, formatter and reader (hal/include/flyshift/hal/asc_log.hpp).
// python_can_log_test.cpp reads the real ASC files of ../shared/can-logs against python-can.
#include "flyshift/hal/asc_log.hpp"

#include <gtest/gtest.h>

#include <array>
#include <sstream>
#include <string>
#include <vector>

namespace flyshift::hal {
namespace {

struct Parsed {
  AscLineKind kind = AscLineKind::kError;
  CanFrame frame;
  std::string channel;
  CandumpDirection direction = CandumpDirection::kUnknown;
  CandumpLineError error;
};

Parsed parse(std::string_view line, AscContext& context) {
  Parsed p;
  AscLineInfo info;
  p.kind = parse_asc_line(line, context, p.frame, info, p.error);
  p.channel = std::string(info.channel);
  p.direction = info.direction;
  return p;
}

Parsed parse(std::string_view line) {
  AscContext context;
  return parse(line, context);
}

TEST(AscLine, ParsesClassicDataFrames) {
  const Parsed p = parse(
      "   3.098426 1  18EBFF00x       Rx   d 8 01 A0 0F A6 60 3B D1 40  Length = 273910 "
      "BitCount = 141 ID = 418119424x");
  ASSERT_EQ(p.kind, AscLineKind::kFrame) << p.error.reason;
  EXPECT_EQ(p.frame.timestamp_ns, 3'098'426'000);
  EXPECT_EQ(p.frame.id, 0x18EBFF00U);
  EXPECT_TRUE(p.frame.is_extended());
  EXPECT_FALSE(p.frame.is_fd());
  ASSERT_EQ(p.frame.length, 8U);
  EXPECT_EQ(p.frame.data[1], 0xA0U);
  EXPECT_EQ(p.frame.data[7], 0x40U);
  EXPECT_EQ(p.channel, "1");
  EXPECT_EQ(p.direction, CandumpDirection::kRx);

  const Parsed short_frame = parse("0.060015 2  66  Tx   d 1 02");
  ASSERT_EQ(short_frame.kind, AscLineKind::kFrame);
  EXPECT_EQ(short_frame.frame.id, 0x66U);
  EXPECT_FALSE(short_frame.frame.is_extended());
  EXPECT_EQ(short_frame.frame.length, 1U);
  EXPECT_EQ(short_frame.direction, CandumpDirection::kTx);

  // DLC 9..F on a classic frame: 8 bytes (as python-can reads it).
  const Parsed dlc13 = parse("13.258671 1  3FF  Tx   d D 55 AA 01 02 03 04 05 06  Length = 1");
  ASSERT_EQ(dlc13.kind, AscLineKind::kFrame);
  EXPECT_EQ(dlc13.frame.length, 8U);
}

TEST(AscLine, ParsesRemoteAndErrorFrames) {
  const Parsed remote = parse("2.584921 4 300 Rx r 8 Length = 1704000 BitCount = 145");
  ASSERT_EQ(remote.kind, AscLineKind::kFrame);
  EXPECT_TRUE(remote.frame.is_rtr());
  EXPECT_EQ(remote.frame.length, 8U);
  const Parsed bare = parse("2.510001 2 100 Tx r");
  ASSERT_EQ(bare.kind, AscLineKind::kFrame);
  EXPECT_TRUE(bare.frame.is_rtr());
  EXPECT_EQ(bare.frame.length, 0U);
  const Parsed error = parse("4.501000 2 ErrorFrame Flags = 0xe CodeExt = 0x20a2 Code = 0x82");
  ASSERT_EQ(error.kind, AscLineKind::kFrame);
  EXPECT_TRUE(error.frame.is_error());
  EXPECT_EQ(error.frame.timestamp_ns, 4'501'000'000);
  const Parsed fd_error =
      parse("30.806898 CANFD   5 Tx ErrorFrame Not Acknowledge error, dominant error flag fffe c7");
  ASSERT_EQ(fd_error.kind, AscLineKind::kFrame);
  EXPECT_TRUE(fd_error.frame.is_error());
  EXPECT_EQ(fd_error.channel, "5");
}

TEST(AscLine, ParsesCanFdLinesWithAndWithoutSymbolicNames) {
  const Parsed named = parse(
      "  30.005071 CANFD   3 Rx        30a  Generic_Name_12                  1 1 8  8 01 02 03 04 "
      "05 06 07 08   102203  133   303000 e0006659 46500250 4b140250 20011736 2001040d");
  ASSERT_EQ(named.kind, AscLineKind::kFrame) << named.error.reason;
  EXPECT_TRUE(named.frame.is_fd());
  EXPECT_TRUE(named.frame.has(CanFlag::kBrs));
  EXPECT_TRUE(named.frame.has(CanFlag::kEsi));
  EXPECT_EQ(named.frame.id, 0x30AU);
  EXPECT_EQ(named.frame.length, 8U);
  std::string long_line = "30.506898 CANFD   4 Rx        4EE        0 0 f 64";
  for (int i = 0; i < 64; ++i)
    long_line.append(i < 4 ? " 0" + std::to_string(i + 1) : " 00");
  long_line.append(" 1331984 11 0 46500250 460a0250 20011736 20010205");
  const Parsed long_fd = parse(long_line);
  ASSERT_EQ(long_fd.kind, AscLineKind::kFrame) << long_fd.error.reason;
  EXPECT_EQ(long_fd.frame.length, 64U);
  EXPECT_EQ(long_fd.frame.data[3], 0x04U);
  EXPECT_FALSE(long_fd.frame.has(CanFlag::kBrs));
  // Zero bytes and the remote bit in <flags>: a classic remote frame logged in FD form.
  const Parsed remote = parse(
      "30.300981 CANFD   3 Tx     50005x                                0 1 5 0 140000 73 200050 "
      "7a60 46500250 460a0250 20011736 20010205");
  ASSERT_EQ(remote.kind, AscLineKind::kFrame);
  EXPECT_TRUE(remote.frame.is_rtr());
  EXPECT_FALSE(remote.frame.is_fd());
  EXPECT_EQ(remote.frame.length, 5U);
  EXPECT_EQ(remote.frame.check(), CanFrameError::kOk);
}

TEST(AscLine, HeadersSetTheBaseAndTheTimestampMode) {
  AscContext context;
  EXPECT_EQ(parse("date Sam Sep 30 15:06:13.191 2017", context).kind, AscLineKind::kHeader);
  EXPECT_EQ(parse("base dec  timestamps relative", context).kind, AscLineKind::kHeader);
  EXPECT_TRUE(context.decimal);
  EXPECT_TRUE(context.relative_timestamps);
  EXPECT_EQ(parse("Begin Triggerblock Sam Sep 30 15:06:13.191 2017", context).kind,
            AscLineKind::kHeader);
  const Parsed first = parse("1.5 1 100 Rx d 2 10 255", context);
  ASSERT_EQ(first.kind, AscLineKind::kFrame) << first.error.reason;
  EXPECT_EQ(first.frame.id, 100U);  // decimal
  EXPECT_EQ(first.frame.data[1], 255U);
  const Parsed second = parse("0.25 1 100 Rx d 0", context);
  EXPECT_EQ(second.frame.timestamp_ns, 1'750'000'000);  // relative: 1.5 + 0.25
  EXPECT_EQ(parse("// a comment", context).kind, AscLineKind::kHeader);
  EXPECT_EQ(parse("End TriggerBlock", context).kind, AscLineKind::kHeader);
  EXPECT_EQ(parse("", context).kind, AscLineKind::kBlank);
}

TEST(AscLine, OtherEventsAreSkippedNotErrors) {
  for (const char* line :
       {"   0.000000 Start of measurement",
        "   0.015991 CAN 1 Status:chip status error passive - TxErr: 132 RxErr: 0",
        "   1.015991 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%",
        "   3.297743 1  J1939TP FEE3p        6    0  0   -   Rx   d 23 A0 0F"}) {
    EXPECT_EQ(parse(line).kind, AscLineKind::kEvent) << line;
  }
}

TEST(AscLine, MalformedLinesSayWhereAndWhy) {
  struct Bad {
    const char* line;
    std::size_t column;
  };
  for (const Bad& bad :
       {Bad{"garbage here", 1}, Bad{"1.0 1 800 Rx d 1 00", 7}, Bad{"1.0 1 1G0 Rx d 1 00", 7},
        Bad{"1.0 1 100 Rx d 3 00 11", 23}, Bad{"1.0 1 100 Rx d 1 100", 18},
        Bad{"1.0 1 100 Rx q 1 00", 14}, Bad{"1.0 1 100 Rx r 9", 16},
        Bad{"1.0 CANFD 1 Rx 100 1 0 9 13 00", 26}, Bad{"1.0 CANFD 1 Rx 100 1 0 9 8 00", 26},
        Bad{"1.0 CANFD x Rx 100 1 0 1 1 00", 11}, Bad{"1.0 CANFD 1 Rx 100 2 0 1 1 00", 22},
        Bad{"99999999999.0 1 100 Rx d 0", 1}}) {
    const Parsed p = parse(bad.line);
    EXPECT_EQ(p.kind, AscLineKind::kError) << bad.line;
    EXPECT_EQ(p.error.column, bad.column) << bad.line << ": " << p.error.reason;
    EXPECT_GT(std::string_view(p.error.reason).size(), 5U) << bad.line;
  }
}

TEST(AscFormat, WrittenLinesReadBackToTheSameFrames) {
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<std::uint8_t>(i * 7);
  std::vector<CanFrame> frames{CanFrame::classic(0x123, std::span(bytes).first(8)),
                               CanFrame::classic(0x0, {}),
                               CanFrame::classic(0x1ABCDEF, std::span(bytes).first(3), true),
                               CanFrame::fd(0x456, std::span(bytes).first(64), false, true),
                               CanFrame::fd(0x1F000001, std::span(bytes).first(12), true),
                               CanFrame::remote(0x321, 4)};
  CanFrame error;
  error.set(CanFlag::kError);
  frames.push_back(error);
  std::string text = asc_header();
  std::int64_t t = 0;
  std::array<char, kAscMaxLineLengthWithoutChannel + 8> line{};
  for (CanFrame& frame : frames) {
    frame.timestamp_ns = (t += 1'234'000);
    const std::size_t n = format_asc_line(frame, "1", CandumpDirection::kTx, line);
    ASSERT_GT(n, 0U);
    text.append(line.data(), n);
  }
  text += kAscFooter;
  std::istringstream input(text);
  StreamByteSource source(input);
  AscReader reader(source);
  CandumpRecord record;
  std::size_t k = 0;
  while (reader.next(record)) {
    ASSERT_LT(k, frames.size());
    EXPECT_EQ(record.frame, frames[k]) << "frame " << k;
    // An ASC error frame has no direction.
    EXPECT_EQ(record.direction,
              frames[k].is_error() ? CandumpDirection::kUnknown : CandumpDirection::kTx);
    EXPECT_EQ(record.interface, "1");
    ++k;
  }
  EXPECT_EQ(k, frames.size());
  EXPECT_EQ(reader.error_count(), 0U);
}

}  // namespace
}  // namespace flyshift::hal
