#include "flyshift/plant/clutch_characteristic.hpp"

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <utility>

namespace flyshift::plant {

namespace {

// y at x on the polyline through (xs[k], ys[k]), xs strictly monotonic either way; x beyond
// the table takes the end value, NaN the first.
double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  const bool rising = xs.front() < xs.back();
  const auto before = [rising](double a, double b) { return rising ? a < b : b < a; };
  if (!before(xs.front(), x)) return ys.front();
  if (!before(x, xs.back())) return ys.back();
  std::size_t k = 1;
  while (before(xs[k], x))
    ++k;
  const double share = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
  return ys[k - 1] + share * (ys[k] - ys[k - 1]);
}

}  // namespace

ClutchCharacteristic::ClutchCharacteristic()
    : ClutchCharacteristic({100.0, 60.0, 55.0, 40.0, 20.0, 0.0},
                           {0.0, 3.0, 30.0, 150.0, 300.0, 400.0}) {}

ClutchCharacteristic::ClutchCharacteristic(std::vector<double> position_pct,
                                           std::vector<double> capacity_nm)
    : position_pct_(std::move(position_pct)), capacity_nm_(std::move(capacity_nm)) {
  if (position_pct_.size() != capacity_nm_.size()) {
    throw std::invalid_argument("clutch characteristic: as many positions as capacities needed");
  }
  if (position_pct_.size() < 2) {
    throw std::invalid_argument("clutch characteristic: at least two breakpoints needed");
  }
  for (std::size_t k = 0; k < position_pct_.size(); ++k) {
    if (!(position_pct_[k] >= 0.0 && position_pct_[k] <= 100.0)) {
      throw std::invalid_argument("clutch characteristic: positions must lie in [0, 100] %");
    }
    if (!(std::isfinite(capacity_nm_[k]) && capacity_nm_[k] >= 0.0)) {
      throw std::invalid_argument("clutch characteristic: capacities must be finite and >= 0");
    }
    if (k > 0 &&
        !(position_pct_[k] < position_pct_[k - 1] && capacity_nm_[k - 1] < capacity_nm_[k])) {
      throw std::invalid_argument(
          "clutch characteristic: capacity must rise strictly as the position falls");
    }
  }
}

double ClutchCharacteristic::capacity_nm(double position_pct) const {
  return interpolate(position_pct_, capacity_nm_, position_pct);
}

double ClutchCharacteristic::position_pct(double capacity_nm) const {
  return interpolate(capacity_nm_, position_pct_, capacity_nm);
}

}  // namespace flyshift::plant
