// Reduced-order observer of the FAT (DESIGN.md §2, paper §2).
//
// Measured: w_e, w_p, w_l, the engine torque the ECU reports, the clutch capacity the
// actuator reports. The speeds are used as they are; only the unmeasured quantities have
// observer states: the grade torque on the secondary shaft T_grade (hence the road grade),
// a bias on the reported engine torque dT_e, and the torque the clutch transmits while it
// slips T_cl. The flywheel speed and energy follow from the kinematics (eq. 6).
//
// Each estimate is a disturbance observer on the driveline's momentum equation of the
// present topology — locked: eq. 26; gear engaged with the clutch slipping or open, and
// neutral: the 2-DOF M w' = b (eqs. 11-20). With p = M w measured, a disturbance D enters
// as M w' = u + D, and the estimate obeys D^' = L (M w' - u - D^): its error decays as
// exp(-L t), the pole placed at -L by calibration (a bandwidth per estimate), so the gains
// are the poles themselves. The update runs when a new output-speed sample arrives, with
// the implicit-Euler discretisation D^ += (L dt / (1 + L dt)) (M dw/dt - u - D^), stable
// for any dt and free of exp() for fixed point; between samples there is nothing to learn.
//
// Gains per gear and clutch state (pole placement, precomputed in configure()): each
// estimate's pole is calibrated per clutch state (observer_*_bandwidth_rad_s: locked and
// open update the grade, open and neutral the engine bias, slipping the clutch correction).
// Because the update works on momentum (M w), the error of every estimate decays as
// exp(-L t) in every gear: what differs per gear is the model the residual is formed with -
// the locked inertia of eq. 26, the 2-DOF matrix of eqs. 11-20 and its inverse, the lever
// alpha_p tau - alpha_s of eq. 25, the least-squares weight of the slipping rows - and with
// it the gain on the speed measurement, L J(gear, state). Those are tabulated per gear
// (GearModel, index 0 = neutral) so that a step does no division for them.
//
// Observability decides which estimate each topology updates: locked, only the lumped
// tau dT_e - T_grade is seen, so T_grade is updated with dT_e held; clutch open (known
// T_cl = 0), the engine row gives dT_e and the secondary row T_grade; slipping, both rows
// see T_cl (least squares over the two), with dT_e and T_grade held. While slipping the
// clutch transmits its capacity in the direction of the slip, so the model predicts
// T_cl = sign(slip) C from the actuator's report and the observer estimates only the
// correction dT_cl (friction coefficient error, capacity measurement error): the estimate
// follows a moving capacity at once instead of lagging it by the observer's time constant.
// Switching topology keeps the physical estimates, so it is bumpless.
#pragma once

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/driveline_model.hpp"
#include "flyshift/firmware/numeric.hpp"

