// The FAT driveline (paper §2) and its manual baseline, integrated with a fixed step.
//
// Three speeds are tracked: engine w_e, gearbox primary w_p and secondary w_l; the flywheel
// speed follows from the planetary kinematics, w_f = alpha_p w_e - alpha_s w_l (eq. 6). Which
// of them are free depends on the clutch (locked / slipping / open) and the gearbox (a gear
// engaged, or neutral with the primary shaft free and maybe a synchroniser working on it):
//
//   gear engaged, clutch slipping or open   2-DOF  M w' = b           (eqs. 11-20)
//   gear engaged, clutch locked             1-DOF  eq. 26
//   neutral, clutch slipping or open        2-DOF engine/secondary + the free primary shaft
//   neutral, clutch locked                  2-DOF with the primary shaft on the engine side
//
// Stick and slip are events: the clutch locks when its slip crosses zero and the torque it
// must carry to stay locked fits within its capacity, and breaks away when it does not.
// Velocity jumps (a dog engagement after an imperfect synchronisation, an ideal
// synchroniser) conserve momentum and book the lost kinetic energy, so the energy balance
// closes exactly.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "flyshift/model/coefficients.hpp"
#include "flyshift/model/configuration.hpp"
#include "flyshift/model/road_load.hpp"

namespace flyshift::model {

enum class ClutchState : std::uint8_t { locked, slipping, open };

struct DrivelineSpeeds {
  double w_e_rad_s = 0.0;
  double w_p_rad_s = 0.0;
  double w_l_rad_s = 0.0;
};

// What acts on the driveline during one step (held constant over the step).
struct DrivelineLoads {
  double T_e_nm = 0.0;
  double clutch_capacity_nm = 0.0;
  double brake_force_n = 0.0;  // service brakes, at the wheels (opposes the motion)
};

// Energy bookkeeping since reset, in joules.
struct DrivelineEnergy {
  double engine_work_j = 0.0;        // integral of T_e w_e
  double clutch_loss_j = 0.0;        // friction work in the clutch, and lock-up jumps
  double synchroniser_loss_j = 0.0;  // friction work in the synchroniser, and dog jumps
  double flywheel_loss_j = 0.0;      // spin losses, eq. 14
  double road_load_work_j = 0.0;     // integral of T_l w_l
};

// Explicit equations, in the paper's form (used by the integrator and by tests).
struct DrivelineEquations {
  DrivelineEquations(const DrivelineParameters& driveline, const VehicleParameters& vehicle);

  [[nodiscard]] double flywheel_speed_rad_s(double w_e_rad_s, double w_l_rad_s) const {
    return alpha_p * w_e_rad_s - alpha_s * w_l_rad_s;  // eq. 6
  }
  // Flywheel spin-loss torque L_f = k_f w_f |w_f| (eq. 14).
  [[nodiscard]] double spin_loss_nm(double w_f_rad_s) const;

  // 2-DOF mass matrix with a gear of ratio tau engaged and the clutch slipping or open
  // (DESIGN.md form of eqs. 11-20; the primary shaft adds tau^2 J_p on the secondary side).
  // tau = 0 gives the neutral case, where the primary shaft is not part of the system.
  [[nodiscard]] Eigen::Matrix2d slipping_mass_matrix(double tau) const;
  // Right-hand side b of M w' = b.
  [[nodiscard]] Eigen::Vector2d slipping_forces(double tau, double T_e_nm, double T_cl_nm,
                                                double T_l_nm, double L_f_nm) const;
  // Eq. 26: inertia and torque of the 1-DOF locked system on the secondary shaft.
  [[nodiscard]] double locked_inertia_kg_m2(double tau) const;
  [[nodiscard]] double locked_torque_nm(double tau, double T_e_nm, double T_l_nm,
                                        double L_f_nm) const;
  // Torque the locked clutch carries, from the engine row with w_e' = tau w_l'.
  [[nodiscard]] double locked_clutch_torque_nm(double tau, double T_e_nm, double L_f_nm,
                                               double w_l_dot) const;

  // Kinetic energy of engine side, primary shaft, vehicle and flywheel.
  [[nodiscard]] double kinetic_energy_j(const DrivelineSpeeds& w) const;

  DesignCoefficients coefficients{};
  double alpha_p = 0.0;
  double alpha_s = 0.0;
  double J_1 = 0.0;
  double J_f = 0.0;
  double J_p = 0.0;
  double J_l = 0.0;
  double k_f = 0.0;
};

class Driveline {
 public:
  explicit Driveline(const PlantConfiguration& configuration);

  // State at rest on the given speeds; gear_ratio 0 is neutral.
  void reset(const DrivelineSpeeds& speeds, double gear_ratio, ClutchState clutch);

  // Gearbox mesh for the coming step. `engaged_ratio` > 0: a gear's dogs are in. Otherwise
  // `synchronising_ratio` > 0 means the synchroniser of that ratio is working on the primary
  // shaft (with `synchroniser_torque_nm`). A newly engaged ratio with a speed mismatch is a
  // velocity jump.
  void set_gear_mesh(double engaged_ratio, double synchronising_ratio);

