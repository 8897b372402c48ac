#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "flyshift/plant/clutch_characteristic.hpp"

namespace flyshift::plant {
namespace {

TEST(ClutchCharacteristic, DefaultIsTheTcuCalibration) {
  const ClutchCharacteristic curve;
  EXPECT_EQ(curve.positions_pct(), (std::vector<double>{100, 60, 55, 40, 20, 0}));
  EXPECT_EQ(curve.capacities_nm(), (std::vector<double>{0, 3, 30, 150, 300, 400}));
}

TEST(ClutchCharacteristic, InterpolatesPiecewiseLinear) {
  const ClutchCharacteristic curve;
  EXPECT_DOUBLE_EQ(curve.capacity_nm(100.0), 0.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(80.0), 1.5);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(55.0), 30.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(47.5), 90.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(10.0), 350.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(0.0), 400.0);
}

TEST(ClutchCharacteristic, ClampsBeyondTheTable) {
  const ClutchCharacteristic curve;
  EXPECT_DOUBLE_EQ(curve.capacity_nm(120.0), 0.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(-5.0), 400.0);
  EXPECT_DOUBLE_EQ(curve.position_pct(-1.0), 100.0);
  EXPECT_DOUBLE_EQ(curve.position_pct(900.0), 0.0);
  EXPECT_DOUBLE_EQ(curve.capacity_nm(std::numeric_limits<double>::quiet_NaN()), 0.0);
}

TEST(ClutchCharacteristic, InverseRoundTrips) {
  const ClutchCharacteristic curve;
  for (double position = 0.0; position <= 100.0; position += 0.5) {
    EXPECT_NEAR(curve.position_pct(curve.capacity_nm(position)), position, 1e-9) << position;
  }
  EXPECT_DOUBLE_EQ(curve.position_pct(90.0), 47.5);
}

TEST(ClutchCharacteristic, RefusesBadTables) {
  EXPECT_THROW(ClutchCharacteristic({100.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({100.0, 0.0}, {0.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({0.0, 100.0}, {0.0, 400.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({100.0, 0.0}, {400.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({100.0, 50.0, 0.0}, {0.0, 10.0, 10.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({120.0, 0.0}, {0.0, 400.0}), std::invalid_argument);
  EXPECT_THROW(ClutchCharacteristic({100.0, 0.0}, {-1.0, 400.0}), std::invalid_argument);
  EXPECT_NO_THROW(ClutchCharacteristic({100.0, 0.0}, {0.0, 400.0}));
}

}  // namespace
}  // namespace flyshift::plant
