// The driveline equations against the paper's own forms (eqs. 19, 20, 26, 27) and limits.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "flyshift/model/driveline.hpp"

namespace flyshift::model {
namespace {

PlantConfiguration no_losses(PlantConfiguration c) {
  c.driveline.k_f_n_m_s2 = 0.0;
  c.vehicle.coastdown_f0_n = 0.0;
  c.vehicle.coastdown_f2_n_s2_m2 = 0.0;
  c.slope = 0.0;
  return c;
}

// With J_p = 0 (the paper has no primary-shaft inertia), solving M w' = b must give the
// paper's eliminated equations 19 and 20, spin losses included.
TEST(Equations, TwoDofSystemReproducesEqs19And20) {
  PlantConfiguration fat = fat_configuration();
  fat.driveline.J_p_kg_m2 = 0.0;
  const DrivelineEquations q(fat.driveline, fat.vehicle);
  const DesignCoefficients& c = q.coefficients;
  const double i_star = c.i_star;
  for (const double tau : {3.9, 2.2, 1.4, 1.0, 0.7}) {
    for (const double i : {0.8, 1.5, 2.0, 3.0}) {
      const double w_l = 150.0;
      const double w_e = i * w_l;
      const double T_e = 120.0;
      const double T_cl = 80.0;
      const double T_l = 30.0;
      const double L_f = q.spin_loss_nm(q.flywheel_speed_rad_s(w_e, w_l));
      const Eigen::Vector2d w_dot =
          q.slipping_mass_matrix(tau).inverse() * q.slipping_forces(tau, T_e, T_cl, T_l, L_f);
      // Eq. 19 solved for w_e'; its spin-loss term alpha_p^3 k_f (1 - i*/i)^2 w_e^2 sign(.)
      // is alpha_p L_f.
      const double x = 1.0 - i_star / i;
      const double loss19 = std::pow(c.alpha_p, 3) * fat.driveline.k_f_n_m_s2 * x * x * w_e * w_e *
                            (x < 0.0 ? -1.0 : 1.0);
      const double w_e_dot = (T_e - c.beta_p * T_l + (tau * c.beta_p - 1.0) * T_cl -
                              (1.0 - i_star * c.beta_p) * loss19) /
                             (q.J_1 + c.alpha_p * c.alpha_p * (1.0 - i_star * c.beta_p) * q.J_f);
      // Eq. 20 solved for w_l'.
      const double y = i_star - i;
      const double loss20 = std::pow(c.alpha_p, 3) * fat.driveline.k_f_n_m_s2 *
                            (i_star - c.beta_s) * y * y * w_l * w_l * (x < 0.0 ? -1.0 : 1.0);
      const double w_l_dot = (c.beta_s * T_e - T_l + (tau - c.beta_s) * T_cl + loss20) /
                             (q.J_l + c.alpha_p * c.alpha_p * i_star * (i_star - c.beta_s) * q.J_f);
      EXPECT_NEAR(w_dot(0), w_e_dot, 1e-9 * std::abs(w_e_dot) + 1e-9)
          << "tau " << tau << " i " << i;
      EXPECT_NEAR(w_dot(1), w_l_dot, 1e-9 * std::abs(w_l_dot) + 1e-9)
          << "tau " << tau << " i " << i;
    }
  }
}

// Eq. 26 is the 2-DOF system under the constraint w_e = tau w_l: loaded by the torque the
// locked clutch carries, M w' = b gives the 1-DOF accelerations, for both cars and all gears.
TEST(Equations, LockedTwoDofEqualsOneDof) {
  for (const PlantConfiguration& configuration : {fat_configuration(), mt_configuration()}) {
    const DrivelineEquations q(configuration.driveline, configuration.vehicle);
    for (const double tau : configuration.driveline.gear_ratios) {
      const double w_l = 120.0;
      const double T_e = 150.0;
      const double T_l = 25.0;
      const double L_f = q.spin_loss_nm(q.flywheel_speed_rad_s(tau * w_l, w_l));
      const double w_l_dot = q.locked_torque_nm(tau, T_e, T_l, L_f) / q.locked_inertia_kg_m2(tau);
      const double T_cl = q.locked_clutch_torque_nm(tau, T_e, L_f, w_l_dot);
      const Eigen::Vector2d w_dot =
          q.slipping_mass_matrix(tau).inverse() * q.slipping_forces(tau, T_e, T_cl, T_l, L_f);
      const double tolerance = 1e-9 * std::abs(w_l_dot) * tau + 1e-12;
      EXPECT_NEAR(w_dot(0), tau * w_l_dot, tolerance) << configuration.name << " tau " << tau;
      EXPECT_NEAR(w_dot(1), w_l_dot, tolerance) << configuration.name << " tau " << tau;
    }
  }
}

// The same through the integrator: a locked run and a slipping run whose clutch torque is
// forced to the lock-up torque follow one trajectory.
TEST(Equations, LockedIntegrationMatchesEq26Closed) {
  const PlantConfiguration fat = fat_configuration();
  Driveline driveline(fat);
  const double tau = 2.2;
  driveline.reset({tau * 150.0, tau * 150.0, 150.0}, tau, ClutchState::locked);
  const DrivelineEquations& q = driveline.equations();
  const double T_e = 100.0;
  double w_l = 150.0;
  for (int k = 0; k < 1000; ++k) {
    driveline.step({T_e, 400.0}, 1e-4);
    // Heun on eq. 26 by hand.
    const auto f = [&](double w) {
      const double L_f = q.spin_loss_nm(q.flywheel_speed_rad_s(tau * w, w));
      return q.locked_torque_nm(tau, T_e, driveline.road_load().torque_nm(w), L_f) /
             q.locked_inertia_kg_m2(tau);
    };
    const double k1 = f(w_l);
    const double k2 = f(w_l + 1e-4 * k1);
    w_l += 0.5e-4 * (k1 + k2);
  }
  EXPECT_EQ(driveline.clutch_state(), ClutchState::locked);
  EXPECT_NEAR(driveline.speeds().w_l_rad_s, w_l, 1e-9 * w_l);
  EXPECT_DOUBLE_EQ(driveline.speeds().w_e_rad_s, driveline.speeds().w_p_rad_s);
  EXPECT_NEAR(driveline.speeds().w_e_rad_s, tau * w_l, 1e-9 * w_l);
}

// Eq. 27 (clutch open, k_f = 0): the secondary shaft sees beta_s T_e through an inertia
// J_l + alpha_p^2 i* (i* - beta_s) J_f, so P_l / P_e = beta_s / i (Fig. 8), at any ratio i.
TEST(Equations, Fig8OpenClutchPowerRatioIsBetaSOverI) {
  const PlantConfiguration fat = no_losses(fat_configuration());
  const DesignCoefficients c = design_coefficients(fat.driveline, fat.vehicle);
  const double J_eq =
      c.J_l + c.alpha_p * c.alpha_p * c.i_star * (c.i_star - c.beta_s) * fat.driveline.J_f_kg_m2;
  for (const double i : {0.7, 1.0, 1.4, 1.75, 2.2, 3.0, 3.9}) {
    Driveline driveline(fat);
    const double w_l = 100.0;
    driveline.reset({i * w_l, 0.0, w_l}, 0.0, ClutchState::open);
    const double T_e = 100.0;
    driveline.step({T_e, 0.0}, 1e-4);
    // Torque delivered to the secondary shaft, as eq. 27 sees it.
    const double T_delivered = J_eq * driveline.w_l_dot_rad_s2();
    EXPECT_NEAR(T_delivered, c.beta_s * T_e, 1e-6) << "i " << i;
    const double P_l_over_P_e = T_delivered * w_l / (T_e * i * w_l);
    EXPECT_NEAR(P_l_over_P_e, c.beta_s / i, 1e-8) << "i " << i;
  }
}

// J_f -> infinity locks the sun: the planetary becomes an ordinary gear of ratio i*.
TEST(Equations, HugeFlywheelBehavesAsFixedGearOfRatioIStar) {
  PlantConfiguration fat = no_losses(fat_configuration());
  fat.driveline.J_f_kg_m2 = 1e7;
  const DesignCoefficients c = design_coefficients(fat.driveline, fat.vehicle);
  Driveline driveline(fat);
  const double w_l = 100.0;
  driveline.reset({c.i_star * w_l, 0.0, w_l}, 0.0, ClutchState::open);
  const double T_e = 100.0;
  for (int k = 0; k < 10000; ++k)
    driveline.step({T_e, 0.0}, 1e-4);
  const DrivelineSpeeds& w = driveline.speeds();
  EXPECT_NEAR(w.w_e_rad_s / w.w_l_rad_s, c.i_star, 1e-5);
  // A fixed gear i*: (J_1 i*^2 + J_l) w_l' = i* T_e.
  const double expected_w_l_dot =
      c.i_star * T_e / (fat.driveline.J_1_kg_m2 * c.i_star * c.i_star + c.J_l);
  EXPECT_NEAR(driveline.w_l_dot_rad_s2(), expected_w_l_dot, 1e-4 * expected_w_l_dot);
  EXPECT_NEAR(w.w_l_rad_s, w_l + expected_w_l_dot * 1.0, 1e-3);
}

// Eq. 9: w_f > 0 when i > i*, w_f < 0 when i < i*.
TEST(Equations, FlywheelSpeedSignFollowsEq9) {
  const PlantConfiguration fat = fat_configuration();
  const DrivelineEquations q(fat.driveline, fat.vehicle);
  const double i_star = q.coefficients.i_star;
  for (double i = 0.5; i < 4.0; i += 0.01) {
    const double w_f = q.flywheel_speed_rad_s(i * 80.0, 80.0);
    if (i > i_star + 1e-9) {
      EXPECT_GT(w_f, 0.0) << i;
    }
    if (i < i_star - 1e-9) {
      EXPECT_LT(w_f, 0.0) << i;
    }
  }
  // Eq. 8: w_f = alpha_p w_l (i - i*).
  EXPECT_NEAR(q.flywheel_speed_rad_s(300.0, 100.0), q.alpha_p * 100.0 * (3.0 - i_star), 1e-9);
}

}  // namespace
}  // namespace flyshift::model
