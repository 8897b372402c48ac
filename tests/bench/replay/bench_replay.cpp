// flyshift-bench-replay: how fast a log replays (issue 6's benchmark).
//
// Two logs of more than a million frames, made once in the build tree:
//   sil_8min.log   flyshift-sim closed-loop upshift.toml for 480 s (the up shifts, then
//                  cruising in IV): the contract's traffic only, about 2.1 frames per 1-ms
//                  control step (the TCU's own and what it receives).
//   busy_1khz.log  its first 75 s with 13 frames of other ECUs (ids 0x600.., 8 bytes) added
//                  to every millisecond: about 15 frames a step, a busy 1 kHz vehicle log.
// Per log: ParseOnly (CanLogReader to the last frame), FullReplay (parse, every TCU input
// into firmware::Tcu<double>::step at 1 kHz, every TCU frame compared bit for bit; the
// replay must PASS), and python-can's CanutilsLogReader's read loop on the same file. The
// counters give frames/s, steps/s, ns per step and the ratios to python-can.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <variant>

#include "flyshift/dbc/parser.hpp"
#include "flyshift/hal/can_log_reader.hpp"
#include "flyshift/replay/replayer.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"
#include "python_can_reference.hpp"

namespace {

namespace fs = std::filesystem;
namespace hal = flyshift::hal;
namespace replay = flyshift::replay;

const fs::path kWork = fs::path(FLYSHIFT_BENCH_WORK_DIR) / "replay";

struct Log {
  std::string path;
  std::string calibration;
};

// True when `path` is missing or older than `source` (a log recorded by an older build of the
// firmware no longer replays bit for bit with this one).
bool stale(const fs::path& path, const fs::path& source) {
  return !fs::exists(path) || fs::last_write_time(path) < fs::last_write_time(source);
}

// The SIL log and its calibration, made once per build of flyshift-sim and flyshift-plant.
Log sil_log() {
  fs::create_directories(kWork);
  const Log log{(kWork / "sil_8min.log").string(), (kWork / "calibration.toml").string()};
  if (stale(log.path, FLYSHIFT_SIM_TOOL)) {
    const std::string temporary = log.path + ".tmp";
    const std::string command = std::string(FLYSHIFT_SIM_TOOL) + " closed-loop " +
                                FLYSHIFT_SCENARIO +
                                " --no-baseline --quiet --t-end 480 --candump " + temporary +
                                " && mv " + temporary + " " + log.path;
    if (flyshift::bench::seconds_of(command) < 0.0) return {};
  }
  if (stale(log.calibration, FLYSHIFT_PLANT_TOOL) &&
      flyshift::bench::seconds_of(std::string(FLYSHIFT_PLANT_TOOL) + " " + FLYSHIFT_SCENARIO +
                                  " --write-calibration " + log.calibration) < 0.0) {
    return {};
  }
  return log;
}

// The SIL log's first 75 s with 13 foreign frames in every millisecond.
Log busy_log(const Log& sil) {
  const Log log{(kWork / "busy_1khz.log").string(), sil.calibration};
  if (sil.path.empty() || !stale(log.path, sil.path)) return log;
  hal::CanLogReader reader(sil.path);
  if (!reader.ok()) return {};
  const std::string temporary = log.path + ".tmp";
  std::FILE* out = std::fopen(temporary.c_str(), "wb");
  if (out == nullptr) return {};
  std::mt19937_64 random(6);
  std::array<char, 256> line{};
  hal::CandumpRecord record;
  // Each millisecond's foreign frames come after the contract's frames of its step (stamped
  // at the step), 50 us apart, as they would on a bus shared with other ECUs.
  std::int64_t current_ms = -1;
  const auto add_foreign = [&](std::int64_t ms) {
    for (int k = 0; k < 13; ++k) {
      std::array<std::uint8_t, 8> bytes{};
      for (auto& b : bytes)
        b = static_cast<std::uint8_t>(random());
      hal::CanFrame frame = hal::CanFrame::classic(0x600U + static_cast<std::uint32_t>(k), bytes);
      frame.timestamp_ns = ms * 1'000'000 + (k + 1) * 50'000;
      std::fwrite(line.data(), 1, hal::format_candump_line(frame, "vcan0", line), out);
    }
  };
  while (reader.next(record) && record.frame.timestamp_ns < 75'000'000'000) {
    const std::int64_t ms = record.frame.timestamp_ns / 1'000'000;
    if (ms != current_ms && current_ms >= 0) add_foreign(current_ms);
    current_ms = ms;
    std::fwrite(line.data(), 1, hal::format_candump_line(record.frame, "vcan0", line), out);
  }
  std::fclose(out);
  fs::rename(temporary, log.path);
  return log;
}

const flyshift::dbc::Database& contract() {
  static const flyshift::dbc::ParseResult parsed =
      flyshift::dbc::parse_dbc_file(FLYSHIFT_CONTRACT_DBC, flyshift::dbc::ParseMode::strict);
  return parsed.database;
}

// python-can's read rate of each log, measured once per run.
double python_can_frames_per_s(const std::string& path) {
  static std::map<std::string, double> measured;
  if (auto found = measured.find(path); found != measured.end()) return found->second;
  const flyshift::bench::PythonCanRead python = flyshift::bench::python_can_read(path);
  const double rate =
      python.loop_s > 0.0 ? static_cast<double>(python.frames) / python.loop_s : 0.0;
  measured[path] = rate;
  return rate;
}

void set_rates(benchmark::State& state, const std::string& path, double frames, double seconds) {
  const double ours = frames / seconds;
  state.counters["frames"] = frames;
  state.counters["frames_per_s"] = ours;
  const double python = python_can_frames_per_s(path);
  if (python > 0.0) {
    state.counters["python_can_frames_per_s"] = python;
    state.counters["ratio_vs_python_can"] = ours / python;
  }
}

void parse_only(benchmark::State& state, const Log& log) {
  if (log.path.empty()) {
    state.SkipWithError("could not make the log");
    return;
  }
  std::uint64_t frames = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    hal::CanLogReader reader(log.path);
    hal::CandumpRecord record;
    std::uint64_t n = 0;
    std::uint32_t checksum = 0;
    while (reader.next(record)) {
      ++n;
      checksum += record.frame.id + record.frame.data[0];
    }
    benchmark::DoNotOptimize(checksum);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(elapsed);
    frames += n;
    seconds += elapsed;
    if (reader.error_count() != 0) state.SkipWithError("malformed lines in the log");
  }
  set_rates(state, log.path, static_cast<double>(frames), seconds);
  state.counters["frames"] = static_cast<double>(frames / state.iterations());
}

