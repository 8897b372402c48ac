#include "flyshift/firmware/tcu.hpp"

#include <cmath>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::firmware {

namespace {

namespace can = flyshift::can;

// The firmware's enums are sent as the contract's values (TCU_Status): each cast below is
// checked here, so the DBC and the code cannot drift apart.
template <typename Ours, typename Contract>
constexpr bool same_value(Ours ours, Contract contract) {
  return static_cast<unsigned>(ours) == static_cast<unsigned>(contract);
}
using PhaseValue = can::TCU_Status::ShiftPhaseValue;
static_assert(same_value(ShiftPhase::drive, PhaseValue::Drive));
static_assert(same_value(ShiftPhase::clutch_release, PhaseValue::ClutchRelease));
static_assert(same_value(ShiftPhase::neutral, PhaseValue::Neutral));
static_assert(same_value(ShiftPhase::gear_engage, PhaseValue::GearEngage));
static_assert(same_value(ShiftPhase::ratio_change, PhaseValue::RatioChange));
static_assert(same_value(ShiftPhase::clutch_engage, PhaseValue::ClutchEngage));
static_assert(same_value(ShiftPhase::torque_restore, PhaseValue::TorqueRestore));
static_assert(same_value(ShiftPhase::abort, PhaseValue::Abort));
static_assert(same_value(ShiftPhase::safe_state, PhaseValue::SafeState));
using StrategyValue = can::TCU_Status::ShiftStrategyValue;
static_assert(same_value(ShiftStrategy::max_power, StrategyValue::MaxPower));
static_assert(same_value(ShiftStrategy::min_slip, StrategyValue::MinSlip));
static_assert(same_value(ShiftStrategy::comfort, StrategyValue::Comfort));
static_assert(same_value(ShiftStrategy::amt_baseline, StrategyValue::AmtBaseline));
using DirectionValue = can::TCU_Status::ShiftDirectionValue;
static_assert(same_value(ShiftDirection::none, DirectionValue::None));
static_assert(same_value(ShiftDirection::up, DirectionValue::Upshift));
static_assert(same_value(ShiftDirection::down, DirectionValue::Downshift));

using hal::kNsPerMs;

// Phase offsets of the TX schedule (ms), so the messages do not all leave in one step.
constexpr std::array<std::int64_t, kTxMessageCount> kTxOffsetMs = {0, 1, 2, 3, 4, 6, 8};
constexpr std::array<std::uint32_t, kTxMessageCount> kTxIds = {
    can::TCU_ClutchCommand::kFrameId, can::TCU_GearCommand::kFrameId,
    can::TCU_EngineRequest::kFrameId, can::TCU_Status::kFrameId,
    can::TCU_Estimates1::kFrameId,    can::TCU_Estimates2::kFrameId,
    can::TCU_Faults::kFrameId,
};
constexpr std::array<std::uint32_t, kTxMessageCount> kTxCycleMs = {
    can::TCU_ClutchCommand::kCycleTime_ms, can::TCU_GearCommand::kCycleTime_ms,
    can::TCU_EngineRequest::kCycleTime_ms, can::TCU_Status::kCycleTime_ms,
    can::TCU_Estimates1::kCycleTime_ms,    can::TCU_Estimates2::kCycleTime_ms,
    can::TCU_Faults::kCycleTime_ms,
};
constexpr std::array<std::uint32_t, kRxMessageCount> kRxCycleMs = {
    can::ECU_EngineData::kCycleTime_ms,    can::ECU_EngineStatus::kCycleTime_ms,
    can::CLU_ClutchStatus::kCycleTime_ms,  can::GEA_GearStatus::kCycleTime_ms,
    can::SPD_PrimarySpeed::kCycleTime_ms,  can::SPD_OutputSpeed::kCycleTime_ms,
    can::SPD_FlywheelSpeed::kCycleTime_ms, can::DRV_DriverControls::kCycleTime_ms,
};

// A step late or early by more than half a period is reported (StepTiming) for this long
// after: long enough to be seen on TCU_Faults (100 ms), not a fault of the car.
constexpr std::int64_t kStepTimingReportNs = 1'000 * kNsPerMs;

// How long a speed sample is carried to the step's time: two cycles of its message.
constexpr std::int64_t kEngineSpeedCarryNs =
    2 * static_cast<std::int64_t>(can::ECU_EngineData::kCycleTime_ms) * kNsPerMs;
constexpr std::int64_t kOutputSpeedCarryNs =
    2 * static_cast<std::int64_t>(can::SPD_OutputSpeed::kCycleTime_ms) * kNsPerMs;

template <typename Scalar>
constexpr Scalar rpm_to_rad_s(Scalar rpm) {
  return rpm * from_double<Scalar>(kRadSPerRpm);
}
template <typename Scalar>
constexpr Scalar rad_s_to_rpm(Scalar w) {
  return w / from_double<Scalar>(kRadSPerRpm);
}

// Every value leaves the step finite: NaN (float only) becomes zero.
template <typename Scalar>
constexpr Scalar finite_or_zero(Scalar value) {
  if constexpr (std::is_floating_point_v<Scalar>) {
    const Scalar huge = std::numeric_limits<Scalar>::max();
    if (!(value >= -huge && value <= huge)) return Scalar{};
  }
  return value;
}

bool quality_usable(unsigned quality) {
  return quality <= 1U;
}  // Valid or Degraded

}  // namespace

