// The shift sequencer on a test bench: a stub driveline model and ideal actuators (the
// sequencer's unit tests and the transition-table tests share it).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/sequencer.hpp"

namespace flyshift::firmware::test {

inline constexpr std::int64_t kMs = 1'000'000;

// A driveline the test chooses: the engine side an inertia J_e driven by T_e - T_cl, the
// vehicle side J_l driven by tau T_cl (no road load), so that every figure the sequencer
// computes from it can be checked by hand. NaN on request, for the sanitising paths.
template <typename Scalar>
class StubDriveline final : public DrivelineModel<Scalar> {
 public:
  void configure(const Calibration<Scalar>& c) { ratios_ = c.gear_ratios; }
  [[nodiscard]] Scalar gear_ratio(int gear) const override {
    return gear >= 1 && gear <= kGearCount ? ratios_[static_cast<std::size_t>(gear - 1)] : Scalar{};
  }
  void predict_slipping(Scalar /*w_e*/, Scalar /*w_l*/, Scalar T_e_nm, Scalar T_cl_nm, int gear,
                        Scalar& w_e_dot, Scalar& w_l_dot) const override {
    w_e_dot = (T_e_nm - T_cl_nm) / J_e;
    w_l_dot = (gear_ratio(gear) * T_cl_nm + planetary_share * T_e_nm) / J_l;
  }
  [[nodiscard]] SlipDynamics<Scalar> slip_dynamics(Scalar /*w_e*/, Scalar /*w_l*/, Scalar T_e_nm,
                                                   int gear) const override {
    if (nan_dynamics) return {nan(), nan()};
    const Scalar tau = gear_ratio(gear);
    return {T_e_nm / J_e, -(from_double<Scalar>(1.0) / J_e + tau * tau / J_l)};
  }
  [[nodiscard]] Scalar clutch_torque_estimate_nm() const override { return clutch_torque_nm; }

  static Scalar nan() {
    if constexpr (std::is_floating_point_v<Scalar>) {
      return std::numeric_limits<Scalar>::quiet_NaN();
    } else {
      return Scalar{};
    }
  }

  Scalar J_e = from_double<Scalar>(0.25);
  Scalar J_l = from_double<Scalar>(9.0);
  Scalar clutch_torque_nm = from_double<Scalar>(100.0);
  // The share of the engine torque that reaches the vehicle with the clutch open (the FAT's
  // planetary); 0: none, as in an AMT.
  Scalar planetary_share{};
  bool nan_dynamics = false;

 private:
  std::array<Scalar, kGearCount> ratios_{};
};

// The sequencer, its inputs and ideal actuators that answer one step later: the clutch
// reports what was commanded, the gear actuator reaches neutral or the gear it is told.
template <typename Scalar>
struct Rig {
  explicit Rig(ShiftStrategy strategy = ShiftStrategy::max_power) {
    c.strategy = strategy;
    configure();
  }
  void configure() {
    model.configure(c);
    sequencer.configure(c);
    in = {};
    in.engaged_gear = 1;
    in.target_gear = 1;
    set_engine_rpm(3000.0);
    synchronise(1);
    in.clutch_capacity_nm = c.clutch_hold_capacity_nm;
    in.T_driver_nm = from_double<Scalar>(100.0);
    in.T_e_nm = from_double<Scalar>(100.0);
    sequencer.resume(1, c.clutch_hold_capacity_nm, true);  // Drive in I, locked
  }
  static Scalar s(double value) { return from_double<Scalar>(value); }
  void set_engine_rpm(double rpm) { in.w_e_rad_s = s(rpm * kRadSPerRpm); }
  // The output speed at which the engine turns synchronously in `gear`.
  void synchronise(int gear) { in.w_l_rad_s = in.w_e_rad_s / model.gear_ratio(gear); }
  // The engine speed synchronous with the output in `gear`, plus `slip_rpm`.
  void engine_at_gear(int gear, double slip_rpm = 0.0) {
    in.w_e_rad_s = model.gear_ratio(gear) * in.w_l_rad_s + s(slip_rpm * kRadSPerRpm);
  }

  const SequencerOutputs<Scalar>& step(std::int64_t dt_ns = kMs) {
    now_ns += dt_ns;
    in.now_ns = now_ns;
    const SequencerOutputs<Scalar>& out = sequencer.step(in, model);
    record();
    if (echo_clutch) in.clutch_capacity_nm = out.clutch_capacity_nm;
    if (echo_gear) {
      if (out.gear_request == GearRequest::disengage && out.gear_target == 0) {
        in.engaged_gear = 0;
        in.neutral = true;
      } else if (out.gear_request == GearRequest::engage) {
        in.engaged_gear = out.gear_target;
        in.neutral = false;
      }
    }
    if (echo_acknowledgement)
      in.intervention_acknowledged = out.engine.mode != InterventionMode::none;
    return out;
  }
  // Steps until the phase is `phase`; the number of steps taken, or -1 after `max_steps`.
  int run_until(ShiftPhase phase, int max_steps = 5000, std::int64_t dt_ns = kMs) {
    for (int k = 1; k <= max_steps; ++k) {
      if (step(dt_ns).phase == phase) return k;
    }
    return -1;
  }
  // Every transition the machine took (also those of resume() and enter_safe_state(), once
  // the next step or record() has seen them); none may be missing from the table.
  void record() {
    const SequencerOutputs<Scalar>& out = sequencer.outputs();
    EXPECT_EQ(out.unlisted_transitions, 0U)
        << phase_name(out.last_transition.from) << " -> " << phase_name(out.last_transition.to)
        << " (" << cause_name(out.last_transition.cause) << ") is not in kShiftTransitions";
    if (out.transition_count != transitions_seen) {
      taken.push_back(out.last_transition);
      transitions_seen = out.transition_count;
    }
  }
  [[nodiscard]] bool took(ShiftPhase from, ShiftPhase to, TransitionCause cause) const {
    for (const ShiftTransition& t : taken) {
      if (t.from == from && t.to == to && t.cause == cause) return true;
    }
    return false;
  }
  [[nodiscard]] const SequencerOutputs<Scalar>& out() const { return sequencer.outputs(); }
  [[nodiscard]] ShiftPhase phase() const { return sequencer.outputs().phase; }
  [[nodiscard]] double capacity_nm() const { return to_double(out().clutch_capacity_nm); }

  // Up shift I -> II into the phase given, with ideal actuators.
  void upshift_into(ShiftPhase phase) {
    in.target_gear = 2;
    ASSERT_EQ(step().phase, ShiftPhase::clutch_release);
    if (phase == ShiftPhase::clutch_release) return;
    ASSERT_GT(run_until(ShiftPhase::neutral), 0);
    if (phase == ShiftPhase::neutral) return;
    ASSERT_GT(run_until(ShiftPhase::gear_engage), 0);
    if (phase == ShiftPhase::gear_engage) return;
    ASSERT_GT(run_until(phase), 0) << "never reached phase " << static_cast<int>(phase);
  }

  Calibration<Scalar> c{};
  StubDriveline<Scalar> model{};
  ShiftSequencer<Scalar> sequencer{};
  SequencerInputs<Scalar> in{};
  std::int64_t now_ns = 7'200 * 1'000 * kMs;  // two hours after power-up
  bool echo_clutch = true;
  bool echo_gear = true;
  bool echo_acknowledgement = true;
  std::vector<ShiftTransition> taken;
  std::uint32_t transitions_seen = 0;
};

}  // namespace flyshift::firmware::test
