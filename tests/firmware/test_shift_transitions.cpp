// The shift machine's table (shift_transitions.hpp) against its drawing and against the
// sequencer: the drawing in the header is the table line for line, and every transition of
// the table has a scenario here that takes it (the list is the table's: a row without a
// scenario fails). The rig checks after every step that no transition outside the table
// was taken. In double, float and Q40_24.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "sequencer_rig.hpp"

namespace flyshift::firmware {
namespace {

using test::Rig;

// --- The drawing ------------------------------------------------------------------------

std::string name_of(const ShiftTransition& t) {
  return std::string(phase_name(t.from)) + " --" + cause_name(t.cause) + "--> " + phase_name(t.to);
}

TEST(ShiftTransitions, TheHeadersDrawingIsTheTable) {
  std::ifstream header(FLYSHIFT_FIRMWARE_INCLUDE_DIR "/flyshift/firmware/shift_transitions.hpp");
  ASSERT_TRUE(header) << "cannot read shift_transitions.hpp";
  const std::regex line_pattern(R"(^//\s+(\w+)\s+--(\w+)-*>\s+(\w+)\s*$)");
  std::vector<std::string> drawn;
  std::string line;
  while (std::getline(header, line)) {
    std::smatch m;
    if (std::regex_match(line, m, line_pattern)) {
      drawn.push_back(m[1].str() + " --" + m[2].str() + "--> " + m[3].str());
    }
  }
  std::vector<std::string> listed;
  for (const ShiftTransition& t : kShiftTransitions)
    listed.push_back(name_of(t));
  EXPECT_EQ(drawn, listed) << "redraw the header's diagram from kShiftTransitions";
}

TEST(ShiftTransitions, EveryRowIsDistinctAndNamed) {
  std::set<std::tuple<int, int, int>> rows;
  for (const ShiftTransition& t : kShiftTransitions) {
    EXPECT_TRUE(
        rows.emplace(static_cast<int>(t.from), static_cast<int>(t.to), static_cast<int>(t.cause))
            .second)
        << name_of(t) << " twice";
    EXPECT_STRNE(phase_name(t.to), "?");
    EXPECT_STRNE(cause_name(t.cause), "?");
    EXPECT_NE(t.cause, TransitionCause::none);
    EXPECT_NE(t.to, kAnyPhase);
  }
}

TEST(ShiftTransitions, IsListedKnowsTheTableAndTheWildcard) {
  EXPECT_TRUE(
      is_listed(ShiftPhase::drive, ShiftPhase::clutch_release, TransitionCause::shift_requested));
  EXPECT_FALSE(is_listed(ShiftPhase::drive, ShiftPhase::neutral, TransitionCause::clutch_open));
  EXPECT_FALSE(is_listed(ShiftPhase::neutral, ShiftPhase::abort, TransitionCause::locked));
  // "any" rows hold from every phase.
  for (int p = 0; p < kShiftPhaseCount; ++p) {
    EXPECT_TRUE(is_listed(static_cast<ShiftPhase>(p), ShiftPhase::safe_state,
                          TransitionCause::safe_state_requested));
  }
}

// --- A scenario for each row --------------------------------------------------------------

template <typename Scalar>
struct Scenario {
  ShiftTransition transition;
  void (*run)(Rig<Scalar>&);
};

template <typename Scalar>
void stuck_clutch(Rig<Scalar>& r) {
  r.echo_clutch = false;
  r.in.clutch_capacity_nm = r.s(100.0);
}
template <typename Scalar>
void shift_timeout(Rig<Scalar>& r, double seconds, ShiftStrategy strategy) {
  r.c.strategy = strategy;
  r.c.shift_timeout_s = r.s(seconds);
  r.configure();
}
template <typename Scalar>
void hold_slip_until(Rig<Scalar>& r, ShiftPhase phase, double slip_rpm, int max_steps) {
  for (int k = 0; k < max_steps && r.phase() != phase; ++k) {
    r.engine_at_gear(2, slip_rpm);
    r.step();
  }
}
template <typename Scalar>
void lock_now(Rig<Scalar>& r) {
  r.engine_at_gear(2, 0.0);
  r.echo_clutch = false;
  r.in.clutch_capacity_nm = r.s(120.0);
  r.step();
}
template <typename Scalar>
void min_slip(Rig<Scalar>& r) {
  r.c.strategy = ShiftStrategy::min_slip;
  r.configure();
}

template <typename S>
std::vector<Scenario<S>> scenarios() {
  using P = ShiftPhase;
  using C = TransitionCause;
  return {
      {{P::drive, P::clutch_release, C::shift_requested},
       [](Rig<S>& r) { r.upshift_into(P::clutch_release); }},
      {{P::clutch_release, P::neutral, C::clutch_open},
       [](Rig<S>& r) { r.upshift_into(P::neutral); }},
      {{P::clutch_release, P::abort, C::release_timeout},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_release);
         stuck_clutch(r);
         r.run_until(P::abort);
       }},
      {{P::clutch_release, P::abort, C::feedback_lost},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_release);
         r.in.feedback_ok = false;
         r.step();
       }},
      {{P::clutch_release, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.1, ShiftStrategy::max_power);
         r.upshift_into(P::clutch_release);
         stuck_clutch(r);
         r.run_until(P::abort);
       }},
      {{P::neutral, P::gear_engage, C::neutral_reached},
       [](Rig<S>& r) { r.upshift_into(P::gear_engage); }},
      {{P::neutral, P::abort, C::neutral_timeout},
       [](Rig<S>& r) {
         r.echo_gear = false;
         r.upshift_into(P::neutral);
         r.run_until(P::abort);
       }},
      {{P::neutral, P::abort, C::feedback_lost},
       [](Rig<S>& r) {
         r.echo_gear = false;
         r.upshift_into(P::neutral);
         r.in.feedback_ok = false;
         r.step();
       }},
      {{P::neutral, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.1, ShiftStrategy::max_power);
         r.echo_gear = false;
         r.upshift_into(P::neutral);
         r.run_until(P::abort);
       }},
      {{P::gear_engage, P::ratio_change, C::gear_engaged},
       [](Rig<S>& r) {
         min_slip(r);
         r.upshift_into(P::ratio_change);
       }},
      {{P::gear_engage, P::clutch_engage, C::gear_engaged},
       [](Rig<S>& r) { r.upshift_into(P::clutch_engage); }},
      {{P::gear_engage, P::abort, C::gear_engage_timeout},
       [](Rig<S>& r) {
         r.upshift_into(P::gear_engage);
         r.echo_gear = false;
         r.in.engaged_gear = 0;
         r.run_until(P::abort);
       }},
      {{P::gear_engage, P::abort, C::feedback_lost},
       [](Rig<S>& r) {
         r.upshift_into(P::gear_engage);
         r.echo_gear = false;
         r.in.feedback_ok = false;
         r.step();
       }},
      {{P::gear_engage, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.1, ShiftStrategy::max_power);
         r.upshift_into(P::gear_engage);
         r.echo_gear = false;
         r.in.engaged_gear = 0;
         r.run_until(P::abort);
       }},
      {{P::ratio_change, P::clutch_engage, C::speeds_matched},
       [](Rig<S>& r) {
         min_slip(r);
         r.upshift_into(P::ratio_change);
         r.engine_at_gear(2, 250.0);
         r.step();
       }},
      {{P::ratio_change, P::clutch_engage, C::handover_planned},
       [](Rig<S>& r) {
         min_slip(r);
         r.upshift_into(P::ratio_change);
         hold_slip_until(r, P::clutch_engage, 1000.0, 2000);
       }},
      // The timeout only guards: it is reached with a plan beyond it (which the calibration
      // check refuses; the sequencer alone does not check it).
      {{P::ratio_change, P::clutch_engage, C::ratio_change_timeout},
       [](Rig<S>& r) {
         r.c.strategy = ShiftStrategy::min_slip;
         r.c.ratio_change_time_s = from_double<S>(5.0);
         r.configure();
         r.upshift_into(P::ratio_change);
         hold_slip_until(r, P::clutch_engage, 1000.0, 2000);
       }},
      {{P::ratio_change, P::clutch_engage, C::engine_unavailable},
       [](Rig<S>& r) {
         min_slip(r);
         r.echo_acknowledgement = false;
         r.upshift_into(P::ratio_change);
         hold_slip_until(r, P::clutch_engage, 1000.0, 500);
       }},
      {{P::ratio_change, P::abort, C::feedback_lost},
       [](Rig<S>& r) {
         min_slip(r);
         r.upshift_into(P::ratio_change);
         r.in.feedback_ok = false;
         r.step();
       }},
      {{P::ratio_change, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.15, ShiftStrategy::min_slip);
         r.upshift_into(P::ratio_change);
         hold_slip_until(r, P::abort, 1000.0, 500);
       }},
      {{P::clutch_engage, P::torque_restore, C::locked},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_engage);
         lock_now(r);
       }},
      {{P::clutch_engage, P::abort, C::clutch_engage_timeout},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_engage);
         hold_slip_until(r, P::abort, 500.0, 3000);
       }},
      {{P::clutch_engage, P::abort, C::feedback_lost},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_engage);
         r.in.feedback_ok = false;
         r.run_until(P::abort, 200);
       }},
      {{P::clutch_engage, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.2, ShiftStrategy::max_power);
         r.upshift_into(P::clutch_engage);
         hold_slip_until(r, P::abort, 500.0, 500);
       }},
      {{P::torque_restore, P::drive, C::restored},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_engage);
         lock_now(r);
         r.run_until(P::drive);
       }},
      {{P::torque_restore, P::abort, C::shift_timeout},
       [](Rig<S>& r) {
         shift_timeout(r, 0.1, ShiftStrategy::max_power);
         r.upshift_into(P::clutch_engage);
         lock_now(r);
         r.run_until(P::abort, 200);
       }},
      {{P::abort, P::gear_engage, C::recovered_in_neutral},
       [](Rig<S>& r) {
         r.upshift_into(P::gear_engage);
         r.echo_gear = false;
         r.in.engaged_gear = 0;
         r.run_until(P::abort);
         r.run_until(P::gear_engage, 200);
       }},
      {{P::abort, P::clutch_release, C::recovered_shift},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_release);
         r.echo_gear = false;
         r.in.feedback_ok = false;
         r.step();
         r.in.feedback_ok = true;
         r.run_until(P::clutch_release, 300);
       }},
      {{P::abort, P::clutch_engage, C::recovered_in_gear},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_release);
         r.echo_gear = false;
         stuck_clutch(r);
         r.run_until(P::abort);
         r.in.clutch_capacity_nm = S{};
         r.echo_clutch = true;
         r.run_until(P::clutch_engage, 300);
       }},
      {{P::abort, P::safe_state, C::second_abort},
       [](Rig<S>& r) {
         r.upshift_into(P::gear_engage);
         r.echo_gear = false;
         r.in.engaged_gear = 0;
         r.run_until(P::abort);
         r.run_until(P::gear_engage);
         r.run_until(P::abort);
         r.run_until(P::safe_state, 200);
       }},
      {{P::abort, P::safe_state, C::abort_timeout},
       [](Rig<S>& r) {
         r.upshift_into(P::clutch_release);
         stuck_clutch(r);
         r.run_until(P::abort);
         r.run_until(P::safe_state, 4000);
       }},
      {{kAnyPhase, P::safe_state, C::safe_state_requested},
       [](Rig<S>& r) {
         r.upshift_into(P::neutral);
         r.sequencer.enter_safe_state();
         r.record();
       }},
      {{kAnyPhase, P::abort, C::resumed_mid_shift},
       [](Rig<S>& r) {
         r.sequencer.resume(2, r.s(150.0), false);
         r.record();
       }},
  };
}