template <typename Scalar>
CalibrationCheck Tcu<Scalar>::configure(const Calibration<Scalar>& calibration) {
  const CalibrationCheck check = validate(calibration);
  calibration_valid_ = check.ok();
  calibration_ = calibration_valid_ ? calibration : Calibration<Scalar>{};
  period_ns_ = static_cast<std::int64_t>(std::llround(to_double(calibration_.step_s) * 1e9));
  // Init ends once every message the car has was received: a car without the planetary has no
  // flywheel speed sensor, and used to wait in Init for ever.
  required_rx_bits_ = (1U << kRxMessageCount) - 1U;
  if (!calibration_.has_planetary) {
    required_rx_bits_ &= ~(1U << static_cast<unsigned>(RxMessage::flywheel_speed));
  }
  // A restart in full: every unit from its configure (the receive supervisors at the first
  // step, with their cycle times), the rest by one assignment.
  observer_.configure(calibration_);
  scheduler_.configure(calibration_);
  sequencer_.configure(calibration_);
  speed_plausibility_.configure(calibration_);
  clutch_tracking_.configure(calibration_);
  bus_state_ = hal::BusStateTracker{};
  diag_ = TcuDiagnostics<Scalar>{};
  diag_.calibration = check;
  run_ = Run{};
  if (!calibration_valid_) sequencer_.enter_safe_state();
  return check;
}

template <typename Scalar>
void Tcu<Scalar>::start(std::int64_t now_ns) {
  for (std::size_t k = 0; k < kRxMessageCount; ++k) {
    rx_[k].configure(kRxCycleMs[k], true);
    rx_[k].reset(now_ns);
  }
  for (std::size_t k = 0; k < kTxMessageCount; ++k) {
    run_.next_tx_ns[k] = now_ns + kTxOffsetMs[k] * kNsPerMs;
    run_.tx_counter[k] = 0;
  }
  run_.last_now_ns = now_ns;
  run_.have_output_sample = false;
  run_.started = true;
}

template <typename Scalar>
template <typename Message>
void Tcu<Scalar>::accept(const hal::CanFrame& frame, std::int64_t now_ns, RxMessage which) {
  typename Message::template Physical<Scalar> m{};
  // A value outside its DBC range in an intact frame: the sender is alive but its data is
  // not usable; the frame is refused like a corrupted one (the timeout then reacts).
  const bool in_range =
      frame.length == Message::kLengthBytes && Message::unpack(frame.payload(), m).ok();
  if (rx(which).template check<Message>(frame, now_ns, in_range) != RxVerdict::accepted) return;
  VehicleSignals<Scalar>& s = run_.signals;
  if constexpr (std::is_same_v<Message, can::ECU_EngineData>) {
    s.engine_running = m.EngineRunning;
    s.engine_speed_valid = m.EngineSpeedValid;
    s.engine_torque_valid = m.EngineTorqueValid;
    s.w_e_rad_s = rpm_to_rad_s(m.EngineSpeed_rpm);
    s.T_e_nm = m.EngineTorqueActual_Nm;
    s.T_driver_nm = m.EngineTorqueDriverDemand_Nm;
  } else if constexpr (std::is_same_v<Message, can::ECU_EngineStatus>) {
    s.intervention_active = m.TorqueInterventionActive;
    s.engine_fault_state = static_cast<std::uint8_t>(m.EngineFaultState);
    s.pedal = clamp_of(m.AcceleratorPedal_pct / from_double<Scalar>(100.0), Scalar{},
                       from_double<Scalar>(1.0));
    s.T_e_max_nm = m.EngineTorqueMaxAvailable_Nm;
  } else if constexpr (std::is_same_v<Message, can::CLU_ClutchStatus>) {
    s.clutch_capacity_nm = m.ClutchCapacityMeasured_Nm;
    s.clutch_position_pct = m.ClutchPosition_pct;
    s.clutch_fault = m.ClutchFaultActive;
  } else if constexpr (std::is_same_v<Message, can::GEA_GearStatus>) {
    const auto gear = static_cast<int>(m.GearEngaged);
    s.gear_report_valid = gear >= 0 && gear <= kGearCount && !(gear != 0 && m.GearNeutral);
    // An invalid report (two positions at once, no gear the box has) changes nothing: the
    // last valid gear stands while the monitor reacts (LimpHome holds it).
    if (s.gear_report_valid) s.engaged_gear = gear;
    s.gear_neutral = m.GearNeutral;
    s.gear_synchronising = m.GearSynchronising;
    s.gear_fault = m.GearFaultActive;
  } else if constexpr (std::is_same_v<Message, can::SPD_PrimarySpeed>) {
    s.primary_speed_valid = quality_usable(static_cast<unsigned>(m.PrimarySpeedQuality));
    s.w_p_rad_s = rpm_to_rad_s(m.PrimaryShaftSpeed_rpm);
  } else if constexpr (std::is_same_v<Message, can::SPD_OutputSpeed>) {
    s.output_speed_valid = quality_usable(static_cast<unsigned>(m.OutputSpeedQuality));
    s.w_l_rad_s = rpm_to_rad_s(m.OutputShaftSpeed_rpm);
  } else if constexpr (std::is_same_v<Message, can::SPD_FlywheelSpeed>) {
    s.flywheel_speed_valid = quality_usable(static_cast<unsigned>(m.FlywheelSpeedQuality));
    s.w_f_measured_rad_s = rpm_to_rad_s(m.FlywheelSpeed_rpm);
  } else if constexpr (std::is_same_v<Message, can::DRV_DriverControls>) {
    const auto selector = static_cast<unsigned>(m.SelectorPosition);
    s.selector = selector <= 4U ? static_cast<Selector>(selector) : Selector::unknown;
    s.kickdown = m.KickdownSwitch;
    s.paddle_up = m.PaddleUp;
    s.paddle_down = m.PaddleDown;
    s.brake_switch = m.BrakePedalSwitch;
    s.brake_bar = m.BrakePressure_bar;
  }
}

