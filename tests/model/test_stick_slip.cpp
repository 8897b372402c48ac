// Stick and slip as events, timed against closed-form solutions (manual car, no losses,
// ideal actuators: the engine torque and the capacity are exactly what is commanded).
#include <gtest/gtest.h>

#include <cmath>

#include "flyshift/model/plant.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::model {
namespace {

PlantConfiguration analytic_car() {
  PlantConfiguration c = mt_configuration();
  c.vehicle.coastdown_f0_n = 0.0;
  c.vehicle.coastdown_f2_n_s2_m2 = 0.0;
  c.ideal_actuators = true;
  return c;
}

// Clutch slipping with the engine faster than the primary shaft; engine torque T0 held by a
// "set" intervention; capacity ramped c(t) = r t. Then the slip obeys
//   s' = T0/J_1 - c(t) K,  K = 1/J_1 + tau^2/(J_l + tau^2 J_p),
// so s(t) = s0 + (T0/J_1) t - K r t^2 / 2 and the lock-up time is its positive root. At that
// time the torque the clutch must carry, T0 (J_l + tau^2 J_p) / (J_1 tau^2 + J_l + tau^2 J_p),
// is below the capacity, so the clutch must lock there.
TEST(StickSlip, CapacityRampLocksAtTheAnalyticTime) {
  const PlantConfiguration c = analytic_car();
  Plant plant(c);
  const double T0 = 60.0;
  const double r = 200.0;           // N m / s
  plant.reset({5.0, 1, 0.0, 0.0});  // clutch open: engine idles, vehicle at 5 km/h in 1st
  const DrivelineSpeeds start = plant.output().truth.speeds;
  const double tau = 3.9;
  const double s0 = start.w_e_rad_s - start.w_p_rad_s;
  ASSERT_GT(s0, 10.0);
  const double J_1 = c.driveline.J_1_kg_m2;
  const double J_load = plant.driveline().equations().J_l + tau * tau * c.driveline.J_p_kg_m2;
  const double K = 1.0 / J_1 + tau * tau / J_load;
  const double a = T0 / J_1;
  const double t_lock = (a + std::sqrt(a * a + 2.0 * K * r * s0)) / (K * r);
  const double needed = T0 * J_load / (J_1 * tau * tau + J_load);
  ASSERT_LT(needed, r * t_lock);

  double t_seen = -1.0;
  for (int k = 0; k < 20000 && t_seen < 0.0; ++k) {
    PlantInputs in;
    in.gear_command = 1;
    in.clutch_capacity_command_nm = r * k * c.step_s;
    in.intervention = {InterventionMode::set, T0, false};
    const PlantOutput& out = plant.step(in);
    if (out.truth.clutch_state == ClutchState::locked) t_seen = out.truth.t_s;
  }
  // The capacity is held over each step (a staircase lagging the ramp by half a step), and
  // the event is seen at the end of its step: within two steps of the continuous solution.
  EXPECT_NEAR(t_seen, t_lock, 2.0 * c.step_s);
  const DrivelineSpeeds& w = plant.output().truth.speeds;
  EXPECT_DOUBLE_EQ(w.w_e_rad_s, w.w_p_rad_s);
}

// Locked in 1st with a constant capacity c; the engine torque ramps T(t) = T0 + r t. The
// clutch carries T (J_l + tau^2 J_p) / (J_1 tau^2 + J_l + tau^2 J_p) and breaks away when
// that exceeds c.
TEST(StickSlip, TorqueRampBreaksAwayAtTheAnalyticTime) {
  const PlantConfiguration c = analytic_car();
  Plant plant(c);
  const double capacity = 100.0;
  const double T0 = 20.0;
  const double r = 100.0;
  plant.reset({15.0, 1, 0.0, capacity});
  ASSERT_EQ(plant.output().truth.clutch_state, ClutchState::locked);
  const double tau = 3.9;
  const double J_1 = c.driveline.J_1_kg_m2;
  const double J_load = plant.driveline().equations().J_l + tau * tau * c.driveline.J_p_kg_m2;
  const double T_break = capacity * (J_1 * tau * tau + J_load) / J_load;
  const double t_break = (T_break - T0) / r;

  double t_seen = -1.0;
  for (int k = 0; k < 30000 && t_seen < 0.0; ++k) {
    PlantInputs in;
    in.gear_command = 1;
    in.clutch_capacity_command_nm = capacity;
    in.intervention = {InterventionMode::set, T0 + r * k * c.step_s, false};
    const PlantOutput& out = plant.step(in);
    if (out.truth.clutch_state == ClutchState::slipping) {
      t_seen = out.truth.t_s;
      EXPECT_GT(out.truth.speeds.w_e_rad_s, out.truth.speeds.w_p_rad_s);  // engine runs ahead
      EXPECT_NEAR(out.truth.T_cl_nm, capacity, 1e-9);
    }
  }
  ASSERT_GT(t_seen, 0.0);
  EXPECT_NEAR(t_seen, t_break, 2.0 * c.step_s);
}

// A slipping clutch whose capacity is too small to hold the engine at the crossing must
// not lock, and must keep slipping in the direction the torque pushes.
TEST(StickSlip, InsufficientCapacityKeepsSlipping) {
  const PlantConfiguration c = analytic_car();
  Plant plant(c);
  plant.reset({20.0, 1, 0.0, 0.0});
  for (int k = 0; k < 5000; ++k) {
    PlantInputs in;
    in.gear_command = 1;
    in.clutch_capacity_command_nm = 20.0;
    in.intervention = {InterventionMode::set, 150.0, false};
    plant.step(in);
    ASSERT_NE(plant.output().truth.clutch_state, ClutchState::locked);
  }
  EXPECT_GT(plant.output().truth.speeds.w_e_rad_s, plant.output().truth.speeds.w_p_rad_s);
}

}  // namespace
}  // namespace flyshift::model
