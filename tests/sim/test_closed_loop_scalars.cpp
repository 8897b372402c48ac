// The firmware in float and in fixed point (Q40_24) against double, over the paper's
// manoeuvres: the double TCU drives the plant; a float and a Q40_24 TCU, configured with
// the same calibration, shadow it — each step they receive the very frames the double one
// received, at the same time — so any difference is their arithmetic's.
//
// Tolerances, and why:
//   shift decisions: the same shifts (from, to), starting within 20 ms (a rounding of a
//     threshold comparison can move a decision by a step or two of the 10-ms output-speed
//     sample);
//   flywheel speed: 0.2 % of max(|w_f|, 50 rad/s): float has 24 bits (6e-8 relative), Q40_24
//     a resolution of 6e-8 rad/s; the kinematics (eq. 6) add two roundings;
//   grade: 0.2 %-points: the disturbance observer integrates rounded increments (10^4 updates
//     a manoeuvre), float's relative rounding 6e-8 on torques of ~100 N m stays far below it;
//   clutch capacity command: 2 N m (0.5 % of the rated 400 N m) — the slip loop divides by a
//     small model gain, which amplifies rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"

namespace flyshift::sim {
namespace {

template <typename Scalar>
firmware::Calibration<Scalar> convert(const firmware::Calibration<double>& c) {
  firmware::Calibration<Scalar> out{};
  for (const auto& parameter : firmware::kCalibrationParameters<Scalar>) {
    for (const auto& source : firmware::kCalibrationParameters<double>) {
      if (source.name == parameter.name)
        out.*parameter.member = firmware::from_double<Scalar>(c.*source.member);
    }
  }
  // The non-scalar parameters.
  out.has_planetary = c.has_planetary;
  for (std::size_t g = 0; g < c.gear_ratios.size(); ++g)
    out.gear_ratios[g] = firmware::from_double<Scalar>(c.gear_ratios[g]);
  for (std::size_t k = 0; k < c.pedal_breakpoints.size(); ++k) {
    out.pedal_breakpoints[k] = firmware::from_double<Scalar>(c.pedal_breakpoints[k]);
  }
  for (std::size_t g = 0; g < c.upshift_kmh.size(); ++g) {
    for (std::size_t k = 0; k < c.upshift_kmh[g].size(); ++k) {
      out.upshift_kmh[g][k] = firmware::from_double<Scalar>(c.upshift_kmh[g][k]);
      out.downshift_kmh[g][k] = firmware::from_double<Scalar>(c.downshift_kmh[g][k]);
    }
  }
  for (std::size_t k = 0; k < c.clutch_curve_capacity_nm.size(); ++k) {
    out.clutch_curve_capacity_nm[k] = firmware::from_double<Scalar>(c.clutch_curve_capacity_nm[k]);
    out.clutch_curve_position_pct[k] =
        firmware::from_double<Scalar>(c.clutch_curve_position_pct[k]);
  }
  out.schedule_mode = c.schedule_mode;
  out.strategy = c.strategy;
  out.max_auto_gear = c.max_auto_gear;
  return out;
}

struct ShiftStart {
  int from = 0;
  int to = 0;
  std::int64_t at_ns = 0;
};

template <typename Scalar>
struct Shadow {
  std::unique_ptr<firmware::Tcu<Scalar>> tcu = std::make_unique<firmware::Tcu<Scalar>>();
  std::vector<ShiftStart> shifts;
  bool in_shift = false;
  double max_w_f_error_pct = 0.0;
  double max_grade_error = 0.0;
  double max_capacity_error_nm = 0.0;
  std::int64_t max_capacity_error_at_ns = 0;
  int max_capacity_error_phase = 0;

