// FatObserver (observer.hpp) against known trajectories, for each scalar the firmware is built
// with (double, float, Q40_24). The "true" car is integrated here, in double, from the
// driveline equations written out by hand (not from the observer's code): the 2-DOF model
// M w' = b of eqs. 11-20 with the clutch slipping or open and in neutral, and the locked
// one-DOF eq. 26, with a known road grade, a known bias on the engine torque the ECU reports,
// and (slipping) a transmitted clutch torque other than the capacity the actuator reports.
// The observer sees what the TCU gives it (SignalConditioning, tcu/signal_conditioning.hpp): the
// speeds every 1-ms step, a new output-speed sample every 10 ms (speeds_fresh, dt_since_sample_s),
// the reported engine torque and clutch capacity. The model's parameters are the observer's own
// calibration, rounded to the scalar and read back, so that both sides use the same numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/observer.hpp"
#include "scalar_test_support.hpp"

namespace flyshift::firmware {
namespace {

using test::ScalarName;

// The arithmetic error of one scalar: relative (floating point: a few units in the last place)
// or absolute (fixed point: a few raw steps of 2^-24).
template <typename Scalar>
struct Precision;
template <>
struct Precision<double> {
  static constexpr double relative = 1e-14;
  static constexpr double resolution = 0.0;
};
template <>
struct Precision<float> {
  static constexpr double relative = 3e-7;  // 2.5 ulp: three roundings of 2^-24 each
  static constexpr double resolution = 0.0;
};
template <>
struct Precision<Q40_24> {
  static constexpr double relative = 0.0;
  static constexpr double resolution = 1.0 / 16777216.0;  // one raw step
};

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity_m_s2 = 9.81;  // as the observer's grade force m g
constexpr double kStep_s = 1e-3;        // the TCU's control step
constexpr int kStepsPerSample = 10;     // output-speed sample every 10 ms
constexpr double kSample_s = kStepsPerSample * kStep_s;
constexpr int kSubsteps = 4;  // RK4 substeps per control step: 0.25 ms

// The driveline of the calibration, in double.
struct Driveline {
  double J_1_kg_m2, J_f_kg_m2, J_p_kg_m2, J_l_kg_m2, k_f_n_m_s2, alpha_p, alpha_s;
  double mass_kg, wheel_radius_m, final_drive_ratio, f0_n, f2_n_s2_m2;
  std::array<double, kGearCount> ratios;

  template <typename Scalar>
  static Driveline of(const Calibration<Scalar>& c) {
    Driveline d{};
    d.J_1_kg_m2 = to_double(c.J_1_kg_m2);
    d.J_f_kg_m2 = to_double(c.J_f_kg_m2);
    d.J_p_kg_m2 = to_double(c.J_p_kg_m2);
    d.J_l_kg_m2 = to_double(c.J_l_kg_m2);
    d.k_f_n_m_s2 = to_double(c.k_f_n_m_s2);
    d.alpha_p = to_double(c.alpha_p);
    d.alpha_s = to_double(c.alpha_s);
    d.mass_kg = to_double(c.mass_kg);
    d.wheel_radius_m = to_double(c.wheel_radius_m);
    d.final_drive_ratio = to_double(c.final_drive_ratio);
    d.f0_n = to_double(c.coastdown_f0_n);
    d.f2_n_s2_m2 = to_double(c.coastdown_f2_n_s2_m2);
    for (std::size_t k = 0; k < d.ratios.size(); ++k)
      d.ratios[k] = to_double(c.gear_ratios[k]);
    return d;
  }

