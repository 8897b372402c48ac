// A progress bar for long logs on stderr: bytes read of the file's size (a gzip file: of
// the decompressed text, against an estimate), frames and their rate, ten updates a second
// at most. Shown only where stderr is a terminal (unless forced), so logs and pipes stay
// clean; erased when the run ends, before the summary.
#pragma once

#include <cstdint>

namespace flyshift::replay {

enum class ProgressMode : std::uint8_t { kAuto, kAlways, kNever };

class ProgressBar {
 public:
  ProgressBar(ProgressMode mode, std::uint64_t total_bytes);
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ProgressBar(ProgressBar&&) = delete;
  ProgressBar& operator=(ProgressBar&&) = delete;
  ~ProgressBar();

  // Cheap to call often: it looks at the clock every 4096 calls.
  void update(std::uint64_t bytes, std::uint64_t frames) {
    if (!enabled_ || (++calls_ & 0xFFFU) != 0U) return;
    draw(bytes, frames);
  }
  void finish();
  [[nodiscard]] bool enabled() const { return enabled_; }

 private:
  void draw(std::uint64_t bytes, std::uint64_t frames);

  bool enabled_ = false;
  bool drawn_ = false;
  std::uint64_t total_bytes_ = 0;
  std::uint64_t calls_ = 0;
  std::int64_t start_ns_ = 0;
  std::int64_t last_draw_ns_ = 0;
};

}  // namespace flyshift::replay