template <typename Scalar>
void Tcu<Scalar>::receive(const hal::CanFrame& frame, std::int64_t now_ns) {
  if (frame.is_error()) {
    bus_state_.apply(frame);  // the controller's own report: warning, passive, bus-off
    return;
  }
  if (frame.is_extended()) {
    ++diag_.foreign_frames;
    return;
  }
  switch (frame.id) {
    case can::ECU_EngineData::kFrameId:
      accept<can::ECU_EngineData>(frame, now_ns, RxMessage::engine_data);
      break;
    case can::ECU_EngineStatus::kFrameId:
      accept<can::ECU_EngineStatus>(frame, now_ns, RxMessage::engine_status);
      break;
    case can::CLU_ClutchStatus::kFrameId:
      accept<can::CLU_ClutchStatus>(frame, now_ns, RxMessage::clutch_status);
      break;
    case can::GEA_GearStatus::kFrameId:
      accept<can::GEA_GearStatus>(frame, now_ns, RxMessage::gear_status);
      break;
    case can::SPD_PrimarySpeed::kFrameId:
      accept<can::SPD_PrimarySpeed>(frame, now_ns, RxMessage::primary_speed);
      break;
    case can::SPD_OutputSpeed::kFrameId:
      accept<can::SPD_OutputSpeed>(frame, now_ns, RxMessage::output_speed);
      break;
    case can::SPD_FlywheelSpeed::kFrameId:
      accept<can::SPD_FlywheelSpeed>(frame, now_ns, RxMessage::flywheel_speed);
      break;
    case can::DRV_DriverControls::kFrameId:
      accept<can::DRV_DriverControls>(frame, now_ns, RxMessage::driver_controls);
      break;
    default:
      ++diag_.foreign_frames;  // our own TX echoed, other nodes, a babbler: not ours to read
      break;
  }
}

template <typename Scalar>
std::size_t Tcu<Scalar>::step(std::int64_t now_ns, std::span<const hal::CanFrame> received,
                              std::span<hal::CanFrame> to_send) {
  if (!run_.started) start(now_ns);
  // The time step is checked: a step late or early by more than half a period is counted
  // (the control laws use the calibrated period; the timeouts use the real time).
  if (diag_.steps > 0) {
    const std::int64_t spacing = now_ns - run_.last_now_ns;
    if (spacing < period_ns_ / 2 || spacing > period_ns_ + period_ns_ / 2) {
      ++diag_.timing_faults;
      run_.timing_fault_until_ns = now_ns + kStepTimingReportNs;
    }
  }
  if (now_ns < run_.last_now_ns) now_ns = run_.last_now_ns;  // time never runs backwards in here
  run_.last_now_ns = now_ns;
  ++diag_.steps;

  for (RxSupervisor& supervisor : rx_)
    supervisor.begin_step();
  for (const hal::CanFrame& frame : received)
    receive(frame, now_ns);
  std::uint32_t ok_bits = 0;
  std::uint32_t received_bits = 0;
  for (std::size_t k = 0; k < kRxMessageCount; ++k) {
    RxSupervisor& supervisor = rx_[k];
    supervisor.end_step(now_ns);
    if (supervisor.ok()) ok_bits |= 1U << k;
    if (supervisor.received_once()) received_bits |= 1U << k;
  }
  run_.rx_ok_bits = ok_bits;
  run_.all_received_once = (received_bits & required_rx_bits_) == required_rx_bits_;
  condition(now_ns);
  control();
  return transmit(now_ns, to_send);
}

