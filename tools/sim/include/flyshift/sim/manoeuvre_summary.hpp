// What a manoeuvre is judged by: time 10 -> 100 km/h, and per shift its duration, the
// deepest acceleration dip (the torque gap) and the clutch energy.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "flyshift/model/plant.hpp"

namespace flyshift::sim {

struct ShiftRecord {
  int from_gear = 0;
  int to_gear = 0;
  double start_s = 0.0;  // the clutch command starts to fall (or the clutch slips)
  double end_s = 0.0;    // the clutch locks in the new gear
  double acceleration_before_m_s2 = 0.0;
  double min_acceleration_m_s2 = 0.0;
  double clutch_energy_j = 0.0;
  // Output torque (secondary shaft, T_out = J_l w_l' + T_l): what the shift does to the
  // drive. Known only when the recorder was given the vehicle's inertia (else 0).
  double output_torque_before_nm = 0.0;
  double min_output_torque_nm = 0.0;
  double torque_gap_depth_pct = 0.0;  // (before - min) / before
  double torque_gap_length_s = 0.0;   // time spent below 90 % of the torque before
  // Peak |jerk| of the acceleration low-passed at 50 ms, in the shift and the 0.3 s after
  // the lock-up (the lurch).
  double peak_jerk_m_s3 = 0.0;
};

// What the recorder needs to turn acceleration into output torque.
struct OutputShaft {
  double J_l_kg_m2 = 0.0;       // vehicle inertia on the secondary shaft (eq. 1)
  double metres_per_rad = 0.0;  // R / tau_f
};

struct ManoeuvreSummary {
  std::optional<double> t_10_kmh_s;
  std::optional<double> t_100_kmh_s;
  std::vector<ShiftRecord> shifts;
  double clutch_energy_j = 0.0;
  double final_speed_kmh = 0.0;
  double final_time_s = 0.0;
  int final_gear = 0;

  [[nodiscard]] std::optional<double> time_10_to_100_s() const;
};

// Watches plant outputs step by step and builds the summary.
class SummaryRecorder {
 public:
  SummaryRecorder() = default;
  explicit SummaryRecorder(OutputShaft shaft) : shaft_(shaft) {}
  void observe(const model::PlantOutput& output, const model::PlantInputs& inputs);
  [[nodiscard]] const ManoeuvreSummary& summary() const { return summary_; }

 private:
  ManoeuvreSummary summary_;
  bool in_window_ = false;
  ShiftRecord current_{};
  double window_clutch_start_j_ = 0.0;
  double last_locked_acceleration_m_s2_ = 0.0;
  int last_locked_gear_ = 0;
  // Where the clutch command began to fall: the shift starts there (before lock-up breaks).
  bool releasing_ = false;
  double release_start_s_ = 0.0;
  double release_acceleration_m_s2_ = 0.0;
  double release_start_command_nm_ = 0.0;
  double last_clutch_command_nm_ = 0.0;
  bool started_ = false;
  OutputShaft shaft_{};
  double last_output_torque_nm_ = 0.0;
  double last_t_s_ = 0.0;
  double filtered_a_m_s2_ = 0.0;
  double jerk_until_s_ = -1.0;  // after a lock-up, keep the last shift's jerk peak open
};

// Human-readable report.
[[nodiscard]] std::string format_summary(const std::string& title, const ManoeuvreSummary& summary);

}  // namespace flyshift::sim