  void step(const StepView& view, std::vector<hal::CanFrame>& scratch) {
    scratch.resize(firmware::kMaxTxFramesPerStep);
    static_cast<void>(tcu->step(view.now_ns, view.received, scratch));
    const auto& d = tcu->diagnostics();
    const auto& reference = view.diagnostics;
    if (d.sequencer.shift_in_progress && !in_shift) {
      shifts.push_back({d.sequencer.from_gear, d.sequencer.to_gear, view.now_ns});
    }
    in_shift = d.sequencer.shift_in_progress;
    if (!reference.estimates.valid) return;
    const double scale = std::max(std::abs(reference.estimates.w_f_rad_s), 50.0);
    max_w_f_error_pct = std::max(
        max_w_f_error_pct,
        100.0 *
            std::abs(firmware::to_double(d.estimates.w_f_rad_s) - reference.estimates.w_f_rad_s) /
            scale);
    max_grade_error = std::max(
        max_grade_error,
        std::abs(firmware::to_double(d.estimates.grade_pct) - reference.estimates.grade_pct));
    // Compared while both are in the same phase (a decision a step apart is allowed above).
    if (d.sequencer.phase == reference.sequencer.phase) {
      const double error = std::abs(firmware::to_double(d.sequencer.clutch_capacity_nm) -
                                    reference.sequencer.clutch_capacity_nm);
      if (error > max_capacity_error_nm) {
        max_capacity_error_nm = error;
        max_capacity_error_at_ns = view.now_ns;
        max_capacity_error_phase = static_cast<int>(reference.sequencer.phase);
      }
    }
  }
};

void compare_on(const std::string& file, bool baseline) {
  auto loaded =
      scenario::load_scenario(std::string(FLYSHIFT_SCENARIO_DIR) + "/closed_loop/" + file);
  ASSERT_TRUE(loaded.ok());
  scenario::Scenario s = loaded.value();
  if (baseline) s.config = "mt";
  auto configuration = scenario::build_configuration(s);
  ASSERT_TRUE(configuration.ok());
  auto calibration = build_calibration(s, configuration.value(), baseline);
  ASSERT_TRUE(calibration.ok());

  Shadow<float> as_float;
  Shadow<firmware::Q40_24> as_fixed;
  ASSERT_TRUE(as_float.tcu->configure(convert<float>(calibration.value())).ok());
  ASSERT_TRUE(as_fixed.tcu->configure(convert<firmware::Q40_24>(calibration.value())).ok());
  std::vector<ShiftStart> reference;
  bool in_shift = false;
  std::vector<hal::CanFrame> scratch;
  ClosedLoopHooks hooks;
  hooks.sink = [&](const StepView& view) {
    const auto& q = view.diagnostics.sequencer;
    if (q.shift_in_progress && !in_shift)
      reference.push_back({q.from_gear, q.to_gear, view.now_ns});
    in_shift = q.shift_in_progress;
    as_float.step(view, scratch);
    as_fixed.step(view, scratch);
  };
  const ClosedLoopResult r = run_closed_loop(s, configuration.value(), calibration.value(), hooks);
  EXPECT_EQ(r.safety.violations, 0U);
  ASSERT_FALSE(reference.empty());
  const auto same_decisions = [&](const std::vector<ShiftStart>& got, const char* name) {
    ASSERT_EQ(got.size(), reference.size()) << name;
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k].from, reference[k].from) << name << " shift " << k;
      EXPECT_EQ(got[k].to, reference[k].to) << name << " shift " << k;
      EXPECT_LE(std::abs(got[k].at_ns - reference[k].at_ns), 20'000'000) << name << " shift " << k;
    }
  };
  same_decisions(as_float.shifts, "float");
  same_decisions(as_fixed.shifts, "Q40_24");
  for (const auto* name : {"float", "Q40_24"}) {
    const bool f = std::string(name) == "float";
    const double w_f = f ? as_float.max_w_f_error_pct : as_fixed.max_w_f_error_pct;
    const double grade = f ? as_float.max_grade_error : as_fixed.max_grade_error;
    const double capacity = f ? as_float.max_capacity_error_nm : as_fixed.max_capacity_error_nm;
    const double capacity_at_s = 1e-9 * static_cast<double>(f ? as_float.max_capacity_error_at_ns
                                                              : as_fixed.max_capacity_error_at_ns);
    const int capacity_phase =
        f ? as_float.max_capacity_error_phase : as_fixed.max_capacity_error_phase;
    if (!baseline) {
      EXPECT_LT(w_f, 0.2) << name;
    }
    EXPECT_LT(grade, 0.2) << name;
    EXPECT_LT(capacity, 2.0) << name;
    std::printf(
        "[ %s %s%s ] max errors vs double: w_f %.4f %%, grade %.4f %%-points, clutch command %.3f "
        "N m (at %.3f s, phase %d)\n",
        file.c_str(), name, baseline ? " baseline" : "", w_f, grade, capacity, capacity_at_s,
        capacity_phase);
  }
}

TEST(ClosedLoopScalars, UpshiftFatFloatAndFixedMatchDouble) {
  compare_on("upshift.toml", false);
}
TEST(ClosedLoopScalars, UpshiftBaselineFloatAndFixedMatchDouble) {
  compare_on("upshift.toml", true);
}
TEST(ClosedLoopScalars, DownshiftFatFloatAndFixedMatchDouble) {
  compare_on("downshift.toml", false);
}

}  // namespace
}  // namespace flyshift::sim
