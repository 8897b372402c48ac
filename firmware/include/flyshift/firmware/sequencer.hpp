// Shift sequencer: the phase machine of up and down shifts (DESIGN.md §2). Its phases and
// every transition between them, with the causes, are the table and drawing of
// shift_transitions.hpp; transition() is the one place the phase changes.
//
// Every phase has an entry action, an exit condition on feedback, a timeout on the step's
// time and an abort path; an overall shift timer guards the whole. The gear moves only while
// the clutch reports (and is commanded) open; lock-up is commanded only at small slip. The
// strategy (calibration) decides what the engine does: max_power keeps the driver's torque
// (the flywheel and the clutch slip deliver the power, paper §3.2), min_slip pulls the
// engine speed to the new gear before closing, comfort does the same with a jerk-limited
// clutch, and the AMT baseline cuts the torque for the shift as a conventional AMT does.
//
// The clutch closes on a slip-speed loop: the slip s = w_e - tau w_l follows a quintic
// profile from its value and rate at the start to rest a little beyond synchronism (s, s'
// and s'' vanish together: no lurch, see step_clutch_engage), and the clutch torque that
// gives the wanted s' comes from the driveline model (eqs. 11-20): s' = a + b T_cl is linear
// in T_cl, so T_cl = (s'_wanted - a) / b, with a PI loop on the slip for the model's error.
//
// Abort: the clutch opens, the engine request is dropped, the gear is held; once the clutch
// is open the sequencer recovers by closing the clutch on whatever gear is engaged (from
// neutral: by engaging the shift's target gear, or the origin gear when the target is what
// failed or does not suit the road speed). A shift aborted only for feedback that came back
// goes on from the origin gear when the scheduler still wants it. A second abort in the same
// shift, or an abort that has not recovered within abort_timeout_s (the clutch not reported
// open, the feedback not back), latches the safe state: clutch open, gear held, no request.
#pragma once

#include <cstdint>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/driveline_model.hpp"
#include "flyshift/firmware/engagement_profile.hpp"
#include "flyshift/firmware/engine_handshake.hpp"
#include "flyshift/firmware/engine_speed_control.hpp"
#include "flyshift/firmware/launch_control.hpp"
#include "flyshift/firmware/shift_transitions.hpp"

