// Clutch actuator tracking: does the clutch do what it is told? (README "Degraded modes")
//
// The TCU runs its commands through a model of the actuator (slew limit and lag, from the
// calibration's data-sheet values) between the actuator's reports. A healthy actuator's
// reported capacity stays within a few N m of that model; a stuck one (open or closed) or a
// slow one drifts away from it. When every report for clutch_tracking_time_s has been more
// than clutch_tracking_error_nm from the model, the actuator is judged faulty even if it
// reports itself healthy. Latched until reset. Reports are judged only while the TCU
// commands a capacity (a Hold command makes the model follow the reports).
#pragma once

#include <cmath>
#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
class ClutchTracking {
 public:
  void configure(const Calibration<Scalar>& c) {
    error_nm_ = c.clutch_tracking_error_nm;
    time_ns_ = nanoseconds_of(c.clutch_tracking_time_s);  // the same in every scalar
    reset();
  }
  void reset() {
    apart_since_ns_ = -1;
    faulty_ = false;
  }

  // One report of the actuator at now_ns: its capacity and the model's at that instant.
  // `commanding`: a capacity (not Hold) has been commanded.
  void report(std::int64_t now_ns, Scalar reported_nm, Scalar model_nm, bool commanding) {
    if (!commanding || !(error_nm_ < abs_of(reported_nm - model_nm))) {
      apart_since_ns_ = -1;
      return;
    }
    if (apart_since_ns_ < 0) apart_since_ns_ = now_ns;
    if (now_ns - apart_since_ns_ >= time_ns_) faulty_ = true;
  }

  [[nodiscard]] bool faulty() const { return faulty_; }

 private:
  Scalar error_nm_{};
  std::int64_t time_ns_ = 0;
  std::int64_t apart_since_ns_ = -1;
  bool faulty_ = false;
};

}  // namespace flyshift::firmware
