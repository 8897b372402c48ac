// Our candump and ASC readers and our candump writer against python-can's (Debian's python3-can,
// run with /usr/bin/python3), an independent implementation of the same format: each reads what the
// other writes, and both describe the frames in one text form to compare.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/hal/can_log_reader.hpp"
#include "flyshift/hal/candump_log.hpp"

namespace flyshift::hal {
namespace {

struct Description {
  std::int64_t timestamp_us = 0;
  std::string rest;  // "ID FLAGS DATA" as python_can_log.py prints it
};

std::string hex_upper(std::span<const std::uint8_t> bytes) {
  constexpr std::array<char, 16> kHex{'0', '1', '2', '3', '4', '5', '6', '7',
                                      '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};
  std::string text;
  for (const std::uint8_t byte : bytes) {
    text += kHex[byte >> 4U];
    text += kHex[byte & 0xFU];
  }
  return text.empty() ? "-" : text;
}

Description describe(const CanFrame& frame) {
  Description description{frame.timestamp_ns / 1000, {}};
  if (frame.is_error()) {
    description.rest = "0 e -";  // python-can keeps no id or data of an error frame
    return description;
  }
  std::ostringstream text;
  text << std::uppercase << std::hex << frame.id << ' ';
  std::string flags;
  flags += frame.is_extended() ? "x" : "";
  flags += frame.is_fd() ? "f" : "";
  flags += frame.has(CanFlag::kBrs) ? "b" : "";
  flags += frame.has(CanFlag::kEsi) ? "s" : "";
  if (frame.is_rtr()) {
    text << flags << "r " << std::dec << int{frame.length};
  } else {
    text << (flags.empty() ? "-" : flags) << ' ' << hex_upper(frame.payload());
  }
  description.rest = text.str();
  return description;
}

Description parse_description(const std::string& line) {
  Description description;
  const std::size_t space = line.find(' ');
  description.timestamp_us = std::stoll(line.substr(0, space));
  description.rest = line.substr(space + 1);
  return description;
}

// Runs python_can_log.py; returns its output lines, or fails the test.
std::vector<Description> run_python(const std::string& mode, const std::string& path) {
  const std::string command =
      std::string("/usr/bin/python3 ") + FLYSHIFT_PYTHON_CAN_LOG + " " + mode + " '" + path + "'";
  FILE* pipe = ::popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << command;
  std::vector<Description> lines;
  if (pipe == nullptr) {
    return lines;
  }
  std::array<char, 1024> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    std::string line(buffer.data());
    if (!line.empty() && line.back() == '\n') {
      line.pop_back();
    }
    lines.push_back(parse_description(line));
  }
  EXPECT_EQ(::pclose(pipe), 0) << command << " failed (is python3-can installed?)";
  return lines;
}

// python-can keeps timestamps as float seconds: at epoch magnitudes a microsecond can be
// lost in its rounding, so timestamps agree within 1 us; everything else exactly.
void expect_same(const std::vector<Description>& ours, const std::vector<Description>& theirs) {
  ASSERT_EQ(ours.size(), theirs.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_EQ(ours[i].rest, theirs[i].rest) << "frame " << i;
    EXPECT_LE(std::llabs(ours[i].timestamp_us - theirs[i].timestamp_us), 1) << "frame " << i;
  }
}

class PythonCanLog : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("flyshift-pycan-" + std::to_string(::getpid()) + "-" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".log"))
                .string();
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_;
};

TEST_F(PythonCanLog, WeReadWhatPythonCanWrites) {
  const std::vector<Description> written = run_python("write", path_);
  ASSERT_FALSE(written.empty());
  std::ifstream file(path_, std::ios::binary);
  CandumpReader reader(file);
  CandumpRecord record;
  std::vector<Description> ours;
  std::vector<CandumpDirection> directions;
  while (reader.next(record)) {
    ours.push_back(describe(record.frame));
    directions.push_back(record.direction);
  }
  EXPECT_EQ(reader.error_count(), 0U);
  expect_same(ours, written);
  ASSERT_FALSE(directions.empty());
  EXPECT_EQ(directions.front(), CandumpDirection::kRx);  // python-can's " R"
  EXPECT_EQ(directions.back(), CandumpDirection::kTx);   // and " T"
}

