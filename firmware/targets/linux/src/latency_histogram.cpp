#include "flyshift/tcu_linux/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace flyshift::tcu_linux {

LatencyHistogram::LatencyHistogram(std::int64_t limit_us)
    : bins_(static_cast<std::size_t>(std::max<std::int64_t>(limit_us, 1)), 0) {}

void LatencyHistogram::add(std::int64_t sample_ns) {
  if (count_ == 0) {
    min_ns_ = sample_ns;
    max_ns_ = sample_ns;
  } else {
    min_ns_ = std::min(min_ns_, sample_ns);
    max_ns_ = std::max(max_ns_, sample_ns);
  }
  ++count_;
  const std::int64_t bin = std::max<std::int64_t>(sample_ns, 0) / 1000;
  if (bin >= static_cast<std::int64_t>(bins_.size())) {
    ++overflow_;
    return;
  }
  ++bins_[static_cast<std::size_t>(bin)];
}

std::int64_t LatencyHistogram::percentile_ns(double fraction) const {
  if (count_ == 0) return 0;
  const double clamped = std::clamp(fraction, 0.0, 1.0);
  const auto wanted = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t bin = 0; bin < bins_.size(); ++bin) {
    seen += bins_[bin];
    if (seen >= wanted) {
      // The bin's upper edge, but never beyond the largest sample seen.
      return std::min(static_cast<std::int64_t>(bin + 1) * 1000, max_ns_);
    }
  }
  return max_ns_;
}

}  // namespace flyshift::tcu_linux
