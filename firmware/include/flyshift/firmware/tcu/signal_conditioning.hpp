// Signal conditioning: the received signals made into what the control laws need at the
// step's instant.
//  - Engine (5 ms) and output (10 ms) speeds come at different times: each is carried to the
//    step's time with the rate of its last two samples, so the kinematics (eq. 6) and the slip
//    see one instant. The rate is limited to what the driveline can do, and a sample is
//    carried at most two of its cycles (then the supervision reports the loss).
//  - The clutch capacity between the actuator's 5-ms reports: the commands sent, through the
//    actuator's slew limit and lag, plus the offset the last report showed.
//  - The observer's inputs and its topology (eqs. 11-27 per clutch state), and the inputs of
//    the speed plausibility check.
#pragma once

#include <cstdint>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/numeric.hpp"
#include "flyshift/firmware/observer.hpp"
#include "flyshift/firmware/speed_plausibility.hpp"
#include "flyshift/firmware/tcu/receive_stage.hpp"
#include "flyshift/firmware/vehicle_signals.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::firmware {

// The clutch command the encode stage last sent, as the actuator model follows it.
template <typename Scalar>
struct SentClutchCommand {
  Scalar capacity_nm{};    // the Position command's capacity (0 for Open)
  bool commanded = false;  // a Position or Open command has gone out (not Hold)
};

// A speed sample carried to a later instant with the rate of the last two samples.
template <typename Scalar>
struct SampledSpeed {
  Scalar value{};
  Scalar rate{};
  std::int64_t time_ns = 0;
  bool have = false;
  constexpr void sample(Scalar w, std::int64_t now_ns, Scalar rate_limit) {
    if (have && now_ns > time_ns) {
      rate = clamp_of((w - value) / seconds_from_ns<Scalar>(now_ns - time_ns), -rate_limit,
                      rate_limit);
    }
    value = w;
    time_ns = now_ns;
    have = true;
  }
  [[nodiscard]] constexpr Scalar at(std::int64_t now_ns) const {
    return value + rate * seconds_from_ns<Scalar>(now_ns - time_ns);
  }
  // At `now_ns` if the sample is at most `carry_ns` old, else `fallback` (the last value).
  [[nodiscard]] constexpr Scalar carried(std::int64_t now_ns, std::int64_t carry_ns,
                                         Scalar fallback) const {
    return have && now_ns - time_ns <= carry_ns ? at(now_ns) : fallback;
  }
};

template <typename Scalar>
struct ConditionedSignals {
  Scalar w_e_rad_s{};           // engine speed at the step's time
  Scalar w_l_rad_s{};           // output speed at the step's time
  Scalar clutch_capacity_nm{};  // the modelled capacity now (>= 0)
  Scalar clutch_model_nm{};     // the actuator model alone (clutch tracking compares it)
  bool clutch_report_fresh = false;
  ObserverInputs<Scalar> observer{};
  ObserverTopology topology = ObserverTopology::slipping;
};

// How long a speed sample is carried to the step's time: two cycles of its message.
inline constexpr std::int64_t kEngineSpeedCarryNs =
    2 * static_cast<std::int64_t>(can::ECU_EngineData::kCycleTime_ms) * hal::kNsPerMs;
inline constexpr std::int64_t kOutputSpeedCarryNs =
    2 * static_cast<std::int64_t>(can::SPD_OutputSpeed::kCycleTime_ms) * hal::kNsPerMs;

