// Design coefficients against hand computation, and the paper's own inconsistency.
#include <gtest/gtest.h>

#include "flyshift/model/coefficients.hpp"

namespace flyshift::model {
namespace {

TEST(Coefficients, MatchHandComputationFromTable1Geometry) {
  const PlantConfiguration fat = fat_configuration();
  const DesignCoefficients c = design_coefficients(fat.driveline, fat.vehicle);
  // alpha_p = sigma / i1 = 4 / 3.5; alpha_s = i2 (1 + sigma) = 0.4 * 5 (eq. 7).
  EXPECT_NEAR(c.alpha_p, 1.142857142857, 1e-12);
  EXPECT_NEAR(c.alpha_s, 2.0, 1e-12);
  EXPECT_NEAR(c.i_star, 1.75, 1e-12);
  // J_l = (1200 * 0.3^2 + 4 * 0.8) / 3.5^2 = 111.2 / 12.25 (eq. 1).
  EXPECT_NEAR(c.J_l, 9.077551020408, 1e-9);
  // beta_s = alpha_p^2 J_f i* / (J_1 + alpha_p^2 J_f) = 0.653061 * 1.75 / 0.903061 (eq. 18).
  EXPECT_NEAR(c.beta_s, 1.265536723164, 1e-9);
  EXPECT_NEAR(c.gamma, 0.723163841808, 1e-9);
  // beta_p = alpha_p^2 J_f i* / (J_l + alpha_s^2 J_f) = 1.142857 / 11.077551.
  EXPECT_NEAR(c.beta_p, 0.103168, 1e-6);
}

// The paper's Table 1 is not self-consistent: its geometry gives i* = 1.75, while the text
// says 1.84 and the table 1.8; beta_s is 1.33 in the table and "1.3" in the text. gamma 0.72
// matches the geometry. i2 = 0.42 (printed rounded as 0.4) reproduces 1.84 and 1.33, so we
// keep the geometry as the source of truth and document the gap here.
TEST(Coefficients, DocumentThePapersInconsistency) {
  const PlantConfiguration fat = fat_configuration();
  const DesignCoefficients table = design_coefficients(fat.driveline, fat.vehicle);
  EXPECT_NEAR(table.i_star, 1.75, 1e-12);
  EXPECT_GT(std::abs(table.i_star - 1.84), 0.08);  // the text's value is not derivable
  EXPECT_NEAR(table.gamma, 0.72, 0.005);           // Table 1's gamma does match
  EXPECT_NEAR(table.beta_s, table.gamma * table.i_star, 1e-12);
  EXPECT_NEAR(table.beta_s, 1.27, 0.005);  // not Table 1's 1.33

  DrivelineParameters rounded = fat.driveline;
  rounded.planetary.i2 = 0.42;
  const DesignCoefficients text = design_coefficients(rounded, fat.vehicle);
  EXPECT_NEAR(text.i_star, 1.84, 0.005);
  EXPECT_NEAR(text.beta_s, 1.33, 0.005);
  EXPECT_NEAR(text.gamma, 0.72, 0.005);  // gamma does not depend on i2
}

TEST(Coefficients, BaselineHasNoPlanetaryTerms) {
  const PlantConfiguration mt = mt_configuration();
  const DesignCoefficients c = design_coefficients(mt.driveline, mt.vehicle);
  EXPECT_EQ(c.alpha_p, 0.0);
  EXPECT_EQ(c.alpha_s, 0.0);
  EXPECT_EQ(c.beta_s, 0.0);
  EXPECT_NEAR(c.J_l, 9.077551020408, 1e-9);
}

// Fig. 6: beta_s rises monotonically with J_f, quickly at first, and tends to i*.
TEST(Coefficients, Fig6BetaSRisesWithFlywheelInertiaTowardsIStar) {
  PlantConfiguration fat = fat_configuration();
  const double alpha_p = design_coefficients(fat.driveline, fat.vehicle).alpha_p;
  const double J_f_star = 9.0 * fat.driveline.J_1_kg_m2 / (alpha_p * alpha_p);  // Fig. 6 axis
  double previous = 0.0;
  double i_star = 0.0;
  for (int k = 0; k <= 100; ++k) {
    fat.driveline.J_f_kg_m2 = J_f_star * k / 100.0;
    const DesignCoefficients c = design_coefficients(fat.driveline, fat.vehicle);
    i_star = c.i_star;
    if (k > 0) {
      EXPECT_GT(c.beta_s, previous);
    }
    EXPECT_LT(c.beta_s, c.i_star);
    previous = c.beta_s;
  }
  // At J_f*, J_f alpha_p^2 = 9 J_1, so beta_s = 0.9 i*: the curve has nearly flattened.
  EXPECT_NEAR(previous, 0.9 * i_star, 1e-9);
  fat.driveline.J_f_kg_m2 = 1e9;
  EXPECT_NEAR(design_coefficients(fat.driveline, fat.vehicle).beta_s, i_star, 1e-6);
  // Eq. 28 inverts the relation: the Table 1 flywheel from its gamma.
  const DesignCoefficients table = design_coefficients(fat_configuration().driveline, fat.vehicle);
  EXPECT_NEAR(flywheel_inertia_for_gamma(table.gamma, 0.25, table.alpha_p), 0.5, 1e-12);
}

// Fig. 7: the flywheel's non-dimensional inertia on the secondary shaft, (tau - i*)^2, is
// zero at tau = i* and grows with the distance; with i* = 1.75 the 3rd gear (1.4) pays least.
TEST(Coefficients, Fig7FlywheelEquivalentInertiaPerGear) {
  const PlantConfiguration fat = fat_configuration();
  const double i_star = design_coefficients(fat.driveline, fat.vehicle).i_star;
  const double expected[] = {4.6225, 0.2025, 0.1225, 0.5625, 1.1025};
  for (std::size_t g = 0; g < fat.driveline.gear_ratios.size(); ++g) {
    EXPECT_NEAR(flywheel_equivalent_inertia(fat.driveline.gear_ratios[g], i_star), expected[g],
                1e-12)
        << "gear " << g + 1;
  }
  EXPECT_EQ(flywheel_equivalent_inertia(i_star, i_star), 0.0);
}

TEST(Configuration, DefaultsAreValidAndBadValuesAreNamed) {
  EXPECT_EQ(validate(fat_configuration()), ConfigurationError::none);
  EXPECT_EQ(validate(mt_configuration()), ConfigurationError::none);
  PlantConfiguration bad = fat_configuration();
  bad.step_s = 0.0;
  EXPECT_EQ(validate(bad), ConfigurationError::non_positive_step);
  bad = fat_configuration();
  bad.driveline.J_1_kg_m2 = -1.0;
  EXPECT_EQ(validate(bad), ConfigurationError::non_positive_inertia);
  bad = fat_configuration();
  bad.driveline.gear_ratios[2] = 0.0;
  EXPECT_EQ(validate(bad), ConfigurationError::bad_gear_ratios);
  bad = fat_configuration();
  bad.engine.fuel_resume_rpm = 7000.0;
  EXPECT_EQ(validate(bad), ConfigurationError::bad_engine_map);
  EXPECT_FALSE(describe(ConfigurationError::bad_engine_map).empty());
}

}  // namespace
}  // namespace flyshift::model
