// flyshift-replay as a user runs it, on the SIL log of the fixture (make-logs.sh): the TCU
// frames replay bit for bit; a what-if calibration diverges where and when it should; a
// corrupted line costs that line only; ASC, candump and gzip give the same result; CSV,
// windows and alignment; and the bad-input catalogue (issue 8): one located message, exit 3,
// no output left behind, an earlier output kept.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/hal/asc_log.hpp"
#include "flyshift/hal/can_log_reader.hpp"
#include "support/bad_input.hpp"

namespace {

namespace fs = std::filesystem;
namespace hal = flyshift::hal;
namespace can = flyshift::can;

const std::string kData = FLYSHIFT_REPLAY_DATA;
const std::string kLog = kData + "/sil.log";
const std::string kCalibration = kData + "/calibration.toml";

struct Result {
  int status = -1;  // exit status; -1 when it did not exit (a crash)
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Result replay(const std::string& arguments) {
  static int serial = 0;
  const std::string err_file =
      (fs::temp_directory_path() /
       ("flyshift-replay-err-" + std::to_string(::getpid()) + "-" + std::to_string(++serial)))
          .string();
  const std::string command =
      std::string(FLYSHIFT_REPLAY_EXE) + " " + arguments + " 2>'" + err_file + "'";
  Result result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    result.out += buffer.data();
  }
  const int status = ::pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = slurp(err_file);
  fs::remove(err_file);
  return result;
}

std::string quoted(const std::string& path) {
  return "'" + path + "'";
}

// The per-message rows of the summary ("  TCU_Status  200 200 200 0 0 0 100.000%").
std::vector<std::string> message_rows(const std::string& out) {
  std::vector<std::string> rows;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("  TCU_")) rows.push_back(line);
  }
  return rows;
}

struct FirstDivergence {
  std::uint64_t line = 0;
  double t_s = 0.0;
  std::string message;
  std::string signal;
};

std::optional<FirstDivergence> first_divergence(const std::string& out) {
  const std::regex pattern(R"(first divergence   : .*:(\d+): t = ([0-9.]+) s: (\w+)\.(\w+): )");
  std::smatch match;
  if (!std::regex_search(out, match, pattern)) return std::nullopt;
  return FirstDivergence{std::stoull(match[1]), std::stod(match[2]), match[3], match[4]};
}

// A frame's signals through the generated codec (an independent decoder of the contract).
template <typename Message>
typename Message::template Physical<double> physical_of(const hal::CanFrame& frame) {
  typename Message::Raw raw{};
  typename Message::template Physical<double> physical{};
  EXPECT_TRUE(Message::unpack(frame.payload(), raw).frame_done());
  static_cast<void>(Message::decode(raw, physical));
  return physical;
}

std::vector<std::string> read_lines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);)
    lines.push_back(line);
  return lines;
}

