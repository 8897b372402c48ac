// Comparing a frame the replayed firmware sent with the one the log recorded: bit for bit,
// or signal by signal with tolerances from the DBC (a signal's factor is its resolution, so
// a tolerance of N LSB is N * factor in physical units).
//
// In both modes a difference is reported at the first signal (in the DBC's order) whose value
// differs, with the physical values expected (the log) and got (the replay). In signal mode
// the CRC8 signals of the E2E protection are not compared (they follow from the other bytes,
// so any tolerated difference changes them), and alive counters are compared exactly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::replay {

enum class CompareMode : std::uint8_t { kBits, kSignals };

struct FrameDifference {
  std::string signal;  // "" when the frames differ in length only
  std::string expected;
  std::string got;
};

class FrameComparator {
 public:
  FrameComparator(CompareMode mode, double tolerance_lsb)
      : mode_(mode), tolerance_lsb_(tolerance_lsb) {}

  // True when `got` matches `expected` (same id assumed); otherwise `difference` says where.
  [[nodiscard]] bool matches(const dbc::Message& message, const hal::CanFrame& expected,
                             const hal::CanFrame& got, FrameDifference& difference) const;

  [[nodiscard]] CompareMode mode() const { return mode_; }

 private:
  CompareMode mode_;
  double tolerance_lsb_;
};

// "11 22 33" for a frame's payload.
[[nodiscard]] std::string payload_hex(const hal::CanFrame& frame);
// A signal's physical value with its resolution's decimals and unit ("1234.25 rpm").
[[nodiscard]] std::string format_signal_value(const dbc::Signal& signal, double physical);
// True for the signals of the E2E protection that signal mode skips (CRC8).
[[nodiscard]] bool is_e2e_checksum(const dbc::Signal& signal);
// True for alive counters (compared exactly in signal mode).
[[nodiscard]] bool is_alive_counter(const dbc::Signal& signal);

}  // namespace flyshift::replay
