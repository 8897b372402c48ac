// flyshift-replay: recorded CAN logs re-run through the TCU firmware (validation), or played
// onto a bus with their own timing (live). README.md, section flyshift-replay.
//
//   flyshift-replay LOG [--calibration FILE] [--compare bits|signals] [--tolerance-lsb N]
//                   [--from S] [--to S] [--tcu-start S] [--csv FILE --signals LIST] [...]
//   flyshift-replay LOG --live IFACE [--speed X] [--loop N] [--map LOGIF=IFACE] [--max-gap S]
//
// Exit status: 0 every compared TCU frame matched (live: every frame sent); 1 divergences
// (live: frames the bus refused); 2 the log cannot be validated (why is printed); 3 bad input
// (options, unreadable or unrecognised log, calibration, outputs, a read error, --strict with
// malformed lines); 130 stopped by SIGINT/SIGTERM (live).
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "flyshift/dbc/parser.hpp"
#include "flyshift/hal/can_log_reader.hpp"
#include "flyshift/replay/live_player.hpp"
#include "flyshift/replay/progress_bar.hpp"
#include "flyshift/replay/replayer.hpp"
#include "flyshift/replay/signal_csv.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"
#include "flyshift/tcu_linux/loops.hpp"

namespace {

namespace replay = flyshift::replay;
namespace hal = flyshift::hal;

constexpr int kExitMatched = 0;
constexpr int kExitDiverged = 1;
constexpr int kExitNotValidatable = 2;
constexpr int kExitBadInput = 3;
constexpr int kExitInterrupted = 130;
constexpr std::uint64_t kMaxLineErrorsShown = 20;

struct Options {
  std::string log_path;
  std::string calibration_path;
  std::string compare = "bits";
  double tolerance_lsb = 1.0;
  std::optional<double> from_s;
  std::optional<double> to_s;
  double tcu_start_s = 0.0;
  std::string csv_path;
  std::vector<std::string> signals;
  std::string format = "auto";
  std::string dbc_path = FLYSHIFT_REPLAY_DEFAULT_DBC;
  std::size_t show = 10;
  bool strict = false;
  bool quiet = false;
  std::string progress = "auto";
  // live
  std::string live_interface;
  double speed = 1.0;
  std::uint64_t loops = 1;
  std::vector<std::string> maps;
  std::optional<double> max_gap_s;
};

int fail(int status, const std::string& message) {
  std::cerr << "flyshift-replay: error: " << message << '\n';
  return status;
}

std::int64_t to_ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

std::string seconds(std::int64_t ns) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.6f s", static_cast<double>(ns) * 1e-9);
  return text.data();
}

std::string microseconds(std::int64_t ns) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.1f us", static_cast<double>(ns) * 1e-3);
  return text.data();
}

// Malformed lines: each reported as LOG:LINE:COLUMN (the first kMaxLineErrorsShown), all counted.
struct LineErrorPrinter {
  std::string path;
  std::uint64_t count = 0;
  void operator()(const hal::LogLineError& e) {
    if (++count > kMaxLineErrorsShown) return;
    std::cerr << path << ':' << e.line_number << ':' << e.column
              << ": malformed line skipped: " << e.reason << ": " << e.line << '\n';
  }
  void summary() const {
    if (count > kMaxLineErrorsShown) {
      std::cerr << path << ": " << (count - kMaxLineErrorsShown)
                << " more malformed lines skipped (not shown)\n";
    }
  }
};

std::optional<replay::ProgressMode> progress_mode(const std::string& name) {
  if (name == "auto") return replay::ProgressMode::kAuto;
  if (name == "always") return replay::ProgressMode::kAlways;
  if (name == "never") return replay::ProgressMode::kNever;
  return std::nullopt;
}

