// Calibration is validated at start-up: out-of-range values, non-monotonic maps, inverted
// hysteresis and contradictions are errors naming the parameter, and a TCU given such a
// calibration stays in its safe state (clutch open, no gear move, no engine request).
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <string_view>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/firmware/tcu.hpp"

namespace flyshift::firmware {
namespace {

TEST(Calibration, DefaultsAreValid) {
  EXPECT_TRUE(validate(Calibration<double>{}).ok());
  EXPECT_TRUE(validate(Calibration<float>{}).ok());
}

TEST(Calibration, EveryDefaultLiesWithinItsDocumentedLimits) {
  const Calibration<double> c{};
  for (const auto& p : kCalibrationParameters<double>) {
    EXPECT_GE(c.*p.member, p.minimum) << p.name;
    EXPECT_LE(c.*p.member, p.maximum) << p.name;
    EXPECT_FALSE(p.unit.empty()) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
  }
}

// Each parameter just outside either limit, and NaN, is rejected by name.
TEST(Calibration, EveryParameterOutsideItsLimitsIsRejectedByName) {
  for (const auto& p : kCalibrationParameters<double>) {
    for (const double bad : {p.minimum - 1e-6 - std::abs(p.minimum) * 1e-3,
                             p.maximum + 1e-6 + std::abs(p.maximum) * 1e-3,
                             std::numeric_limits<double>::quiet_NaN()}) {
      Calibration<double> c{};
      c.*p.member = bad;
      const CalibrationCheck check = validate(c);
      EXPECT_EQ(check.status, CalibrationStatus::out_of_range) << p.name << " = " << bad;
      EXPECT_EQ(check.parameter, p.name);
    }
  }
}

TEST(Calibration, NonMonotonicMapsAreRejected) {
  Calibration<double> c{};
  c.upshift_kmh[1][2] = c.upshift_kmh[1][1] - 1.0;  // falls as the pedal rises
  EXPECT_EQ(validate(c).status, CalibrationStatus::map_not_monotonic);

  c = {};
  c.pedal_breakpoints[3] = c.pedal_breakpoints[2];
  EXPECT_EQ(validate(c).status, CalibrationStatus::map_not_monotonic);
  EXPECT_EQ(validate(c).parameter, "pedal_breakpoints");

  c = {};
  c.gear_ratios[2] = c.gear_ratios[1] + 0.1;
  EXPECT_EQ(validate(c).status, CalibrationStatus::map_not_monotonic);

  c = {};
  c.clutch_curve_capacity_nm[3] = c.clutch_curve_capacity_nm[2];
  EXPECT_EQ(validate(c).status, CalibrationStatus::curve_not_monotonic);
}

TEST(Calibration, InvertedHysteresisIsRejected) {
  Calibration<double> c{};
  c.downshift_kmh[2][1] = c.upshift_kmh[2][1] + 1.0;  // down above up
  EXPECT_EQ(validate(c).status, CalibrationStatus::inverted_hysteresis);
  EXPECT_EQ(validate(c).parameter, "downshift_kmh");

  c = {};
  c.downshift_kmh[0][0] = c.upshift_kmh[0][0] - 0.5 * c.min_hysteresis_kmh;  // too close
  EXPECT_EQ(validate(c).status, CalibrationStatus::inverted_hysteresis);

  c = {};
  c.upshift_rpm = 3000.0;  // both within their own limits, but no hysteresis
  c.downshift_rpm = 3000.0;
  EXPECT_EQ(validate(c).status, CalibrationStatus::inverted_hysteresis);
}

TEST(Calibration, ContradictionsAreRejected) {
  Calibration<double> c{};
  c.clutch_hold_capacity_nm = c.clutch_curve_capacity_nm.back() + 10.0;
  EXPECT_EQ(validate(c).status, CalibrationStatus::inconsistent);
  c = {};
  c.stall_protect_rpm = c.launch_engage_rpm;
  EXPECT_EQ(validate(c).status, CalibrationStatus::inconsistent);
  c = {};
  c.ratio_change_time_s = c.ratio_change_timeout_s + 0.1;  // the plan beyond its guard
  EXPECT_EQ(validate(c).status, CalibrationStatus::inconsistent);
  EXPECT_EQ(validate(c).parameter, "ratio_change_time_s");
  c.ratio_change_time_s = c.ratio_change_timeout_s;  // equal: the plan ends first
  EXPECT_TRUE(validate(c).ok());
  c = {};
  c.max_auto_gear = 0;
  EXPECT_EQ(validate(c).status, CalibrationStatus::out_of_range);
}

// A TCU configured with a bad calibration is in SafeState from its first step and commands
// nothing: the clutch open, the gear held, no intervention, TcuReady 0.
TEST(Calibration, TcuWithInvalidCalibrationStaysInItsSafeState) {
  Calibration<double> bad{};
  bad.lockup_slip_rpm = -1.0;
  Tcu<double> tcu;
  const CalibrationCheck check = tcu.configure(bad);
  ASSERT_FALSE(check.ok());
  EXPECT_EQ(check.parameter, "lockup_slip_rpm");
  std::array<hal::CanFrame, kMaxTxFramesPerStep> out{};
  bool saw_clutch = false;
  bool saw_gear = false;
  bool saw_engine = false;
  for (int k = 0; k < 200; ++k) {
    const std::size_t n = tcu.step(static_cast<std::int64_t>(k) * 1'000'000, {}, out);
    ASSERT_EQ(tcu.diagnostics().mode, OperatingMode::safe_state);
    EXPECT_TRUE(tcu.diagnostics().faults.calibration);
    for (std::size_t i = 0; i < n; ++i) {
      const hal::CanFrame& f = out[i];
      if (f.id == can::TCU_ClutchCommand::kFrameId) {
        can::TCU_ClutchCommand::Physical<double> m{};
        ASSERT_TRUE(can::TCU_ClutchCommand::unpack(f.payload(), m).ok());
        EXPECT_EQ(m.ClutchControlMode, can::TCU_ClutchCommand::ClutchControlModeValue::Open);
        EXPECT_EQ(m.ClutchCapacityTarget_Nm, 0.0);
        saw_clutch = true;
      } else if (f.id == can::TCU_GearCommand::kFrameId) {
        can::TCU_GearCommand::Physical<double> m{};
        ASSERT_TRUE(can::TCU_GearCommand::unpack(f.payload(), m).ok());
        EXPECT_EQ(m.GearActuatorRequest, can::TCU_GearCommand::GearActuatorRequestValue::Hold);
        saw_gear = true;
      } else if (f.id == can::TCU_EngineRequest::kFrameId) {
        can::TCU_EngineRequest::Physical<double> m{};
        ASSERT_TRUE(can::TCU_EngineRequest::unpack(f.payload(), m).ok());
        EXPECT_EQ(m.TorqueInterventionMode,
                  can::TCU_EngineRequest::TorqueInterventionModeValue::None);
        EXPECT_FALSE(m.TcuReady);
        saw_engine = true;
      }
    }
  }
  EXPECT_TRUE(saw_clutch && saw_gear && saw_engine);  // it kept sending, on time
}

}  // namespace
}  // namespace flyshift::firmware
