#include "flyshift/firmware/sequencer.hpp"

#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::firmware {

namespace {
// An abort's cause as the machine's transition cause.
constexpr TransitionCause cause_of(AbortCause cause) {
  switch (cause) {
    case AbortCause::release_timeout:
      return TransitionCause::release_timeout;
    case AbortCause::neutral_timeout:
      return TransitionCause::neutral_timeout;
    case AbortCause::gear_engage_timeout:
      return TransitionCause::gear_engage_timeout;
    case AbortCause::clutch_engage_timeout:
      return TransitionCause::clutch_engage_timeout;
    case AbortCause::shift_timeout:
      return TransitionCause::shift_timeout;
    case AbortCause::feedback_lost:
      return TransitionCause::feedback_lost;
    case AbortCause::none:
      break;
  }
  return TransitionCause::none;
}
}  // namespace

template <typename Scalar>
void ShiftSequencer<Scalar>::configure(const Calibration<Scalar>& calibration) {
  c_ = calibration;
  timeouts_ = {
      .release_ns = nanoseconds_of(calibration.release_timeout_s),
      .neutral_ns = nanoseconds_of(calibration.neutral_timeout_s),
      .gear_engage_ns = nanoseconds_of(calibration.gear_engage_timeout_s),
      .ratio_change_ns = nanoseconds_of(calibration.ratio_change_timeout_s),
      .ratio_change_plan_ns = nanoseconds_of(calibration.ratio_change_time_s),
      .clutch_engage_ns = nanoseconds_of(calibration.clutch_engage_timeout_s),
      .torque_restore_ns =
          nanoseconds_of(calibration.torque_restore_time_s) + kTorqueRestoreGraceNs,
      .shift_ns = nanoseconds_of(calibration.shift_timeout_s),
      .abort_ns = nanoseconds_of(calibration.abort_timeout_s),
      .feedback_hold_ns = nanoseconds_of(calibration.feedback_hold_s),
  };
  handshake_.configure(calibration);
  launch_.configure(calibration);
  speed_control_.gain_1_s = calibration.engine_speed_gain_1_s;
  reset(0);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::reset(int engaged_gear) {
  out_ = SequencerOutputs<Scalar>{};
  out_.gear_target = engaged_gear;
  out_.from_gear = engaged_gear;
  out_.to_gear = engaged_gear;
  handshake_.reset();
  wanted_ = {};
  // The clocks start at the next step's time (reset and resume come between steps).
  clock_pending_ = true;
  entry_pending_ = false;
  since_shift_s_ = c_.min_time_between_shifts_s;
  aborts_in_shift_ = 0;
  launch_.set_locked(false);
  request_nm_ = Scalar{};
  restore_from_nm_ = Scalar{};
}

template <typename Scalar>
void ShiftSequencer<Scalar>::enter_safe_state(TransitionCause cause) {
  out_.clutch_capacity_nm = Scalar{};
  out_.clutch_open = true;
  out_.gear_request = GearRequest::hold;
  out_.engine = {};
  out_.shift_in_progress = false;
  out_.lockup_commanded = false;
  handshake_.reset();
  launch_.set_locked(false);
  if (out_.phase != ShiftPhase::safe_state) transition(ShiftPhase::safe_state, cause);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::transition(ShiftPhase next, TransitionCause cause) {
  if (!is_listed(out_.phase, next, cause)) ++out_.unlisted_transitions;
  out_.last_transition = {out_.phase, next, cause};
  ++out_.transition_count;
  out_.phase = next;
  phase_entered_ns_ = now_ns_;
  entry_pending_ = true;
}

template <typename Scalar>
Scalar ShiftSequencer<Scalar>::phase_time_s() const {
  // Saturated: every phase that reads its time has a timeout far below this, and a narrow
  // fixed-point format must not overflow in a phase without one (Drive).
  const std::int64_t elapsed = phase_elapsed_ns();
  return seconds_from_ns<Scalar>(elapsed < kPhaseTimeLimitNs ? elapsed : kPhaseTimeLimitNs);
}

template <typename Scalar>
Scalar ShiftSequencer<Scalar>::slip_of(const SequencerInputs<Scalar>& in, int gear) const {
  if (gear < 1 || gear > kGearCount) return Scalar{};
  return in.w_e_rad_s - c_.gear_ratios[static_cast<std::size_t>(gear - 1)] * in.w_l_rad_s;
}

template <typename Scalar>
void ShiftSequencer<Scalar>::set_capacity(Scalar wanted) {
  Scalar capacity = clamp_of(wanted, Scalar{}, c_.clutch_hold_capacity_nm);
  // Comfort limits the rate of the clutch command, hence the jerk it can cause.
  if (c_.strategy == ShiftStrategy::comfort && out_.phase != ShiftPhase::abort) {
    capacity = ramp(out_.clutch_capacity_nm, capacity, c_.comfort_capacity_rate_nm_s);
  }
  out_.clutch_capacity_nm = capacity;
  out_.clutch_open = !(Scalar{} < capacity);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::start_shift(const SequencerInputs<Scalar>& in) {
  out_.from_gear = in.engaged_gear;
  out_.to_gear = in.target_gear;
  out_.direction = in.target_gear > in.engaged_gear ? ShiftDirection::up : ShiftDirection::down;
  out_.shift_in_progress = true;
  out_.last_abort = AbortCause::none;
  shift_started_ns_ = now_ns_;
  aborts_in_shift_ = 0;
  handshake_.rearm();
  request_nm_ = in.T_driver_nm;
  tracking_ = false;  // decided at the release's entry, with the observer
  transition(ShiftPhase::clutch_release, TransitionCause::shift_requested);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::track_output(const SequencerInputs<Scalar>& in,
                                          const DrivelineModel<Scalar>& observer, Scalar T_cl_nm,
                                          int gear) {
  // M w' = b is linear in the engine torque (eqs. 11-20): two predictions give the torque
  // for the wanted w_l'. Without authority (no planetary) the driver's torque stays.
  Scalar w_e_dot{};
  Scalar w_l_dot_0{};
  Scalar w_l_dot_1{};
  observer.predict_slipping(in.w_e_rad_s, in.w_l_rad_s, Scalar{}, T_cl_nm, gear, w_e_dot,
                            w_l_dot_0);
  observer.predict_slipping(in.w_e_rad_s, in.w_l_rad_s, from_double<Scalar>(1.0), T_cl_nm, gear,
                            w_e_dot, w_l_dot_1);
  const Scalar per_nm = w_l_dot_1 - w_l_dot_0;
  const Scalar wanted = Scalar{} < per_nm ? (fill_w_l_dot_ - w_l_dot_0) / per_nm : in.T_driver_nm;
  request_nm_ = clamp_of(wanted, c_.engine_request_min_nm, c_.engine_request_max_nm);
  want_engine(InterventionMode::set, request_nm_, true);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::abort_shift(AbortCause cause) {
  tracking_ = false;
  out_.last_abort = cause;
  ++aborts_in_shift_;
  // The abort's entry action, in the step it is decided: the gear held and no engine request
  // from here (the phase that timed out had asked for a gear move or a torque this step).
  out_.gear_request = GearRequest::hold;
  wanted_ = {};
  transition(ShiftPhase::abort, cause_of(cause));
}

// Without feedback (LimpHome: a required message stale, an actuator fault) most phases abort:
// the clutch opens and the gear is held. Two do better by going on:
//  - torque_restore: the clutch has locked; ramping its capacity to the holding torque needs
//    no feedback, and opening a locked clutch would cut the drive for a second engagement;
//  - clutch_engage, for feedback_hold_s, when no engine intervention runs (max_power, the
//    baseline): the clutch command is held where it is (the slip keeps closing under it, or
//    the clutch locks, as it would have), and the slip loop goes on when the feedback is back.
//    A stall of a few tens of ms (a late ECU message) costs that much and not a release and a
//    second engagement (lockstep HIL, 30 ms in the 1 -> 2 engagement: the shift 1.80 s and
//    5.95 m/s^3 peak jerk as without the loss; aborting, 2.09 s and 14.8 m/s^3). Past
//    feedback_hold_s it aborts. With an intervention (min_slip and comfort hand the torque
//    back over the engagement) the loss ends it, and the engine's step to the driver's torque
//    under a held capacity locked the clutch with a lurch (comfort: 52.8 m/s^3 against 9.3
//    when it aborts), so that engagement aborts at once.
// Neither sends an engine request meanwhile (LimpHome: none).
template <typename Scalar>
bool ShiftSequencer<Scalar>::rides_through_feedback_loss() const {
  if (out_.phase == ShiftPhase::torque_restore) return true;
  return out_.phase == ShiftPhase::clutch_engage && !intervening() &&
         !(now_ns_ - feedback_ok_ns_ > timeouts_.feedback_hold_ns);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::hold_engagement() {
  // The capacity command stays as it was (out_.clutch_capacity_nm); the slip loop's integral
  // is not fed with a slip that is not known.
  out_.gear_request = GearRequest::hold;
  out_.gear_target = out_.to_gear;
}

template <typename Scalar>
const SequencerOutputs<Scalar>& ShiftSequencer<Scalar>::step(
    const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer) {
  out_.lockup_commanded = false;
  wanted_ = {};
  now_ns_ = in.now_ns;
  if (clock_pending_) {
    phase_entered_ns_ = now_ns_;
    shift_started_ns_ = now_ns_;
    feedback_ok_ns_ = now_ns_;
    clock_pending_ = false;
  }
  if (in.feedback_ok) feedback_ok_ns_ = now_ns_;
  if (out_.phase == ShiftPhase::safe_state) {
    enter_safe_state();
    out_.gear_target = in.engaged_gear;
    return out_;
  }
  // A dwell for the scheduler, not a safety timeout: summed per step and saturated.
  since_shift_s_ = min_of(since_shift_s_ + c_.step_s, from_double<Scalar>(1000.0));
  if (out_.shift_in_progress && out_.phase != ShiftPhase::abort) {
    if (!in.feedback_ok && !rides_through_feedback_loss()) {
      abort_shift(AbortCause::feedback_lost);
    } else if (now_ns_ - shift_started_ns_ > timeouts_.shift_ns) {
      abort_shift(AbortCause::shift_timeout);
    }
  }
  switch (out_.phase) {
    case ShiftPhase::drive:
      step_drive(in);
      break;
    case ShiftPhase::clutch_release:
      step_release(in, observer);
      break;
    case ShiftPhase::neutral:
      set_capacity(Scalar{});
      out_.gear_request = GearRequest::disengage;
      out_.gear_target = 0;
      if (tracking_) {
        track_output(in, observer, Scalar{}, 0);
      } else {
        want_engine(out_.engine.mode, request_nm_);  // keep the release phase's request
      }
      if (in.neutral && in.engaged_gear == 0) {
        transition(ShiftPhase::gear_engage, TransitionCause::neutral_reached);
      } else if (phase_elapsed_ns() > timeouts_.neutral_ns) {
        abort_shift(AbortCause::neutral_timeout);
      }
      break;
    case ShiftPhase::gear_engage:
      set_capacity(Scalar{});
      out_.gear_target = out_.to_gear;
      // The synchroniser may only work against an open clutch.
      out_.gear_request = clutch_reported_open(in) ? GearRequest::engage : GearRequest::hold;
      if (tracking_) {
        track_output(in, observer, Scalar{}, 0);
      } else {
        want_engine(out_.engine.mode, request_nm_);
      }
      if (in.engaged_gear == out_.to_gear) {
        out_.gear_request = GearRequest::hold;
        // Down shifts blip the engine up to the new gear's speed first (every strategy: with
        // the engine spun up by the clutch alone, the car would pay for it with a lurch);
        // the baseline's up shift lets the clutch pull the engine down, as conventional AMTs
        // do; min_slip and comfort pull it down with the engine.
        const bool down = out_.direction == ShiftDirection::down;
        const bool speed_control =
            down || (uses_speed_control() && c_.strategy != ShiftStrategy::amt_baseline);
        if (speed_control && handshake_.available()) {
          transition(ShiftPhase::ratio_change, TransitionCause::gear_engaged);
        } else {
          begin_engagement(in, observer, TransitionCause::gear_engaged);
        }
      } else if (phase_elapsed_ns() > timeouts_.gear_engage_ns) {
        abort_shift(AbortCause::gear_engage_timeout);
      }
      break;
    case ShiftPhase::ratio_change:
      step_ratio_change(in, observer);
      break;
    case ShiftPhase::clutch_engage:
      if (in.feedback_ok) {
        step_clutch_engage(in, observer);
      } else {
        hold_engagement();
      }
      break;
    case ShiftPhase::torque_restore:
      step_torque_restore(in);
      break;
    case ShiftPhase::abort:
      step_abort(in, observer);
      break;
    case ShiftPhase::safe_state:
      break;  // handled above
  }
  if (out_.phase == ShiftPhase::safe_state) return out_;
  if (c_.strategy == ShiftStrategy::comfort && in.feedback_ok) {
    // Comfort limits the rate of the engine request too: from the driver's torque into the
    // intervention, between its set points, and back (the jerk an engine step would cause).
    const bool was = out_.engine.mode != InterventionMode::none;
    const bool wants = wanted_.mode != InterventionMode::none;
    if (wants || was) {
      const Scalar from = was ? out_.engine.torque_nm : in.T_driver_nm;
      const Scalar to = wants ? wanted_.torque_nm : in.T_driver_nm;
      const Scalar limited = ramp(from, to, c_.comfort_torque_rate_nm_s);
      // Back at the driver's torque the intervention ends; until then it is held.
      if (wants || abs_of(limited - in.T_driver_nm) > from_double<Scalar>(1.0)) {
        wanted_ = {InterventionMode::set, limited, wanted_.fast_path};
      }
    }
  }
  handshake_.update(wanted_, in.intervention_acknowledged, in.engine_available, now_ns_);
  out_.engine = handshake_.request();
  const int slip_gear = out_.shift_in_progress ? out_.to_gear : in.engaged_gear;
  out_.slip_rad_s = slip_of(in, slip_gear);
  return out_;
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_drive(const SequencerInputs<Scalar>& in) {
  out_.gear_request = GearRequest::hold;
  out_.gear_target = in.engaged_gear;
  out_.direction = ShiftDirection::none;
  out_.from_gear = in.engaged_gear;
  out_.to_gear = in.engaged_gear;
  const Scalar engine_rpm = in.w_e_rad_s / from_double<Scalar>(kRadSPerRpm);
  if (!in.drive_selected) {
    // Neutral selected: open the clutch, then take the gear out.
    launch_.set_locked(false);
    set_capacity(ramp(out_.clutch_capacity_nm, Scalar{}, c_.clutch_release_rate_nm_s));
    if (clutch_reported_open(in) && out_.clutch_open && in.engaged_gear != 0) {
      out_.gear_request = GearRequest::disengage;
      out_.gear_target = 0;
    }
    return;
  }
  if (in.engaged_gear == 0) {
    // Drive selected in neutral: engage the scheduler's gear (first at a standstill) with
    // the clutch open.
    launch_.set_locked(false);
    set_capacity(ramp(out_.clutch_capacity_nm, Scalar{}, c_.clutch_release_rate_nm_s));
    if (clutch_reported_open(in) && out_.clutch_open) {
      out_.gear_request = GearRequest::engage;
      out_.gear_target = in.target_gear >= 1 ? in.target_gear : 1;
    }
    return;
  }
  const Scalar slip = abs_of(slip_of(in, in.engaged_gear));
  if (launch_.locked()) {
    // Unless stall protection or a breakaway unlocks it (then the launch logic below).
    if (launch_.stays_locked(engine_rpm, slip)) {
      set_capacity(
          ramp(out_.clutch_capacity_nm, c_.clutch_hold_capacity_nm, c_.clutch_apply_rate_nm_s));
      if (in.allow_shift && in.feedback_ok && in.target_gear >= 1 &&
          (in.target_gear == in.engaged_gear + 1 || in.target_gear == in.engaged_gear - 1)) {
        start_shift(in);
      }
      return;
    }
  }
  // Not locked, the clutch open (stopped, or stall protection opened it): a gear change
  // needs no release; take the scheduler's gear before the next launch.
  if (out_.clutch_open && clutch_reported_open(in) && in.allow_shift && in.feedback_ok &&
      in.target_gear >= 1 &&
      (in.target_gear == in.engaged_gear + 1 || in.target_gear == in.engaged_gear - 1)) {
    start_shift(in);
    return;
  }
  // Launch: the clutch follows the engine speed, so the engine can neither stall nor race.
  const Scalar launch = launch_.capacity_nm(engine_rpm);
  if (launch_.locks(engine_rpm, slip)) {
    // Synchronous: locked (at start-up the clutch may already be closed).
    out_.lockup_commanded = !(c_.clutch_open_threshold_nm < in.clutch_capacity_nm);
    set_capacity(max_of(launch, max_of(out_.clutch_capacity_nm, in.clutch_capacity_nm)));
    return;
  }
  set_capacity(launch);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_release(const SequencerInputs<Scalar>& in,
                                          const DrivelineModel<Scalar>& observer) {
  out_.gear_request = GearRequest::hold;
  out_.gear_target = out_.from_gear;
  if (take_entry() && c_.strategy != ShiftStrategy::amt_baseline) {
    // Entry: drop straight to a little above the torque the clutch carries, so the release
    // ramp starts where the clutch begins to slip.
    const Scalar carried = abs_of(observer.clutch_torque_estimate_nm()) * from_double<Scalar>(1.1) +
                           c_.clutch_open_threshold_nm;
    out_.clutch_capacity_nm = min_of(out_.clutch_capacity_nm, carried);
    // max_power's up shift with the output torque tracked: the vehicle's acceleration before
    // the shift (locked: the clutch carries its estimate) is what the shift keeps a share of.
    tracking_ = out_.direction == ShiftDirection::up && c_.strategy == ShiftStrategy::max_power &&
                Scalar{} < c_.upshift_fill_fraction && handshake_.available();
    if (tracking_) {
      Scalar w_e_dot{};
      Scalar w_l_dot{};
      observer.predict_slipping(in.w_e_rad_s, in.w_l_rad_s, in.T_e_nm,
                                observer.clutch_torque_estimate_nm(), out_.from_gear, w_e_dot,
                                w_l_dot);
      fill_w_l_dot_ = c_.upshift_fill_fraction * w_l_dot;
    }
  }
  // The engine's torque is raised for the open clutch before it opens: its rise lags, and
  // the planetary's path must carry the drive the moment the clutch lets go.
  if (tracking_) track_output(in, observer, Scalar{}, 0);
  if (c_.strategy == ShiftStrategy::amt_baseline) {
    // A conventional AMT cuts the engine torque while the clutch opens.
    const Scalar cut_rate =
        max_of(abs_of(in.T_driver_nm), from_double<Scalar>(10.0)) / c_.torque_cut_time_s;
    request_nm_ = ramp(request_nm_, Scalar{}, cut_rate);
    want_engine(InterventionMode::set, request_nm_);
  }
  set_capacity(ramp(out_.clutch_capacity_nm, Scalar{}, c_.clutch_release_rate_nm_s));
  if (out_.clutch_open && clutch_reported_open(in)) {
    transition(ShiftPhase::neutral, TransitionCause::clutch_open);
  } else if (phase_elapsed_ns() > timeouts_.release_ns) {
    abort_shift(AbortCause::release_timeout);
  }
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_ratio_change(const SequencerInputs<Scalar>& in,
                                               const DrivelineModel<Scalar>& observer) {
  set_capacity(Scalar{});
  out_.gear_request = GearRequest::hold;
  out_.gear_target = out_.to_gear;
  request_nm_ =
      speed_control_.torque_nm(observer, in.w_e_rad_s, in.w_l_rad_s, out_.to_gear, in.T_driver_nm);
  request_nm_ = clamp_of(request_nm_, c_.engine_request_min_nm, c_.engine_request_max_nm);
  want_engine(InterventionMode::set, request_nm_, true);
  // Close the clutch near the new gear's speed; on a timeout or a silent ECU the slip loop
  // alone finishes the synchronisation.
  const Scalar exit_slip = c_.min_slip_exit_rpm * from_double<Scalar>(kRadSPerRpm);
  if (abs_of(slip_of(in, out_.to_gear)) < exit_slip) {
    begin_engagement(in, observer, TransitionCause::speeds_matched);
  } else if (!handshake_.available()) {
    begin_engagement(in, observer, TransitionCause::engine_unavailable);
  } else if (phase_elapsed_ns() >= timeouts_.ratio_change_plan_ns) {
    // By design, not by timeout: where the engine alone would take longer than the plan
    // (an up shift: only its drag slows the engine and the flywheel), the clutch closes the
    // slip that is left, on its profile to synchronism.
    begin_engagement(in, observer, TransitionCause::handover_planned);
  } else if (phase_elapsed_ns() > timeouts_.ratio_change_ns) {
    begin_engagement(in, observer, TransitionCause::ratio_change_timeout);
  }
}

template <typename Scalar>
void ShiftSequencer<Scalar>::begin_engagement(const SequencerInputs<Scalar>& in,
                                              const DrivelineModel<Scalar>& observer,
                                              TransitionCause cause) {
  typename EngagementProfile<Scalar>::Plan plan{};
  plan.slip_rad_s = slip_of(in, out_.to_gear);
  plan.duration_s =
      c_.strategy == ShiftStrategy::comfort ? c_.comfort_engage_time_s : c_.engage_time_s;
  plan.longest_duration_s = c_.clutch_engage_timeout_s;
  // The steepest rate within a fraction of the hold capacity: a margin for the model's error.
  plan.usable_capacity_nm = c_.engage_capacity_fraction * c_.clutch_hold_capacity_nm;
  plan.capacity_now_nm = in.clutch_capacity_nm;
  plan.lockup_slip_rate_rad_s2 = c_.lockup_slip_rate_rpm_s * from_double<Scalar>(kRadSPerRpm);
  // With the output torque tracked (max_power's up shift), the engine's torque goes to its
  // least as the clutch takes over the drive: the profile is timed for that torque.
  const Scalar planned_T_e = tracking_ ? c_.engine_request_min_nm : in.T_e_nm;
  plan.dynamics = observer.slip_dynamics(in.w_e_rad_s, in.w_l_rad_s, planned_T_e, out_.to_gear);
  engagement_.begin(plan);
  restore_from_nm_ = handshake_.state() == HandshakeState::active ? request_nm_ : in.T_driver_nm;
  transition(ShiftPhase::clutch_engage, cause);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_clutch_engage(const SequencerInputs<Scalar>& in,
                                                const DrivelineModel<Scalar>& observer) {
  out_.gear_request = GearRequest::hold;
  out_.gear_target = out_.to_gear;
  const Scalar phase_time = phase_time_s();
  const auto reference = engagement_.reference(phase_time, c_.clutch_actuator_time_constant_s);
  const Scalar progress = reference.progress;
  const Scalar slip = slip_of(in, out_.to_gear);
  const Scalar wanted_slip_dot =
      engagement_.wanted_slip_rate(reference, slip, c_.slip_gain_1_s, c_.step_s);
  // The engine: the speed-control strategies hand the torque back to the driver over the
  // engagement; max_power never took it.
  if (tracking_) {
    track_output(in, observer, observer.clutch_torque_estimate_nm(), out_.to_gear);
    // The engine's torque rises with a lag (the ECU's slow path): it is handed back over the
    // profile's last upshift_torque_lead_s, so that it is there when the clutch, closing,
    // lets go of the drive (the optimal shifts do the same).
    const Scalar remaining_s = engagement_.duration_s() - phase_time;
    const Scalar back = clamp_of(from_double<Scalar>(1.0) - remaining_s / c_.upshift_torque_lead_s,
                                 Scalar{}, from_double<Scalar>(1.0));
    request_nm_ = max_of(request_nm_, request_nm_ + (in.T_driver_nm - request_nm_) * back);
    want_engine(InterventionMode::set, request_nm_, true);
  } else if (intervening()) {
    request_nm_ = restore_from_nm_ + (in.T_driver_nm - restore_from_nm_) * progress;
    want_engine(InterventionMode::set, request_nm_);
  }
  const auto dynamics = observer.slip_dynamics(in.w_e_rad_s, in.w_l_rad_s, in.T_e_nm, out_.to_gear);
  const Scalar a = dynamics.rate_without_clutch_rad_s2;
  const Scalar b = dynamics.rate_per_nm;  // < 0: clutch torque reduces the slip
  const Scalar T_cl = b < Scalar{} ? (wanted_slip_dot - a) / b : Scalar{};
  // The clutch transmits its capacity in the direction of the slip: a torque of the other
  // sign is out of its reach. Within the sensors' resolution of synchronism the slip's sign
  // is noise: the direction is then the one the engagement started with.
  const Scalar sync_slip = c_.synchronised_slip_rpm * from_double<Scalar>(kRadSPerRpm);
  const bool synchronised = abs_of(slip) < sync_slip;
  const Scalar direction = synchronised ? engagement_.slip_start_rad_s() : slip;
  const Scalar capacity = direction < Scalar{} ? -T_cl : T_cl;
  set_capacity(max_of(capacity, Scalar{}));
  const Scalar lockup_slip = c_.lockup_slip_rpm * from_double<Scalar>(kRadSPerRpm);
  // Synchronous within the sensors' resolution with the capacity to hold: the clutch has
  // locked (at the profile's
  // crossing, at the calibrated rate, or a little early: the overshoot is of the order of the
  // resolution). The capacity then rises to the holding torque with a margin and ramps to
  // hold; a locked clutch transmits what holds it, whatever its capacity, so this does not
  // jerk the car. Only a slip the loop has not closed within a settling time after the
  // profile (3 / slip_gain) is locked from further out, still below lockup_slip.
  const Scalar T_lock = b < Scalar{} ? -a / b : out_.clutch_capacity_nm;
  const bool settled_late =
      engagement_.duration_s() + from_double<Scalar>(3.0) / c_.slip_gain_1_s < phase_time;
  // Synchronism is a lock only with the capacity to hold it: an open clutch that the engine
  // sweeps through zero slip (a down shift's speed control) is not locked.
  const bool can_hold = !(in.clutch_capacity_nm < abs_of(T_lock));
  if ((synchronised && can_hold) || (abs_of(slip) < lockup_slip && settled_late)) {
    out_.clutch_capacity_nm =
        clamp_of(max_of(out_.clutch_capacity_nm, c_.lockup_margin * abs_of(T_lock)), Scalar{},
                 c_.clutch_hold_capacity_nm);
    out_.clutch_open = false;
    out_.lockup_commanded = true;
    restore_from_nm_ = request_nm_;
    transition(ShiftPhase::torque_restore, TransitionCause::locked);
  } else if (phase_elapsed_ns() > timeouts_.clutch_engage_ns) {
    abort_shift(AbortCause::clutch_engage_timeout);
  }
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_torque_restore(const SequencerInputs<Scalar>& in) {
  out_.gear_request = GearRequest::hold;
  out_.gear_target = out_.to_gear;
  const Scalar rate = c_.strategy == ShiftStrategy::comfort ? c_.comfort_capacity_rate_nm_s
                                                            : c_.clutch_apply_rate_nm_s;
  set_capacity(ramp(out_.clutch_capacity_nm, c_.clutch_hold_capacity_nm, rate));
  const Scalar progress =
      min_of(phase_time_s() / c_.torque_restore_time_s, from_double<Scalar>(1.0));
  if (intervening() && in.feedback_ok && progress < from_double<Scalar>(1.0)) {
    request_nm_ = restore_from_nm_ + (in.T_driver_nm - restore_from_nm_) * progress;
    want_engine(InterventionMode::set, request_nm_);
  }
  const bool capacity_done = !(out_.clutch_capacity_nm < c_.clutch_hold_capacity_nm);
  if ((capacity_done && !(progress < from_double<Scalar>(1.0))) ||
      phase_elapsed_ns() > timeouts_.torque_restore_ns) {
    launch_.set_locked(true);
    out_.shift_in_progress = false;
    out_.direction = ShiftDirection::none;
    since_shift_s_ = Scalar{};
    transition(ShiftPhase::drive, TransitionCause::restored);
  }
}

template <typename Scalar>
void ShiftSequencer<Scalar>::step_abort(const SequencerInputs<Scalar>& in,
                                        const DrivelineModel<Scalar>& observer) {
  // Open the clutch, drop the request, hold the gear; then recover.
  set_capacity(ramp(out_.clutch_capacity_nm, Scalar{}, c_.clutch_release_rate_nm_s));
  out_.gear_request = GearRequest::hold;
  out_.gear_target = in.engaged_gear;
  // Every wait here is bounded: a clutch that does not report open, or feedback that does not
  // come back, within abort_timeout_s leaves the car in the safe state (clutch open, gear
  // held, no request) instead of waiting in the abort for ever.
  const bool waited_out = phase_elapsed_ns() > timeouts_.abort_ns;
  if (!(out_.clutch_open && clutch_reported_open(in)) || phase_elapsed_ns() < kAbortDwellNs) {
    if (waited_out) enter_safe_state(TransitionCause::abort_timeout);
    return;
  }
  if (!in.feedback_ok) {  // coast with the clutch open until the feedback is back
    if (waited_out) enter_safe_state(TransitionCause::abort_timeout);
    return;
  }
  if (aborts_in_shift_ >= 2) {
    enter_safe_state(TransitionCause::second_abort);
    return;
  }
  shift_started_ns_ = now_ns_;
  request_nm_ = in.T_driver_nm;
  // A shift cut short only because its feedback was missing for a moment (a late message,
  // a stalled bus) goes on once the feedback is back, where the car still wants it: going
  // back to the origin gear would cost a second engagement, and the scheduler would ask for
  // the same shift again min_time_between_shifts_s later, the engine above its shift point
  // all that time (an up shift then came seconds late).
  const bool feedback_was_lost = out_.last_abort == AbortCause::feedback_lost;
  if (in.engaged_gear == 0) {
    // In neutral: the shift's own gear unless that gear is what failed or the engine could
    // not run in it at this road speed; else the origin gear.
    const bool to_gear_usable =
        out_.last_abort != AbortCause::gear_engage_timeout && engine_speed_fits(in, out_.to_gear);
    if (!to_gear_usable) out_.to_gear = out_.from_gear;
    transition(ShiftPhase::gear_engage, TransitionCause::recovered_in_neutral);
  } else if (feedback_was_lost && in.allow_shift && in.engaged_gear == out_.from_gear &&
             out_.to_gear != out_.from_gear && in.target_gear == out_.to_gear) {
    // Still in the origin gear, the clutch open, the scheduler still asking for the shift:
    // the release phase again (it finds the clutch open and goes on to neutral).
    handshake_.rearm();
    transition(ShiftPhase::clutch_release, TransitionCause::recovered_shift);
  } else {
    out_.to_gear = in.engaged_gear;
    begin_engagement(in, observer, TransitionCause::recovered_in_gear);
  }
}

template <typename Scalar>
bool ShiftSequencer<Scalar>::engine_speed_fits(const SequencerInputs<Scalar>& in, int gear) const {
  if (gear < 1 || gear > kGearCount) return false;
  const Scalar engine_rpm = c_.gear_ratios[static_cast<std::size_t>(gear - 1)] * in.w_l_rad_s /
                            from_double<Scalar>(kRadSPerRpm);
  return !(engine_rpm < c_.lugging_rpm) && !(c_.max_engine_rpm < engine_rpm);
}

template <typename Scalar>
void ShiftSequencer<Scalar>::resume(int engaged_gear, Scalar clutch_capacity_nm, bool locked) {
  // reset() restarts the clocks at the next step's time: the abort below is timed from there.
  reset(engaged_gear);
  out_.clutch_capacity_nm = clamp_of(clutch_capacity_nm, Scalar{}, c_.clutch_hold_capacity_nm);
  out_.clutch_open = !(Scalar{} < out_.clutch_capacity_nm);
  launch_.set_locked(locked);
  if (engaged_gear != 0 && !locked && c_.clutch_open_threshold_nm < out_.clutch_capacity_nm) {
    out_.shift_in_progress = true;
    aborts_in_shift_ = 1;  // the reset was the first upset of this "shift"
    transition(ShiftPhase::abort, TransitionCause::resumed_mid_shift);
  }
}

template class ShiftSequencer<double>;
template class ShiftSequencer<float>;
template class ShiftSequencer<Q40_24>;

}  // namespace flyshift::firmware