namespace flyshift::firmware {

enum class GearRequest : std::uint8_t { hold = 0, disengage = 1, engage = 2 };
enum class ShiftDirection : std::uint8_t { none = 0, up = 1, down = 2 };

// Why the last shift was aborted (for the fault report).
enum class AbortCause : std::uint8_t {
  none,
  release_timeout,
  neutral_timeout,
  gear_engage_timeout,
  clutch_engage_timeout,
  shift_timeout,
  feedback_lost,
};

// Time limits of the machine that are not calibration: how long an abort keeps the clutch
// open before it may recover (the actuator's report settles), the grace a torque restore
// gets beyond its ramp for the capacity to reach the holding torque, and the saturation of a
// phase's time as a Scalar.
inline constexpr std::int64_t kAbortDwellNs = 50'000'000;
inline constexpr std::int64_t kTorqueRestoreGraceNs = 1'000'000'000;
inline constexpr std::int64_t kPhaseTimeLimitNs = 100'000'000'000;

template <typename Scalar>
struct SequencerInputs {
  std::int64_t now_ns = 0;  // the step's time (monotonic): every timeout runs on it
  int target_gear = 0;      // from the scheduler (0: neutral wanted)
  int engaged_gear = 0;     // reported by the gear actuator (0: neutral or moving)
  bool neutral = false;     // the gear actuator reports neutral
  Scalar w_e_rad_s{};
  Scalar w_l_rad_s{};
  Scalar clutch_capacity_nm{};             // reported by the clutch actuator
  Scalar T_driver_nm{};                    // driver-demand torque reported by the ECU
  Scalar T_e_nm{};                         // actual torque reported by the ECU
  bool intervention_acknowledged = false;  // the ECU reports an active intervention
  bool engine_available = true;            // the ECU is there and may be asked for interventions
  bool allow_shift = true;                 // the operating mode allows starting a shift
  bool feedback_ok = true;                 // speeds and actuator feedback usable
  bool drive_selected = true;              // selector in D or M; false: neutral, clutch open
};

template <typename Scalar>
struct SequencerOutputs {
  Scalar clutch_capacity_nm{};  // wanted clutch capacity (actuation turns it into a position)
  bool clutch_open = true;      // the clutch is commanded fully open
  GearRequest gear_request = GearRequest::hold;
  int gear_target = 0;
  EngineRequest<Scalar> engine{};
  ShiftPhase phase = ShiftPhase::drive;
  ShiftDirection direction = ShiftDirection::none;
  int from_gear = 0;
  int to_gear = 0;
  bool shift_in_progress = false;
  bool lockup_commanded = false;  // the capacity was raised for lock-up this step
  Scalar slip_rad_s{};            // w_e - tau(to_gear) w_l
  AbortCause last_abort = AbortCause::none;
  ShiftTransition last_transition{};       // the last phase change, with its cause
  std::uint32_t transition_count = 0;      // phase changes since reset
  std::uint16_t unlisted_transitions = 0;  // not in kShiftTransitions: a programming error
};

template <typename Scalar>
class ShiftSequencer {
 public:
  void configure(const Calibration<Scalar>& calibration);
  // Starts in Drive on the engaged gear (clutch state unknown: the launch logic takes over).
  void reset(int engaged_gear);
  const SequencerOutputs<Scalar>& step(const SequencerInputs<Scalar>& in,
                                       const DrivelineModel<Scalar>& observer);
  // The safe state on demand (calibration invalid, operating mode SafeState).
  void enter_safe_state(TransitionCause cause = TransitionCause::safe_state_requested);
  // After a (re)start, the car as the actuators report it: the gear engaged (0: none) and
  // the clutch capacity. Locked (a gear, the clutch closed without slip): Drive, locked, the
  // clutch held from where it is. A gear engaged with the clutch slipping (a reset in the
  // middle of a shift): the abort path from the reported capacity (the clutch opens, then
  // closes on that gear; a second failure latches the safe state). No gear: Drive in
  // neutral, the clutch opening from where it is before a gear is engaged.
  void resume(int engaged_gear, Scalar clutch_capacity_nm, bool locked);

  [[nodiscard]] const SequencerOutputs<Scalar>& outputs() const { return out_; }
  [[nodiscard]] bool in_safe_state() const { return out_.phase == ShiftPhase::safe_state; }
  [[nodiscard]] Scalar time_since_last_shift_s() const { return since_shift_s_; }
  [[nodiscard]] HandshakeState handshake_state() const { return handshake_.state(); }

