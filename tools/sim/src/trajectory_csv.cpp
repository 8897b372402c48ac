#include "flyshift/sim/trajectory_csv.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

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

TrajectoryCsv::~TrajectoryCsv() {
  discard();
}

bool TrajectoryCsv::open(const std::string& path, std::string& error,
                         const std::string& extra_columns) {
  path_ = path;
  temporary_path_ = path + ".tmp." + std::to_string(::getpid());
  file_ = std::fopen(temporary_path_.c_str(), "wb");
  if (file_ == nullptr) {
    error = path + ": cannot create output: " + std::strerror(errno);
    return false;
  }
  if (extra_columns.empty()) {
    std::fputs(header(), file_);
  } else {
    std::string line = header();
    line.pop_back();  // the newline
    line += "," + extra_columns + "\n";
    std::fputs(line.c_str(), file_);
  }
  return true;
}

void TrajectoryCsv::write(const model::PlantOutput& output, const model::PlantInputs& inputs,
                          const std::string& extra) {
  if (file_ == nullptr) return;
  const model::PlantTruth& t = output.truth;
  std::fprintf(
      file_,
      "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.4g,%.6g,%.6g,%d,%s,"
      "%.6g%s%s\n",
      t.t_s, t.speeds.w_e_rad_s, t.speeds.w_p_rad_s, t.speeds.w_l_rad_s, t.w_f_rad_s,
      model::m_s_to_kmh(t.v_m_s), t.a_m_s2, t.mechanical_gear, clutch_state_name(t.clutch_state),
      t.T_e_nm, t.T_cl_nm, t.T_l_nm, t.E_f_j, model::rad_s_to_rpm(t.speeds.w_e_rad_s), inputs.tvo,
      t.clutch_capacity_nm, inputs.clutch_capacity_command_nm, inputs.gear_command,
      gear_phase_name(t.gear_phase), t.energy.clutch_loss_j, extra.empty() ? "" : ",",
      extra.c_str());
}

bool TrajectoryCsv::commit(std::string& error) {
  if (file_ == nullptr) return true;
  const bool written = std::fflush(file_) == 0 && std::ferror(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!written || !closed) {
    error = path_ + ": write failed: " + std::strerror(errno);
    std::remove(temporary_path_.c_str());
    return false;
  }
  if (std::rename(temporary_path_.c_str(), path_.c_str()) != 0) {
    error = path_ + ": cannot move output into place: " + std::strerror(errno);
    std::remove(temporary_path_.c_str());
    return false;
  }
  return true;
}

void TrajectoryCsv::discard() {
  if (file_ == nullptr) return;
  std::fclose(file_);
  file_ = nullptr;
  std::remove(temporary_path_.c_str());
}

}  // namespace flyshift::sim