template <typename Scalar>
void Tcu<Scalar>::condition(std::int64_t now_ns) {
  VehicleSignals<Scalar>& s = run_.signals;
  const Scalar rate_limit = calibration_.speed_rate_limit_rad_s2;
  if (rx(RxMessage::engine_data).fresh()) run_.w_e_sampled.sample(s.w_e_rad_s, now_ns, rate_limit);
  if (rx(RxMessage::output_speed).fresh()) run_.w_l_sampled.sample(s.w_l_rad_s, now_ns, rate_limit);
  // The actuator model, one step on with the last command sent.
  if (run_.capacity_commanded) {
    const Scalar dt = calibration_.step_s;
    run_.actuator_setpoint_nm = step_towards(run_.actuator_setpoint_nm, run_.sent_capacity_nm,
                                             calibration_.clutch_actuator_rate_nm_s * dt);
    run_.actuator_model_nm += (run_.actuator_setpoint_nm - run_.actuator_model_nm) * dt /
                              (calibration_.clutch_actuator_time_constant_s + dt);
  } else {
    run_.actuator_setpoint_nm = s.clutch_capacity_nm;
    run_.actuator_model_nm = s.clutch_capacity_nm;
  }
  if (rx(RxMessage::clutch_status).fresh()) {
    clutch_tracking_.report(now_ns, s.clutch_capacity_nm, run_.actuator_model_nm,
                            run_.capacity_commanded);
    run_.actuator_offset_nm = s.clutch_capacity_nm - run_.actuator_model_nm;
  }
  run_.capacity_now = max_of(run_.actuator_model_nm + run_.actuator_offset_nm, Scalar{});
  // Carried forward at most two of the message's cycles; beyond that the supervision reports
  // the loss.
  run_.w_e_now = run_.w_e_sampled.have && now_ns - run_.w_e_sampled.time_ns <= kEngineSpeedCarryNs
                     ? run_.w_e_sampled.at(now_ns)
                     : s.w_e_rad_s;
  run_.w_l_now = run_.w_l_sampled.have && now_ns - run_.w_l_sampled.time_ns <= kOutputSpeedCarryNs
                     ? run_.w_l_sampled.at(now_ns)
                     : s.w_l_rad_s;
  // Observer: the speeds as measured; a new output-speed sample drives its update.
  ObserverInputs<Scalar> in{};
  in.w_e_rad_s = run_.w_e_now;
  in.w_p_rad_s = s.w_p_rad_s;
  in.w_l_rad_s = run_.w_l_now;
  in.T_e_reported_nm = s.T_e_nm;
  in.clutch_capacity_nm = run_.capacity_now;
  in.gear = s.engaged_gear;
  in.speeds_fresh = rx(RxMessage::output_speed).fresh() && s.output_speed_valid &&
                    rx_ok(RxMessage::engine_data) && s.engine_speed_valid;
  if (in.speeds_fresh) {
    const std::int64_t dt_ns = run_.have_output_sample ? now_ns - run_.last_output_sample_ns : 0;
    in.dt_since_sample_s = seconds_from_ns<Scalar>(dt_ns);
    run_.last_output_sample_ns = now_ns;
    run_.have_output_sample = true;
  }
  ObserverTopology topology = ObserverTopology::slipping;
  // Slip seen from 10 rpm: forty steps of the speed signals' resolution (0.25 rpm), and small
  // against the slip at which lock-up is allowed.
  const Scalar slip_seen = rpm_to_rad_s(from_double<Scalar>(10.0));
  if (s.engaged_gear == 0) {
    topology = ObserverTopology::neutral;
  } else if (s.clutch_capacity_nm < calibration_.clutch_open_threshold_nm) {
    topology = ObserverTopology::open;
  } else if (abs_of(run_.w_e_now - s.w_p_rad_s) < slip_seen) {
    topology = ObserverTopology::locked;
  }
  observer_.update(in, topology);

  // Plausibility of the speeds against each other (speed_plausibility.hpp).
  SpeedPlausibilityInputs<Scalar> speeds{};
  speeds.w_e_rad_s = run_.w_e_now;
  speeds.w_p_rad_s = s.w_p_rad_s;
  speeds.w_l_rad_s = s.w_l_rad_s;
  speeds.w_f_measured_rad_s = s.w_f_measured_rad_s;
  speeds.w_f_kinematic_rad_s = observer_.estimates().w_f_rad_s;
  speeds.engaged_gear = s.engaged_gear;
  speeds.engine_valid = rx_ok(RxMessage::engine_data) && s.engine_speed_valid;
  speeds.primary_valid = rx_ok(RxMessage::primary_speed) && s.primary_speed_valid;
  speeds.output_valid = rx_ok(RxMessage::output_speed) && s.output_speed_valid;
  speeds.flywheel_valid = rx_ok(RxMessage::flywheel_speed) && s.flywheel_speed_valid;
  static_cast<void>(speed_plausibility_.update(speeds));
}

