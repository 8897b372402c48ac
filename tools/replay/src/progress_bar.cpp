#include "flyshift/replay/progress_bar.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>

#include "flyshift/hal/host_clock.hpp"

namespace flyshift::replay {

namespace {

constexpr std::int64_t kRedrawNs = 100'000'000;
constexpr int kBarWidth = 30;

}  // namespace

ProgressBar::ProgressBar(ProgressMode mode, std::uint64_t total_bytes)
    : enabled_(mode == ProgressMode::kAlways ||
               (mode == ProgressMode::kAuto && ::isatty(STDERR_FILENO) == 1)),
      total_bytes_(total_bytes),
      start_ns_(hal::HostClock{}.now_ns()),
      last_draw_ns_(start_ns_) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::draw(std::uint64_t bytes, std::uint64_t frames) {
  const std::int64_t now = hal::HostClock{}.now_ns();
  if (now - last_draw_ns_ < kRedrawNs) return;
  last_draw_ns_ = now;
  const double elapsed_s = static_cast<double>(now - start_ns_) * 1e-9;
  const double rate = elapsed_s > 0.0 ? static_cast<double>(frames) / elapsed_s : 0.0;
  std::array<char, 160> line{};
  if (total_bytes_ > 0) {
    const double fraction =
        std::min(1.0, static_cast<double>(bytes) / static_cast<double>(total_bytes_));
    const int filled = static_cast<int>(fraction * kBarWidth);
    const std::string bar = std::string(static_cast<std::size_t>(filled), '#') +
                            std::string(static_cast<std::size_t>(kBarWidth - filled), '.');
    std::snprintf(line.data(), line.size(), "\r\033[K[%s] %5.1f %%  %llu frames  %.2f M frames/s",
                  bar.c_str(), fraction * 100.0, static_cast<unsigned long long>(frames),
                  rate * 1e-6);
  } else {
    std::snprintf(line.data(), line.size(), "\r\033[K%llu frames  %.2f M frames/s",
                  static_cast<unsigned long long>(frames), rate * 1e-6);
  }
  std::fputs(line.data(), stderr);
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::finish() {
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    drawn_ = false;
  }
}

}  // namespace flyshift::replay
