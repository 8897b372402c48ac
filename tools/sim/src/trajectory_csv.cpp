#include "flyshift/sim/trajectory_csv.hpp"

#include <cstdio>

#include "flyshift/model/units.hpp"

namespace flyshift::sim {

namespace {
const char* clutch_state_name(model::ClutchState state) {
  switch (state) {
    case model::ClutchState::locked:
      return "locked";
    case model::ClutchState::slipping:
      return "slipping";
    case model::ClutchState::open:
      return "open";
  }
  return "?";
}
const char* gear_phase_name(model::GearPhase phase) {
  switch (phase) {
    case model::GearPhase::engaged:
      return "engaged";
    case model::GearPhase::disengaging:
      return "disengaging";
    case model::GearPhase::neutral:
      return "neutral";
    case model::GearPhase::synchronising:
      return "synchronising";
    case model::GearPhase::engaging:
      return "engaging";
  }
  return "?";
}
}  // namespace

const char* TrajectoryCsv::header() {
  return "t_s,w_e_rad_s,w_p_rad_s,w_l_rad_s,w_f_rad_s,v_kmh,a_m_s2,gear,clutch_state,T_e_nm,"
         "T_cl_nm,T_l_nm,E_f_j,engine_rpm,tvo,clutch_capacity_nm,clutch_command_nm,gear_command,"
         "gear_phase,E_clutch_j\n";
}

bool TrajectoryCsv::open(const std::string& path, std::string& error,
                         const std::string& extra_columns) {
  if (!file_.open(path, error)) return false;
  if (extra_columns.empty()) {
    file_.write(header());
  } else {
    std::string line = header();
    line.pop_back();  // the newline
    line += "," + extra_columns + "\n";
    file_.write(line);
  }
  return true;
}

void TrajectoryCsv::write(const model::PlantOutput& output, const model::PlantInputs& inputs,
                          const std::string& extra) {
  if (!file_.is_open()) return;
  const model::PlantTruth& t = output.truth;
  const auto format = [&](char* text, std::size_t size) {
    return std::snprintf(
        text, size,
        "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g,%.6g,%.6g,%d,%s,"
        "%.6g",
        t.t_s, t.speeds.w_e_rad_s, t.speeds.w_p_rad_s, t.speeds.w_l_rad_s, t.w_f_rad_s,
        model::m_s_to_kmh(t.v_m_s), t.a_m_s2, t.mechanical_gear, clutch_state_name(t.clutch_state),
        t.T_e_nm, t.T_cl_nm, t.T_l_nm, t.E_f_j, model::rad_s_to_rpm(t.speeds.w_e_rad_s), inputs.tvo,
        t.clutch_capacity_nm, inputs.clutch_capacity_command_nm, inputs.gear_command,
        gear_phase_name(t.gear_phase), t.energy.clutch_loss_j);
  };
  // Twenty numbers fit 384 characters; a longer row (a huge value) is formatted again at
  // its length rather than cut.
  row_.resize(384);
  int length = format(row_.data(), row_.size());
  if (length < 0) return;
  if (static_cast<std::size_t>(length) >= row_.size()) {
    row_.resize(static_cast<std::size_t>(length) + 1);
    length = format(row_.data(), row_.size());
  }
  row_.resize(static_cast<std::size_t>(length));
  if (!extra.empty()) row_ += "," + extra;
  row_ += '\n';
  file_.write(row_);
}

bool TrajectoryCsv::commit(std::string& error) {
  if (!file_.is_open()) return true;
  return file_.commit(error);
}

}  // namespace flyshift::sim