template <typename Scalar>
void Tcu<Scalar>::control() {
  const VehicleSignals<Scalar>& s = run_.signals;
  MonitorInputs monitor{};
  monitor.calibration_valid = calibration_valid_;
  monitor.sequencer_safe_state = sequencer_.in_safe_state();
  monitor.shift_aborted = sequencer_.outputs().last_abort != AbortCause::none;
  monitor.all_received_once = run_.all_received_once;
  // Bus-off: the controller neither sends nor receives; every message counts as lost at
  // once (not only after its timeout), until the controller reports its restart.
  const bool bus_off = bus_state_.state() == hal::BusState::kBusOff;
  const std::uint32_t usable_bits = bus_off ? 0U : run_.rx_ok_bits;
  const auto usable = [usable_bits](RxMessage which) {
    return (usable_bits & (1U << static_cast<unsigned>(which))) != 0U;
  };
  const SpeedPlausibilityVerdict& speeds = speed_plausibility_.verdict();
  monitor.engine_data_ok = usable(RxMessage::engine_data) && s.engine_speed_valid;
  monitor.engine_status_ok = usable(RxMessage::engine_status);
  monitor.engine_degraded = s.engine_fault_state >= 2U && s.engine_fault_state != 7U;
  monitor.clutch_status_ok = usable(RxMessage::clutch_status);
  monitor.gear_status_ok = usable(RxMessage::gear_status) && s.gear_report_valid;
  monitor.output_speed_ok = usable(RxMessage::output_speed) && s.output_speed_valid;
  monitor.primary_speed_ok = usable(RxMessage::primary_speed) && s.primary_speed_valid;
  monitor.flywheel_speed_ok =
      !calibration_.has_planetary || (usable(RxMessage::flywheel_speed) && s.flywheel_speed_valid);
  monitor.speeds_plausible =
      !speeds.primary_implausible && !speeds.flywheel_implausible && !speeds.unattributed;
  monitor.output_speed_plausible = !speeds.output_implausible;
  monitor.driver_controls_ok = usable(RxMessage::driver_controls);
  // A gear that was not left (neutral timeout) or not reached (engage timeout) with the
  // clutch open: the gear actuator does not do what it is told.
  const AbortCause abort = sequencer_.outputs().last_abort;
  if (abort == AbortCause::neutral_timeout || abort == AbortCause::gear_engage_timeout) {
    run_.gear_actuator_timeout = true;
  }
  monitor.clutch_fault = s.clutch_fault || clutch_tracking_.faulty();
  monitor.gear_fault = s.gear_fault || run_.gear_actuator_timeout;
  monitor.gear_engage_timeout = run_.gear_actuator_timeout;
  monitor.observer_fault = observer_.estimates().diverged;
  monitor.step_timing_fault = run_.last_now_ns < run_.timing_fault_until_ns;
  monitor.ecu_e2e_errors = !rx_ok(RxMessage::engine_data) &&
                           rx(RxMessage::engine_data).recent_e2e_error(run_.last_now_ns);
  // The selector: an undefined value, or Park or Reverse at speed, is not obeyed; the last
  // plausible selector stays.
  const Scalar v_kmh = s.w_l_rad_s * calibration_.wheel_radius_m / calibration_.final_drive_ratio *
                       from_double<Scalar>(3.6);
  const bool parking_or_reversing = s.selector == Selector::park || s.selector == Selector::reverse;
  monitor.selector_plausible =
      !monitor.driver_controls_ok ||
      (s.selector != Selector::unknown &&
       !(parking_or_reversing && calibration_.selector_plausible_kmh < abs_of(v_kmh)));
  const MonitorOutputs verdict = evaluate_safety(monitor);
  const OperatingMode mode = verdict.mode;

  if (monitor.driver_controls_ok && monitor.selector_plausible) run_.selector = s.selector;
  const Selector selector = run_.selector;
  const bool drive_selected = selector == Selector::drive || selector == Selector::manual;

  SchedulerInputs<Scalar> sched{};
  sched.gear = s.engaged_gear;
  sched.v_kmh = v_kmh;
  sched.pedal = s.pedal;
  sched.engine_rpm = rad_s_to_rpm(s.w_e_rad_s);
  sched.grade_pct = observer_.estimates().grade_pct;
  sched.brake_bar = s.brake_bar;
  sched.time_since_last_shift_s = sequencer_.time_since_last_shift_s();
  sched.manual = selector == Selector::manual;
  sched.paddle_up = s.paddle_up && !run_.paddle_up_before;
  sched.paddle_down = s.paddle_down && !run_.paddle_down_before;
  run_.paddle_up_before = s.paddle_up;
  run_.paddle_down_before = s.paddle_down;
  sched.kickdown = s.kickdown;
  const bool mode_allows_shifts = mode == OperatingMode::normal || mode == OperatingMode::degraded;
  sched.shifts_allowed = mode_allows_shifts && monitor.driver_controls_ok;
  const int target = scheduler_.target(sched);

  if (mode == OperatingMode::safe_state) {
    sequencer_.enter_safe_state();
  } else if (mode != OperatingMode::init) {
    if (!run_.resumed) {
      // Out of Init (power-up, reset): take over the car as the actuators report it.
      const int gear = s.engaged_gear;
      const Scalar slip =
          gear >= 1 ? abs_of(run_.w_e_now - observer_.gear_ratio(gear) * run_.w_l_now) : Scalar{};
      const bool locked = gear >= 1 && slip < rpm_to_rad_s(calibration_.lockup_slip_rpm) &&
                          calibration_.clutch_open_threshold_nm < s.clutch_capacity_nm;
      sequencer_.resume(gear, s.clutch_capacity_nm, locked);
      run_.resumed = true;
    }
    SequencerInputs<Scalar> seq{};
    seq.now_ns = run_.last_now_ns;
    seq.target_gear = target;
    seq.engaged_gear = s.engaged_gear;
    seq.neutral = s.gear_neutral;
    seq.w_e_rad_s = run_.w_e_now;
    seq.w_l_rad_s = run_.w_l_now;
    seq.clutch_capacity_nm = s.clutch_capacity_nm;
    seq.T_driver_nm = s.T_driver_nm;
    seq.T_e_nm = s.T_e_nm;
    seq.intervention_acknowledged = s.intervention_active;
    seq.engine_available = monitor.engine_status_ok && !monitor.engine_degraded;
    seq.allow_shift = mode_allows_shifts;
    // Feedback usable: everything LimpHome stands for but a gear actuator that timed out
    // (then the abort recovers: the clutch closes on the gear the box has).
    seq.feedback_ok = mode != OperatingMode::limp_home ||
                      (monitor.engine_data_ok && monitor.clutch_status_ok &&
                       monitor.gear_status_ok && monitor.output_speed_ok &&
                       monitor.output_speed_plausible && !monitor.clutch_fault && !s.gear_fault);
    seq.drive_selected = drive_selected;
    const Scalar held_capacity = sequencer_.outputs().clutch_capacity_nm;
    const bool was_in_drive = sequencer_.outputs().phase == ShiftPhase::drive;
    sequencer_.step(seq, observer_);
    // LimpHome in Drive: hold the clutch command it had when LimpHome began (the launch logic
    // needs feedback). Latched then: re-reading the sequencer's output every step, as the
    // sequencer keeps running, made the clutch follow the launch logic a step late.
    if (mode == OperatingMode::limp_home && was_in_drive) {
      if (!run_.limp_hold) run_.limp_capacity_nm = held_capacity;
      run_.limp_hold = true;
    } else {
      run_.limp_hold = false;
      run_.limp_capacity_nm = sequencer_.outputs().clutch_capacity_nm;
    }
  }
  // The step's verdicts; the state the TCU keeps anyway is copied by diagnostics().
  diag_.mode = mode;
  diag_.faults = verdict.faults;
  diag_.selector_plausible = monitor.selector_plausible;
  diag_.scheduler_target = target;
}