namespace flyshift::firmware {

enum class ObserverTopology : std::uint8_t { locked, slipping, open, neutral };

template <typename Scalar>
struct ObserverInputs {
  Scalar w_e_rad_s{};
  Scalar w_p_rad_s{};
  Scalar w_l_rad_s{};
  Scalar T_e_reported_nm{};
  Scalar clutch_capacity_nm{};
  int gear = 0;               // engaged gear, 0 neutral
  bool speeds_fresh = false;  // a new output-speed sample arrived this step
  Scalar dt_since_sample_s{};
};

template <typename Scalar>
struct ObserverEstimates {
  Scalar w_f_rad_s{};
  Scalar E_f_j{};
  Scalar T_grade_nm{};  // grade part of the road load on the secondary shaft
  Scalar T_l_nm{};      // whole road load (eq. 1)
  Scalar grade_pct{};   // road slope, 100 rise/run
  Scalar T_cl_nm{};     // clutch torque (slipping: estimated; locked: carried; open: 0)
  Scalar dT_e_nm{};     // bias of the reported engine torque
  Scalar dT_cl_nm{};    // slipping: transmitted torque minus the reported capacity (signed)
  Scalar ratio_i{};     // w_e / w_l
  Scalar w_l_dot_rad_s2{};
  Scalar w_e_dot_rad_s2{};
  ObserverTopology topology = ObserverTopology::locked;
  bool valid = false;  // has converged since start
  // An estimate beyond what the car can be (a grade steeper than vertical, an engine-torque
  // bias beyond the engine's range, a clutch correction beyond twice its capacity) or not
  // finite: the model no longer describes the car (ObserverDivergence, reported).
  bool diverged = false;
};

// Final and never deleted through DrivelineModel (whose destructor is protected): a public
// non-virtual destructor, so that no deleting destructor (and with it operator delete) is
// emitted into a heap-free image.
template <typename Scalar>
class FatObserver final  // NOLINT(cppcoreguidelines-virtual-class-destructor)
    : public DrivelineModel<Scalar> {
 public:
  void configure(const Calibration<Scalar>& calibration);
  void reset();
  // One control step. Returns the estimates (also kept in estimates()).
  const ObserverEstimates<Scalar>& update(const ObserverInputs<Scalar>& in,
                                          ObserverTopology topology);

  [[nodiscard]] const ObserverEstimates<Scalar>& estimates() const { return estimates_; }

  // Known part of the road load (rolling + air, eq. 1) at a secondary-shaft speed.
  [[nodiscard]] Scalar known_road_load_nm(Scalar w_l_rad_s) const;
  // DrivelineModel: the sequencer's view of the driveline, from the estimates so far.
  // Predicted secondary-shaft and engine accelerations with the clutch transmitting T_cl
  // (slipping or open, gear `gear` engaged or neutral): used to time the clutch closing.
  void predict_slipping(Scalar w_e, Scalar w_l, Scalar T_e, Scalar T_cl, int gear, Scalar& w_e_dot,
                        Scalar& w_l_dot) const override;
  // The slip's rate with the clutch slipping in gear `gear`; its sensitivity to the clutch
  // torque (eqs. 11-20) is a constant of the gear, tabulated. Used to time and close the clutch.
  [[nodiscard]] SlipDynamics<Scalar> slip_dynamics(Scalar w_e, Scalar w_l, Scalar T_e,
                                                   int gear) const override;
  [[nodiscard]] Scalar gear_ratio(int gear) const override {
    return gear >= 1 && gear <= kGearCount ? ratios_[static_cast<std::size_t>(gear - 1)] : Scalar{};
  }
  [[nodiscard]] Scalar clutch_torque_estimate_nm() const override { return estimates_.T_cl_nm; }

 private:
  [[nodiscard]] Scalar spin_loss_nm(Scalar w_f) const { return k_f_ * w_f * abs_of(w_f); }
  [[nodiscard]] Scalar blend(Scalar bandwidth, Scalar dt) const;

  // The driveline model of one gear (index 0: neutral), precomputed.
  struct GearModel {
    Scalar tau{};        // gear ratio
    Scalar lever{};      // alpha_p tau - alpha_s = alpha_p (tau - i*), eq. 25
    Scalar J_locked{};   // eq. 26: the inertia on the secondary shaft with the clutch locked
    Scalar m11{};        // J_l + alpha_s^2 J_f + tau^2 J_p: the 2-DOF matrix's secondary entry
    Scalar inv_det{};    // 1 / det M of the 2-DOF matrix (eqs. 11-20)
    Scalar ls_weight{};  // 1 / (1 + tau^2): least squares over the two slipping rows
    Scalar slip_rate_per_nm{};  // d(w_e' - tau w_l') / dT_cl from M w' = b
  };
  [[nodiscard]] const GearModel& model_of(int gear) const {
    return gear >= 1 && gear <= kGearCount ? gear_models_[static_cast<std::size_t>(gear)]
                                           : gear_models_[0];
  }

  Calibration<Scalar> c_{};
  std::array<Scalar, kGearCount> ratios_{};
  std::array<GearModel, kGearCount + 1> gear_models_{};
  // Precomputed per topology (pole placement and model constants).
  Scalar a_{};    // J_1 + alpha_p^2 J_f
  Scalar cpl_{};  // alpha_p alpha_s J_f
  Scalar d_{};    // J_l + alpha_s^2 J_f
  Scalar k_f_{};
  Scalar road_n_to_nm_{};            // R / tau_f
  Scalar grade_force_per_sine_n_{};  // m g
  ObserverEstimates<Scalar> estimates_{};
  Scalar last_w_e_{};
  Scalar last_w_l_{};
  bool have_last_ = false;
  Scalar time_since_start_s_{};  // saturated just past the 1 s it is compared with
  // The bounds of `diverged` (configure).
  Scalar grade_torque_limit_nm_{};
  Scalar engine_bias_limit_nm_{};
  Scalar clutch_correction_limit_nm_{};
};

}  // namespace flyshift::firmware