int run_live(const Options& options, hal::CanLogFormat format) {
  replay::LiveOptions live;
  live.default_interface = options.live_interface;
  for (const std::string& map : options.maps) {
    const std::size_t equals = map.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == map.size()) {
      return fail(kExitBadInput, "--map '" + map + "': expected LOG_INTERFACE=BUS_INTERFACE");
    }
    live.interface_map[map.substr(0, equals)] = map.substr(equals + 1);
  }
  live.speed = options.speed;
  live.loops = options.loops;
  if (options.max_gap_s) live.max_gap_ns = to_ns(*options.max_gap_s);
  if (options.from_s) live.window_from_ns = to_ns(*options.from_s);
  if (options.to_s) live.window_to_ns = to_ns(*options.to_s);
  live.format = format;
  LineErrorPrinter errors{options.log_path};
  const auto mode = progress_mode(options.progress);
  // Progress against the file's size; a gzip file's decompressed bytes have no known total.
  std::uint64_t total = 0;
  {
    const hal::CanLogReader probe(options.log_path, format);
    if (!probe.ok()) return fail(kExitBadInput, probe.open_error());
    if (!probe.compressed()) total = probe.file_bytes();
  }
  replay::ProgressBar bar(options.quiet ? replay::ProgressMode::kNever : *mode, total);
  replay::LiveReport report;
  std::uint64_t frames_seen = 0;
  const std::string error = replay::play_live(
      options.log_path, live, [&errors](const hal::LogLineError& e) { errors(e); },
      [&](std::uint64_t bytes, std::uint64_t) { bar.update(bytes, frames_seen += 256); }, report);
  bar.finish();
  errors.summary();
  if (!error.empty()) return fail(kExitBadInput, error);
  const auto& t = report.timing_error;
  std::cout << "flyshift-replay --live " << options.live_interface << ": " << options.log_path
            << '\n'
            << "  frames sent        : " << report.frames_sent << " in "
            << seconds(report.played_ns) << " (" << report.loops_done << " loop"
            << (report.loops_done == 1 ? "" : "s") << ", speed x" << options.speed << ")\n"
            << "  frames lost        : " << report.frames_lost
            << (report.first_send_error.empty() ? "" : " (first: " + report.first_send_error + ")")
            << '\n'
            << "  frames skipped     : " << report.frames_skipped
            << " (outside the window or an unmapped interface)\n"
            << "  send retries       : " << report.send_retries << " (ENOBUFS: queue full)\n"
            << "  gaps cut           : " << report.gaps_cut << '\n'
            << "  malformed lines    : " << errors.count << '\n'
            << "  timing error       : p50 " << microseconds(t.percentile_ns(0.5)) << "  p99 "
            << microseconds(t.percentile_ns(0.99)) << "  max " << microseconds(t.max_ns())
            << "  (send time - deadline; " << report.late_frames << " frames > 1 ms late, "
            << t.overflow() << " > 100 ms)\n";
  if (report.stopped) return kExitInterrupted;
  if (options.strict && errors.count > 0) return kExitBadInput;
  return report.frames_lost > 0 ? kExitDiverged : kExitMatched;
}