template <typename Scalar>
const TcuDiagnostics<Scalar>& Tcu<Scalar>::diagnostics() const {
  // Before the first step (after configure) the diagnostics are the defaults configure set.
  if (diag_.steps == 0) return diag_;
  // Nothing below changes after control() in a step, so this is what a copy at the end of
  // control() gave.
  diag_.bus_state = bus_state_.state();
  diag_.bus_off_events = static_cast<std::uint32_t>(bus_state_.bus_off_events());
  diag_.speed_plausibility = speed_plausibility_.verdict();
  diag_.clutch_tracking_fault = clutch_tracking_.faulty();
  diag_.gear_actuator_timeout = run_.gear_actuator_timeout;
  diag_.signals = run_.signals;
  diag_.estimates = observer_.estimates();
  diag_.sequencer = sequencer_.outputs();
  diag_.clutch_position_target_pct = run_.clutch_position_pct;
  for (std::size_t k = 0; k < kRxMessageCount; ++k) {
    diag_.rx[k] = rx_[k].counters();
    diag_.rx_ok[k] = rx_[k].ok();
  }
  return diag_;
}

template <typename Scalar>
template <typename Message>
bool Tcu<Scalar>::emit(typename Message::template Physical<Scalar> physical, TxMessage which,
                       std::span<hal::CanFrame> to_send, std::size_t& written) {
  const auto index = static_cast<std::size_t>(which);
  if (Message::kFrameId != kTxIds[index]) {
    ++diag_.tx_refused;  // only the whitelist leaves the TCU
    return false;
  }
  if (written >= to_send.size()) {
    ++diag_.tx_overflows;
    return false;
  }
  hal::CanFrame& frame = to_send[written];
  // Every member is written but the data bytes beyond the payload, which are no part of the
  // frame (CanFrame::same_content) and stay as the caller's buffer had them: clearing the
  // whole frame first cost a Cortex-M4F a memset, some 140 instructions a frame. pack writes
  // every payload byte.
  frame.timestamp_ns = run_.last_now_ns;
  frame.id = Message::kFrameId;
  frame.flags = 0;
  frame.length = static_cast<std::uint8_t>(Message::kLengthBytes);
  // Saturation of an out-of-range value is the documented policy (codec_support.hpp).
  static_cast<void>(Message::pack(physical, frame.payload()));
  if constexpr (requires { Message::kE2eDataId; }) {
    static_cast<void>(Message::e2e_protect(frame.payload(), run_.tx_counter[index]));
    run_.tx_counter[index] = can::next_alive_counter(run_.tx_counter[index]);
  }
  ++written;
  return true;
}

