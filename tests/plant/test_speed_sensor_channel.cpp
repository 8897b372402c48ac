#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flyshift/plant/speed_sensor_channel.hpp"

namespace flyshift::plant {
namespace {

TEST(SpeedSensorChannel, HealthyPassesThrough) {
  SpeedSensorChannel channel(1);
  EXPECT_EQ(channel.read(1234.5, {}), 1234.5);
}

TEST(SpeedSensorChannel, StuckKeepsTheFirstValueUntilCleared) {
  SpeedSensorChannel channel(1);
  const SpeedSensorFault stuck{.stuck = true};
  EXPECT_EQ(channel.read(1000.0, stuck), 1000.0);
  EXPECT_EQ(channel.read(2000.0, stuck), 1000.0);
  EXPECT_EQ(channel.read(3000.0, {}), 3000.0);
  EXPECT_EQ(channel.read(4000.0, stuck), 4000.0);  // sticks anew
}

TEST(SpeedSensorChannel, NoiseIsGaussianWithTheGivenSpread) {
  SpeedSensorChannel channel(42);
  const SpeedSensorFault noisy{.noise_rpm = 10.0};
  constexpr int kSamples = 20000;
  double sum = 0.0;
  double sum_sq = 0.0;
  int beyond_two_sigma = 0;
  for (int k = 0; k < kSamples; ++k) {
    const double error = channel.read(2000.0, noisy) - 2000.0;
    sum += error;
    sum_sq += error * error;
    if (std::abs(error) > 20.0) ++beyond_two_sigma;
  }
  const double mean = sum / kSamples;
  const double sigma = std::sqrt(sum_sq / kSamples - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.3);
  EXPECT_NEAR(sigma, 10.0, 0.3);
  EXPECT_NEAR(static_cast<double>(beyond_two_sigma) / kSamples, 0.0455, 0.006);
}

TEST(SpeedSensorChannel, SameSeedSameNoiseOtherSeedOther) {
  const SpeedSensorFault noisy{.noise_rpm = 5.0};
  SpeedSensorChannel a(7);
  SpeedSensorChannel b(7);
  SpeedSensorChannel c(8);
  std::vector<double> from_a;
  std::vector<double> from_b;
  std::vector<double> from_c;
  for (int k = 0; k < 100; ++k) {
    from_a.push_back(a.read(0.0, noisy));
    from_b.push_back(b.read(0.0, noisy));
    from_c.push_back(c.read(0.0, noisy));
  }
  EXPECT_EQ(from_a, from_b);
  EXPECT_NE(from_a, from_c);
  a.reset();
  EXPECT_EQ(a.read(0.0, noisy), from_a.front());
}

}  // namespace
}  // namespace flyshift::plant
