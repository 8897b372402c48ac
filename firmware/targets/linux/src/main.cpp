// flyshift-tcu: the TCU firmware (firmware::Tcu<double>) as a Linux process on SocketCAN.
//
//   flyshift-tcu --can IFACE [--calibration FILE.toml] [--rate-hz HZ] [--rt-priority N]
//                [--lockstep [--lockstep-timeout S]] [--duration S] [--quiet]
//   flyshift-tcu --print-calibration [--calibration FILE.toml]
//
// Exit status: 0 after a clean stop (SIGINT/SIGTERM, --duration, the lockstep timeout);
// 1 a run-time failure or inconsistent options; 2 the CAN interface cannot be used (missing,
// down, not CAN); 3 the calibration file is bad; CLI11's codes for unparsable arguments.
// Start-up may allocate and throw; the stepping loops do neither (the heap allocations made
// while they run are counted by the operator new below and reported at exit).
#include <CLI/CLI.hpp>
#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <variant>

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/socketcan_bus.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"
#include "flyshift/tcu_linux/loops.hpp"
#include "flyshift/tcu_linux/status.hpp"
#include "flyshift/tcu_linux/tcu_port.hpp"

namespace {

std::atomic<std::uint64_t> g_allocations{0};

}  // namespace

// Counts every allocation through operator new; the report says how many the loops made.
// The memory comes from malloc, so free() is the match (GCC cannot see that and warns).
// A replaced operator new has nothing but malloc and free to build on.
// NOLINTBEGIN(cppcoreguidelines-no-malloc)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* memory = std::malloc(size == 0 ? 1 : size)) return memory;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return ::operator new(size);
}
void operator delete(void* memory) noexcept {
  std::free(memory);
}
void operator delete[](void* memory) noexcept {
  std::free(memory);
}
void operator delete(void* memory, std::size_t /*size*/) noexcept {
  std::free(memory);
}
void operator delete[](void* memory, std::size_t /*size*/) noexcept {
  std::free(memory);
}
// NOLINTEND(cppcoreguidelines-no-malloc)