template <typename Scalar>
class SignalConditioning {
 public:
  const ConditionedSignals<Scalar>& run(std::int64_t now_ns, const VehicleSignals<Scalar>& s,
                                        const Reception& reception,
                                        const SentClutchCommand<Scalar>& sent,
                                        const Calibration<Scalar>& calibration) {
    ConditionedSignals<Scalar>& out = out_;
    const Scalar rate_limit = calibration.speed_rate_limit_rad_s2;
    if (reception.fresh(RxMessage::engine_data)) w_e_.sample(s.w_e_rad_s, now_ns, rate_limit);
    if (reception.fresh(RxMessage::output_speed)) w_l_.sample(s.w_l_rad_s, now_ns, rate_limit);
    // The actuator model, one step on with the last command sent.
    if (sent.commanded) {
      const Scalar dt = calibration.step_s;
      setpoint_nm_ =
          step_towards(setpoint_nm_, sent.capacity_nm, calibration.clutch_actuator_rate_nm_s * dt);
      model_nm_ +=
          (setpoint_nm_ - model_nm_) * dt / (calibration.clutch_actuator_time_constant_s + dt);
    } else {
      setpoint_nm_ = s.clutch_capacity_nm;
      model_nm_ = s.clutch_capacity_nm;
    }
    out.clutch_model_nm = model_nm_;
    out.clutch_report_fresh = reception.fresh(RxMessage::clutch_status);
    if (out.clutch_report_fresh) offset_nm_ = s.clutch_capacity_nm - model_nm_;
    out.clutch_capacity_nm = max_of(model_nm_ + offset_nm_, Scalar{});
    out.w_e_rad_s = w_e_.carried(now_ns, kEngineSpeedCarryNs, s.w_e_rad_s);
    out.w_l_rad_s = w_l_.carried(now_ns, kOutputSpeedCarryNs, s.w_l_rad_s);

    // The observer: the speeds as measured; a new output-speed sample drives its update.
    ObserverInputs<Scalar>& in = out.observer;
    in.w_e_rad_s = out.w_e_rad_s;
    in.w_p_rad_s = s.w_p_rad_s;
    in.w_l_rad_s = out.w_l_rad_s;
    in.T_e_reported_nm = s.T_e_nm;
    in.clutch_capacity_nm = out.clutch_capacity_nm;
    in.gear = s.engaged_gear;
    in.speeds_fresh = reception.fresh(RxMessage::output_speed) && s.output_speed_valid &&
                      reception.ok(RxMessage::engine_data) && s.engine_speed_valid;
    in.dt_since_sample_s = Scalar{};
    if (in.speeds_fresh) {
      const std::int64_t dt_ns = have_output_sample_ ? now_ns - last_output_sample_ns_ : 0;
      in.dt_since_sample_s = seconds_from_ns<Scalar>(dt_ns);
      last_output_sample_ns_ = now_ns;
      have_output_sample_ = true;
    }
    // Slip seen from 10 rpm: forty steps of the speed signals' resolution (0.25 rpm), and
    // small against the slip at which lock-up is allowed.
    const Scalar slip_seen = from_double<Scalar>(10.0) * from_double<Scalar>(kRadSPerRpm);
    if (s.engaged_gear == 0) {
      out.topology = ObserverTopology::neutral;
    } else if (s.clutch_capacity_nm < calibration.clutch_open_threshold_nm) {
      out.topology = ObserverTopology::open;
    } else if (abs_of(out.w_e_rad_s - s.w_p_rad_s) < slip_seen) {
      out.topology = ObserverTopology::locked;
    } else {
      out.topology = ObserverTopology::slipping;
    }
    return out;
  }

  [[nodiscard]] const ConditionedSignals<Scalar>& conditioned() const { return out_; }

 private:
  ConditionedSignals<Scalar> out_{};
  SampledSpeed<Scalar> w_e_{};
  SampledSpeed<Scalar> w_l_{};
  Scalar setpoint_nm_{};
  Scalar model_nm_{};
  Scalar offset_nm_{};
  std::int64_t last_output_sample_ns_ = 0;
  bool have_output_sample_ = false;
};

// The speed plausibility check's inputs (speed_plausibility.hpp): the engine speed at the
// step's time, the others as received, each with its validity; `w_f_kinematic_rad_s` is the
// observer's flywheel speed from the kinematics (alpha_p w_e - alpha_s w_l, eq. 6).
template <typename Scalar>
[[nodiscard]] constexpr SpeedPlausibilityInputs<Scalar> speed_plausibility_inputs(
    const VehicleSignals<Scalar>& s, const Reception& reception,
    const ConditionedSignals<Scalar>& conditioned, Scalar w_f_kinematic_rad_s) {
  SpeedPlausibilityInputs<Scalar> speeds{};
  speeds.w_e_rad_s = conditioned.w_e_rad_s;
  speeds.w_p_rad_s = s.w_p_rad_s;
  speeds.w_l_rad_s = s.w_l_rad_s;
  speeds.w_f_measured_rad_s = s.w_f_measured_rad_s;
  speeds.w_f_kinematic_rad_s = w_f_kinematic_rad_s;
  speeds.engaged_gear = s.engaged_gear;
  speeds.engine_valid = reception.ok(RxMessage::engine_data) && s.engine_speed_valid;
  speeds.primary_valid = reception.ok(RxMessage::primary_speed) && s.primary_speed_valid;
  speeds.output_valid = reception.ok(RxMessage::output_speed) && s.output_speed_valid;
  speeds.flywheel_valid = reception.ok(RxMessage::flywheel_speed) && s.flywheel_speed_valid;
  return speeds;
}

}  // namespace flyshift::firmware