  [[nodiscard]] double tau(int gear) const {
    return gear == 0 ? 0.0 : ratios[static_cast<std::size_t>(gear - 1)];
  }
  // eq. 6: the planetary's kinematics.
  [[nodiscard]] double flywheel_rad_s(double w_e, double w_l) const {
    return alpha_p * w_e - alpha_s * w_l;
  }
  // L_f = k_f w_f |w_f|: the flywheel's spin loss.
  [[nodiscard]] double spin_loss_nm(double w_f) const { return k_f_n_m_s2 * w_f * std::abs(w_f); }
  [[nodiscard]] double shaft_per_road_m() const { return wheel_radius_m / final_drive_ratio; }
  // Rolling and air resistance on the secondary shaft, (F_0 + F_2 v^2) R / tau_f, v > 0.
  [[nodiscard]] double known_load_nm(double w_l) const {
    const double v_m_s = w_l * shaft_per_road_m();
    return (f0_n + f2_n_s2_m2 * v_m_s * v_m_s) * shaft_per_road_m();
  }
  // The grade's part m g sin(theta) R / tau_f, with tan(theta) = grade_pct / 100.
  [[nodiscard]] double grade_torque_nm(double grade_pct) const {
    const double sine = grade_pct / std::sqrt(100.0 * 100.0 + grade_pct * grade_pct);
    return mass_kg * kGravity_m_s2 * sine * shaft_per_road_m();
  }
  // The 2-DOF matrix M of eqs. 11-20 (with the primary shaft's J_p on the secondary side,
  // through the engaged gear; none in neutral).
  struct Matrix {
    double m00, m01, m11;
  };
  [[nodiscard]] Matrix matrix(int gear) const {
    const double t = tau(gear);
    return {J_1_kg_m2 + alpha_p * alpha_p * J_f_kg_m2, -alpha_p * alpha_s * J_f_kg_m2,
            J_l_kg_m2 + alpha_s * alpha_s * J_f_kg_m2 + t * t * J_p_kg_m2};
  }
  // M w' = b solved by Cramer's rule; b = [T_e - T_cl - alpha_p L_f, tau T_cl - T_l + alpha_s L_f].
  void two_dof(double w_e, double w_l, double T_e_nm, double T_cl_nm, double T_l_nm, int gear,
               double& w_e_dot, double& w_l_dot) const {
    const Matrix m = matrix(gear);
    const double L_f = spin_loss_nm(flywheel_rad_s(w_e, w_l));
    const double b0 = T_e_nm - T_cl_nm - alpha_p * L_f;
    const double b1 = tau(gear) * T_cl_nm - T_l_nm + alpha_s * L_f;
    const double det = m.m00 * m.m11 - m.m01 * m.m01;
    w_e_dot = (m.m11 * b0 - m.m01 * b1) / det;
    w_l_dot = (m.m00 * b1 - m.m01 * b0) / det;
  }
  // eq. 26 (clutch locked, w_e = tau w_l, w_f = (alpha_p tau - alpha_s) w_l), the engine side's
  // and the primary shaft's inertias through the gear.
  [[nodiscard]] double lever(int gear) const { return alpha_p * tau(gear) - alpha_s; }
  [[nodiscard]] double locked_inertia_kg_m2(int gear) const {
    const double t = tau(gear);
    return (J_1_kg_m2 + J_p_kg_m2) * t * t + J_l_kg_m2 + J_f_kg_m2 * lever(gear) * lever(gear);
  }
  [[nodiscard]] double locked_w_l_dot(double w_l, double T_e_nm, double T_l_nm, int gear) const {
    const double L_f = spin_loss_nm(lever(gear) * w_l);
    return (tau(gear) * T_e_nm - T_l_nm - lever(gear) * L_f) / locked_inertia_kg_m2(gear);
  }
  // The torque a locked clutch transmits: the engine row of M w' = b with w_e' = tau w_l'.
  [[nodiscard]] double locked_clutch_nm(double w_l, double w_l_dot, double T_e_nm, int gear) const {
    const Matrix m = matrix(gear);
    const double L_f = spin_loss_nm(lever(gear) * w_l);
    return T_e_nm - alpha_p * L_f - (m.m00 * tau(gear) + m.m01) * w_l_dot;
  }
};

// The car's true constants.
struct Truth {
  double grade_pct = 0.0;
  double engine_bias_nm = 0.0;  // true engine torque = reported + bias
};

// One stretch of driving in one clutch state.
struct Phase {
  ObserverTopology topology = ObserverTopology::locked;  // the plant's clutch state
  int gear = 1;
  std::function<double(double)> engine_nm = [](double) { return 0.0; };    // true, against t
  std::function<double(double)> capacity_nm = [](double) { return 0.0; };  // as reported
  double clutch_error_nm = 0.0;  // slipping: transmitted = reported capacity + error (slip > 0)
};

// What each fresh sample gives the checks: the estimates after the update and the truth then.
template <typename Scalar>
struct Sample {
  double t_s;
  const ObserverEstimates<Scalar>& estimates;
  double true_grade_nm;
  double true_clutch_nm;  // slipping: transmitted torque; locked: from eq. 26's accelerations
};

// The plant (integrated by RK4) and the observer, fed as the TCU feeds it.
template <typename Scalar>
class Rig {
 public:
  Rig(const Calibration<Scalar>& calibration, Truth truth, double w_e_rad_s, double w_l_rad_s)
      : model_(Driveline::of(calibration)), truth_(truth), w_e_(w_e_rad_s), w_l_(w_l_rad_s) {
    observer_.configure(calibration);
  }

  // Runs `phase` for `duration_s`. The observer's step at time t gets the label and inputs of
  // the interval that ended at t, as the TCU sees the clutch state of the last interval;
  // `on_sample` sees every fresh sample's update.
  template <typename OnSample>
  void run(const Phase& phase, double duration_s, OnSample&& on_sample) {
    if (phase.topology == ObserverTopology::locked) w_e_ = model_.tau(phase.gear) * w_l_;
    if (step_ == 0) feed(phase);  // the first sample at t = 0 only primes the difference quotient
    const auto steps = static_cast<std::int64_t>(std::lround(duration_s / kStep_s));
    for (std::int64_t k = 0; k < steps; ++k) {
      integrate(phase);
      ++step_;
      const bool fresh = feed(phase);
      ASSERT_EQ(observer_.estimates().topology, phase.topology) << "the topology it was given";
      if (fresh) {
        on_sample(
            Sample<Scalar>{t_s(), observer_.estimates(), true_grade_nm(), true_clutch_nm(phase)});
      }
      ASSERT_TRUE(phase.topology != ObserverTopology::slipping ||
                  w_e_ > model_.tau(phase.gear) * w_l_)
          << "the scenario must keep the slip positive";
      ASSERT_GT(w_l_ * model_.shaft_per_road_m(), 0.5) << "the scenario must keep the car moving";
    }
  }
  void run(const Phase& phase, double duration_s) {
    run(phase, duration_s, [](const Sample<Scalar>&) {});
  }

  [[nodiscard]] double t_s() const { return static_cast<double>(step_) * kStep_s; }
  [[nodiscard]] double w_e() const { return w_e_; }
  [[nodiscard]] double w_l() const { return w_l_; }
  [[nodiscard]] double true_grade_nm() const { return model_.grade_torque_nm(truth_.grade_pct); }
  [[nodiscard]] const Driveline& model() const { return model_; }
  [[nodiscard]] FatObserver<Scalar>& observer() { return observer_; }
  [[nodiscard]] const ObserverInputs<Scalar>& last_inputs() const { return last_inputs_; }