int run_validation(const Options& options, hal::CanLogFormat format) {
  replay::ReplayConfig config;
  std::string calibration_source = "firmware defaults";
  if (!options.calibration_path.empty()) {
    flyshift::tcu_linux::CalibrationResult loaded =
        flyshift::tcu_linux::load_calibration_file(options.calibration_path);
    if (const auto* error = std::get_if<flyshift::tcu_linux::CalibrationFileError>(&loaded)) {
      return fail(kExitBadInput, error->message());
    }
    const auto& good = std::get<flyshift::tcu_linux::LoadedCalibration>(loaded);
    config.calibration = good.calibration;
    calibration_source = options.calibration_path + " (" + std::to_string(good.keys_set) +
                         " keys set, the rest firmware defaults)";
  }
  config.compare =
      options.compare == "signals" ? replay::CompareMode::kSignals : replay::CompareMode::kBits;
  config.tolerance_lsb = options.tolerance_lsb;
  config.tcu_start_ns = to_ns(options.tcu_start_s);
  if (options.from_s) config.window_from_ns = to_ns(*options.from_s);
  if (options.to_s) config.window_to_ns = to_ns(*options.to_s);

  flyshift::dbc::ParseResult dbc =
      flyshift::dbc::parse_dbc_file(options.dbc_path, flyshift::dbc::ParseMode::tolerant);
  if (!dbc.ok) {
    std::string reason = "cannot be read";
    if (!dbc.diagnostics.empty()) reason = dbc.diagnostics.front().message;
    return fail(kExitBadInput, options.dbc_path + ": " + reason);
  }
  replay::SignalCsv csv;
  std::string error;
  if (!options.csv_path.empty()) {
    if (options.signals.empty()) return fail(kExitBadInput, "--csv needs --signals");
    if (!csv.select(dbc.database, options.signals, error)) return fail(kExitBadInput, error);
  } else if (!options.signals.empty()) {
    return fail(kExitBadInput, "--signals needs --csv FILE");
  }

  hal::CanLogReader log(options.log_path, format);
  if (!log.ok()) return fail(kExitBadInput, log.open_error());
  LineErrorPrinter errors{options.log_path};
  log.set_error_handler([&errors](const hal::LogLineError& e) { errors(e); });

  replay::Replayer replayer(dbc.database, config);
  if (!replayer.calibration_check().ok()) {
    const auto& check = replayer.calibration_check();
    return fail(kExitBadInput,
                (options.calibration_path.empty() ? "" : options.calibration_path + ": ") +
                    "calibration rejected: '" + std::string(check.parameter) +
                    "': " + std::string(check.reason));
  }
  if (!options.csv_path.empty()) {
    if (!csv.open(options.csv_path, error)) return fail(kExitBadInput, error);
    replayer.set_step_sink(
        [&](const replay::StepView& view) { csv.step(view, replayer.report().log_start_ns); });
  }
  replay::ProgressBar bar(
      options.quiet ? replay::ProgressMode::kNever : *progress_mode(options.progress),
      log.compressed() ? 0 : log.file_bytes());
  hal::CandumpRecord record;
  while (log.next(record)) {
    if (!replayer.feed(record.frame, record.line_number)) break;
    bar.update(log.bytes_read(), log.frames_read());
  }
  bar.finish();
  errors.summary();
  if (log.io_failed()) return fail(kExitBadInput, log.io_error());
  replayer.finish();
  const replay::ReplayReport& r = replayer.report();
  if (!options.csv_path.empty() && !csv.commit(error)) return fail(kExitBadInput, error);

  std::cout << "flyshift-replay: " << options.log_path << " ("
            << hal::can_log_format_name(log.format()) << (log.compressed() ? ", gzip" : "") << ", "
            << log.frames_read() << " frames, " << seconds(r.duration_ns) << ", " << errors.count
            << " malformed lines skipped)\n"
            << "  calibration        : " << calibration_source << '\n'
            << "  compared           : "
            << (config.compare == replay::CompareMode::kBits
                    ? std::string("bit for bit")
                    : "per signal, within " + std::to_string(options.tolerance_lsb) +
                          " LSB (CRC8 skipped, alive counters exact)")
            << '\n'
            << "  steps              : " << r.steps << " (" << r.compared_steps
            << " in the window)\n"
            << "  frames             : " << r.input_frames << " to the TCU, " << r.tcu_frames
            << " from the TCU, " << r.hil_frames << " HIL, " << r.error_frames << " error frames, "
            << r.before_tcu_start << " before the TCU's start, " << r.out_of_order
            << " out of order\n";
  std::array<char, 160> row{};
  std::snprintf(row.data(), row.size(), "  %-20s %9s %9s %9s %9s %9s %9s %8s\n", "message",
                "recorded", "replayed", "matched", "differ", "missing", "extra", "match");
  std::cout << row.data();
  for (const replay::MessageReport& m : r.messages) {
    std::snprintf(row.data(), row.size(), "  %-20s %9llu %9llu %9llu %9llu %9llu %9llu %7.3f%%\n",
                  m.name.c_str(), static_cast<unsigned long long>(m.recorded),
                  static_cast<unsigned long long>(m.replayed),
                  static_cast<unsigned long long>(m.matched),
                  static_cast<unsigned long long>(m.differing),
                  static_cast<unsigned long long>(m.not_replayed),
                  static_cast<unsigned long long>(m.not_recorded), 100.0 * m.match_rate());
    std::cout << row.data();
  }
  if (!r.not_validatable.empty()) {
    std::cout << "  result             : CANNOT VALIDATE: " << options.log_path << ": "
              << r.not_validatable << '\n';
    return kExitNotValidatable;
  }
  const auto describe = [&](const replay::Divergence& d) {
    std::string where = options.log_path;
    if (d.line_number > 0) where += ":" + std::to_string(d.line_number);
    return where + ": t = " + seconds(d.time_ns) + ": " + d.message +
           (d.signal.empty() ? "" : "." + d.signal) + ": expected " + d.expected + ", got " + d.got;
  };
  if (r.first_divergence) {
    std::cout << "  first divergence   : " << describe(*r.first_divergence) << '\n';
    for (std::size_t k = 1; k < std::min(options.show, r.divergences.size()); ++k) {
      std::cout << "  then               : " << describe(r.divergences[k]) << '\n';
    }
    std::cout << "  result             : FAIL: " << r.divergence_count
              << " TCU frames differ from the log\n";
  } else {
    std::cout << "  result             : PASS: every TCU frame in the window matched\n";
  }
  if (options.strict && errors.count > 0) return kExitBadInput;
  return r.all_matched() ? kExitMatched : kExitDiverged;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{
      "flyshift-replay: recorded CAN logs (candump, Vector ASC; plain or gzip) re-run "
      "through the TCU firmware and compared with what the TCU sent, or played onto a "
      "bus (--live)"};
  app.add_option("LOG", options.log_path,
                 "the log (candump -L/-l or .asc, may be gzipped; - for stdin)")
      ->required();
  app.add_option("--calibration", options.calibration_path,
                 "what-if: the TCU runs this calibration (TOML, as flyshift-tcu reads)");
  app.add_option("--compare", options.compare, "bits (default) or signals (DBC tolerances)")
      ->check(CLI::IsMember({"bits", "signals"}));
  app.add_option("--tolerance-lsb", options.tolerance_lsb,
                 "signals: allowed difference in LSBs of each signal (its DBC factor); default 1")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--from", options.from_s, "window start, s after the log's first frame")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--to", options.to_s, "window end, s after the log's first frame")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--tcu-start", options.tcu_start_s,
                 "the recorded TCU's first step, s after the log's first frame (default 0)")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--csv", options.csv_path, "write the --signals to this CSV file");
  app.add_option("--signals", options.signals,
                 "Message.Signal or Message, comma-separated (log and replay columns)")
      ->delimiter(',');
  app.add_option("--format", options.format, "auto (default), candump or asc")
      ->check(CLI::IsMember({"auto", "candump", "asc"}));
  app.add_option("--dbc", options.dbc_path, "the CAN contract (default: the build's flyshift.dbc)");
  app.add_option("--show", options.show, "divergences listed (default 10)")
      ->check(CLI::Range(0, 100));
  app.add_flag("--strict", options.strict, "malformed log lines make the exit status 3");
  app.add_flag("--quiet", options.quiet, "no progress bar");
  app.add_option("--progress", options.progress, "auto (on a terminal; default), always, never")
      ->check(CLI::IsMember({"auto", "always", "never"}));
  app.add_option("--live", options.live_interface,
                 "play the log onto this SocketCAN interface with its timing (no validation)");
  app.add_option("--speed", options.speed, "live: speed factor (default 1)")
      ->check(CLI::Range(1e-3, 1e3));
  app.add_option("--loop", options.loops, "live: play the log N times (0: until stopped)")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{1'000'000'000}));
  app.add_option(
      "--map", options.maps,
      "live: LOG_INTERFACE=BUS_INTERFACE (repeatable; then only mapped interfaces play)");
  app.add_option("--max-gap", options.max_gap_s,
                 "live: gaps in the log longer than this many seconds are cut to it")
      ->check(CLI::Range(0.0, 1e9));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(kExitBadInput, std::string(e.what()) + " (see --help)");
  }
  if (options.from_s && options.to_s && *options.to_s < *options.from_s) {
    return fail(kExitBadInput, "--to must not be before --from");
  }
  const auto format = hal::parse_can_log_format(options.format);
  const bool live = !options.live_interface.empty();
  const bool live_only =
      !options.maps.empty() || options.max_gap_s || options.loops != 1 || options.speed != 1.0;
  if (!live && live_only) {
    return fail(kExitBadInput, "--speed, --loop, --map and --max-gap need --live IFACE");
  }
  if (live && (!options.calibration_path.empty() || !options.csv_path.empty())) {
    return fail(kExitBadInput, "--live plays the log only: no --calibration or --csv with it");
  }
  try {
    return live ? run_live(options, *format) : run_validation(options, *format);
  } catch (const std::exception& e) {
    return fail(kExitBadInput, e.what());
  }
}
