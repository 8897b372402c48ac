// LatencyHistogram: the distribution of a duration (the real-time loop's wake-up lateness,
// its step time) over an unbounded run, in fixed memory: 1-us bins up to a limit chosen at
// start-up, an overflow count beyond it, exact minimum and maximum. Percentiles are read off
// the bins (1 us resolution; a percentile in the overflow is reported as the maximum).
// Adding a sample allocates nothing; the bins are allocated by the constructor.
#pragma once

#include <cstdint>
#include <vector>

namespace flyshift::tcu_linux {

class LatencyHistogram {
 public:
  // Bins [0, 1) us, [1, 2) us, ... up to `limit_us`; later samples count as overflow.
  explicit LatencyHistogram(std::int64_t limit_us = 20'000);

  void add(std::int64_t sample_ns);

  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] std::uint64_t overflow() const { return overflow_; }
  [[nodiscard]] std::int64_t min_ns() const { return count_ == 0 ? 0 : min_ns_; }
  [[nodiscard]] std::int64_t max_ns() const { return count_ == 0 ? 0 : max_ns_; }
  // The smallest bin edge (ns) below which at least `fraction` of the samples lie, as the
  // bin's upper edge; 0 without samples. Samples below zero (a clock that went back) count
  // in the first bin.
  [[nodiscard]] std::int64_t percentile_ns(double fraction) const;

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::uint64_t overflow_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace flyshift::tcu_linux