 private:
  [[nodiscard]] double road_load_nm(double w_l) const {
    return model_.known_load_nm(w_l) + true_grade_nm();
  }
  [[nodiscard]] double clutch_nm(const Phase& phase, double t) const {
    return phase.topology == ObserverTopology::slipping
               ? phase.capacity_nm(t) + phase.clutch_error_nm
               : 0.0;
  }
  [[nodiscard]] double true_clutch_nm(const Phase& phase) const {
    if (phase.topology != ObserverTopology::locked) return clutch_nm(phase, t_s());
    const double w_l_dot =
        model_.locked_w_l_dot(w_l_, phase.engine_nm(t_s()), road_load_nm(w_l_), phase.gear);
    return model_.locked_clutch_nm(w_l_, w_l_dot, phase.engine_nm(t_s()), phase.gear);
  }
  void derivative(const Phase& phase, double t, double w_e, double w_l, double& w_e_dot,
                  double& w_l_dot) const {
    if (phase.topology == ObserverTopology::locked) {
      w_l_dot = model_.locked_w_l_dot(w_l, phase.engine_nm(t), road_load_nm(w_l), phase.gear);
      w_e_dot = model_.tau(phase.gear) * w_l_dot;
      return;
    }
    model_.two_dof(w_e, w_l, phase.engine_nm(t), clutch_nm(phase, t), road_load_nm(w_l), phase.gear,
                   w_e_dot, w_l_dot);
  }
  // Classical RK4 over one control step in kSubsteps substeps.
  void integrate(const Phase& phase) {
    const double h = kStep_s / kSubsteps;
    double t = t_s();
    for (int k = 0; k < kSubsteps; ++k) {
      double e1 = 0.0, l1 = 0.0, e2 = 0.0, l2 = 0.0, e3 = 0.0, l3 = 0.0, e4 = 0.0, l4 = 0.0;
      derivative(phase, t, w_e_, w_l_, e1, l1);
      derivative(phase, t + h / 2, w_e_ + h / 2 * e1, w_l_ + h / 2 * l1, e2, l2);
      derivative(phase, t + h / 2, w_e_ + h / 2 * e2, w_l_ + h / 2 * l2, e3, l3);
      derivative(phase, t + h, w_e_ + h * e3, w_l_ + h * l3, e4, l4);
      w_e_ += h / 6 * (e1 + 2 * e2 + 2 * e3 + e4);
      w_l_ += h / 6 * (l1 + 2 * l2 + 2 * l3 + l4);
      t += h;
    }
    if (phase.topology == ObserverTopology::locked) w_e_ = model_.tau(phase.gear) * w_l_;
  }
  // One TCU step: the speeds, the reported torques, a sample every 10 ms. Returns whether the
  // output-speed sample was fresh.
  bool feed(const Phase& phase) {
    const double t = t_s();
    ObserverInputs<Scalar> in{};
    in.w_e_rad_s = from_double<Scalar>(w_e_);
    in.w_p_rad_s = from_double<Scalar>(model_.tau(phase.gear) * w_l_);
    in.w_l_rad_s = from_double<Scalar>(w_l_);
    in.T_e_reported_nm = from_double<Scalar>(phase.engine_nm(t) - truth_.engine_bias_nm);
    in.clutch_capacity_nm = from_double<Scalar>(phase.capacity_nm(t));
    in.gear = phase.gear;
    in.speeds_fresh = step_ % kStepsPerSample == 0;
    in.dt_since_sample_s = from_double<Scalar>(step_ == 0 ? 0.0 : kSample_s);
    last_inputs_ = in;
    observer_.update(in, phase.topology);
    return in.speeds_fresh;
  }