void full_replay(benchmark::State& state, const Log& log) {
  if (log.path.empty()) {
    state.SkipWithError("could not make the log");
    return;
  }
  auto loaded = flyshift::tcu_linux::load_calibration_file(log.calibration);
  if (!std::holds_alternative<flyshift::tcu_linux::LoadedCalibration>(loaded)) {
    state.SkipWithError("calibration file");
    return;
  }
  replay::ReplayConfig config;
  config.calibration = std::get<flyshift::tcu_linux::LoadedCalibration>(loaded).calibration;
  std::uint64_t frames = 0;
  std::uint64_t steps = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    hal::CanLogReader reader(log.path);
    replay::Replayer replayer(contract(), config);
    hal::CandumpRecord record;
    while (reader.next(record)) {
      if (!replayer.feed(record.frame, record.line_number)) break;
    }
    replayer.finish();
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(elapsed);
    const replay::ReplayReport& report = replayer.report();
    if (!report.all_matched() || !report.not_validatable.empty()) {
      state.SkipWithError("the replay did not pass bit for bit");
      return;
    }
    frames += report.frames;
    steps += report.steps;
    seconds += elapsed;
  }
  set_rates(state, log.path, static_cast<double>(frames), seconds);
  state.counters["frames"] = static_cast<double>(frames / state.iterations());
  state.counters["steps_per_s"] = static_cast<double>(steps) / seconds;
  state.counters["frames_per_step"] = static_cast<double>(frames) / static_cast<double>(steps);
  state.counters["ns_per_frame"] = seconds * 1e9 / static_cast<double>(frames);
}

}  // namespace

int main(int argc, char** argv) {
  const Log sil = sil_log();
  const Log busy = busy_log(sil);
  for (const auto& [name, log] : {std::pair{"sil_8min", sil}, std::pair{"busy_1khz", busy}}) {
    benchmark::RegisterBenchmark((std::string("ParseOnly/") + name).c_str(),
                                 [log](benchmark::State& state) { parse_only(state, log); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->MinTime(1.0);
    benchmark::RegisterBenchmark((std::string("FullReplay/") + name).c_str(),
                                 [log](benchmark::State& state) { full_replay(state, log); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->MinTime(1.0);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
