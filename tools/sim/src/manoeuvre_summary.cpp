#include "flyshift/sim/manoeuvre_summary.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "flyshift/model/units.hpp"

namespace flyshift::sim {

std::optional<double> ManoeuvreSummary::time_10_to_100_s() const {
  if (!t_10_kmh_s || !t_100_kmh_s) return std::nullopt;
  return *t_100_kmh_s - *t_10_kmh_s;
}

void SummaryRecorder::observe(const model::PlantOutput& output, const model::PlantInputs& inputs) {
  const model::PlantTruth& truth = output.truth;
  const double v_kmh = model::m_s_to_kmh(truth.v_m_s);
  const double command_nm = inputs.clutch_capacity_command_nm;
  if (!started_) {
    started_ = true;
    last_clutch_command_nm_ = command_nm;
    if (v_kmh >= 10.0) summary_.t_10_kmh_s = truth.t_s;
  }
  if (!summary_.t_10_kmh_s && v_kmh >= 10.0) summary_.t_10_kmh_s = truth.t_s;
  if (!summary_.t_100_kmh_s && v_kmh >= 100.0) summary_.t_100_kmh_s = truth.t_s;

  const bool locked = truth.clutch_state == model::ClutchState::locked;
  const double dt_s = truth.t_s - last_t_s_;
  last_t_s_ = truth.t_s;
  const double output_torque_nm =
      shaft_.metres_per_rad > 0.0
          ? shaft_.J_l_kg_m2 * truth.a_m_s2 / shaft_.metres_per_rad + truth.T_l_nm
          : 0.0;
  // Jerk of the acceleration low-passed with a 50-ms time constant (what a passenger feels,
  // without the integrator's step-to-step noise).
  double jerk_m_s3 = 0.0;
  if (dt_s > 0.0) {
    constexpr double kFilterTimeConstantS = 0.05;
    const double previous = filtered_a_m_s2_;
    filtered_a_m_s2_ += (truth.a_m_s2 - filtered_a_m_s2_) * dt_s / (kFilterTimeConstantS + dt_s);
    jerk_m_s3 = (filtered_a_m_s2_ - previous) / dt_s;
  } else {
    filtered_a_m_s2_ = truth.a_m_s2;
  }
  if (!in_window_ && truth.t_s <= jerk_until_s_ && !summary_.shifts.empty()) {
    summary_.shifts.back().peak_jerk_m_s3 =
        std::max(summary_.shifts.back().peak_jerk_m_s3, std::abs(jerk_m_s3));
  }
  if (!in_window_ && locked) {
    if (!releasing_ && command_nm < last_clutch_command_nm_) {
      releasing_ = true;
      release_start_s_ = truth.t_s;
      release_acceleration_m_s2_ = last_locked_acceleration_m_s2_;
      release_start_command_nm_ = last_clutch_command_nm_;
    } else if (releasing_ && command_nm >= release_start_command_nm_) {
      releasing_ = false;  // the command came back without a slip: no shift
    }
  }
  last_clutch_command_nm_ = command_nm;
  if (!in_window_ && !locked) {
    in_window_ = true;
    current_ = ShiftRecord{};
    current_.from_gear = last_locked_gear_;
    current_.start_s = releasing_ ? release_start_s_ : truth.t_s;
    current_.acceleration_before_m_s2 =
        releasing_ ? release_acceleration_m_s2_ : last_locked_acceleration_m_s2_;
    current_.min_acceleration_m_s2 = truth.a_m_s2;
    current_.output_torque_before_nm = last_output_torque_nm_;
    current_.min_output_torque_nm = output_torque_nm;
    window_clutch_start_j_ = truth.energy.clutch_loss_j;
    releasing_ = false;
  }
  if (in_window_) {
    current_.min_acceleration_m_s2 = std::min(current_.min_acceleration_m_s2, truth.a_m_s2);
    current_.min_output_torque_nm = std::min(current_.min_output_torque_nm, output_torque_nm);
    if (output_torque_nm < 0.9 * current_.output_torque_before_nm)
      current_.torque_gap_length_s += dt_s;
    current_.peak_jerk_m_s3 = std::max(current_.peak_jerk_m_s3, std::abs(jerk_m_s3));
    if (locked) {
      in_window_ = false;
      // A slip that ends in the gear it started in was no shift.
      if (truth.mechanical_gear != current_.from_gear && truth.mechanical_gear != 0) {
        current_.to_gear = truth.mechanical_gear;
        current_.end_s = truth.t_s;
        current_.clutch_energy_j = truth.energy.clutch_loss_j - window_clutch_start_j_;
        // Relative to the drive before the shift; below 20 N m (coasting, braking) there was
        // no drive to lose and the depth stays 0.
        if (current_.output_torque_before_nm > 20.0) {
          current_.torque_gap_depth_pct =
              100.0 *
              std::max(0.0, current_.output_torque_before_nm - current_.min_output_torque_nm) /
              current_.output_torque_before_nm;
        }
        summary_.shifts.push_back(current_);
        jerk_until_s_ = truth.t_s + 0.3;
      }
    }
  }
  if (locked) {
    if (!releasing_) last_output_torque_nm_ = output_torque_nm;
    last_locked_acceleration_m_s2_ = truth.a_m_s2;
    if (truth.mechanical_gear != 0) last_locked_gear_ = truth.mechanical_gear;
  }
  summary_.clutch_energy_j = truth.energy.clutch_loss_j;
  summary_.final_speed_kmh = v_kmh;
  summary_.final_time_s = truth.t_s;
  summary_.final_gear = truth.mechanical_gear;
}

std::string format_summary(const std::string& title, const ManoeuvreSummary& summary) {
  std::string text;
  std::array<char, 256> line{};
  std::snprintf(line.data(), line.size(), "== %s ==\n", title.c_str());
  text += line.data();
  if (const auto t = summary.time_10_to_100_s(); t) {
    std::snprintf(line.data(), line.size(), "  time 10 -> 100 km/h : %.2f s (%.2f s -> %.2f s)\n",
                  *t, *summary.t_10_kmh_s, *summary.t_100_kmh_s);
  } else {
    std::snprintf(line.data(), line.size(), "  time 10 -> 100 km/h : not reached\n");
  }
  text += line.data();
  const bool torque =
      std::any_of(summary.shifts.begin(), summary.shifts.end(),
                  [](const ShiftRecord& s) { return s.output_torque_before_nm != 0.0; });
  if (!summary.shifts.empty()) {
    text += "  shift   start_s  dur_s  a_before_m_s2  a_min_m_s2  clutch_energy_kJ";
    text += torque ? "  T_out_before_nm  gap_depth_%  gap_length_s  peak_jerk_m_s3\n" : "\n";
  }
  for (const ShiftRecord& s : summary.shifts) {
    std::snprintf(line.data(), line.size(), "  %d -> %d  %7.2f  %5.2f  %13.2f  %10.2f  %16.2f",
                  s.from_gear, s.to_gear, s.start_s, s.end_s - s.start_s,
                  s.acceleration_before_m_s2, s.min_acceleration_m_s2, s.clutch_energy_j / 1000.0);
    text += line.data();
    if (torque) {
      std::snprintf(line.data(), line.size(), "  %15.1f  %11.1f  %12.3f  %14.2f",
                    s.output_torque_before_nm, s.torque_gap_depth_pct, s.torque_gap_length_s,
                    s.peak_jerk_m_s3);
      text += line.data();
    }
    text += "\n";
  }
  std::snprintf(line.data(), line.size(),
                "  clutch energy total : %.2f kJ; end: %.2f s, %.1f km/h, gear %d\n",
                summary.clutch_energy_j / 1000.0, summary.final_time_s, summary.final_speed_kmh,
                summary.final_gear);
  text += line.data();
  return text;
}

}  // namespace flyshift::sim