  Driveline model_;
  Truth truth_;
  FatObserver<Scalar> observer_;
  ObserverInputs<Scalar> last_inputs_{};
  double w_e_;
  double w_l_;
  std::int64_t step_ = 0;
};

double kmh_to_w_l(const Driveline& model, double v_kmh) {
  return v_kmh / 3.6 / model.shaft_per_road_m();
}
double rpm(double value) {
  return value * kRadSPerRpm;
}

template <typename Scalar>
class FatObserverTest : public ::testing::Test {
 protected:
  static Scalar s(double value) { return from_double<Scalar>(value); }
  // One operation's rounding on a result of size `scale`.
  static double tolerance(double scale) {
    return Precision<Scalar>::relative * std::abs(scale) + 2.0 * Precision<Scalar>::resolution;
  }
  // A chain of a dozen operations whose intermediate terms are of size `scale` (fixed point:
  // a raw step of a factor times the other factor).
  static double chain_tolerance(double scale) {
    return 10.0 * (Precision<Scalar>::relative + Precision<Scalar>::resolution) * std::abs(scale) +
           2.0 * Precision<Scalar>::resolution;
  }
  Calibration<Scalar> calibration_{};
  Driveline model_ = Driveline::of(calibration_);
  // Time constants of the estimates: each error decays as exp(-bandwidth t).
  double grade_time_constant_s() const {
    return 1.0 / to_double(calibration_.observer_grade_bandwidth_rad_s);
  }
  double bias_time_constant_s() const {
    return 1.0 / to_double(calibration_.observer_engine_bias_bandwidth_rad_s);
  }
  double clutch_time_constant_s() const {
    return 1.0 / to_double(calibration_.observer_clutch_bandwidth_rad_s);
  }
};

using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(FatObserverTest, Scalars, ScalarName);

// Records how an estimate's error decays: the error at the first update, at one time
// constant, the largest from five time constants on, and the last (the runs last eight).
struct Decay {
  double start_s;
  double time_constant_s;
  double initial_error = 0.0;
  double error_at_one = 0.0;
  double worst_after_five = 0.0;
  double final_error = 0.0;
  bool have_initial = false;
  void add(double t_s, double error) {
    const double age_s = t_s - start_s;
    if (!have_initial) {
      initial_error = error;
      have_initial = true;
    }
    // The sample nearest the mark (half a sample either side).
    if (std::abs(age_s - time_constant_s) < kSample_s / 2) error_at_one = error;
    if (age_s > 5.0 * time_constant_s - kSample_s / 2)
      worst_after_five = std::max(worst_after_five, std::abs(error));
    final_error = error;
  }
};
// The pole at -bandwidth, discretised by implicit Euler at 10 ms: after one time constant the
// error is about exp(-1) of the first (1.04^-24 = 0.39 for 4 rad/s); a gain twice or half as
// large gives 0.15 or 0.62. After five time constants exp(-5) = 0.7 % (1.04^-124 = 0.8 %)
// is left, after eight 0.04 %. `steady_tolerance` is what the modelling leaves: the observer
// evaluates the model at the interval's mid-point but takes the reported torques at its end,
// which costs a torque's rate times 5 ms while the torques move.
void expect_decays_with_its_time_constant(const Decay& decay, double steady_tolerance,
                                          const char* what) {
  ASSERT_GT(std::abs(decay.initial_error), 5.0) << what << ": the test needs an initial error";
  const double ratio_at_one = decay.error_at_one / decay.initial_error;
  EXPECT_GT(ratio_at_one, 0.30) << what << " converges faster than its pole";
  EXPECT_LT(ratio_at_one, 0.45) << what << " converges slower than its pole";
  EXPECT_LT(decay.worst_after_five, 0.01 * std::abs(decay.initial_error) + steady_tolerance)
      << what << " has not converged after five time constants";
  EXPECT_LT(std::abs(decay.final_error), steady_tolerance) << what << " after eight";
}

// ---- Kinematics ------------------------------------------------------------------------------

// eq. 6 every step, fresh sample or not: w_f = alpha_p w_e - alpha_s w_l (the flywheel runs
// backwards at low engine speed, forwards at high), E_f = J_f w_f^2 / 2.
TYPED_TEST(FatObserverTest, FlywheelSpeedIsEq6KinematicsAndEnergyIsHalfJfWf2) {
  FatObserver<TypeParam> observer;
  observer.configure(this->calibration_);
  const double alpha_p = this->model_.alpha_p;
  const double alpha_s = this->model_.alpha_s;
  const double J_f = this->model_.J_f_kg_m2;
  int forwards = 0;
  int backwards = 0;
  for (int step = 0; step < 400; ++step) {
    // Engine 1000..6000 rpm, secondary shaft 20..200 rad/s, not in step.
    const double t = step * kStep_s;
    ObserverInputs<TypeParam> in{};
    in.w_e_rad_s = this->s(rpm(3500.0 + 2500.0 * std::sin(31.0 * t)));
    in.w_l_rad_s = this->s(110.0 + 90.0 * std::cos(17.0 * t));
    in.w_p_rad_s = in.w_l_rad_s * this->s(2.2);
    in.gear = 2;
    in.speeds_fresh = step % kStepsPerSample == 0;
    in.dt_since_sample_s = this->s(step == 0 ? 0.0 : kSample_s);
    const auto& e = observer.update(in, ObserverTopology::open);
    const double w_e = to_double(in.w_e_rad_s);
    const double w_l = to_double(in.w_l_rad_s);
    const double expected_w_f = alpha_p * w_e - alpha_s * w_l;
    const double w_f = to_double(e.w_f_rad_s);
    EXPECT_NEAR(w_f, expected_w_f, this->tolerance(alpha_p * w_e + alpha_s * w_l))
        << "step " << step;
    const double expected_energy = 0.5 * J_f * w_f * w_f;
    EXPECT_NEAR(
        to_double(e.E_f_j), expected_energy,
        this->tolerance(expected_energy) + Precision<TypeParam>::resolution * (std::abs(w_f) + 1.0))
        << "step " << step;
    (expected_w_f > 0.0 ? forwards : backwards) += 1;
  }
  EXPECT_GT(forwards, 0);
  EXPECT_GT(backwards, 0);
}

// Without the planetary (conventional AMT calibration) there is no flywheel to see.
TYPED_TEST(FatObserverTest, WithoutThePlanetaryTheFlywheelSpeedAndEnergyAreZero) {
  this->calibration_.has_planetary = false;
  FatObserver<TypeParam> observer;
  observer.configure(this->calibration_);
  ObserverInputs<TypeParam> in{};
  in.w_e_rad_s = this->s(300.0);
  in.w_l_rad_s = this->s(60.0);
  in.gear = 3;
  const auto& e = observer.update(in, ObserverTopology::locked);
  EXPECT_EQ(to_double(e.w_f_rad_s), 0.0);
  EXPECT_EQ(to_double(e.E_f_j), 0.0);
}

// ---- Grade --------------------------------------------------------------------------------------

// Clutch locked in gear 3 on a 4 % grade, the engine torque varying (eq. 26): the grade torque
// and the road grade converge with the grade pole; the carried clutch torque is the engine row
// of M w' = b. With the clutch locked only tau dT_e - T_grade is observable, so the engine
// torque is reported without bias here and the bias estimate is held at 0.
TYPED_TEST(FatObserverTest, GradeConvergesWithinAFewTimeConstantsClutchLocked) {
  const Truth truth{4.0, 0.0};
  Rig<TypeParam> rig(this->calibration_, truth, 0.0, kmh_to_w_l(this->model_, 60.0));
  Phase locked{};
  locked.topology = ObserverTopology::locked;
  locked.gear = 3;
  locked.engine_nm = [](double t) { return 60.0 + 10.0 * std::sin(2.0 * kPi * 0.2 * t); };
  Decay grade{0.0, this->grade_time_constant_s()};
  double worst_clutch_nm = 0.0;
  double worst_load_nm = 0.0;
  rig.run(locked, 8.0 * this->grade_time_constant_s(), [&](const Sample<TypeParam>& sample) {
    grade.add(sample.t_s, to_double(sample.estimates.T_grade_nm) - sample.true_grade_nm);
    if (sample.t_s > 5.0 * this->grade_time_constant_s()) {
      worst_clutch_nm = std::max(
          worst_clutch_nm, std::abs(to_double(sample.estimates.T_cl_nm) - sample.true_clutch_nm));
      const double true_load_nm = rig.model().known_load_nm(rig.w_l()) + sample.true_grade_nm;
      worst_load_nm =
          std::max(worst_load_nm, std::abs(to_double(sample.estimates.T_l_nm) - true_load_nm));
    }
    EXPECT_EQ(to_double(sample.estimates.dT_e_nm), 0.0);
  });
  expect_decays_with_its_time_constant(grade, 0.15, "T_grade (locked)");
  EXPECT_NEAR(to_double(rig.observer().estimates().grade_pct), truth.grade_pct, 0.05);
  EXPECT_LT(worst_clutch_nm, 0.05);
  EXPECT_LT(worst_load_nm, 0.45);  // the grade's error after five time constants
  EXPECT_EQ(rig.observer().estimates().topology, ObserverTopology::locked);
}

// Clutch open in gear 3 (2-DOF, T_cl = 0 known) on a 5 % grade with the ECU reporting 12 N m
// more than the engine gives: each row of M w' = b isolates one unknown, the secondary row the
// grade, the engine row the bias, and both converge with their poles.
TYPED_TEST(FatObserverTest, GradeAndEngineBiasConvergeWithinAFewTimeConstantsClutchOpen) {
  const Truth truth{5.0, -12.0};
  Rig<TypeParam> rig(this->calibration_, truth, rpm(2000.0), kmh_to_w_l(this->model_, 60.0));
  Phase open{};
  open.topology = ObserverTopology::open;
  open.gear = 3;
  open.engine_nm = [](double t) { return 4.0 + 3.0 * std::sin(2.0 * kPi * 0.3 * t); };
  Decay grade{0.0, this->grade_time_constant_s()};
  Decay bias{0.0, this->bias_time_constant_s()};
  rig.run(open, 8.0 * this->grade_time_constant_s(), [&](const Sample<TypeParam>& sample) {
    grade.add(sample.t_s, to_double(sample.estimates.T_grade_nm) - sample.true_grade_nm);
    bias.add(sample.t_s, to_double(sample.estimates.dT_e_nm) - truth.engine_bias_nm);
    EXPECT_EQ(to_double(sample.estimates.T_cl_nm), 0.0);
  });
  expect_decays_with_its_time_constant(grade, 0.15, "T_grade (open)");
  expect_decays_with_its_time_constant(bias, 0.05, "dT_e (open)");
  EXPECT_NEAR(to_double(rig.observer().estimates().grade_pct), truth.grade_pct, 0.05);
}

// In neutral the secondary shaft's reaction is not measured, so the grade is held (here at its
// start value 0 on a 5 % grade); the engine row of M w' = b (tau = 0) gives the bias.
TYPED_TEST(FatObserverTest, EngineBiasConvergesInNeutralWhileTheGradeIsHeld) {
  const Truth truth{5.0, 9.0};
  Rig<TypeParam> rig(this->calibration_, truth, rpm(1500.0), kmh_to_w_l(this->model_, 50.0));
  Phase neutral{};
  neutral.topology = ObserverTopology::neutral;
  neutral.gear = 0;
  neutral.engine_nm = [](double t) { return 2.0 + 4.0 * std::sin(2.0 * kPi * 0.4 * t); };
  Decay bias{0.0, this->bias_time_constant_s()};
  rig.run(neutral, 8.0 * this->bias_time_constant_s(), [&](const Sample<TypeParam>& sample) {
    bias.add(sample.t_s, to_double(sample.estimates.dT_e_nm) - truth.engine_bias_nm);
    EXPECT_EQ(to_double(sample.estimates.T_grade_nm), 0.0);
    EXPECT_EQ(to_double(sample.estimates.T_cl_nm), 0.0);
  });
  expect_decays_with_its_time_constant(bias, 0.05, "dT_e (neutral)");
}

// ---- Clutch ------------------------------------------------------------------------------------

// After the gear is engaged with the clutch open (grade and bias learnt), the clutch slips in
// gear 2 and transmits 18 N m less than the actuator reports, while the reported capacity
// moves: the estimate is the capacity at once plus a correction that converges with the clutch
// pole. Grade and bias are held while slipping (both rows see T_cl).
TYPED_TEST(FatObserverTest, ClutchTorqueWhileSlippingConvergesToTheTransmittedTorque) {
  const Truth truth{5.0, -12.0};
  Rig<TypeParam> rig(this->calibration_, truth, rpm(3150.0), kmh_to_w_l(this->model_, 30.0));
  Phase open{};
  open.topology = ObserverTopology::open;
  open.gear = 2;
  open.engine_nm = [](double) { return 4.0; };
  rig.run(open, 2.0);
  const ObserverEstimates<TypeParam> learnt = rig.observer().estimates();
  ASSERT_NEAR(to_double(learnt.T_grade_nm), rig.true_grade_nm(), 0.3);
  ASSERT_NEAR(to_double(learnt.dT_e_nm), truth.engine_bias_nm, 0.1);

  Phase slipping{};
  slipping.topology = ObserverTopology::slipping;
  slipping.gear = 2;
  const double start_s = rig.t_s();
  slipping.engine_nm = [](double) { return 125.0; };
  slipping.capacity_nm = [start_s](double t) {
    return 140.0 + 20.0 * std::sin(2.0 * kPi * 0.5 * (t - start_s));
  };
  slipping.clutch_error_nm = -18.0;
  Decay correction{start_s, this->clutch_time_constant_s()};
  Decay clutch{start_s, this->clutch_time_constant_s()};
  rig.run(slipping, 8.0 * this->clutch_time_constant_s(), [&](const Sample<TypeParam>& sample) {
    correction.add(sample.t_s, to_double(sample.estimates.dT_cl_nm) - slipping.clutch_error_nm);
    clutch.add(sample.t_s, to_double(sample.estimates.T_cl_nm) - sample.true_clutch_nm);
    // Held while slipping, to the bit.
    EXPECT_EQ(to_double(sample.estimates.T_grade_nm), to_double(learnt.T_grade_nm));
    EXPECT_EQ(to_double(sample.estimates.dT_e_nm), to_double(learnt.dT_e_nm));
  });
  expect_decays_with_its_time_constant(correction, 0.4, "dT_cl (slipping)");
  expect_decays_with_its_time_constant(clutch, 0.4, "T_cl (slipping)");

  rig.run(slipping, 3 * kStep_s);  // ends between two samples
  ASSERT_FALSE(rig.last_inputs().speeds_fresh);
  // Between samples the estimate follows the reported capacity step by step (the model part).
  const auto& in = rig.last_inputs();
  const auto& e = rig.observer().estimates();
  EXPECT_NEAR(to_double(e.T_cl_nm), to_double(in.clutch_capacity_nm) + to_double(e.dT_cl_nm),
              this->tolerance(200.0));
}

// ---- Topology switches -------------------------------------------------------------------------

// Locked -> open -> neutral: the grade estimate carries over without a jump (the physical
// estimate is kept, not a per-topology state), and stays converged; the bias carries over from
// open to neutral.
TYPED_TEST(FatObserverTest, TopologySwitchesKeepTheEstimatesWithoutAJump) {
  const Truth truth{6.0, 0.0};
  Rig<TypeParam> rig(this->calibration_, truth, 0.0, kmh_to_w_l(this->model_, 70.0));
  Phase locked{};
  locked.topology = ObserverTopology::locked;
  locked.gear = 3;
  locked.engine_nm = [](double) { return 80.0; };
  rig.run(locked, 2.0);
  const double grade_before_nm = to_double(rig.observer().estimates().T_grade_nm);
  ASSERT_NEAR(grade_before_nm, rig.true_grade_nm(), 0.3);

  Phase open{};
  open.topology = ObserverTopology::open;
  open.gear = 3;
  open.engine_nm = [](double) { return 3.0; };
  bool first = true;
  double worst_open_nm = 0.0;
  rig.run(open, 1.0, [&](const Sample<TypeParam>& sample) {
    const double grade_nm = to_double(sample.estimates.T_grade_nm);
    if (first) {
      // One update's step: gain (0.04 / 1.04) times a residual of the model's size.
      EXPECT_NEAR(grade_nm, grade_before_nm, 0.05) << "the grade jumped at locked -> open";
      first = false;
    }
    worst_open_nm = std::max(worst_open_nm, std::abs(grade_nm - sample.true_grade_nm));
  });
  EXPECT_LT(worst_open_nm, 0.1);
  const double bias_before_nm = to_double(rig.observer().estimates().dT_e_nm);
  const double grade_held_nm = to_double(rig.observer().estimates().T_grade_nm);
  EXPECT_NEAR(bias_before_nm, 0.0, 0.1);

  Phase neutral{};
  neutral.topology = ObserverTopology::neutral;
  neutral.gear = 0;
  neutral.engine_nm = [](double) { return 3.0; };
  rig.run(neutral, 0.5, [&](const Sample<TypeParam>& sample) {
    EXPECT_EQ(to_double(sample.estimates.T_grade_nm), grade_held_nm);
    EXPECT_NEAR(to_double(sample.estimates.dT_e_nm), bias_before_nm, 0.1);
  });
}

// ---- predict_slipping and slip_dynamics ---------------------------------------------------------

struct Operating {
  int gear;
  double w_e_rad_s;
  double w_l_rad_s;
  double T_e_nm;
  double T_cl_nm;
};
constexpr std::array<Operating, 7> kOperatingPoints{{
    {1, 300.0, 60.0, 120.0, 80.0},
    {2, 320.0, 110.0, 125.0, 122.0},
    {2, 150.0, 90.0, -20.0, -40.0},  // engine braking, slip negative
    {3, 420.0, 250.0, 60.0, 0.0},
    {4, 330.0, 300.0, 150.0, 200.0},
    {5, 480.0, 500.0, 90.0, 60.0},
    {0, 260.0, 150.0, 30.0, 10.0},  // neutral: T_cl on the engine only
}};

// The size of the products m11 b0, m01 b1, ... at these points (N m kg m^2).
constexpr double kModelTermScale = 3000.0;

// With no grade and no bias learnt (a configured observer), predict_slipping is M w' = b of
// eqs. 11-20 with the known road load: compared with Cramer's rule here.
TYPED_TEST(FatObserverTest, PredictSlippingSolvesTheTwoDofModel) {
  FatObserver<TypeParam> observer;
  observer.configure(this->calibration_);
  for (const Operating& p : kOperatingPoints) {
    const TypeParam w_e = this->s(p.w_e_rad_s);
    const TypeParam w_l = this->s(p.w_l_rad_s);
    TypeParam w_e_dot{};
    TypeParam w_l_dot{};
    observer.predict_slipping(w_e, w_l, this->s(p.T_e_nm), this->s(p.T_cl_nm), p.gear, w_e_dot,
                              w_l_dot);
    double expected_w_e_dot = 0.0;
    double expected_w_l_dot = 0.0;
    this->model_.two_dof(to_double(w_e), to_double(w_l), p.T_e_nm, p.T_cl_nm,
                         this->model_.known_load_nm(to_double(w_l)), p.gear, expected_w_e_dot,
                         expected_w_l_dot);
    EXPECT_NEAR(to_double(w_e_dot), expected_w_e_dot, this->chain_tolerance(kModelTermScale))
        << "gear " << p.gear;
    EXPECT_NEAR(to_double(w_l_dot), expected_w_l_dot, this->chain_tolerance(kModelTermScale))
        << "gear " << p.gear;
  }
}

// After learning grade and bias, predict_slipping predicts the true car: the reported engine
// torque plus the bias, the known load plus the grade.
TYPED_TEST(FatObserverTest, PredictSlippingUsesTheLearntGradeAndBias) {
  const Truth truth{7.0, -15.0};
  Rig<TypeParam> rig(this->calibration_, truth, rpm(2500.0), kmh_to_w_l(this->model_, 45.0));
  Phase open{};
  open.topology = ObserverTopology::open;
  open.gear = 2;
  open.engine_nm = [](double) { return 5.0; };
  rig.run(open, 2.5);
  const double reported_T_e_nm = 110.0;
  const double T_cl_nm = 90.0;
  const double w_e = rig.w_e();
  const double w_l = rig.w_l();
  TypeParam w_e_dot{};
  TypeParam w_l_dot{};
  rig.observer().predict_slipping(this->s(w_e), this->s(w_l), this->s(reported_T_e_nm),
                                  this->s(T_cl_nm), 2, w_e_dot, w_l_dot);
  double true_w_e_dot = 0.0;
  double true_w_l_dot = 0.0;
  rig.model().two_dof(w_e, w_l, reported_T_e_nm + truth.engine_bias_nm, T_cl_nm,
                      rig.model().known_load_nm(w_l) + rig.true_grade_nm(), 2, true_w_e_dot,
                      true_w_l_dot);
  // What the estimates have left (~0.02 N m) times m11 / det M = 1.3 / (kg m^2); for scale,
  // the bias alone moves w_e' by 19 rad/s^2, the grade w_l' by 7.
  EXPECT_NEAR(to_double(w_e_dot), true_w_e_dot, 0.02);
  EXPECT_NEAR(to_double(w_l_dot), true_w_l_dot, 0.01);
}

// slip_dynamics: s' = w_e' - tau w_l' of M w' = b, linear in T_cl: its value without clutch
// torque and its sensitivity, which is negative (the clutch torque pulls the speeds together).
// The sensitivity is -(m11 - 2 (-m01) tau + m00 tau^2) / det M by hand; checked both ways.
TYPED_TEST(FatObserverTest, SlipDynamicsIsTheTwoDofSlipRateAndClutchTorqueReducesIt) {
  FatObserver<TypeParam> observer;
  observer.configure(this->calibration_);
  const Driveline& m = this->model_;
  for (const Operating& p : kOperatingPoints) {
    const TypeParam w_e = this->s(p.w_e_rad_s);
    const TypeParam w_l = this->s(p.w_l_rad_s);
    const auto dynamics = observer.slip_dynamics(w_e, w_l, this->s(p.T_e_nm), p.gear);
    const double load_nm = m.known_load_nm(to_double(w_l));
    const double tau = m.tau(p.gear);
    double e0 = 0.0, l0 = 0.0, e1 = 0.0, l1 = 0.0;
    m.two_dof(to_double(w_e), to_double(w_l), p.T_e_nm, 0.0, load_nm, p.gear, e0, l0);
    m.two_dof(to_double(w_e), to_double(w_l), p.T_e_nm, 100.0, load_nm, p.gear, e1, l1);
    const double rate_without_clutch = e0 - tau * l0;
    const double rate_per_nm = ((e1 - tau * l1) - rate_without_clutch) / 100.0;
    const Driveline::Matrix mm = m.matrix(p.gear);
    const double by_hand = -(mm.m11 - 2.0 * (-mm.m01) * tau + mm.m00 * tau * tau) /
                           (mm.m00 * mm.m11 - mm.m01 * mm.m01);
    ASSERT_NEAR(rate_per_nm, by_hand, 1e-9);  // the two derivations of the test agree
    EXPECT_NEAR(to_double(dynamics.rate_without_clutch_rad_s2), rate_without_clutch,
                this->chain_tolerance(kModelTermScale))
        << "gear " << p.gear;
    // From the matrix entries (~10 kg m^2) and 1 / det M.
    EXPECT_NEAR(to_double(dynamics.rate_per_nm), rate_per_nm, this->chain_tolerance(30.0))
        << "gear " << p.gear;
    EXPECT_LT(to_double(dynamics.rate_per_nm), 0.0) << "gear " << p.gear;
  }
}

// ---- valid, reset(), configure() ----------------------------------------------------------------

// valid is false while the estimates converge and true one second after the start, with the
// samples arriving from the start (four grade time constants: exp(-4) = 2 % of the initial
// error left).
TYPED_TEST(FatObserverTest, ValidBecomesTrueAfterConvergenceAndNotBefore) {
  const Truth truth{5.0, -12.0};
  Rig<TypeParam> rig(this->calibration_, truth, rpm(2000.0), kmh_to_w_l(this->model_, 60.0));
  Phase open{};
  open.topology = ObserverTopology::open;
  open.gear = 3;
  open.engine_nm = [](double) { return 4.0; };
  const double initial_error_nm = rig.true_grade_nm();
  double first_valid_s = -1.0;
  rig.run(open, 2.0, [&](const Sample<TypeParam>& sample) {
    const double error_nm = std::abs(to_double(sample.estimates.T_grade_nm) - sample.true_grade_nm);
    if (sample.estimates.valid && first_valid_s < 0.0) {
      first_valid_s = sample.t_s;
      EXPECT_LT(error_nm, 0.03 * initial_error_nm);
    }
    if (sample.t_s < 0.99) {
      EXPECT_FALSE(sample.estimates.valid) << sample.t_s;
    }
    if (sample.t_s > 1.015) {
      EXPECT_TRUE(sample.estimates.valid) << sample.t_s;
    }
  });
  EXPECT_NEAR(first_valid_s, 1.0, 0.015);
}

// `valid` counts the time of the estimates' updates, not the steps since start: when the
// output-speed samples begin late (the ABS module starts after the TCU; the TCU calls update()
// every step from its start), the observer used to report valid after its first update, with
// the grade estimate at 4 % of the way to its value.
TYPED_TEST(FatObserverTest, ValidWaitsForUpdatesNotForStepsWithoutSamples) {
  FatObserver<TypeParam> observer;
  observer.configure(this->calibration_);
  ObserverInputs<TypeParam> in{};
  in.w_e_rad_s = this->s(250.0);
  in.w_p_rad_s = this->s(250.0);
  in.w_l_rad_s = this->s(178.0);
  in.T_e_reported_nm = this->s(100.0);
  in.gear = 3;
  for (int step = 0; step < 1500; ++step)  // 1.5 s without an output-speed sample
    observer.update(in, ObserverTopology::locked);
  in.speeds_fresh = true;
  in.dt_since_sample_s = this->s(0.0);
  observer.update(in, ObserverTopology::locked);
  in.dt_since_sample_s = this->s(kSample_s);
  const auto& e = observer.update(in, ObserverTopology::locked);  // the first update
  EXPECT_FALSE(e.valid);
}

// reset() clears every estimate, valid and the last sample (the next sample only primes the
// difference quotient again); configure() does as much and takes the new calibration.
TYPED_TEST(FatObserverTest, ResetAndConfigureClearTheState) {
  const Truth truth{5.0, -12.0};
  for (const bool by_configure : {false, true}) {
    Rig<TypeParam> rig(this->calibration_, truth, rpm(2000.0), kmh_to_w_l(this->model_, 60.0));
    Phase open{};
    open.topology = ObserverTopology::open;
    open.gear = 3;
    open.engine_nm = [](double) { return 4.0; };
    rig.run(open, 1.5);
    ASSERT_TRUE(rig.observer().estimates().valid);
    ASSERT_GT(std::abs(to_double(rig.observer().estimates().T_grade_nm)), 10.0);
    if (by_configure) {
      Calibration<TypeParam> other = this->calibration_;
      other.has_planetary = false;
      rig.observer().configure(other);
    } else {
      rig.observer().reset();
    }
    const auto& e = rig.observer().estimates();
    EXPECT_EQ(to_double(e.w_f_rad_s), 0.0);
    EXPECT_EQ(to_double(e.E_f_j), 0.0);
    EXPECT_EQ(to_double(e.T_grade_nm), 0.0);
    EXPECT_EQ(to_double(e.T_l_nm), 0.0);
    EXPECT_EQ(to_double(e.grade_pct), 0.0);
    EXPECT_EQ(to_double(e.T_cl_nm), 0.0);
    EXPECT_EQ(to_double(e.dT_e_nm), 0.0);
    EXPECT_EQ(to_double(e.dT_cl_nm), 0.0);
    EXPECT_EQ(to_double(e.w_l_dot_rad_s2), 0.0);
    EXPECT_EQ(to_double(e.w_e_dot_rad_s2), 0.0);
    EXPECT_FALSE(e.valid);
    // A fresh sample 100 rad/s away from the last one before the reset: had the last sample
    // been kept, this would be a 10^4 rad/s^2 difference quotient.
    ObserverInputs<TypeParam> in = rig.last_inputs();
    in.w_e_rad_s = in.w_e_rad_s + this->s(100.0);
    in.w_l_rad_s = in.w_l_rad_s + this->s(100.0);
    in.speeds_fresh = true;
    in.dt_since_sample_s = this->s(kSample_s);
    rig.observer().update(in, ObserverTopology::open);
    EXPECT_EQ(to_double(e.w_e_dot_rad_s2), 0.0);
    EXPECT_EQ(to_double(e.T_grade_nm), 0.0);
    EXPECT_EQ(to_double(e.dT_e_nm), 0.0);
    if (by_configure) {
      EXPECT_EQ(to_double(e.w_f_rad_s), 0.0) << "the new calibration has no flywheel";
    } else {
      EXPECT_NE(to_double(e.w_f_rad_s), 0.0);
    }
    // valid again only after another second.
    for (int step = 0; step < 500; ++step) {
      in.speeds_fresh = step % kStepsPerSample == 0;
      rig.observer().update(in, ObserverTopology::open);
    }
    EXPECT_FALSE(e.valid);
  }
}

}  // namespace
}  // namespace flyshift::firmware
