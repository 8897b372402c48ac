// Design coefficients of the flywheel-assisted transmission (paper eqs. 1, 7, 8, 18, 28),
// derived from the geometry and inertias, never typed in.
#pragma once

#include "flyshift/model/configuration.hpp"

namespace flyshift::model {

struct DesignCoefficients {
  double alpha_p = 0.0;  // eq. 7: sigma / i1
  double alpha_s = 0.0;  // eq. 7: i2 (1 + sigma)
  double i_star = 0.0;   // eq. 8: alpha_s / alpha_p, ratio w_e/w_l at which w_f = 0
  double beta_p = 0.0;   // eq. 18
  double beta_s = 0.0;   // eq. 18: torque ratio engine -> secondary shaft with the clutch open
  double gamma = 0.0;    // beta_s / i_star (eq. 28)
  double J_l = 0.0;      // eq. 1: vehicle inertia on the secondary shaft, kg m^2
};

// Equivalent vehicle inertia on the secondary shaft, eq. 1: (m R^2 + n J_w) / tau_f^2.
[[nodiscard]] double vehicle_inertia_kg_m2(const VehicleParameters& vehicle);

// Coefficients of a configuration. For the baseline (no planetary) alpha_p, alpha_s,
// beta_p, beta_s and gamma are zero, and i_star is undefined (reported as 0).
[[nodiscard]] DesignCoefficients design_coefficients(const DrivelineParameters& driveline,
                                                     const VehicleParameters& vehicle);

// Flywheel inertia giving a chosen gamma (eq. 28).
[[nodiscard]] double flywheel_inertia_for_gamma(double gamma, double J_1_kg_m2, double alpha_p);

// Non-dimensional flywheel inertia on the secondary shaft at a fixed gear (Fig. 7):
// (tau - i_star)^2.
[[nodiscard]] constexpr double flywheel_equivalent_inertia(double tau, double i_star) {
  return (tau - i_star) * (tau - i_star);
}

}  // namespace flyshift::model
