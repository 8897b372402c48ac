// Live replay: a log played onto SocketCAN with its own timing, as can-utils' canplayer
// does, more precisely.
//
// - Absolute scheduling on CLOCK_MONOTONIC: frame k is due at start + (t_k - t_0 - gaps
//   cut) / speed and sent after clock_nanosleep(TIMER_ABSTIME) to that deadline, so errors
//   do not add up over a long log; a late frame is sent at once, never dropped.
// - Speed factor; loops (each loop starts one `loop_gap_ns` after the last frame of the one
//   before); gaps in the log longer than `max_gap_ns` are cut to it.
// - Interface mapping: frames recorded on interface A go to bus B (`A=B`); without a map
//   every frame goes to the default interface. With a map, frames of unmapped interfaces
//   are skipped (counted).
// - ENOBUFS (the device queue is full, as on a real controller at high bus load) is
//   handled by SocketCanBus: it waits for the socket to become writable and tries again;
//   a frame refused for `send_timeout_ns` counts as lost.
// - Timing error (actual send time - deadline) of every frame in a histogram: p50, p99,
//   max, the number of frames more than 1 ms late.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "flyshift/hal/can_log_reader.hpp"
#include "flyshift/tcu_linux/latency_histogram.hpp"

namespace flyshift::replay {

struct LiveOptions {
  std::string default_interface;
  std::map<std::string, std::string> interface_map;  // log interface -> bus interface
  double speed = 1.0;
  std::uint64_t loops = 1;  // 0: until stopped
  std::optional<std::int64_t> max_gap_ns;
  std::int64_t loop_gap_ns = 1'000'000;
  std::int64_t send_timeout_ns = 100'000'000;
  std::int64_t window_from_ns = 0;  // relative to the log's first frame
  std::optional<std::int64_t> window_to_ns;
  hal::CanLogFormat format = hal::CanLogFormat::kAuto;
};

struct LiveReport {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_lost = 0;     // refused by the bus (after the retries)
  std::uint64_t frames_skipped = 0;  // unmapped interface, outside the window
  std::uint64_t send_retries = 0;    // ENOBUFS/EAGAIN waits
  std::uint64_t late_frames = 0;     // sent more than 1 ms after their deadline
  std::uint64_t gaps_cut = 0;
  std::uint64_t loops_done = 0;
  std::int64_t played_ns = 0;  // wall time from the first deadline to the last send
  tcu_linux::LatencyHistogram timing_error{100'000};
  std::string first_send_error;
  bool stopped = false;  // SIGINT or SIGTERM
};

// Plays the log at `path`. Returns "" when it ran (check the report), else why it could not
// start (the file, an interface); `line_errors` sees every malformed line.
[[nodiscard]] std::string play_live(
    const std::string& path, const LiveOptions& options,
    const std::function<void(const hal::LogLineError&)>& line_errors,
    const std::function<void(std::uint64_t, std::uint64_t)>& progress, LiveReport& report);

}  // namespace flyshift::replay