namespace {

namespace firmware = flyshift::firmware;
namespace hal = flyshift::hal;
namespace tcu_linux = flyshift::tcu_linux;

constexpr int kExitRunFailure = 1;
constexpr int kExitInterface = 2;
constexpr int kExitCalibration = 3;

struct Options {
  std::string interface;
  std::string calibration_path;
  bool lockstep = false;
  double lockstep_timeout_s = 5.0;
  std::optional<double> rate_hz;
  double duration_s = 0.0;
  int rt_priority = 80;
  bool quiet = false;
  bool print_calibration = false;
};

int fail(int status, const std::string& message) {
  std::fprintf(stderr, "flyshift-tcu: error: %s\n", message.c_str());
  return status;
}

const char* signal_name(int signal_number) {
  if (signal_number == SIGINT) return "SIGINT";
  if (signal_number == SIGTERM) return "SIGTERM";
  return "a signal";
}

double us(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-3;
}

void print_histogram(const char* title, const tcu_linux::LatencyHistogram& h) {
  std::printf("  %-22s: min %.1f us, median %.1f us, p99 %.1f us, max %.1f us (%llu samples", title,
              us(h.min_ns()), us(h.percentile_ns(0.5)), us(h.percentile_ns(0.99)), us(h.max_ns()),
              static_cast<unsigned long long>(h.count()));
  if (h.overflow() > 0) {
    std::printf(", %llu beyond the histogram", static_cast<unsigned long long>(h.overflow()));
  }
  std::printf(")\n");
}

void print_common(const tcu_linux::TcuPort& port, firmware::Tcu<double>& tcu,
                  std::uint64_t allocations) {
  const tcu_linux::BusStats& s = port.stats();
  std::printf(
      "  frames                : %llu to the TCU, %llu sent, %llu send failures, %llu receive "
      "errors, %llu error frames, %llu HIL frames",
      static_cast<unsigned long long>(s.frames_received),
      static_cast<unsigned long long>(s.frames_sent),
      static_cast<unsigned long long>(s.send_failures),
      static_cast<unsigned long long>(s.receive_errors),
      static_cast<unsigned long long>(s.error_frames),
      static_cast<unsigned long long>(s.hil_frames));
  if (s.rx_buffer_full > 0) {
    std::printf(", receive buffer full %llu times",
                static_cast<unsigned long long>(s.rx_buffer_full));
  }
  std::printf("\n");
  const firmware::TcuDiagnostics<double>& d = tcu.diagnostics();
  std::uint64_t from_the_future = 0;
  std::uint64_t delayed = 0;
  for (const firmware::RxCounters& counters : d.rx) {
    from_the_future += counters.from_the_future;
    delayed += counters.replayed;
  }
  std::printf(
      "  firmware              : %llu steps, %u timing faults, %u foreign frames, %llu frames "
      "stamped in its future, %llu delayed or replayed, %u bus-off events (bus %s)\n",
      static_cast<unsigned long long>(d.steps), d.timing_faults, d.foreign_frames,
      static_cast<unsigned long long>(from_the_future), static_cast<unsigned long long>(delayed),
      d.bus_off_events, hal::to_string(d.bus_state));
  std::printf("  heap allocations      : %llu while stepping\n",
              static_cast<unsigned long long>(allocations));
  tcu_linux::StatusText status{};
  tcu_linux::format_status(d, status);
  std::printf("  last status           : %s\n", status.data());
}

// Placed in static storage: the controller and the port's buffers are large.
firmware::Tcu<double> g_tcu;
hal::SocketCanBus g_bus;

int run(const Options& options) {
  // Line-buffered even into a pipe or the journal, with a buffer that is not the heap's.
  static std::array<char, 8192> stdout_buffer{};
  std::setvbuf(stdout, stdout_buffer.data(), _IOLBF, stdout_buffer.size());

  firmware::Calibration<double> calibration{};
  std::string calibration_source = "firmware defaults";
  if (!options.calibration_path.empty()) {
    tcu_linux::CalibrationResult loaded =
        tcu_linux::load_calibration_file(options.calibration_path);
    if (const auto* error = std::get_if<tcu_linux::CalibrationFileError>(&loaded)) {
      return fail(kExitCalibration, error->message());
    }
    const auto& good = std::get<tcu_linux::LoadedCalibration>(loaded);
    calibration = good.calibration;
    calibration_source = options.calibration_path + " (" + std::to_string(good.keys_set) + " of " +
                         std::to_string(tcu_linux::calibration_keys().size()) +
                         " keys set, the rest firmware defaults)";
  }
  const firmware::CalibrationCheck check = g_tcu.configure(calibration);
  if (!check.ok()) {
    return fail(kExitCalibration, "calibration rejected: '" + std::string(check.parameter) +
                                      "': " + std::string(check.reason));
  }
  if (options.print_calibration) {
    std::fputs(tcu_linux::format_calibration(calibration).c_str(), stdout);
    return 0;
  }

  const auto step_ns = static_cast<std::int64_t>(std::llround(calibration.step_s * 1e9));
  std::int64_t period_ns = step_ns;
  if (options.rate_hz) {
    period_ns = static_cast<std::int64_t>(std::llround(1e9 / *options.rate_hz));
    if (std::llabs(period_ns - step_ns) > step_ns / 1000) {
      std::array<char, 240> text{};
      std::snprintf(text.data(), text.size(),
                    "--rate-hz %g is a %.6g ms step, the calibration's step_s is %.6g s: the "
                    "firmware would take every step for a timing fault (set step_s = %.6g)",
                    *options.rate_hz, static_cast<double>(period_ns) * 1e-6, calibration.step_s,
                    1.0 / *options.rate_hz);
      return fail(kExitRunFailure, text.data());
    }
  }

  if (g_bus.open(options.interface) != hal::OpenStatus::kOk) {
    return fail(kExitInterface, g_bus.last_error());
  }
  tcu_linux::install_stop_handlers();
  if (!options.quiet) {
    std::printf("flyshift-tcu: %s open (%s), calibration: %s, strategy %s, schedule %s\n",
                options.interface.c_str(), g_bus.supports_fd() ? "CAN FD capable" : "classic CAN",
                calibration_source.c_str(),
                std::string(tcu_linux::strategy_name(calibration.strategy)).c_str(),
                std::string(tcu_linux::schedule_name(calibration.schedule_mode)).c_str());
  }

  tcu_linux::EventLog log(stdout, !options.quiet, !options.lockstep);
  const auto port = std::make_unique<tcu_linux::TcuPort>(g_tcu, g_bus, &log);
  const auto duration_ns = static_cast<std::int64_t>(std::llround(options.duration_s * 1e9));

  if (options.lockstep) {
    const auto session = std::make_unique<tcu_linux::LockstepSession>(*port);
    const tcu_linux::LockstepOptions lockstep{
        g_bus.native_handle(),
        static_cast<std::int64_t>(std::llround(options.lockstep_timeout_s * 1e9)), duration_ns};
    std::printf("flyshift-tcu: ready on %s (lockstep: one step per HIL_Tick)\n",
                options.interface.c_str());
    const std::uint64_t before = g_allocations.load();
    const tcu_linux::LockstepEnd end = tcu_linux::run_lockstep(*session, lockstep);
    const std::uint64_t allocations = g_allocations.load() - before;

    const tcu_linux::LockstepCounters& c = session->counters();
    switch (end) {
      case tcu_linux::LockstepEnd::stopped:
        std::printf("flyshift-tcu: stopped by %s", signal_name(tcu_linux::stop_signal()));
        break;
      case tcu_linux::LockstepEnd::timed_out:
        std::printf("flyshift-tcu: no HIL_Tick for %g s: stopping", options.lockstep_timeout_s);
        break;
      case tcu_linux::LockstepEnd::duration:
        std::printf("flyshift-tcu: %g s of simulated time done", options.duration_s);
        break;
      case tcu_linux::LockstepEnd::poll_failed:
        std::printf("flyshift-tcu: waiting on the socket failed");
        break;
    }
    std::printf(" after %llu lockstep steps\n", static_cast<unsigned long long>(c.ticks));
    if (c.ticks > 0) {
      std::printf(
          "  ticks                 : %u to %u, period %u us, %llu gaps, %llu period changes, "
          "%llu malformed\n",
          c.first_tick, c.last_tick, static_cast<unsigned>(c.period_us),
          static_cast<unsigned long long>(c.tick_gaps),
          static_cast<unsigned long long>(c.period_changes),
          static_cast<unsigned long long>(c.malformed_ticks));
      if (static_cast<std::int64_t>(c.period_us) * 1000 != step_ns) {
        std::printf(
            "  warning               : the tick period is not the calibration's step_s "
            "(%g s)\n",
            calibration.step_s);
      }
    }
    print_common(*port, g_tcu, allocations);
    return end == tcu_linux::LockstepEnd::poll_failed ? kExitRunFailure : 0;
  }

  for (const std::string& warning : tcu_linux::prepare_realtime(options.rt_priority)) {
    std::fprintf(stderr, "flyshift-tcu: warning: %s\n", warning.c_str());
  }
  const auto stepper = std::make_unique<tcu_linux::RealtimeStepper>(*port);
  const auto report = std::make_unique<tcu_linux::RealtimeReport>();
  std::printf("flyshift-tcu: ready on %s (real time, %g Hz)\n", options.interface.c_str(),
              1e9 / static_cast<double>(period_ns));
  const std::uint64_t before = g_allocations.load();
  tcu_linux::run_realtime(*stepper, {period_ns, duration_ns}, *report);
  const std::uint64_t allocations = g_allocations.load() - before;

  if (tcu_linux::stop_signal() != 0) {
    std::printf("flyshift-tcu: stopped by %s", signal_name(tcu_linux::stop_signal()));
  } else {
    std::printf("flyshift-tcu: %g s done", options.duration_s);
  }
  std::printf(" after %llu steps in %.3f s\n", static_cast<unsigned long long>(report->steps),
              static_cast<double>(report->run_ns) * 1e-9);
  std::printf("  deadline misses       : %llu (%llu periods skipped)\n",
              static_cast<unsigned long long>(report->deadline_misses),
              static_cast<unsigned long long>(report->skipped_periods));
  print_histogram("wake-up lateness", report->lateness);
  print_histogram("step time", report->step_time);
  print_common(*port, g_tcu, allocations);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flyshift-tcu: the flywheel-assisted AMT's TCU firmware on SocketCAN"};
  Options options;
  app.add_option("--can", options.interface,
                 "SocketCAN interface (can0, vcan0, ...); required but with --print-calibration");
  app.add_option("--calibration", options.calibration_path,
                 "calibration file (TOML); without it the firmware's defaults");
  CLI::Option* lockstep =
      app.add_flag("--lockstep", options.lockstep,
                   "one step per HIL_Tick frame of the plant simulator (flyshift_hil.dbc)");
  app.add_option("--lockstep-timeout", options.lockstep_timeout_s,
                 "lockstep: stop when no tick came for this long after the first, s")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 3600.0))
      ->needs(lockstep);
  app.add_option("--rate-hz", options.rate_hz,
                 "real time: steps per second (default and only accepted value: 1 / step_s)")
      ->check(CLI::Range(50.0, 10000.0))
      ->excludes(lockstep);
  app.add_option("--rt-priority", options.rt_priority,
                 "real time: SCHED_FIFO priority (0: the normal scheduler)")
      ->capture_default_str()
      ->check(CLI::Range(0, 99))
      ->excludes(lockstep);
  app.add_option("--duration", options.duration_s,
                 "stop after this long, s (lockstep: simulated time); default: until stopped")
      ->check(CLI::Range(1e-3, 1e9));
  app.add_flag("--quiet", options.quiet,
               "no start-up details, no event log (the ready line, warnings and the exit report "
               "stay)");
  app.add_flag("--print-calibration", options.print_calibration,
               "print the complete calibration (the file's, else the defaults) as a calibration "
               "file and exit");
  try {
    app.parse(argc, argv);
    if (options.interface.empty() && !options.print_calibration) {
      throw CLI::RequiredError("--can");
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run(options);
  } catch (const std::exception& e) {
    return fail(kExitRunFailure, e.what());
  }
}
