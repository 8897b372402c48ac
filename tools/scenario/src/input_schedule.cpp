#include "flyshift/scenario/input_schedule.hpp"

namespace flyshift::scenario {

model::PlantInputs InputSchedule::at(double t_s) {
  model::PlantInputs inputs;
  if (samples_.empty()) return inputs;
  if (cursor_ >= samples_.size() || samples_[cursor_].t_s > t_s) cursor_ = 0;
  while (cursor_ + 1 < samples_.size() && samples_[cursor_ + 1].t_s <= t_s)
    ++cursor_;

  const InputSample& a = samples_[cursor_];
  inputs.gear_command = a.gear;
  inputs.intervention.mode = a.intervention;
  inputs.intervention.fast_path = a.fast_path;
  if (cursor_ + 1 == samples_.size() || t_s <= a.t_s) {
    inputs.tvo = a.tvo;
    inputs.clutch_capacity_command_nm = a.clutch_capacity_nm;
    inputs.intervention.torque_nm = a.intervention_torque_nm;
    return inputs;
  }
  const InputSample& b = samples_[cursor_ + 1];
  const double fraction = (t_s - a.t_s) / (b.t_s - a.t_s);
  inputs.tvo = a.tvo + fraction * (b.tvo - a.tvo);
  inputs.clutch_capacity_command_nm =
      a.clutch_capacity_nm + fraction * (b.clutch_capacity_nm - a.clutch_capacity_nm);
  inputs.intervention.torque_nm =
      a.intervention_torque_nm + fraction * (b.intervention_torque_nm - a.intervention_torque_nm);
  return inputs;
}

}  // namespace flyshift::scenario
