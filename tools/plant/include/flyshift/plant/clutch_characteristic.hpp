// The clutch's true characteristic: the torque capacity at each release-bearing position
// (0 % fully engaged, 100 % fully released), piecewise linear between breakpoints. The clutch
// actuator follows a position target through it and reports its position through its inverse.
#pragma once

#include <vector>

namespace flyshift::plant {

class ClutchCharacteristic {
 public:
  // The TCU's default calibration (firmware Calibration::clutch_curve_*): position
  // {100, 60, 55, 40, 20, 0} % -> capacity {0, 3, 30, 150, 300, 400} N m.
  ClutchCharacteristic();
  // Breakpoints in order of falling position: positions strictly falling within [0, 100],
  // capacities finite, at least 0 and strictly rising; at least two points, as many
  // positions as capacities. Throws std::invalid_argument naming the problem otherwise.
  ClutchCharacteristic(std::vector<double> position_pct, std::vector<double> capacity_nm);

  // Capacity at a position; positions beyond the table take the end values.
  [[nodiscard]] double capacity_nm(double position_pct) const;
  // Position of a capacity (the inverse); capacities beyond the table take the end positions.
  [[nodiscard]] double position_pct(double capacity_nm) const;

  [[nodiscard]] const std::vector<double>& positions_pct() const { return position_pct_; }
  [[nodiscard]] const std::vector<double>& capacities_nm() const { return capacity_nm_; }

 private:
  std::vector<double> position_pct_;  // falling
  std::vector<double> capacity_nm_;   // rising
};

}  // namespace flyshift::plant
