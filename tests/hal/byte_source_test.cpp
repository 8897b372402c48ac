// Byte sources (files, gzip), the line reader and the format-detecting CanLogReader.
#include "flyshift/hal/byte_source.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "flyshift/hal/can_log_reader.hpp"
#include "flyshift/hal/line_reader.hpp"

namespace flyshift::hal {
namespace {

class LogFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("flyshift-bytes-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  std::string write_gzip(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    gzFile file = gzopen(path.c_str(), "wb");
    EXPECT_NE(file, nullptr);
    EXPECT_EQ(gzwrite(file, text.data(), static_cast<unsigned>(text.size())),
              static_cast<int>(text.size()));
    gzclose(file);
    return path;
  }
  static std::string slurp(const std::string& path) {
    std::string bytes(std::filesystem::file_size(path), '\0');
    std::ifstream in(path, std::ios::binary);
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return bytes;
  }
  std::filesystem::path dir_;
};

std::string candump_text(int lines) {
  std::string text;
  std::array<char, 64> line{};
  for (int i = 0; i < lines; ++i) {
    const int n = std::snprintf(line.data(), line.size(), "(%d.000000) can0 123#%s\n", 1000 + i,
                                i % 2 == 0 ? "11223344" : "55");
    text.append(line.data(), static_cast<std::size_t>(n));
  }
  return text;
}

std::size_t count_frames(CanLogReader& reader) {
  CandumpRecord record;
  std::size_t n = 0;
  while (reader.next(record))
    ++n;
  return n;
}

TEST_F(LogFiles, LineReaderNumbersLinesAcrossRefillsAndCutsOverlongOnes) {
  std::string text = "a\nbb\n";
  text.append(600, 'x');
  text.append("\nccc");
  const std::string path = write("lines.txt", text);
  FileByteSource source(path);
  ASSERT_FALSE(source.failed()) << source.error();
  LineReader lines(source, 256);
  std::string_view line;
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "a");
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "bb");
  ASSERT_TRUE(lines.next(line));
  EXPECT_TRUE(lines.too_long());
  EXPECT_EQ(lines.line_number(), 3U);
  ASSERT_TRUE(lines.next(line));
  EXPECT_FALSE(lines.too_long());
  EXPECT_EQ(line, "ccc");  // the last line without '\n'
  EXPECT_EQ(lines.line_number(), 4U);
  EXPECT_FALSE(lines.next(line));
  EXPECT_EQ(lines.bytes_consumed(), 2U + 3U + 601U + 3U);
}

TEST_F(LogFiles, GzipIsDetectedByContentAndReadsLikeThePlainFile) {
  const std::string text = candump_text(5000);
  CanLogReader plain(write("plain.log", text));
  CanLogReader compressed(write_gzip("renamed.txt", text));  // the name says nothing
  ASSERT_TRUE(plain.ok()) << plain.open_error();
  ASSERT_TRUE(compressed.ok()) << compressed.open_error();
  EXPECT_TRUE(compressed.compressed());
  EXPECT_EQ(compressed.format(), CanLogFormat::kCandump);
  CandumpRecord a;
  CandumpRecord b;
  std::size_t n = 0;
  while (plain.next(a)) {
    ASSERT_TRUE(compressed.next(b));
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.line_number, b.line_number);
    ++n;
  }
  EXPECT_FALSE(compressed.next(b));
  EXPECT_EQ(n, 5000U);
  EXPECT_FALSE(compressed.io_failed());
}

TEST_F(LogFiles, ConcatenatedGzipMembersReadOneAfterAnother) {
  const std::string first = slurp(write_gzip("a.gz", candump_text(10)));
  const std::string second = slurp(write_gzip("b.gz", candump_text(7)));
  CanLogReader reader(write("both.log.gz", first + second));
  ASSERT_TRUE(reader.ok()) << reader.open_error();
  EXPECT_EQ(count_frames(reader), 17U);
  EXPECT_FALSE(reader.io_failed());
}

TEST_F(LogFiles, TruncatedAndCorruptGzipFailWithTheReason) {
  const std::string whole = slurp(write_gzip("whole.gz", candump_text(20000)));
  CanLogReader truncated(write("truncated.log.gz", whole.substr(0, whole.size() / 2)));
  ASSERT_TRUE(truncated.ok()) << truncated.open_error();
  EXPECT_LT(count_frames(truncated), 20000U);
  EXPECT_TRUE(truncated.io_failed());
  EXPECT_NE(truncated.io_error().find("truncated gzip"), std::string::npos) << truncated.io_error();

  std::string corrupt = whole;
  for (std::size_t i = 100; i < 200; ++i)
    corrupt[i] = static_cast<char>(corrupt[i] ^ 0x5A);
  CanLogReader broken(write("corrupt.log.gz", corrupt));
  if (broken.ok()) static_cast<void>(count_frames(broken));
  EXPECT_TRUE(!broken.ok() || broken.io_failed());
  const std::string reason = broken.ok() ? broken.io_error() : broken.open_error();
  EXPECT_NE(reason.find("corrupt.log.gz"), std::string::npos) << reason;
}

TEST_F(LogFiles, FormatsAreToldApartByTheirFirstLine) {
  EXPECT_EQ(detect_can_log_format("\n\n(1.000000) can0 123#\n"), CanLogFormat::kCandump);
  EXPECT_EQ(detect_can_log_format("date Sam Sep 30 15:06:13.191 2017\n"), CanLogFormat::kAsc);
  EXPECT_EQ(detect_can_log_format("   0.019968 1  64  Rx   d 4 64 00 00 00\n"), CanLogFormat::kAsc);
  EXPECT_EQ(detect_can_log_format("timestamp,id,data\n"), CanLogFormat::kAuto);
  EXPECT_EQ(detect_can_log_format(std::string("\x00\x01\x02", 3)), CanLogFormat::kAuto);
}

TEST_F(LogFiles, UnreadableInputsSayWhatIsWrongWithThem) {
  const CanLogReader missing((dir_ / "missing.log").string());
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.open_error().find("missing.log: cannot open"), std::string::npos);
  const CanLogReader directory(dir_.string());
  EXPECT_FALSE(directory.ok());
  EXPECT_NE(directory.open_error().find("directory"), std::string::npos);
  const CanLogReader empty(write("empty.log", ""));
  EXPECT_FALSE(empty.ok());
  EXPECT_NE(empty.open_error().find("empty"), std::string::npos);
  const CanLogReader binary(write("binary.log", std::string("\x7f"
                                                            "ELF\x02\x01\x01\x00",
                                                            8)));
  EXPECT_FALSE(binary.ok());
  EXPECT_NE(binary.open_error().find("binary.log:1: not a CAN log: binary"), std::string::npos)
      << binary.open_error();
  // UTF-16 (a log saved by an editor in the wrong encoding): the NUL bytes give it away.
  std::string utf16 = "\xff\xfe";
  for (const char c : std::string("(1.000000) can0 123#11\n")) {
    utf16 += c;
    utf16 += '\0';
  }
  const CanLogReader wide(write("utf16.log", utf16));
  EXPECT_FALSE(wide.ok());
  EXPECT_NE(wide.open_error().find("not a CAN log"), std::string::npos) << wide.open_error();
}

}  // namespace
}  // namespace flyshift::hal
