#include "flyshift/hal/candump_log.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace flyshift::hal {
namespace {

struct Parsed {
  CandumpLineKind kind;
  CanFrame frame;
  CandumpLineInfo info;
  CandumpLineError error;
};

Parsed parse(std::string_view line) {
  Parsed parsed{};
  parsed.kind = parse_candump_line(line, parsed.frame, parsed.info, parsed.error);
  return parsed;
}

std::string format(const CanFrame& frame, std::string_view interface = "vcan0",
                   CandumpTimestampDigits digits = CandumpTimestampDigits::kMicroseconds,
                   CandumpDirection direction = CandumpDirection::kUnknown) {
  std::array<char, 256> buffer{};
  const std::size_t n = format_candump_line(frame, interface, buffer, digits, direction);
  return {buffer.data(), n};
}

TEST(CandumpLine, ParsesAClassicStandardFrame) {
  const Parsed p = parse("(1436509052.249713) vcan0 123#11223344");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << p.error.reason;
  EXPECT_EQ(p.frame.timestamp_ns, 1436509052'249713000);
  EXPECT_EQ(p.info.interface, "vcan0");
  EXPECT_EQ(p.frame.id, 0x123U);
  EXPECT_FALSE(p.frame.is_extended());
  ASSERT_EQ(p.frame.length, 4);
  EXPECT_EQ(p.frame.data[0], 0x11);
  EXPECT_EQ(p.frame.data[3], 0x44);
  EXPECT_EQ(p.info.direction, CandumpDirection::kUnknown);
}

TEST(CandumpLine, ParsesExtendedRemoteFdAndErrorFrames) {
  Parsed p = parse("(0.000001) can0 12345678#");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << p.error.reason;
  EXPECT_TRUE(p.frame.is_extended());
  EXPECT_EQ(p.frame.id, 0x12345678U);
  EXPECT_EQ(p.frame.length, 0);

  p = parse("(0.000001) can0 123#R");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(p.frame.is_rtr());
  EXPECT_EQ(p.frame.length, 0);
  p = parse("(0.000001) can0 1ABCDEF0#R5");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(p.frame.is_rtr());
  EXPECT_TRUE(p.frame.is_extended());
  EXPECT_EQ(p.frame.length, 5);

  p = parse("(0.000001) can0 123##1AABBCCDDEEFF001122334455");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << p.error.reason;
  EXPECT_TRUE(p.frame.is_fd());
  EXPECT_TRUE(p.frame.has(CanFlag::kBrs));
  EXPECT_FALSE(p.frame.has(CanFlag::kEsi));
  EXPECT_EQ(p.frame.length, 12);

  p = parse("(0.000001) can0 20000080#0000000000000000");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(p.frame.is_error());
  EXPECT_FALSE(p.frame.is_extended());
  EXPECT_EQ(p.frame.id, can_error::kBusError);
}

TEST(CandumpLine, ReadsTheVariantsOtherToolsWrite) {
  // 9 fraction digits, and fewer than 6.
  Parsed p = parse("(1700000000.123456789) can0 123#00");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_EQ(p.frame.timestamp_ns, 1700000000'123456789);
  p = parse("(12.5) can0 123#00");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_EQ(p.frame.timestamp_ns, 12'500000000);
  // python-can's direction field.
  p = parse("(1.000000) vcan0 123#00 R");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_EQ(p.info.direction, CandumpDirection::kRx);
  p = parse("(1.000000) vcan0 123#00 T");
  EXPECT_EQ(p.info.direction, CandumpDirection::kTx);
  // FDF (0x4) as new kernels set it, with ESI (0x2): BRS off, ESI on.
  p = parse("(1.000000) vcan0 123##6AA");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(p.frame.has(CanFlag::kEsi));
  EXPECT_FALSE(p.frame.has(CanFlag::kBrs));
  for (const char* nibble : {"0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "A", "F", "f"}) {
    p = parse(std::string("(1.0) can0 123##") + nibble + "00");
    EXPECT_EQ(p.kind, CandumpLineKind::kFrame) << nibble;
  }
  // '.' separators, lower-case hex, CRLF, leading blanks, a tab as separator.
  p = parse("  (1.000000)\tcan0 1ab#de.ad.be.ef\r");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << p.error.reason;
  EXPECT_EQ(p.frame.id, 0x1ABU);
  EXPECT_EQ(p.frame.length, 4);
  EXPECT_EQ(p.frame.data[3], 0xEF);
  // len8_dlc suffix of an 8-byte classic frame.
  p = parse("(1.0) can0 123#1122334455667788_C");
  ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << p.error.reason;
  EXPECT_EQ(p.frame.length, 8);
}

TEST(CandumpLine, ReadsDropCountAndBlankLines) {
  Parsed p = parse("DROPCOUNT: dropped 5 CAN frames on 'vcan0' socket (total drops 12)");
  ASSERT_EQ(p.kind, CandumpLineKind::kDropCount);
  EXPECT_EQ(p.info.dropped_frames, 5U);
  EXPECT_EQ(parse("").kind, CandumpLineKind::kBlank);
  EXPECT_EQ(parse("   \t\r").kind, CandumpLineKind::kBlank);
}

// Deterministic mutation of valid lines (a cheap stand-in for the fuzzer of a later issue):
// the parser never reads out of bounds (ASan watches), every frame it accepts is a valid
// CanFrame, and every error points inside the line or just past its end.
TEST(CandumpLine, MutatedLinesNeverCrashAndAlwaysSayWhere) {
  const std::vector<std::string> seeds = {
      "(1436509052.249713) vcan0 123#11223344",
      "(1700000000.123456789) can0 1ABCDEF0##5112233445566778899AABBCC R",
      "(1.0) can0 20000080#0000000000000000",
      "(1.0) can0 123#R5",
      "(1.0) can0 123#1122334455667788_C",
      "DROPCOUNT: dropped 5 CAN frames on 'vcan0' socket (total drops 12)"};
  const std::string alphabet = "0123456789ABCDEFabcdef#.()_ RrTxD\t\r";
  std::mt19937 random(20261212U);
  std::size_t frames = 0;
  std::size_t errors = 0;
  for (int round = 0; round < 200'000; ++round) {
    std::string line = seeds[random() % seeds.size()];
    const int edits = 1 + static_cast<int>(random() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = line.empty() ? 0 : random() % line.size();
      const char c = alphabet[random() % alphabet.size()];
      switch (random() % 4) {
        case 0:
          if (!line.empty()) {
            line[at] = c;
          }
          break;
        case 1:
          line.insert(line.begin() + static_cast<std::ptrdiff_t>(at), c);
          break;
        case 2:
          if (!line.empty()) {
            line.erase(at, 1);
          }
          break;
        default:
          line.resize(at);  // truncation, as at the end of a cut log
          break;
      }
    }
    // The parser gets exactly the line's bytes, in a buffer of that size.
    const std::vector<char> exact(line.begin(), line.end());
    const Parsed p = parse(std::string_view(exact.data(), exact.size()));
    if (p.kind == CandumpLineKind::kFrame) {
      ++frames;
      ASSERT_EQ(p.frame.check(), CanFrameError::kOk) << line;
    } else if (p.kind == CandumpLineKind::kError) {
      ++errors;
      ASSERT_GE(p.error.column, 1U) << line;
      ASSERT_LE(p.error.column, line.size() + 1) << line;
      ASSERT_FALSE(std::string_view(p.error.reason).empty()) << line;
    }
  }
  EXPECT_GT(frames, 1000U);  // the mutations reach both outcomes
  EXPECT_GT(errors, 1000U);
}

struct BadLine {
  const char* line;
  std::size_t column;
};

TEST(CandumpLine, MalformedLinesSayWhereAndWhy) {
  const std::vector<BadLine> cases = {
      {"1436509052.249713 vcan0 123#00", 1},                 // no '('
      {"(1436509052,249713) vcan0 123#00", 12},              // ',' instead of '.'
      {"(1.1234567890) vcan0 123#00", 13},                   // 10 fraction digits
      {"(1.0 vcan0 123#00", 5},                              // no ')'
      {"(1.0)vcan0 123#00", 6},                              // no blank
      {"(1.0) vcan0", 12},                                   // no frame
      {"(1.0) vcan0 12#00", 13},                             // 2-digit id
      {"(1.0) vcan0 800#00", 13},                            // standard id beyond 0x7FF
      {"(1.0) vcan0 C0000000#00", 13},                       // beyond 29 bits
      {"(1.0) vcan0 123456789#00", 21},                      // 9 digits
      {"(1.0) vcan0 123:00", 16},                            // no '#'
      {"(1.0) vcan0 123#0", 18},                             // odd digit count
      {"(1.0) vcan0 123#0G", 18},                            // not hex
      {"(1.0) vcan0 123#112233445566778899", 33},            // 9 classic bytes
      {"(1.0) vcan0 123##0112233445566778899AABBCCDD", 19},  // FD length 13
      {"(1.0) vcan0 123##", 18},                             // no flags nibble
      {"(1.0) vcan0 123#R9", 18},                            // RTR DLC 9
      {"(1.0) vcan0 123#00 X", 20},                          // junk after the frame
      {"(9223372037.0) vcan0 123#00", 11},                   // beyond int64 nanoseconds
      {"(1.0) vcan0 123#00 R extra", 22},                    // junk after the direction
      {"(1.0) vcan0 123#0011_C", 21},                        // len8_dlc without 8 bytes
      {"DROPCOUNT: lost some", 12},
  };
  for (const BadLine& bad : cases) {
    const Parsed p = parse(bad.line);
    EXPECT_EQ(p.kind, CandumpLineKind::kError) << bad.line;
    EXPECT_EQ(p.error.column, bad.column) << bad.line << ": " << p.error.reason;
    EXPECT_GT(std::string_view(p.error.reason).size(), 5U) << bad.line;
  }
}

TEST(CandumpFormat, WritesCandumpLLines) {
  constexpr std::array<std::uint8_t, 4> kBytes{0x11, 0x22, 0x33, 0x44};
  CanFrame frame = CanFrame::classic(0x123, kBytes);
  frame.timestamp_ns = 1436509052'249713999;
  EXPECT_EQ(format(frame), "(1436509052.249713) vcan0 123#11223344\n");
  EXPECT_EQ(format(frame, "can1", CandumpTimestampDigits::kNanoseconds, CandumpDirection::kTx),
            "(1436509052.249713999) can1 123#11223344 T\n");
  frame.timestamp_ns = 1'000;
  EXPECT_EQ(format(frame), "(0000000000.000001) vcan0 123#11223344\n");

  EXPECT_EQ(format(CanFrame::classic(0x1F, {}, true)), "(0000000000.000000) vcan0 0000001F#\n");
  EXPECT_EQ(format(CanFrame::remote(0x7FF, 3)), "(0000000000.000000) vcan0 7FF#R3\n");
  EXPECT_EQ(format(CanFrame::remote(0x7FF, 0)), "(0000000000.000000) vcan0 7FF#R\n");
  CanFrame fd = CanFrame::fd(0x42, kBytes, false, true);
  fd.set(CanFlag::kEsi);
  EXPECT_EQ(format(fd), "(0000000000.000000) vcan0 042##311223344\n");
  CanFrame error;
  error.set(CanFlag::kError);
  error.id = can_error::kBusOff;
  error.length = 8;
  EXPECT_EQ(format(error), "(0000000000.000000) vcan0 20000040#0000000000000000\n");
}

TEST(CandumpFormat, RefusesATooSmallBuffer) {
  std::array<char, 16> small{};
  EXPECT_EQ(format_candump_line(CanFrame::classic(1, {}), "vcan0", small), 0U);
}

std::vector<CanFrame> every_kind_of_frame() {
  std::vector<CanFrame> frames;
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(i * 37);
  }
  for (std::size_t n = 0; n <= 8; ++n) {
    frames.push_back(
        CanFrame::classic(0x100 + static_cast<std::uint32_t>(n), std::span(bytes).first(n)));
    frames.push_back(CanFrame::classic(0x1000000 + static_cast<std::uint32_t>(n),
                                       std::span(bytes).first(n), true));
  }
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    const auto n = fd_dlc_to_length(dlc);
    frames.push_back(CanFrame::fd(0x200 + dlc, std::span(bytes).first(n)));
    frames.push_back(CanFrame::fd(0x1FFFFFF0U + dlc % 16U, std::span(bytes).first(n), true, true));
  }
  CanFrame esi = CanFrame::fd(0x300, std::span(bytes).first(8));
  esi.set(CanFlag::kEsi);
  frames.push_back(esi);
  frames.push_back(CanFrame::remote(0x400, 0));
  frames.push_back(CanFrame::remote(0x401, 8));
  frames.push_back(CanFrame::remote(0x1234567, 2, true));
  CanFrame error;
  error.set(CanFlag::kError);
  error.id = can_error::kController | can_error::kCounters;
  error.length = 8;
  error.data[1] = can_error::kCtrlRxPassive;
  error.data[6] = 130;
  frames.push_back(error);
  std::int64_t t = 1'700'000'000'000'000'000;
  for (CanFrame& frame : frames) {
    frame.timestamp_ns = (t += 1'001'000);
  }
  return frames;
}

TEST(CandumpLog, WriterAndReaderRoundTripEveryKindOfFrame) {
  for (const auto digits :
       {CandumpTimestampDigits::kMicroseconds, CandumpTimestampDigits::kNanoseconds}) {
    const std::vector<CanFrame> frames = every_kind_of_frame();
    std::stringstream log;
    CandumpWriter writer(log, digits);
    for (const CanFrame& frame : frames) {
      ASSERT_TRUE(writer.write(frame, "vcan0"));
    }
    CandumpReader reader(log);
    CandumpRecord record;
    for (const CanFrame& expected : frames) {
      ASSERT_TRUE(reader.next(record));
      EXPECT_TRUE(record.frame.same_content(expected)) << format(expected);
      EXPECT_EQ(record.frame.timestamp_ns, expected.timestamp_ns);  // whole microseconds
      EXPECT_EQ(record.interface, "vcan0");
    }
    EXPECT_FALSE(reader.next(record));
    EXPECT_EQ(reader.error_count(), 0U);
    EXPECT_EQ(reader.frames_read(), frames.size());
  }
}

TEST(CandumpLog, DropCountLinesRoundTrip) {
  std::stringstream log;
  CandumpWriter writer(log);
  ASSERT_TRUE(writer.write(CanFrame::classic(0x1, {}), "vcan0"));
  ASSERT_TRUE(writer.write_drop_count(1, "vcan0", 1));
  ASSERT_TRUE(writer.write_drop_count(6, "vcan0", 7));
  ASSERT_TRUE(writer.write(CanFrame::classic(0x2, {}), "vcan0"));
  EXPECT_NE(log.str().find("DROPCOUNT: dropped 1 CAN frame on 'vcan0' socket (total drops 1)\n"),
            std::string::npos);
  EXPECT_NE(log.str().find("DROPCOUNT: dropped 6 CAN frames on 'vcan0' socket (total drops 7)\n"),
            std::string::npos);
  CandumpReader reader(log);
  CandumpRecord record;
  std::size_t frames = 0;
  while (reader.next(record)) {
    ++frames;
  }
  EXPECT_EQ(frames, 2U);
  EXPECT_EQ(reader.dropped_frames(), 7U);
  EXPECT_EQ(reader.error_count(), 0U);
}

TEST(CandumpLog, ReaderSkipsMalformedLinesAndReportsTheirNumbers) {
  std::istringstream log(
      "(1.000000) can0 100#01\n"
      "garbage\n"
      "\n"
      "(2.000000) can0 101#02 R\n"
      "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)\n"
      "(3.000000) can0 12#03\n"
      "(4.000000) can0 102#04");  // last line without '\n'
  CandumpReader reader(log);
  std::vector<std::uint64_t> seen_by_handler;
  reader.set_error_handler(
      [&](const CandumpError& e) { seen_by_handler.push_back(e.line_number); });
  CandumpRecord record;
  std::vector<std::uint32_t> ids;
  std::vector<std::uint64_t> lines;
  while (reader.next(record)) {
    ids.push_back(record.frame.id);
    lines.push_back(record.line_number);
  }
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x100, 0x101, 0x102}));
  EXPECT_EQ(lines, (std::vector<std::uint64_t>{1, 4, 7}));
  ASSERT_EQ(reader.errors().size(), 2U);
  EXPECT_EQ(reader.errors()[0].line_number, 2U);
  EXPECT_EQ(reader.errors()[0].column, 1U);
  EXPECT_EQ(reader.errors()[0].line, "garbage");
  EXPECT_EQ(reader.errors()[1].line_number, 6U);
  EXPECT_EQ(reader.errors()[1].column, 17U);
  EXPECT_EQ(seen_by_handler, (std::vector<std::uint64_t>{2, 6}));
  EXPECT_EQ(reader.dropped_frames(), 3U);
  EXPECT_EQ(reader.lines_read(), 7U);
}

