// What the shift sequencer asks of the driveline model (the observer's eqs. 11-20 and 26): the
// gear ratios, how the slip and the two free speeds move with a given clutch and engine
// torque, and the clutch torque the observer estimates. An interface of its own, so that the
// sequencer's unit tests drive it with a model they choose (a stub), and the firmware with
// the observer (FatObserver implements it).
#pragma once

namespace flyshift::firmware {

// The slip's rate s' = w_e' - tau w_l' with the clutch slipping in a gear, as
// rate_without_clutch + rate_per_nm T_cl: M w' = b is linear in T_cl (eqs. 11-20).
template <typename Scalar>
struct SlipDynamics {
  Scalar rate_without_clutch_rad_s2{};
  Scalar rate_per_nm{};  // < 0: clutch torque reduces the slip
};

template <typename Scalar>
class DrivelineModel {
 public:
  DrivelineModel() = default;
  DrivelineModel(const DrivelineModel&) = default;
  DrivelineModel(DrivelineModel&&) noexcept = default;
  DrivelineModel& operator=(const DrivelineModel&) = default;
  DrivelineModel& operator=(DrivelineModel&&) noexcept = default;

  // tau of gear 1..kGearCount; 0 for neutral or a gear the box does not have.
  [[nodiscard]] virtual Scalar gear_ratio(int gear) const = 0;
  // Secondary-shaft and engine accelerations with the clutch transmitting T_cl (slipping or
  // open, `gear` engaged or neutral), from the 2-DOF M w' = b.
  virtual void predict_slipping(Scalar w_e_rad_s, Scalar w_l_rad_s, Scalar T_e_nm, Scalar T_cl_nm,
                                int gear, Scalar& w_e_dot_rad_s2, Scalar& w_l_dot_rad_s2) const = 0;
  [[nodiscard]] virtual SlipDynamics<Scalar> slip_dynamics(Scalar w_e_rad_s, Scalar w_l_rad_s,
                                                           Scalar T_e_nm, int gear) const = 0;
  // The torque the clutch transmits now (slipping: estimated; locked: carried; open: 0).
  [[nodiscard]] virtual Scalar clutch_torque_estimate_nm() const = 0;

 protected:
  // Not deleted through this interface: the model lives in the TCU's static state.
  ~DrivelineModel() = default;
};

}  // namespace flyshift::firmware