template <typename Scalar>
class ShiftMachine : public ::testing::Test {};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(ShiftMachine, Scalars);

// The list of transitions to take is the table: a row added without a scenario fails here.
TYPED_TEST(ShiftMachine, EveryTransitionOfTheTableIsTakenByItsScenario) {
  const std::vector<Scenario<TypeParam>> all = scenarios<TypeParam>();
  for (const ShiftTransition& row : kShiftTransitions) {
    SCOPED_TRACE(name_of(row));
    const Scenario<TypeParam>* scenario = nullptr;
    for (const Scenario<TypeParam>& s : all) {
      if (s.transition.from == row.from && s.transition.to == row.to &&
          s.transition.cause == row.cause) {
        scenario = &s;
      }
    }
    ASSERT_NE(scenario, nullptr) << "no scenario takes this transition";
    Rig<TypeParam> rig;
    scenario->run(rig);
    // An "any" row is taken from the phase the scenario was in.
    bool taken = false;
    for (const ShiftTransition& t : rig.taken) {
      taken = taken || ((row.from == kAnyPhase || t.from == row.from) && t.to == row.to &&
                        t.cause == row.cause);
    }
    EXPECT_TRUE(taken) << "last: " << name_of(rig.out().last_transition);
  }
}

TYPED_TEST(ShiftMachine, EveryScenarioIsARowOfTheTable) {
  for (const Scenario<TypeParam>& s : scenarios<TypeParam>()) {
    bool listed = false;
    for (const ShiftTransition& row : kShiftTransitions) {
      listed = listed || (row.from == s.transition.from && row.to == s.transition.to &&
                          row.cause == s.transition.cause);
    }
    EXPECT_TRUE(listed) << name_of(s.transition);
  }
}

}  // namespace
}  // namespace flyshift::firmware