TEST(CandumpLog, SmallBufferSplitsLinesAnywhereAndSkipsOverlongOnes) {
  std::string text;
  for (int i = 0; i < 200; ++i) {
    text += "(1.000000) can0 123#1122334455667788\n";
  }
  text += std::string(1000, 'x') + "\n";
  text += "(2.000000) can0 456#99\n";
  std::istringstream log(text);
  CandumpReader reader(log, 256);
  CandumpRecord record;
  std::size_t frames = 0;
  std::uint32_t last_id = 0;
  while (reader.next(record)) {
    ++frames;
    last_id = record.frame.id;
  }
  EXPECT_EQ(frames, 201U);
  EXPECT_EQ(last_id, 0x456U);
  ASSERT_EQ(reader.error_count(), 1U);
  EXPECT_EQ(reader.errors()[0].line_number, 201U);
  EXPECT_EQ(reader.lines_read(), 202U);
}

TEST(CandumpLog, KeepsOnlyTheFirstErrorsButCountsThemAll) {
  std::string text;
  for (int i = 0; i < 500; ++i) {
    text += "bad\n";
  }
  std::istringstream log(text);
  CandumpReader reader(log);
  CandumpRecord record;
  EXPECT_FALSE(reader.next(record));
  EXPECT_EQ(reader.error_count(), 500U);
  EXPECT_EQ(reader.errors().size(), CandumpReader::kMaxKeptErrors);
}

