// Invariants on whole simulated manoeuvres.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flyshift/model/plant.hpp"
#include "flyshift/model/scripted_driver.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::model {
namespace {

// Up shifts 1 -> 3 with the paper's driver; calls `check` after every step.
template <typename Check>
void run_upshifts(const PlantConfiguration& configuration, double seconds, Check check) {
  Plant plant(configuration);
  ScriptedDriverParameters parameters;
  parameters.max_gear = 3;
  ScriptedDriver driver(parameters);
  driver.reset(1);
  plant.reset({10.0, 1, parameters.tvo, parameters.clutch_closed_capacity_nm});
  const auto steps = static_cast<int>(seconds / configuration.step_s);
  for (int k = 0; k < steps; ++k) {
    const DriverCommand command = driver.step(
        k * configuration.step_s, rad_s_to_rpm(plant.output().sensors.engine_speed_rad_s));
    PlantInputs in;
    in.tvo = command.tvo;
    in.clutch_capacity_command_nm = command.clutch_capacity_command_nm;
    in.gear_command = command.gear_command;
    check(plant.step(in));
  }
}

// With k_f = 0 and no road load, engine work = kinetic energy gained + clutch and
// synchroniser friction, to 1e-6 of the work done, through slips, lock-ups and shifts.
TEST(PlantInvariants, EnergyBalanceClosesWithoutLosses) {
  for (PlantConfiguration c : {fat_configuration(), mt_configuration()}) {
    c.driveline.k_f_n_m_s2 = 0.0;
    c.vehicle.coastdown_f0_n = 0.0;
    c.vehicle.coastdown_f2_n_s2_m2 = 0.0;
    double initial_energy = -1.0;
    int shifts_seen = 0;
    int last_gear = 1;
    PlantTruth last{};
    run_upshifts(c, 14.0, [&](const PlantOutput& out) {
      if (initial_energy < 0.0) {
        // Energy before the first step: subtract that step's work.
        initial_energy = out.truth.kinetic_energy_j - out.truth.energy.engine_work_j +
                         out.truth.energy.clutch_loss_j + out.truth.energy.synchroniser_loss_j;
      }
      if (out.truth.mechanical_gear != 0 && out.truth.mechanical_gear != last_gear) {
        ++shifts_seen;
        last_gear = out.truth.mechanical_gear;
      }
      last = out.truth;
    });
    ASSERT_GE(shifts_seen, 2) << c.name;
    const DrivelineEnergy& e = last.energy;
    EXPECT_EQ(e.flywheel_loss_j, 0.0);
    EXPECT_EQ(e.road_load_work_j, 0.0);
    EXPECT_GT(e.clutch_loss_j, 0.0);
    const double imbalance = (last.kinetic_energy_j - initial_energy) -
                             (e.engine_work_j - e.clutch_loss_j - e.synchroniser_loss_j);
    EXPECT_LT(std::abs(imbalance) / e.engine_work_j, 1e-6) << c.name << ": imbalance " << imbalance;
  }
}

// The flywheel speed is always the planetary's kinematics (eq. 6), its sign follows eq. 9,
// and a locked clutch means equal engine and primary speeds.
TEST(PlantInvariants, KinematicsHoldAtEveryStep) {
  const PlantConfiguration fat = fat_configuration();
  const DrivelineEquations q(fat.driveline, fat.vehicle);
  int positive = 0;
  int negative = 0;
  run_upshifts(fat, 20.0, [&](const PlantOutput& out) {
    const DrivelineSpeeds& w = out.truth.speeds;
    ASSERT_NEAR(out.truth.w_f_rad_s, q.alpha_p * w.w_e_rad_s - q.alpha_s * w.w_l_rad_s,
                1e-9 * std::abs(w.w_e_rad_s));
    const double i = w.w_e_rad_s / w.w_l_rad_s;
    if (i > q.coefficients.i_star + 1e-6) {
      ASSERT_GT(out.truth.w_f_rad_s, 0.0);
      ++positive;
    } else if (i < q.coefficients.i_star - 1e-6) {
      ASSERT_LT(out.truth.w_f_rad_s, 0.0);
      ++negative;
    }
    if (out.truth.clutch_state == ClutchState::locked) {
      ASSERT_EQ(w.w_e_rad_s, w.w_p_rad_s);
    }
    if (out.truth.mechanical_gear > 0) {
      const double tau =
          fat.driveline.gear_ratios[static_cast<std::size_t>(out.truth.mechanical_gear - 1)];
      ASSERT_NEAR(w.w_p_rad_s, tau * w.w_l_rad_s, 1e-9 * w.w_p_rad_s);
    }
  });
  // Gears 1 and 2 run above i* = 1.75, gear 3 below: both signs occur.
  EXPECT_GT(positive, 0);
  EXPECT_GT(negative, 0);
}

TEST(PlantInvariants, DeterministicBitForBit) {
  std::vector<double> first;
  std::vector<double> second;
  run_upshifts(fat_configuration(), 8.0,
               [&](const PlantOutput& o) { first.push_back(o.truth.speeds.w_e_rad_s); });
  run_upshifts(fat_configuration(), 8.0,
               [&](const PlantOutput& o) { second.push_back(o.truth.speeds.w_e_rad_s); });
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k)
    ASSERT_EQ(first[k], second[k]) << k;
}

// The synchroniser matches the primary shaft to the new gear before the dogs engage, so the
// engagement needs (almost) no velocity jump; the ideal one jumps and books the loss.
TEST(PlantInvariants, SynchroniserBringsPrimaryToTheNewGear) {
  PlantConfiguration c = fat_configuration();
  Plant plant(c);
  plant.reset({40.0, 1, 0.5, 400.0});
  bool saw_synchronising = false;
  for (int k = 0; k < 8000; ++k) {
    PlantInputs in;
    in.tvo = 0.5;
    in.clutch_capacity_command_nm = 0.0;
    in.gear_command = k < 2000 ? 1 : 2;
    const PlantOutput& out = plant.step(in);
    saw_synchronising = saw_synchronising || out.truth.gear_phase == GearPhase::synchronising;
  }
  EXPECT_TRUE(saw_synchronising);
  const PlantTruth& t = plant.output().truth;
  EXPECT_EQ(t.gear_phase, GearPhase::engaged);
  EXPECT_EQ(t.mechanical_gear, 2);
  EXPECT_NEAR(t.speeds.w_p_rad_s, 2.2 * t.speeds.w_l_rad_s, 1e-9 * t.speeds.w_p_rad_s);
  EXPECT_GT(t.energy.synchroniser_loss_j, 0.0);
}

}  // namespace
}  // namespace flyshift::model
