#include <gtest/gtest.h>

#include <cmath>

#include "flyshift/model/engine.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::model {
namespace {

TEST(EngineMap, FullLoadFollowsTheDesignCurve) {
  const EngineParameters e;
  EXPECT_NEAR(full_load_torque_nm(e, rpm_to_rad_s(800.0)), 110.0, 1e-9);
  EXPECT_NEAR(full_load_torque_nm(e, rpm_to_rad_s(1150.0)), 145.0, 1e-9);
  EXPECT_NEAR(full_load_torque_nm(e, rpm_to_rad_s(2000.0)), 180.0, 1e-9);
  // Above ~2706 rpm the 51 kW power limit takes over.
  EXPECT_NEAR(full_load_torque_nm(e, rpm_to_rad_s(5000.0)), 51000.0 / rpm_to_rad_s(5000.0), 1e-9);
  EXPECT_NEAR(drag_torque_nm(e, rpm_to_rad_s(3000.0)), -(8.0 + 12.0), 1e-9);
  EXPECT_NEAR(map_torque_nm(e, rpm_to_rad_s(3000.0), 0.5),
              -20.0 + 0.5 * (51000.0 / rpm_to_rad_s(3000.0) + 20.0), 1e-9);
}

TEST(EngineEcu, InterventionsLimitSetAndRespectTheMap) {
  const EngineParameters e;
  EngineEcu ecu(e, 1e-4, true);
  const double w = rpm_to_rad_s(2500.0);
  ecu.reset(w, 0.8);
  ecu.step(w, 0.8, {InterventionMode::limit, 50.0, false});
  EXPECT_NEAR(ecu.state().torque_nm, 50.0, 1e-9);
  EXPECT_TRUE(ecu.state().intervention_active);
  ecu.step(w, 0.1, {InterventionMode::limit, 150.0, false});  // the limit is above demand
  EXPECT_NEAR(ecu.state().torque_nm, map_torque_nm(e, w, 0.1), 1e-9);
  ecu.step(w, 0.1, {InterventionMode::set, 400.0, false});  // beyond full load: clamped
  EXPECT_NEAR(ecu.state().torque_nm, full_load_torque_nm(e, w), 1e-9);
  ecu.step(rpm_to_rad_s(6100.0), 1.0, {});  // fuel cut
  EXPECT_TRUE(ecu.state().fuel_cut);
  EXPECT_NEAR(ecu.state().torque_nm, drag_torque_nm(e, rpm_to_rad_s(6100.0)), 1e-9);
}

TEST(EngineEcu, TorqueFollowsAFirstOrderLagWithItsTimeConstant) {
  const EngineParameters e;
  const double dt = 1e-4;
  EngineEcu ecu(e, dt, false);
  const double w = rpm_to_rad_s(2500.0);
  ecu.reset(w, 0.0);
  const double start = ecu.state().torque_nm;
  const double target = map_torque_nm(e, w, 1.0);
  const int steps = static_cast<int>(e.torque_time_constant_s / dt);
  for (int k = 0; k < steps; ++k)
    ecu.step(w, 1.0, {});
  // After one time constant, 1 - 1/e of the step is done.
  EXPECT_NEAR((ecu.state().torque_nm - start) / (target - start), 1.0 - std::exp(-1.0), 1e-6);
}

TEST(EngineEcu, IdleGovernorHoldsTheEngineNearIdle) {
  const EngineParameters e;
  EngineEcu ecu(e, 1e-4, true);
  // At 700 rpm the governor opens half the throttle band.
  ecu.step(rpm_to_rad_s(700.0), 0.0, {});
  EXPECT_NEAR(ecu.state().torque_nm, map_torque_nm(e, rpm_to_rad_s(700.0), 0.5), 1e-9);
  ecu.step(rpm_to_rad_s(900.0), 0.0, {});
  EXPECT_LT(ecu.state().torque_nm, 0.0);
}

}  // namespace
}  // namespace flyshift::model