TEST(CandumpLog, ReadsTheRealIcsimRecordingCompletely) {
  std::ifstream file(FLYSHIFT_ICSIM_LOG, std::ios::binary);
  ASSERT_TRUE(file) << "missing " << FLYSHIFT_ICSIM_LOG;
  CandumpReader reader(file);
  CandumpRecord record;
  std::int64_t previous_ns = 0;
  std::size_t frames = 0;
  while (reader.next(record)) {
    ++frames;
    EXPECT_EQ(record.interface, "can0");
    EXPECT_EQ(record.frame.check(), CanFrameError::kOk);
    EXPECT_GE(record.frame.timestamp_ns, previous_ns);
    previous_ns = record.frame.timestamp_ns;
  }
  EXPECT_EQ(frames, 6158U);
  EXPECT_EQ(reader.error_count(), 0U);
  EXPECT_FALSE(reader.io_failed());
}

TEST(CandumpLog, IcsimRecordingRewritesByteForByte) {
  std::ifstream file(FLYSHIFT_ICSIM_LOG, std::ios::binary);
  ASSERT_TRUE(file);
  std::stringstream original;
  original << file.rdbuf();
  const std::string text = original.str();
  std::istringstream input(text);
  CandumpReader reader(input);
  std::ostringstream output;
  CandumpWriter writer(output);
  CandumpRecord record;
  while (reader.next(record)) {
    ASSERT_TRUE(writer.write(record.frame, record.interface));
  }
  EXPECT_EQ(output.str(), text);
}

}  // namespace
}  // namespace flyshift::hal
