#include "flyshift/replay/live_player.hpp"

#include <time.h>

#include <cmath>
#include <csignal>
#include <memory>
#include <vector>

#include "flyshift/hal/host_clock.hpp"
#include "flyshift/hal/socketcan_bus.hpp"
#include "flyshift/tcu_linux/loops.hpp"

namespace flyshift::replay {

namespace {

using hal::kNsPerS;
constexpr std::int64_t kLateNs = 1'000'000;
constexpr std::int64_t kStartLeadNs = 20'000'000;  // time to get going before the first frame
constexpr std::int64_t kSleepThresholdNs = 20'000;

void sleep_until(std::int64_t deadline_ns) {
  timespec t{};
  t.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  t.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    if (tcu_linux::stop_signal() != 0) return;
  }
}

struct Target {
  std::string name;
  std::unique_ptr<hal::SocketCanBus> bus;
};

}  // namespace

std::string play_live(const std::string& path, const LiveOptions& options,
                      const std::function<void(const hal::LogLineError&)>& line_errors,
                      const std::function<void(std::uint64_t, std::uint64_t)>& progress,
                      LiveReport& report) {
  // Every bus is opened before the first frame, so that a wrong name fails at once.
  std::vector<Target> targets;
  const auto open_target = [&](const std::string& name, std::string& error) -> hal::SocketCanBus* {
    for (Target& target : targets) {
      if (target.name == name) return target.bus.get();
    }
    auto bus = std::make_unique<hal::SocketCanBus>();
    hal::SocketCanOptions bus_options{};
    bus_options.retry_wait_ns = 1'000'000;
    bus_options.max_send_retries =
        static_cast<int>(std::max<std::int64_t>(1, options.send_timeout_ns / 1'000'000));
    if (bus->open(name, bus_options) != hal::OpenStatus::kOk) {
      error = "--live: " + bus->last_error();
      return nullptr;
    }
    targets.push_back({name, std::move(bus)});
    return targets.back().bus.get();
  };
  std::string error;
  hal::SocketCanBus* default_bus = nullptr;
  if (options.interface_map.empty()) {
    default_bus = open_target(options.default_interface, error);
    if (default_bus == nullptr) return error;
  }
  for (const auto& [from, to] : options.interface_map) {
    if (open_target(to, error) == nullptr) return error;
  }

  tcu_linux::install_stop_handlers();
  std::int64_t start_ns = 0;
  std::int64_t now_ns = 0;
  std::int64_t first_deadline = 0;
  std::int64_t last_deadline = 0;
  bool have_first = false;
  for (std::uint64_t loop = 0; options.loops == 0 || loop < options.loops; ++loop) {
    hal::CanLogReader log(path, options.format);
    if (!log.ok()) return log.open_error();
    if (loop == 0) {
      log.set_error_handler(line_errors);
      // The clock starts once the reader is ready: its buffer's first page faults can cost
      // a lot where they are slow (UML), and would make every frame late.
      now_ns = hal::HostClock{}.now_ns();
      start_ns = now_ns + kStartLeadNs;
      last_deadline = start_ns;
    }
    hal::CandumpRecord record;
    bool first_of_loop = true;
    std::int64_t log_first_ns = 0;
    std::int64_t previous_ns = 0;
    std::int64_t cut_ns = 0;  // log time removed by gap cutting
    std::uint64_t frames_in_loop = 0;
    while (log.next(record)) {
      if (tcu_linux::stop_signal() != 0) {
        report.stopped = true;
        break;
      }
      const hal::CanFrame& frame = record.frame;
      if (first_of_loop) {
        log_first_ns = frame.timestamp_ns;
        previous_ns = frame.timestamp_ns;
        first_of_loop = false;
      }
      const std::int64_t relative = frame.timestamp_ns - log_first_ns;
      if (relative < options.window_from_ns ||
          (options.window_to_ns && relative > *options.window_to_ns)) {
        ++report.frames_skipped;
        if (options.window_to_ns && relative > *options.window_to_ns) break;
        previous_ns = frame.timestamp_ns;
        continue;
      }
      const std::int64_t step = std::max<std::int64_t>(0, frame.timestamp_ns - previous_ns);
      if (options.max_gap_ns && step > *options.max_gap_ns) {
        cut_ns += step - *options.max_gap_ns;
        ++report.gaps_cut;
      }
      previous_ns = std::max(previous_ns, frame.timestamp_ns);
      hal::SocketCanBus* bus = default_bus;
      if (!options.interface_map.empty()) {
        const auto mapped = options.interface_map.find(std::string(record.interface));
        if (mapped == options.interface_map.end()) {
          ++report.frames_skipped;
          continue;
        }
        bus = open_target(mapped->second, error);
      }
      if (frames_in_loop == 0) {
        // The first frame played (the window's start) is due at the loop's start.
        cut_ns = std::max<std::int64_t>(relative, 0);
      }
      const std::int64_t played_log_ns = std::max<std::int64_t>(relative - cut_ns, 0);
      const std::int64_t deadline =
          start_ns + static_cast<std::int64_t>(
                         std::llround(static_cast<double>(played_log_ns) / options.speed));
      if (!have_first) {
        first_deadline = deadline;
        have_first = true;
      }
      // Frames already due (several share a timestamp; a late player catches up) go at once:
      // a sleep is a system call, which costs a lot where system calls are slow (UML).
      // The clock read after the last send stands in for "now" (one clock read a frame).
      if (deadline - now_ns > kSleepThresholdNs) sleep_until(deadline);
      hal::CanFrame out = frame;
      out.timestamp_ns = 0;
      const hal::BusCounters before = bus->counters();
      const hal::SendStatus status = bus->send(out);
      const std::int64_t sent_at = hal::HostClock{}.now_ns();
      now_ns = sent_at;
      report.send_retries += bus->counters().tx_retries - before.tx_retries;
      if (status == hal::SendStatus::kSent) {
        ++report.frames_sent;
        report.timing_error.add(sent_at - deadline);
        if (sent_at - deadline > kLateNs) ++report.late_frames;
      } else {
        ++report.frames_lost;
        if (report.first_send_error.empty()) {
          report.first_send_error =
              "line " + std::to_string(record.line_number) + ": " + bus->last_error();
        }
      }
      last_deadline = std::max(last_deadline, deadline);
      report.played_ns = sent_at - first_deadline;
      ++frames_in_loop;
      if (progress && (frames_in_loop & 0xFFU) == 0) progress(log.bytes_read(), log.file_bytes());
    }
    if (log.io_failed()) return log.io_error();
    if (report.stopped) break;
    ++report.loops_done;
    if (frames_in_loop == 0) break;
    // The next loop begins a loop gap after this one's last frame.
    start_ns = last_deadline + options.loop_gap_ns;
  }
  return "";
}

}  // namespace flyshift::replay