class Replay : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kLog)) << kLog << " missing: run ctest (fixture replay.make_logs)";
    dir_ = fs::temp_directory_path() /
           ("flyshift-replay-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  std::string write_lines(const std::string& name, const std::vector<std::string>& lines) const {
    std::string text;
    for (const std::string& line : lines)
      text += line + "\n";
    return write(name, text);
  }
  std::string gzip(const std::string& name, const std::string& text) const {
    gzFile file = gzopen(path(name).c_str(), "wb");
    EXPECT_NE(file, nullptr);
    EXPECT_EQ(gzwrite(file, text.data(), static_cast<unsigned>(text.size())),
              static_cast<int>(text.size()));
    gzclose(file);
    return path(name);
  }
  // A calibration file: the fixture's with one key's value replaced.
  std::string calibration_with(const std::string& key, const std::string& value) const {
    std::vector<std::string> lines = read_lines(kCalibration);
    bool found = false;
    for (std::string& line : lines) {
      if (line.starts_with(key + " = ")) {
        line = key + " = " + value;
        found = true;
      }
    }
    EXPECT_TRUE(found) << key;
    return write_lines("what-if.toml", lines);
  }
  [[nodiscard]] std::size_t files_in_dir() const {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(Replay, SilLogReplaysEveryTcuFrameBitForBit) {
  const Result r = replay(quoted(kLog) + " --calibration " + quoted(kCalibration));
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS"), std::string::npos) << r.out;
  const std::vector<std::string> rows = message_rows(r.out);
  ASSERT_EQ(rows.size(), 7U) << r.out;  // the seven messages the TCU sends
  for (const std::string& row : rows) {
    std::istringstream fields(row);
    std::string name;
    std::uint64_t recorded = 0, replayed = 0, matched = 0, differ = 0, missing = 0, extra = 0;
    fields >> name >> recorded >> replayed >> matched >> differ >> missing >> extra;
    EXPECT_GT(recorded, 10U) << row;
    EXPECT_EQ(replayed, recorded) << row;
    EXPECT_EQ(matched, recorded) << row;
    EXPECT_EQ(differ + missing + extra, 0U) << row;
  }
  // Every TCU frame of the log counted: the log's own count, read independently.
  hal::CanLogReader log(kLog);
  hal::CandumpRecord record;
  std::uint64_t tcu = 0;
  const std::array<std::uint32_t, 7> tcu_ids{
      can::TCU_ClutchCommand::kFrameId, can::TCU_GearCommand::kFrameId,
      can::TCU_EngineRequest::kFrameId, can::TCU_Status::kFrameId,
      can::TCU_Estimates1::kFrameId,    can::TCU_Estimates2::kFrameId,
      can::TCU_Faults::kFrameId};
  while (log.next(record)) {
    if (std::find(tcu_ids.begin(), tcu_ids.end(), record.frame.id) != tcu_ids.end()) ++tcu;
  }
  EXPECT_GT(tcu, 1000U);
  EXPECT_NE(r.out.find(std::to_string(tcu) + " from the TCU"), std::string::npos) << r.out;
}

// upshift_rpm 5000 -> 5200: the recorded TCU begins the 1 -> 2 shift when the engine passes
// 5000 rpm; the what-if TCU must not. The first divergence is then the first TCU frame of
// that shift in the log, on a shift signal, with the engine between the two thresholds;
// up to the step before it, everything matches.
TEST_F(Replay, ChangedCalibrationDivergesAtTheShiftItMoves) {
  const std::string what_if = calibration_with("upshift_rpm", "5200.0");
  const Result r = replay(quoted(kLog) + " --calibration " + quoted(what_if));
  ASSERT_EQ(r.status, 1) << r.out << r.err;
  const auto first = first_divergence(r.out);
  ASSERT_TRUE(first) << r.out;
  EXPECT_TRUE(first->signal == "ClutchCapacityTarget_Nm" || first->signal == "ShiftInProgress" ||
              first->signal == "GearTarget" || first->signal == "ShiftPhase" ||
              first->signal == "ClutchControlMode")
      << first->message << "." << first->signal;

  // The log read on its own: when the recorded TCU first says it is shifting, and the engine
  // speed it had then.
  hal::CanLogReader log(kLog);
  hal::CandumpRecord record;
  double engine_rpm = 0.0;
  double engine_rpm_at_divergence = 0.0;
  std::optional<double> shift_start_s;
  while (log.next(record)) {
    const double t = static_cast<double>(record.frame.timestamp_ns) * 1e-9;
    if (record.line_number == first->line) engine_rpm_at_divergence = engine_rpm;
    if (record.frame.id == can::ECU_EngineData::kFrameId) {
      engine_rpm = physical_of<can::ECU_EngineData>(record.frame).EngineSpeed_rpm;
    }
    if (record.frame.id == can::TCU_EngineRequest::kFrameId && !shift_start_s) {
      if (physical_of<can::TCU_EngineRequest>(record.frame).ShiftInProgress) shift_start_s = t;
    }
  }
  ASSERT_TRUE(shift_start_s);
  EXPECT_LE(first->t_s, *shift_start_s + 1e-9);
  EXPECT_GT(first->t_s, *shift_start_s - 0.010);  // within one engine-request cycle before it
  EXPECT_GE(engine_rpm_at_divergence, 5000.0);
  EXPECT_LT(engine_rpm_at_divergence, 5200.0);

  // Up to the step before: no divergence at all.
  std::array<char, 32> before{};
  std::snprintf(before.data(), before.size(), "%.6f", first->t_s - 0.001);
  const Result until =
      replay(quoted(kLog) + " --calibration " + quoted(what_if) + " --to " + before.data());
  EXPECT_EQ(until.status, 0) << until.out;
}

TEST_F(Replay, PerSignalComparisonToleratesWhatTheTolerancesAllow) {
  // One LSB (0.2 Nm) more on every clutch capacity target the TCU sent, CRC left stale:
  // bit for bit this diverges; per signal within 1 LSB it passes; within 0 LSB it does not.
  std::vector<std::string> lines = read_lines(kLog);
  std::size_t changed = 0;
  for (std::string& line : lines) {
    const std::size_t hash = line.find(" 080#");
    if (hash == std::string::npos) continue;
    hal::CanFrame frame;
    hal::CandumpLineInfo info;
    hal::CandumpLineError error;
    ASSERT_EQ(hal::parse_candump_line(line, frame, info, error), hal::CandumpLineKind::kFrame);
    can::TCU_ClutchCommand::Raw raw{};
    ASSERT_TRUE(can::TCU_ClutchCommand::unpack(frame.payload(), raw).ok());
    if (raw.ClutchCapacityTarget_Nm >= 4000) continue;
    raw.ClutchCapacityTarget_Nm = static_cast<std::uint16_t>(raw.ClutchCapacityTarget_Nm + 1);
    ASSERT_TRUE(can::TCU_ClutchCommand::pack(raw, frame.payload()).ok());
    std::array<char, 256> text{};
    const std::size_t n = hal::format_candump_line(frame, "vcan0", text);
    line.assign(text.data(), n - 1);
    ++changed;
  }
  ASSERT_GT(changed, 100U);
  const std::string nudged = write_lines("nudged.log", lines);
  const std::string common = quoted(nudged) + " --calibration " + quoted(kCalibration);
  EXPECT_EQ(replay(common).status, 1);
  const Result tolerant = replay(common + " --compare signals --tolerance-lsb 1");
  EXPECT_EQ(tolerant.status, 0) << tolerant.out;
  const Result strict = replay(common + " --compare signals --tolerance-lsb 0");
  EXPECT_EQ(strict.status, 1) << strict.out;
  const auto first = first_divergence(strict.out);
  ASSERT_TRUE(first) << strict.out;
  EXPECT_EQ(first->message + "." + first->signal, "TCU_ClutchCommand.ClutchCapacityTarget_Nm");
}

TEST_F(Replay, CorruptedLinesAreReportedWithTheirNumberAndCostNothingElse) {
  std::vector<std::string> lines = read_lines(kLog);
  ASSERT_GT(lines.size(), 5000U);
  // A garbage line inserted: reported at its line, the replay still matches bit for bit.
  std::vector<std::string> inserted = lines;
  inserted.insert(inserted.begin() + 4000, "(0000000002.000000) vcan0 1Q3#1122 garbage");
  const Result r = replay(quoted(write_lines("inserted.log", inserted)) + " --calibration " +
                          quoted(kCalibration));
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("inserted.log:4001:28: malformed line skipped"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find(std::to_string(lines.size()) + " frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 malformed lines skipped"), std::string::npos) << r.out;
  // --strict makes it an error.
  EXPECT_EQ(
      replay(quoted(path("inserted.log")) + " --calibration " + quoted(kCalibration) + " --strict")
          .status,
      3);

  // A frame's own line damaged: that frame is lost, every other one read as before.
  std::vector<std::string> damaged = lines;
  damaged[2999].replace(damaged[2999].find('#') + 1, 1, "X");
  const std::string damaged_path = write_lines("damaged.log", damaged);
  hal::CanLogReader original(kLog);
  hal::CanLogReader reader(damaged_path);
  hal::CandumpRecord a;
  hal::CandumpRecord b;
  std::size_t compared = 0;
  while (original.next(a)) {
    if (a.line_number == 3000) continue;
    ASSERT_TRUE(reader.next(b));
    EXPECT_EQ(a.frame, b.frame) << "line " << a.line_number;
    EXPECT_EQ(a.line_number, b.line_number);
    ++compared;
  }
  EXPECT_FALSE(reader.next(b));
  EXPECT_EQ(compared, lines.size() - 1);
  ASSERT_EQ(reader.error_count(), 1U);
  EXPECT_EQ(reader.errors()[0].line_number, 3000U);
  EXPECT_EQ(reader.errors()[0].column, damaged[2999].find('#') + 2);
  const Result damaged_run =
      replay(quoted(damaged_path) + " --calibration " + quoted(kCalibration));
  EXPECT_NE(damaged_run.err.find("damaged.log:3000:"), std::string::npos) << damaged_run.err;
  EXPECT_LE(damaged_run.status, 1) << damaged_run.err;  // it ran; the lost input may show
}

TEST_F(Replay, AscCandumpAndGzipGiveTheSameReplay) {
  // The same frames as ASC (channel 1, the TCU's as Tx) and both compressed.
  std::string asc = hal::asc_header();
  hal::CanLogReader log(kLog);
  hal::CandumpRecord record;
  std::array<char, hal::kAscMaxLineLengthWithoutChannel + 8> line{};
  while (log.next(record)) {
    const bool tcu = (record.frame.id & 0x780U) == 0x080U && record.frame.id != 0x090U &&
                     record.frame.id != 0x0A0U && record.frame.id != 0x0B0U;
    const std::size_t n = hal::format_asc_line(
        record.frame, "1", tcu ? hal::CandumpDirection::kTx : hal::CandumpDirection::kRx, line);
    ASSERT_GT(n, 0U);
    asc.append(line.data(), n);
  }
  asc += hal::kAscFooter;
  const std::string asc_path = write("sil.asc", asc);
  const std::string asc_gz = gzip("sil.asc.gz", asc);
  const std::string candump_gz = gzip("sil.log.gz", slurp(kLog));
  const std::string options = " --calibration " + quoted(kCalibration);
  const Result candump = replay(quoted(kLog) + options);
  ASSERT_EQ(candump.status, 0) << candump.out;
  for (const std::string& other : {asc_path, asc_gz, candump_gz}) {
    SCOPED_TRACE(other);
    const Result r = replay(quoted(other) + options);
    EXPECT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_EQ(message_rows(r.out), message_rows(candump.out));
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
  EXPECT_NE(replay(quoted(asc_gz) + options).out.find("(asc, gzip,"), std::string::npos);
  // And with a what-if calibration, the same divergence in every form.
  const std::string what_if = " --calibration " + quoted(calibration_with("upshift_rpm", "5200.0"));
  const auto from_candump = first_divergence(replay(quoted(kLog) + what_if).out);
  const auto from_asc = first_divergence(replay(quoted(asc_gz) + what_if).out);
  ASSERT_TRUE(from_candump && from_asc);
  EXPECT_DOUBLE_EQ(from_candump->t_s, from_asc->t_s);
  EXPECT_EQ(from_candump->signal, from_asc->signal);
}

TEST_F(Replay, SelectedSignalsGoToCsvWithTheLogsAndTheReplaysValues) {
  const std::string csv = path("signals.csv");
  const Result r =
      replay(quoted(kLog) + " --calibration " + quoted(kCalibration) + " --csv " + quoted(csv) +
             " --signals TCU_Status.GearTarget,ECU_EngineData.EngineSpeed_rpm,"
             "TCU_ClutchCommand.ClutchCapacityTarget_Nm");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const std::vector<std::string> rows = read_lines(csv);
  ASSERT_GT(rows.size(), 1000U);
  EXPECT_EQ(rows[0],
            "t_s,TCU_Status.GearTarget,TCU_Status.GearTarget@replay,ECU_EngineData.EngineSpeed_rpm,"
            "TCU_ClutchCommand.ClutchCapacityTarget_Nm,"
            "TCU_ClutchCommand.ClutchCapacityTarget_Nm@replay");
  bool gear_two = false;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    std::vector<std::string> cells;
    std::stringstream row(rows[k]);
    for (std::string cell; std::getline(row, cell, ',');)
      cells.push_back(cell);
    cells.resize(6);
    EXPECT_EQ(cells[1], cells[2]) << rows[k];  // bit for bit: the log's = the replay's
    EXPECT_EQ(cells[4], cells[5]) << rows[k];
    gear_two = gear_two || cells[1] == "2";
  }
  EXPECT_TRUE(gear_two);          // the 1 -> 2 shift is in it
  EXPECT_EQ(files_in_dir(), 1U);  // no temporary left
}

TEST_F(Replay, ALogThatStartsMidRunCannotBeValidated) {
  std::vector<std::string> lines = read_lines(kLog);
  lines.erase(lines.begin(), lines.begin() + 3001);
  const Result r =
      replay(quoted(write_lines("mid.log", lines)) + " --calibration " + quoted(kCalibration));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("CANNOT VALIDATE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("alive counter"), std::string::npos) << r.out;
  // No TCU frames at all: nothing to compare.
  std::vector<std::string> vehicle_only;
  for (const std::string& line : read_lines(kLog)) {
    if (line.find(" 080#") == std::string::npos && line.find(" 0C0#") == std::string::npos &&
        line.find(" 100#") == std::string::npos && line.find(" 200#") == std::string::npos &&
        line.find(" 300#") == std::string::npos && line.find(" 310#") == std::string::npos &&
        line.find(" 400#") == std::string::npos) {
      vehicle_only.push_back(line);
    }
  }
  const Result none = replay(quoted(write_lines("vehicle.log", vehicle_only)));
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("no frame the TCU sends"), std::string::npos) << none.out;
}

TEST_F(Replay, ATcuThatStartedAfterTheLogIsFoundAndAlignedWithTcuStart) {
  // 50 ms of vehicle traffic (the first step's frames, repeated) before the TCU's start.
  std::vector<std::string> lines = read_lines(kLog);
  std::vector<std::string> shifted;
  const std::regex stamp(R"(^\((\d+)\.(\d+)\) (.*)$)");
  for (int ms = 0; ms < 50; ++ms) {
    std::array<char, 64> line{};
    std::snprintf(line.data(), line.size(), "(0000000000.%06d) vcan0 090#E60000007D00", ms * 1000);
    shifted.emplace_back(line.data());
  }
  for (const std::string& line : lines) {
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, stamp)) << line;
    const long long us = std::stoll(m[1]) * 1'000'000 + std::stoll(m[2]) + 50'000;
    std::array<char, 64> head{};
    std::snprintf(head.data(), head.size(), "(%010lld.%06lld) ", us / 1'000'000, us % 1'000'000);
    shifted.push_back(head.data() + m[3].str());
  }
  const std::string late = write_lines("late.log", shifted);
  const Result r = replay(quoted(late) + " --calibration " + quoted(kCalibration));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--tcu-start"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0.050000"), std::string::npos) << r.out;
  const Result aligned =
      replay(quoted(late) + " --calibration " + quoted(kCalibration) + " --tcu-start 0.05");
  EXPECT_EQ(aligned.status, 0) << aligned.out;
  EXPECT_NE(aligned.out.find("50 before the TCU's start"), std::string::npos) << aligned.out;
}

