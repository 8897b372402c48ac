// The ratio change's engine-speed control: a unit of the shift sequencer (its ratio_change
// phase, shift_transitions.hpp). With the clutch open the engine torque steers the speed
// ratio i = w_e / w_l towards the new gear's tau (paper §3: the flywheel gives or takes the
// energy): the engine speed follows w_e' = tau w_l' + k (tau w_l - w_e), a first-order loop
// around the new gear's synchronous speed, and the driveline model's M w' = b (eqs. 11-20,
// T_cl = 0) is linear in the engine torque, so the torque that gives that w_e' is solved
// from two predictions. No state: the loop is proportional, the model carries the rest.
#pragma once

#include "flyshift/firmware/driveline_model.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

template <typename Scalar>
struct EngineSpeedControl {
  Scalar gain_1_s{};  // k: the loop's pole (engine_speed_gain_1_s)

  // The engine torque for the wanted engine acceleration at (w_e, w_l) in `gear`, unlimited;
  // `fallback_nm` when the model gives the engine no authority over its speed.
  [[nodiscard]] Scalar torque_nm(const DrivelineModel<Scalar>& model, Scalar w_e_rad_s,
                                 Scalar w_l_rad_s, int gear, Scalar fallback_nm) const {
    const Scalar tau = model.gear_ratio(gear);
    const Scalar w_target = tau * w_l_rad_s;
    Scalar w_e_dot_0{};
    Scalar w_l_dot_0{};
    Scalar w_e_dot_1{};
    Scalar w_l_dot_1{};
    model.predict_slipping(w_e_rad_s, w_l_rad_s, Scalar{}, Scalar{}, gear, w_e_dot_0, w_l_dot_0);
    model.predict_slipping(w_e_rad_s, w_l_rad_s, from_double<Scalar>(1.0), Scalar{}, gear,
                           w_e_dot_1, w_l_dot_1);
    const Scalar wanted_w_e_dot = tau * w_l_dot_0 + gain_1_s * (w_target - w_e_rad_s);
    const Scalar per_nm = w_e_dot_1 - w_e_dot_0;
    return Scalar{} < per_nm ? (wanted_w_e_dot - w_e_dot_0) / per_nm : fallback_nm;
  }
};

}  // namespace flyshift::firmware
