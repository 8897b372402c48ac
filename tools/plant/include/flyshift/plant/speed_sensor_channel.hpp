// One speed sensor between the plant's reading and the frame: healthy, stuck, or noisy.
// Noise is zero-mean Gaussian (Box-Muller over std::mt19937_64, whose sequence the standard
// fixes), so a seed gives the same noise on every platform and every run.
#pragma once

#include <cstdint>
#include <optional>
#include <random>

#include "flyshift/plant/vehicle_faults.hpp"

namespace flyshift::plant {

class SpeedSensorChannel {
 public:
  explicit SpeedSensorChannel(std::uint64_t seed) : seed_(seed), generator_(seed) {}

  // Back to the seed's first draw, not stuck.
  void reset();
  // The reported speed for the plant's speed_rpm under `fault`. Stuck: the first value read
  // while stuck, until the fault clears. Noise draws one sample per call.
  [[nodiscard]] double read(double speed_rpm, const SpeedSensorFault& fault);

 private:
  [[nodiscard]] double standard_normal();

  std::uint64_t seed_;
  std::mt19937_64 generator_;
  std::optional<double> stuck_rpm_;
};

}  // namespace flyshift::plant