TEST_F(Replay, TheProgressBarIsForTerminalsOnly) {
  const Result piped = replay(quoted(kLog) + " --calibration " + quoted(kCalibration));
  EXPECT_EQ(piped.err.find('\r'), std::string::npos);
  const Result forced =
      replay(quoted(kLog) + " --calibration " + quoted(kCalibration) + " --progress always");
  EXPECT_EQ(forced.status, 0);
  EXPECT_EQ(forced.out, piped.out);  // stdout untouched
}

// ---- The bad-input catalogue -------------------------------------------------------------

struct BadCase {
  std::string name;
  std::string arguments;
  std::string message;  // expected in stderr: where and why
};

TEST_F(Replay, BadInputGivesOneLocatedMessageExitThreeAndNoOutput) {
  const std::string log = quoted(kLog);
  const std::string whole_gz = gzip("whole.log.gz", slurp(kLog));
  const std::string half = slurp(whole_gz).substr(0, slurp(whole_gz).size() / 2);
  const std::string utf16 = flyshift::test_support::utf16_le(slurp(kLog).substr(0, 2000));
  const std::string binary = flyshift::test_support::binary_garbage();
  const std::string bad_value = calibration_with("upshift_rpm", "1e300");
  const std::string precious = write("precious.csv", "earlier output\n");
  const std::vector<BadCase> cases{
      {"missing file", quoted(path("nope.log")), "nope.log: cannot open: No such file"},
      {"a directory", quoted(dir_.string()), "is a directory"},
      {"empty file", quoted(write("empty.log", "")), "empty.log: empty file"},
      {"binary garbage", quoted(write("garbage.log", binary)), "garbage.log:1: not a CAN log"},
      {"UTF-16", quoted(write("utf16.log", utf16)), "utf16.log:1: not a CAN log"},
      {"truncated gzip",
       quoted(write("half.log.gz", half)) + " --csv " + quoted(precious) + " --signals TCU_Status",
       "half.log.gz: truncated gzip stream"},
      {"unknown option", log + " --frobnicate", "--frobnicate"},
      {"no log", "", "LOG is required"},
      {"bad compare", log + " --compare loosely", "--compare"},
      {"negative tolerance", log + " --tolerance-lsb -1", "--tolerance-lsb"},
      {"absurd window", log + " --from 1e300", "--from"},
      {"window backwards", log + " --from 2 --to 1", "--to must not be before --from"},
      {"not a number", log + " --tcu-start soon", "--tcu-start"},
      {"live option without --live", log + " --speed 2", "need --live"},
      {"absurd speed", log + " --live vcan0 --speed 1e9", "--speed"},
      {"calibration missing", log + " --calibration " + quoted(path("none.toml")), "none.toml"},
      {"calibration value", log + " --calibration " + quoted(bad_value),
       "what-if.toml:" + std::to_string([&] {
         const auto l = read_lines(bad_value);
         for (std::size_t k = 0; k < l.size(); ++k)
           if (l[k].starts_with("upshift_rpm")) return k + 1;
         return std::size_t{0};
       }()) +
           ":"},
      {"unknown signal", log + " --csv " + quoted(path("out.csv")) + " --signals TCU_Status.Nope",
       "'TCU_Status.Nope': message TCU_Status has no signal 'Nope'"},
      {"unknown message", log + " --csv " + quoted(path("out.csv")) + " --signals Nope",
       "no message 'Nope'"},
      {"csv without signals", log + " --csv " + quoted(path("out.csv")), "--csv needs --signals"},
      {"csv in a missing directory",
       log + " --csv " + quoted(path("no/such/dir/out.csv")) + " --signals TCU_Status",
       "out.csv: cannot create"},
      {"bad map", log + " --live vcan0 --map can0", "--map 'can0'"},
      {"live with csv", log + " --live vcan0 --csv x.csv --signals TCU_Status", "--live"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::size_t before = files_in_dir();
    const Result r = replay(c.arguments);
    EXPECT_EQ(r.status, 3) << r.out << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one message
    EXPECT_EQ(r.out.find("result"), std::string::npos) << r.out;          // no summary
    EXPECT_EQ(files_in_dir(), before);                                    // nothing left
  }
  EXPECT_EQ(slurp(precious), "earlier output\n");
}

TEST_F(Replay, AbsurdTimestampsAreReportedNotSteppedThrough) {
  std::vector<std::string> lines = read_lines(kLog);
  lines.insert(lines.begin() + 2000, "(9000000000.000000) vcan0 0A0#25709C48066110");
  const Result r =
      replay(quoted(write_lines("jump.log", lines)) + " --calibration " + quoted(kCalibration));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("line 2001: the log's time jumps"), std::string::npos) << r.out;
}

}  // namespace
