// The shift sequencer's phase machine as data: every transition it may take, each with its
// cause. ShiftSequencer::transition() is the one place a phase changes, and it records the
// transition it took (SequencerOutputs::last_transition); a transition missing from this
// table is a programming error, counted in SequencerOutputs::unlisted_transitions (the unit
// tests require none). The drawing below is the table, line for line: a test reads this file
// and compares (tests/firmware/test_shift_transitions.cpp), so the two cannot drift apart.
//
// Up and down shifts take the same path: Drive, the clutch released (the torque handed to
// the planetary path, paper §3), neutral, the new gear engaged against the open clutch, the
// engine speed steered to the new gear (strategies with speed control; the flywheel gives or
// takes the energy), the clutch closed on a slip profile, the torque restored. Every phase
// of a shift has a timeout and aborts without feedback (the torque restore rides through),
// the shift timer guards the whole, and the abort recovers or ends in the safe state.
//
// transitions (from --cause--> to; "any": from every phase):
//   drive          --shift_requested----------> clutch_release
//   clutch_release --clutch_open--------------> neutral
//   clutch_release --release_timeout----------> abort
//   clutch_release --feedback_lost------------> abort
//   clutch_release --shift_timeout------------> abort
//   neutral        --neutral_reached----------> gear_engage
//   neutral        --neutral_timeout----------> abort
//   neutral        --feedback_lost------------> abort
//   neutral        --shift_timeout------------> abort
//   gear_engage    --gear_engaged-------------> ratio_change
//   gear_engage    --gear_engaged-------------> clutch_engage
//   gear_engage    --gear_engage_timeout------> abort
//   gear_engage    --feedback_lost------------> abort
//   gear_engage    --shift_timeout------------> abort
//   ratio_change   --speeds_matched-----------> clutch_engage
//   ratio_change   --handover_planned---------> clutch_engage
//   ratio_change   --ratio_change_timeout-----> clutch_engage
//   ratio_change   --engine_unavailable-------> clutch_engage
//   ratio_change   --feedback_lost------------> abort
//   ratio_change   --shift_timeout------------> abort
//   clutch_engage  --locked-------------------> torque_restore
//   clutch_engage  --clutch_engage_timeout----> abort
//   clutch_engage  --feedback_lost------------> abort
//   clutch_engage  --shift_timeout------------> abort
//   torque_restore --restored-----------------> drive
//   torque_restore --shift_timeout------------> abort
//   abort          --recovered_in_neutral-----> gear_engage
//   abort          --recovered_shift----------> clutch_release
//   abort          --recovered_in_gear--------> clutch_engage
//   abort          --second_abort-------------> safe_state
//   abort          --abort_timeout------------> safe_state
//   any            --safe_state_requested-----> safe_state
//   any            --resumed_mid_shift--------> abort
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace flyshift::firmware {

enum class ShiftPhase : std::uint8_t {
  drive = 0,
  clutch_release = 1,
  neutral = 2,
  gear_engage = 3,
  ratio_change = 4,
  clutch_engage = 5,
  torque_restore = 6,
  abort = 7,
  safe_state = 8,  // latched: clutch open, gear held, no request (until reset)
};
inline constexpr int kShiftPhaseCount = 9;
// A transition's origin that stands for every phase (the safe state on demand, a restart).
inline constexpr auto kAnyPhase = static_cast<ShiftPhase>(0xFF);

enum class TransitionCause : std::uint8_t {
  none,
  shift_requested,
  clutch_open,
  release_timeout,
  feedback_lost,
  shift_timeout,
  neutral_reached,
  neutral_timeout,
  gear_engaged,
  gear_engage_timeout,
  speeds_matched,
  ratio_change_timeout,
  engine_unavailable,
  locked,
  clutch_engage_timeout,
  restored,
  recovered_in_neutral,
  recovered_shift,
  recovered_in_gear,
  second_abort,
  abort_timeout,
  safe_state_requested,
  resumed_mid_shift,
  handover_planned,  // the ratio change's planned end: the clutch closes the slip that is left
};

struct ShiftTransition {
  ShiftPhase from = ShiftPhase::drive;
  ShiftPhase to = ShiftPhase::drive;
  TransitionCause cause = TransitionCause::none;
};

inline constexpr std::array<ShiftTransition, 33> kShiftTransitions{{
    {ShiftPhase::drive, ShiftPhase::clutch_release, TransitionCause::shift_requested},
    {ShiftPhase::clutch_release, ShiftPhase::neutral, TransitionCause::clutch_open},
    {ShiftPhase::clutch_release, ShiftPhase::abort, TransitionCause::release_timeout},
    {ShiftPhase::clutch_release, ShiftPhase::abort, TransitionCause::feedback_lost},
    {ShiftPhase::clutch_release, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::neutral, ShiftPhase::gear_engage, TransitionCause::neutral_reached},
    {ShiftPhase::neutral, ShiftPhase::abort, TransitionCause::neutral_timeout},
    {ShiftPhase::neutral, ShiftPhase::abort, TransitionCause::feedback_lost},
    {ShiftPhase::neutral, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::gear_engage, ShiftPhase::ratio_change, TransitionCause::gear_engaged},
    {ShiftPhase::gear_engage, ShiftPhase::clutch_engage, TransitionCause::gear_engaged},
    {ShiftPhase::gear_engage, ShiftPhase::abort, TransitionCause::gear_engage_timeout},
    {ShiftPhase::gear_engage, ShiftPhase::abort, TransitionCause::feedback_lost},
    {ShiftPhase::gear_engage, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::ratio_change, ShiftPhase::clutch_engage, TransitionCause::speeds_matched},
    {ShiftPhase::ratio_change, ShiftPhase::clutch_engage, TransitionCause::handover_planned},
    {ShiftPhase::ratio_change, ShiftPhase::clutch_engage, TransitionCause::ratio_change_timeout},
    {ShiftPhase::ratio_change, ShiftPhase::clutch_engage, TransitionCause::engine_unavailable},
    {ShiftPhase::ratio_change, ShiftPhase::abort, TransitionCause::feedback_lost},
    {ShiftPhase::ratio_change, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::clutch_engage, ShiftPhase::torque_restore, TransitionCause::locked},
    {ShiftPhase::clutch_engage, ShiftPhase::abort, TransitionCause::clutch_engage_timeout},
    {ShiftPhase::clutch_engage, ShiftPhase::abort, TransitionCause::feedback_lost},
    {ShiftPhase::clutch_engage, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::torque_restore, ShiftPhase::drive, TransitionCause::restored},
    {ShiftPhase::torque_restore, ShiftPhase::abort, TransitionCause::shift_timeout},
    {ShiftPhase::abort, ShiftPhase::gear_engage, TransitionCause::recovered_in_neutral},
    {ShiftPhase::abort, ShiftPhase::clutch_release, TransitionCause::recovered_shift},
    {ShiftPhase::abort, ShiftPhase::clutch_engage, TransitionCause::recovered_in_gear},
    {ShiftPhase::abort, ShiftPhase::safe_state, TransitionCause::second_abort},
    {ShiftPhase::abort, ShiftPhase::safe_state, TransitionCause::abort_timeout},
    {kAnyPhase, ShiftPhase::safe_state, TransitionCause::safe_state_requested},
    {kAnyPhase, ShiftPhase::abort, TransitionCause::resumed_mid_shift},
}};

// The transition from `from` to `to` for `cause` is in the table.
[[nodiscard]] constexpr bool is_listed(ShiftPhase from, ShiftPhase to, TransitionCause cause) {
  return std::ranges::any_of(kShiftTransitions, [&](const ShiftTransition& t) {
    return (t.from == from || t.from == kAnyPhase) && t.to == to && t.cause == cause;
  });
}

// The names the table's drawing and the DBC use (TCU_Status.ShiftPhase's values are the
// phases' numbers).
[[nodiscard]] constexpr const char* phase_name(ShiftPhase phase) {
  switch (phase) {
    case ShiftPhase::drive:
      return "drive";
    case ShiftPhase::clutch_release:
      return "clutch_release";
    case ShiftPhase::neutral:
      return "neutral";
    case ShiftPhase::gear_engage:
      return "gear_engage";
    case ShiftPhase::ratio_change:
      return "ratio_change";
    case ShiftPhase::clutch_engage:
      return "clutch_engage";
    case ShiftPhase::torque_restore:
      return "torque_restore";
    case ShiftPhase::abort:
      return "abort";
    case ShiftPhase::safe_state:
      return "safe_state";
  }
  return phase == kAnyPhase ? "any" : "?";
}

[[nodiscard]] constexpr const char* cause_name(TransitionCause cause) {
  switch (cause) {
    case TransitionCause::none:
      return "none";
    case TransitionCause::shift_requested:
      return "shift_requested";
    case TransitionCause::clutch_open:
      return "clutch_open";
    case TransitionCause::release_timeout:
      return "release_timeout";
    case TransitionCause::feedback_lost:
      return "feedback_lost";
    case TransitionCause::shift_timeout:
      return "shift_timeout";
    case TransitionCause::neutral_reached:
      return "neutral_reached";
    case TransitionCause::neutral_timeout:
      return "neutral_timeout";
    case TransitionCause::gear_engaged:
      return "gear_engaged";
    case TransitionCause::gear_engage_timeout:
      return "gear_engage_timeout";
    case TransitionCause::speeds_matched:
      return "speeds_matched";
    case TransitionCause::ratio_change_timeout:
      return "ratio_change_timeout";
    case TransitionCause::handover_planned:
      return "handover_planned";
    case TransitionCause::engine_unavailable:
      return "engine_unavailable";
    case TransitionCause::locked:
      return "locked";
    case TransitionCause::clutch_engage_timeout:
      return "clutch_engage_timeout";
    case TransitionCause::restored:
      return "restored";
    case TransitionCause::recovered_in_neutral:
      return "recovered_in_neutral";
    case TransitionCause::recovered_shift:
      return "recovered_shift";
    case TransitionCause::recovered_in_gear:
      return "recovered_in_gear";
    case TransitionCause::second_abort:
      return "second_abort";
    case TransitionCause::abort_timeout:
      return "abort_timeout";
    case TransitionCause::safe_state_requested:
      return "safe_state_requested";
    case TransitionCause::resumed_mid_shift:
      return "resumed_mid_shift";
  }
  return "?";
}

}  // namespace flyshift::firmware