 private:
  // The one place the phase changes: records the transition and its cause, starts the new
  // phase's clock and its entry action.
  void transition(ShiftPhase next, TransitionCause cause);
  // The phase's entry action is due: true once, in the first step the phase runs.
  [[nodiscard]] bool take_entry() {
    const bool entry = entry_pending_;
    entry_pending_ = false;
    return entry;
  }
  [[nodiscard]] std::int64_t phase_elapsed_ns() const { return now_ns_ - phase_entered_ns_; }
  [[nodiscard]] Scalar phase_time_s() const;
  void start_shift(const SequencerInputs<Scalar>& in);
  void abort_shift(AbortCause cause);
  // A shift phase that goes on without feedback for now (see step()).
  [[nodiscard]] bool rides_through_feedback_loss() const;
  void hold_engagement();
  void step_drive(const SequencerInputs<Scalar>& in);
  void step_release(const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer);
  void step_ratio_change(const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer);
  void step_clutch_engage(const SequencerInputs<Scalar>& in,
                          const DrivelineModel<Scalar>& observer);
  void step_torque_restore(const SequencerInputs<Scalar>& in);
  void step_abort(const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer);
  void begin_engagement(const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer,
                        TransitionCause cause);
  [[nodiscard]] Scalar slip_of(const SequencerInputs<Scalar>& in, int gear) const;
  // The engine would run between lugging_rpm and max_engine_rpm in `gear` at this speed.
  [[nodiscard]] bool engine_speed_fits(const SequencerInputs<Scalar>& in, int gear) const;
  [[nodiscard]] Scalar ramp(Scalar value, Scalar target, Scalar rate_per_s) const {
    return step_towards(value, target, rate_per_s * c_.step_s);
  }
  // An engine intervention is asked for or running (the handshake's request is on the bus).
  [[nodiscard]] bool intervening() const {
    return handshake_.state() == HandshakeState::active ||
           handshake_.state() == HandshakeState::requested;
  }
  [[nodiscard]] bool uses_speed_control() const { return c_.strategy != ShiftStrategy::max_power; }
  [[nodiscard]] bool clutch_reported_open(const SequencerInputs<Scalar>& in) const {
    return in.clutch_capacity_nm < c_.clutch_open_threshold_nm;
  }
  void set_capacity(Scalar wanted);
  // The engine request that gives the secondary shaft fill_w_l_dot_ with the clutch at
  // T_cl_nm in `gear` (0: neutral), within the request limits.
  void track_output(const SequencerInputs<Scalar>& in, const DrivelineModel<Scalar>& observer,
                    Scalar T_cl_nm, int gear);
  void want_engine(InterventionMode mode, Scalar torque_nm, bool fast_path = false) {
    wanted_ = {mode, torque_nm, fast_path};
  }

  // The calibration's timeouts in the step's time base (configure).
  struct Timeouts {
    std::int64_t release_ns = 0;
    std::int64_t neutral_ns = 0;
    std::int64_t gear_engage_ns = 0;
    std::int64_t ratio_change_ns = 0;
    std::int64_t ratio_change_plan_ns = 0;  // the planned end (ratio_change_time_s)
    std::int64_t clutch_engage_ns = 0;
    std::int64_t torque_restore_ns = 0;  // the ramp and its grace
    std::int64_t shift_ns = 0;
    std::int64_t abort_ns = 0;
    std::int64_t feedback_hold_ns = 0;
  };

  Calibration<Scalar> c_{};
  Timeouts timeouts_{};
  EngineHandshake<Scalar> handshake_{};
  EngineRequest<Scalar> wanted_{};  // what this step's phase asks of the engine
  SequencerOutputs<Scalar> out_{};
  std::int64_t now_ns_ = 0;            // this step's time
  std::int64_t phase_entered_ns_ = 0;  // the step the phase was entered in
  std::int64_t shift_started_ns_ = 0;  // the shift timer's start (a recovery restarts it)
  std::int64_t feedback_ok_ns_ = 0;    // the last step with usable feedback
  bool clock_pending_ = true;          // the clocks start at the next step (after a reset)
  bool entry_pending_ = false;         // the phase's first step has not run yet
  Scalar since_shift_s_{};
  int aborts_in_shift_ = 0;
  LaunchControl<Scalar> launch_{};              // Drive: locked, or the launch logic's clutch
  EngineSpeedControl<Scalar> speed_control_{};  // the ratio change's engine speed loop
  EngagementProfile<Scalar> engagement_{};      // the clutch engagement's profile and slip loop
  // Engine request ramp state (torque cut, speed control, restore).
  Scalar request_nm_{};
  Scalar restore_from_nm_{};
  // max_power's up shift tracking the output torque (upshift_fill_fraction): on in this
  // shift, and the secondary shaft's acceleration it keeps.
  bool tracking_ = false;
  Scalar fill_w_l_dot_{};
};

}  // namespace flyshift::firmware
