#include "flyshift/model/coefficients.hpp"

namespace flyshift::model {

double vehicle_inertia_kg_m2(const VehicleParameters& vehicle) {
  const double R = vehicle.wheel_radius_m;
  const double tau_f = vehicle.final_drive_ratio;
  return (vehicle.mass_kg * R * R + vehicle.wheel_count * vehicle.wheel_inertia_kg_m2) /
         (tau_f * tau_f);
}

DesignCoefficients design_coefficients(const DrivelineParameters& driveline,
                                       const VehicleParameters& vehicle) {
  DesignCoefficients c;
  c.J_l = vehicle_inertia_kg_m2(vehicle);
  if (!driveline.has_planetary) return c;
  const PlanetaryGeometry& g = driveline.planetary;
  c.alpha_p = g.sigma / g.i1;
  c.alpha_s = g.i2 * (1.0 + g.sigma);
  c.i_star = c.alpha_s / c.alpha_p;
  const double flywheel_on_engine = c.alpha_p * c.alpha_p * driveline.J_f_kg_m2;
  c.beta_p = flywheel_on_engine / (c.J_l + c.alpha_s * c.alpha_s * driveline.J_f_kg_m2) * c.i_star;
  c.beta_s = flywheel_on_engine / (driveline.J_1_kg_m2 + flywheel_on_engine) * c.i_star;
  c.gamma = c.beta_s / c.i_star;
  return c;
}

double flywheel_inertia_for_gamma(double gamma, double J_1_kg_m2, double alpha_p) {
  return gamma * J_1_kg_m2 / ((1.0 - gamma) * alpha_p * alpha_p);
}

}  // namespace flyshift::model