  // Advances by dt with the loads held.
  void step(const DrivelineLoads& loads, double dt_s);

  [[nodiscard]] const DrivelineSpeeds& speeds() const { return speeds_; }
  [[nodiscard]] ClutchState clutch_state() const { return clutch_; }
  [[nodiscard]] double engaged_ratio() const { return tau_; }
  // The synchroniser has matched the primary shaft to its ratio (it now holds it there).
  [[nodiscard]] bool synchronised() const { return synchronised_; }
  [[nodiscard]] double flywheel_speed_rad_s() const {
    return equations_.flywheel_speed_rad_s(speeds_.w_e_rad_s, speeds_.w_l_rad_s);
  }
  [[nodiscard]] double flywheel_energy_j() const;
  [[nodiscard]] double kinetic_energy_j() const { return equations_.kinetic_energy_j(speeds_); }
  // Clutch torque over the last step (time average, N m, engine -> primary positive).
  [[nodiscard]] double clutch_torque_nm() const { return last_clutch_torque_nm_; }
  // Road-load torque at the end of the last step.
  [[nodiscard]] double road_load_torque_nm() const {
    return road_load_.torque_nm(speeds_.w_l_rad_s, brake_force_n_);
  }
  // Secondary-shaft acceleration over the last step.
  [[nodiscard]] double w_l_dot_rad_s2() const { return last_w_l_dot_; }
  [[nodiscard]] const DrivelineEnergy& energy() const { return energy_; }
  [[nodiscard]] const DrivelineEquations& equations() const { return equations_; }
  [[nodiscard]] const RoadLoad& road_load() const { return road_load_; }
  // The road's slope changes between steps (the loads are held within one).
  void set_slope(double slope) { road_load_.set_slope(slope); }

 private:
  struct Frictions {
    bool clutch_locked = false;
    double T_cl_nm = 0.0;   // slipping clutch torque (signed), 0 when open or locked
    double T_syn_nm = 0.0;  // synchroniser torque on the primary shaft, towards tau_sync w_l
  };
  struct Increment {
    Eigen::Vector3d w = Eigen::Vector3d::Zero();  // speeds at the end
    DrivelineEnergy energy{};                     // energy booked over the increment
    double clutch_torque_nm = 0.0;                // mean clutch torque over it
  };
  struct Derivative {
    Eigen::Vector3d w_dot = Eigen::Vector3d::Zero();  // (w_e', w_p', w_l')
    double T_l_nm = 0.0;
    double L_f_nm = 0.0;
    double w_f_rad_s = 0.0;
    double locked_clutch_torque_nm = 0.0;
  };

  struct TopologyCache {
    bool valid = false;
    double ratio = 0.0;
    bool clutch_locked = false;
    Eigen::Matrix2d inverse_mass_matrix = Eigen::Matrix2d::Zero();
    double inverse_locked_inertia = 0.0;
  };

  [[nodiscard]] const TopologyCache& topology_for(double ratio, bool clutch_locked) const;
  [[nodiscard]] Derivative derivative(const Eigen::Vector3d& w, double T_e_nm,
                                      const Frictions& frictions) const;
  [[nodiscard]] Frictions frictions(const Eigen::Vector3d& w, double capacity_nm) const;
  // Integrates h seconds in the current topology with Heun's method; the energies use the
  // trapezoidal rule, exact when the torques are constant over the step.
  [[nodiscard]] Increment integrate(const Eigen::Vector3d& w0, double T_e_nm,
                                    const Frictions& frictions, double h) const;
  [[nodiscard]] double constrained_ratio() const {
    return tau_ > 0.0 ? tau_ : (synchronised_ ? tau_sync_ : 0.0);
  }
  // Momentum-conserving jump onto the current constraints; lost energy booked to `loss_j`.
  void project_onto_constraints(double* loss_j);
  void update_clutch_state(double T_e_nm, double capacity_nm);
  [[nodiscard]] bool clutch_locked_torque_fits(double T_e_nm, double capacity_nm,
                                               double* required_nm) const;

  DrivelineEquations equations_;
  RoadLoad road_load_;
  double brake_force_n_ = 0.0;  // held over the step, like the other loads
  double open_threshold_nm_ = 0.0;
  double synchroniser_torque_nm_ = 0.0;
  Eigen::Matrix3d mass_matrix_ = Eigen::Matrix3d::Zero();  // in (w_e, w_p, w_l)
  mutable TopologyCache topology_{};

  DrivelineSpeeds speeds_{};
  ClutchState clutch_ = ClutchState::open;
  double slip_direction_ = 1.0;  // sign of the slip w_e - w_p while slipping
  double sync_direction_ = 1.0;  // sign of tau_sync w_l - w_p while synchronising
  double tau_ = 0.0;             // engaged ratio, 0 in neutral
  double tau_sync_ = 0.0;        // synchroniser target ratio, 0 when none
  bool synchronised_ = false;
  double last_clutch_torque_nm_ = 0.0;
  double last_w_l_dot_ = 0.0;
  DrivelineEnergy energy_{};
};

}  // namespace flyshift::model