template <typename Scalar>
std::size_t Tcu<Scalar>::transmit(std::int64_t now_ns, std::span<hal::CanFrame> to_send) {
  std::array<bool, kTxMessageCount> due{};
  for (std::size_t k = 0; k < kTxMessageCount; ++k) {
    if (now_ns < run_.next_tx_ns[k]) continue;
    due[k] = true;
    const std::int64_t cycle_ns = static_cast<std::int64_t>(kTxCycleMs[k]) * kNsPerMs;
    run_.next_tx_ns[k] += cycle_ns;
    if (run_.next_tx_ns[k] <= now_ns)
      run_.next_tx_ns[k] = now_ns + cycle_ns;  // fell behind: no burst
  }
  const SequencerOutputs<Scalar>& q = sequencer_.outputs();
  const ObserverEstimates<Scalar>& e = observer_.estimates();
  const OperatingMode mode = diag_.mode;
  const bool active = mode != OperatingMode::init && mode != OperatingMode::safe_state;
  const Scalar capacity = active ? finite_or_zero(run_.limp_capacity_nm) : Scalar{};
  run_.clutch_position_pct = interpolate(calibration_.clutch_curve_capacity_nm,
                                         calibration_.clutch_curve_position_pct, capacity);
  std::size_t written = 0;

  if (due[static_cast<std::size_t>(TxMessage::clutch_command)]) {
    can::TCU_ClutchCommand::Physical<Scalar> m{};
    using ModeValue = can::TCU_ClutchCommand::ClutchControlModeValue;
    if (mode == OperatingMode::init) {
      m.ClutchControlMode = ModeValue::Hold;  // the car's state is not known yet
    } else if (!active || !(Scalar{} < capacity)) {
      m.ClutchControlMode = ModeValue::Open;
    } else {
      m.ClutchControlMode = ModeValue::Position;
    }
    m.ClutchCapacityTarget_Nm = capacity;
    m.ClutchPositionTarget_pct = run_.clutch_position_pct;
    run_.capacity_commanded = m.ClutchControlMode != ModeValue::Hold;
    run_.sent_capacity_nm = m.ClutchControlMode == ModeValue::Position ? capacity : Scalar{};
    static_cast<void>(emit<can::TCU_ClutchCommand>(m, TxMessage::clutch_command, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::gear_command)]) {
    can::TCU_GearCommand::Physical<Scalar> m{};
    using Request = can::TCU_GearCommand::GearActuatorRequestValue;
    GearRequest request = active ? q.gear_request : GearRequest::hold;
    // Safety: the gear moves only against an open clutch, commanded and reported.
    const bool clutch_open =
        !(calibration_.clutch_open_threshold_nm < capacity) &&
        run_.signals.clutch_capacity_nm < calibration_.clutch_open_threshold_nm;
    if (!clutch_open) request = GearRequest::hold;
    m.GearActuatorRequest = request == GearRequest::engage      ? Request::Engage
                            : request == GearRequest::disengage ? Request::Disengage
                                                                : Request::Hold;
    const int gear = request == GearRequest::hold ? run_.signals.engaged_gear : q.gear_target;
    m.GearTarget = static_cast<can::TCU_GearCommand::GearTargetValue>(gear);
    m.SynchroForceLimit_pct = 100U;
    static_cast<void>(emit<can::TCU_GearCommand>(m, TxMessage::gear_command, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::engine_request)]) {
    can::TCU_EngineRequest::Physical<Scalar> m{};
    using ModeValue = can::TCU_EngineRequest::TorqueInterventionModeValue;
    const bool request = active && q.engine.mode != InterventionMode::none && q.shift_in_progress;
    m.TorqueInterventionMode = !request                                 ? ModeValue::None
                               : q.engine.mode == InterventionMode::set ? ModeValue::Set
                                                                        : ModeValue::Limit;
    m.TorqueInterventionRequest_Nm =
        request ? clamp_of(finite_or_zero(q.engine.torque_nm), calibration_.engine_request_min_nm,
                           calibration_.engine_request_max_nm)
                : Scalar{};
    m.TorqueInterventionFastPath = request && q.engine.fast_path;
    m.TcuReady = active;
    m.ShiftInProgress = q.shift_in_progress;
    static_cast<void>(emit<can::TCU_EngineRequest>(m, TxMessage::engine_request, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::status)]) {
    can::TCU_Status::Physical<Scalar> m{};
    m.TcuOperatingMode = static_cast<can::TCU_Status::TcuOperatingModeValue>(mode);
    m.GearCurrent = static_cast<can::TCU_Status::GearCurrentValue>(run_.signals.engaged_gear);
    m.GearTarget = static_cast<can::TCU_Status::GearTargetValue>(
        q.shift_in_progress ? q.to_gear : run_.signals.engaged_gear);
    m.ShiftPhase = static_cast<can::TCU_Status::ShiftPhaseValue>(q.phase);
    m.ShiftStrategy = static_cast<can::TCU_Status::ShiftStrategyValue>(calibration_.strategy);
    m.ShiftDirection = static_cast<can::TCU_Status::ShiftDirectionValue>(q.direction);
    m.VehicleSpeed_kph = max_of(run_.signals.w_l_rad_s * calibration_.wheel_radius_m /
                                    calibration_.final_drive_ratio * from_double<Scalar>(3.6),
                                Scalar{});
    m.ClutchSlip_rpm =
        rad_s_to_rpm(finite_or_zero(run_.signals.w_e_rad_s - run_.signals.w_p_rad_s));
    static_cast<void>(emit<can::TCU_Status>(m, TxMessage::status, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::estimates1)]) {
    can::TCU_Estimates1::Physical<Scalar> m{};
    m.FlywheelSpeedEstimate_rpm = rad_s_to_rpm(finite_or_zero(e.w_f_rad_s));
    m.FlywheelEnergy_kJ = finite_or_zero(e.E_f_j) / from_double<Scalar>(1000.0);
    m.RoadLoadTorque_Nm = finite_or_zero(e.T_l_nm);
    m.RoadGrade_pct = finite_or_zero(e.grade_pct);
    static_cast<void>(emit<can::TCU_Estimates1>(m, TxMessage::estimates1, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::estimates2)]) {
    can::TCU_Estimates2::Physical<Scalar> m{};
    m.ClutchTorqueEstimate_Nm = finite_or_zero(e.T_cl_nm);
    m.EngineTorqueBias_Nm = finite_or_zero(e.dT_e_nm);
    using State = can::TCU_Estimates2::ObserverStateValue;
    m.ObserverState =
        !run_.started ? State::NotReady : (e.valid ? State::Valid : State::Converging);
    using Model = can::TCU_Estimates2::ObserverClutchModelValue;
    m.ObserverClutchModel = e.topology == ObserverTopology::locked     ? Model::Locked
                            : e.topology == ObserverTopology::slipping ? Model::Slipping
                                                                       : Model::Open;
    m.SpeedRatioEstimate = finite_or_zero(e.ratio_i);
    static_cast<void>(emit<can::TCU_Estimates2>(m, TxMessage::estimates2, to_send, written));
  }
  if (due[static_cast<std::size_t>(TxMessage::faults)]) {
    can::TCU_Faults::Physical<Scalar> m{};
    const FaultReport& f = diag_.faults;
    m.ActiveFaultCode = static_cast<can::TCU_Faults::ActiveFaultCodeValue>(f.active_code);
    m.ActiveFaultCount = f.count;
    m.FaultEcuComms = f.ecu_comms;
    m.FaultClutchComms = f.clutch_comms;
    m.FaultGearComms = f.gear_comms;
    m.FaultSpeedSensors = f.speed_sensors;
    m.FaultDriverComms = f.driver_comms;
    m.FaultClutchActuator = f.clutch_actuator;
    m.FaultGearActuator = f.gear_actuator;
    m.FaultShiftTimeout = f.shift_timeout;
    m.FaultCalibration = f.calibration;
    m.FaultObserver = f.observer;
    m.FaultStepTiming = f.step_timing;
    static_cast<void>(emit<can::TCU_Faults>(m, TxMessage::faults, to_send, written));
  }
  return written;
}

template class Tcu<double>;
template class Tcu<float>;
template class Tcu<Q40_24>;

}  // namespace flyshift::firmware