TEST_F(PythonCanLog, PythonCanReadsWhatWeWrite) {
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(255 - i);
  }
  std::vector<CanFrame> frames;
  for (std::size_t n = 0; n <= 8; ++n) {
    frames.push_back(
        CanFrame::classic(0x100 + static_cast<std::uint32_t>(n), std::span(bytes).first(n)));
    frames.push_back(CanFrame::classic(0x18DA00F1 + static_cast<std::uint32_t>(n),
                                       std::span(bytes).first(n), true));
  }
  for (std::uint8_t dlc = 9; dlc < 16; ++dlc) {
    CanFrame fd = CanFrame::fd(0x200U + dlc, std::span(bytes).first(fd_dlc_to_length(dlc)),
                               dlc % 2 == 0, dlc % 3 == 0);
    fd.set(CanFlag::kEsi, dlc % 4 == 0);
    frames.push_back(fd);
  }
  frames.push_back(CanFrame::remote(0x300, 0));
  frames.push_back(CanFrame::remote(0x301, 8));
  frames.push_back(CanFrame::remote(0x1234567, 3, true));
  CanFrame error;
  error.set(CanFlag::kError);
  error.id = can_error::kBusError;  // the one class python-can reads as an error frame
  error.length = 8;
  frames.push_back(error);
  std::int64_t t = 1'700'000'000'000'000'000;
  for (CanFrame& frame : frames) {
    frame.timestamp_ns = (t += 12'345'000);
  }
  {
    std::ofstream file(path_, std::ios::binary);
    CandumpWriter writer(file);
    for (const CanFrame& frame : frames) {
      ASSERT_TRUE(writer.write(frame, "vcan0"));
    }
  }
  std::vector<Description> ours;
  ours.reserve(frames.size());
  for (const CanFrame& frame : frames) {
    ours.push_back(describe(frame));
  }
  expect_same(ours, run_python("read", path_));
}

}  // namespace
}  // namespace flyshift::hal

namespace flyshift::hal {
namespace {

// Every candump and ASC log of ../shared/can-logs (real recordings and python-can's own
// test files: classic, FD, remote and error frames, header variants, gzip) reads to the
// same frames as python-can's can.LogReader gives. One difference is python-can's, not ours:
// it marks a remote frame logged on a CANFD line as FD and remote at once, which no CAN
// frame is (FD has no remote frames); our reader makes it the classic remote frame it is.
TEST(SharedCanLogs, EveryLogReadsAsPythonCanReadsIt) {
  const std::filesystem::path root(FLYSHIFT_CAN_LOGS_DIR);
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << "no logs at " << root;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(".log") || name.ends_with(".asc") || name.ends_with(".asc.gz")) {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 10U) << "expected the ASC files of python-can and the ICSim log";
  // One python run for all the files (its start-up costs more than reading them).
  std::string names;
  for (const auto& file : files)
    names += " '" + file.string() + "'";
  const std::string command =
      std::string("/usr/bin/python3 ") + FLYSHIFT_PYTHON_CAN_LOG + " read-any" + names;
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr) << command;
  std::map<std::string, std::vector<Description>> by_file;
  std::vector<Description>* current = nullptr;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    std::string line(buffer.data());
    if (!line.empty() && line.back() == '\n') line.pop_back();
    if (line.starts_with("# ")) {
      current = &by_file[line.substr(2)];
      continue;
    }
    ASSERT_NE(current, nullptr) << line;
    current->push_back(parse_description(line));
  }
  ASSERT_EQ(::pclose(pipe), 0) << command << " failed (is python3-can installed?)";
  std::size_t total = 0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    std::vector<Description>& theirs = by_file[file.string()];
    for (Description& d : theirs) {
      // "ID FLAGS ..." with FLAGS holding 'r': keep x and r only.
      const std::size_t id_end = d.rest.find(' ');
      const std::size_t flags_end = d.rest.find(' ', id_end + 1);
      std::string flags = d.rest.substr(id_end + 1, flags_end - id_end - 1);
      if (flags.find('r') == std::string::npos) continue;
      std::erase_if(flags, [](char c) { return c != 'x' && c != 'r'; });
      d.rest = d.rest.substr(0, id_end + 1) + flags + d.rest.substr(flags_end);
    }
    CanLogReader reader(file.string());
    ASSERT_TRUE(reader.ok()) << reader.open_error();
    CandumpRecord record;
    std::vector<Description> ours;
    while (reader.next(record))
      ours.push_back(describe(record.frame));
    EXPECT_EQ(reader.error_count(), 0U)
        << (reader.errors().empty()
                ? ""
                : reader.errors().front().reason + ": " + reader.errors().front().line);
    EXPECT_FALSE(reader.io_failed()) << reader.io_error();
    EXPECT_FALSE(ours.empty());
    expect_same(ours, theirs);
    total += ours.size();
  }
  EXPECT_GT(total, 6158U);  // the ICSim recording alone has 6158
}

}  // namespace
}  // namespace flyshift::hal
