// The fault-injection matrix (SIL): one row a fault, when it starts, and the reaction the
// TCU must show, checked against the plant's truth. The README's reaction table
// ("Degraded modes") lists the same rows. Every row runs the short up shift (the 1 -> 2
// shift from about 1.0 s to 2.8 s, from 38.5 km/h at TVO 0.7) and checks:
//   - no safety invariant broken at any step (SafetyInvariants: gear moves only against an
//     open clutch, engine requests only in a shift's handshake, no lock-up with slip, a lost
//     message leads to its mode, and the TCU's own frames on their TX schedule);
//   - the documented mode reached within the row's deadline from the fault's start (or,
//     for a tolerated fault, Normal throughout), with its TCU_Faults flag;
//   - what it sends from then on: no engine request in LimpHome and SafeState; in SafeState
//     the clutch commanded open, the gear held and TcuReady 0;
//   - the mode and the car's true gear at the end (for a short fault, also by when the shift
//     must be over).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/hal/clock.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"

namespace flyshift::sim {
namespace {

namespace can = flyshift::can;
using firmware::FaultReport;
using firmware::OperatingMode;

using hal::kNsPerMs;

enum class Injection : std::uint8_t {
  vehicle,      // VehicleFaults switched on at start_s (and off at end_s)
  bus_off,      // the TCU's controller bus-off at start_s, restarted at end_s
  babbler,      // a node floods foreign ids at 100 % bus load from start_s
  reset,        // the TCU power-cycles at start_s
  calibration,  // the TCU starts with a corrupted calibration
};

struct FaultRow {
  const char* name;
  Injection injection = Injection::vehicle;
  double start_s = 1.5;
  double end_s = 0.0;  // 0: the fault stays
  void (*apply)(plant::VehicleFaults&) = nullptr;
  OperatingMode mode = OperatingMode::normal;  // at least this severe (Normal: throughout)
  double deadline_ms = 0.0;                    // from start_s
  bool FaultReport::*flag = nullptr;           // set after the fault (nullptr: none needed)
  OperatingMode final_mode = OperatingMode::normal;
  int final_gear = -1;  // the plant's true gear at the end (-1: not judged)
  double t_end_s = 3.5;
  bool clutch_only = false;    // no engine intervention after the fault (ECU faults)
  double in_drive_by_s = 0.0;  // > 0: the shift over by then (Drive, the box in final_gear)
  // The clutch command kept while the TCU is LimpHome after the fault: never Open, never below
  // what it was as the mode was entered (a shift that rides through a short loss instead of
  // aborting).
  bool clutch_kept = false;
  firmware::ShiftStrategy strategy = firmware::ShiftStrategy::max_power;
  // The gap-filling calibration of max_power (tools/sim/scenarios/closed_loop/upshift_fill.toml):
  // the whole matrix runs again with it (kFillRows).
  bool gap_filling = false;
};

void PrintTo(const FaultRow& row, std::ostream* os) {
  *os << row.name;
}

int severity(OperatingMode mode) {
  switch (mode) {
    case OperatingMode::init:
      return -1;
    case OperatingMode::normal:
      return 0;
    case OperatingMode::degraded:
      return 1;
    case OperatingMode::limp_home:
      return 2;
    case OperatingMode::safe_state:
      return 3;
  }
  return 0;
}

scenario::Scenario short_upshift(double t_end_s) {
  auto loaded = scenario::load_scenario(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml");
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message());
  scenario::Scenario s = loaded.value();
  s.v0_kmh = 38.5;
  s.t_end_s = t_end_s;
  return s;
}

// What the TCU sent, decoded, at one step.
struct SentView {
  bool engine_request_active = false;
  bool has_engine_request = false;
  bool tcu_ready = true;
  bool has_clutch = false;
  bool clutch_open = false;
  bool has_gear = false;
  bool gear_hold = false;
  bool clutch_hold = false;
  double clutch_capacity_nm = 0.0;
};

SentView decode(std::span<const hal::CanFrame> sent) {
  SentView v;
  for (const hal::CanFrame& f : sent) {
    if (f.id == can::TCU_EngineRequest::kFrameId) {
      can::TCU_EngineRequest::Physical<double> m{};
      static_cast<void>(can::TCU_EngineRequest::unpack(f.payload(), m));
      v.has_engine_request = true;
      v.engine_request_active =
          m.TorqueInterventionMode != can::TCU_EngineRequest::TorqueInterventionModeValue::None;
      v.tcu_ready = m.TcuReady;
    } else if (f.id == can::TCU_ClutchCommand::kFrameId) {
      can::TCU_ClutchCommand::Physical<double> m{};
      static_cast<void>(can::TCU_ClutchCommand::unpack(f.payload(), m));
      v.has_clutch = true;
      v.clutch_open = m.ClutchControlMode == can::TCU_ClutchCommand::ClutchControlModeValue::Open;
      v.clutch_hold = m.ClutchControlMode == can::TCU_ClutchCommand::ClutchControlModeValue::Hold;
      v.clutch_capacity_nm = m.ClutchCapacityTarget_Nm;
    } else if (f.id == can::TCU_GearCommand::kFrameId) {
      can::TCU_GearCommand::Physical<double> m{};
      static_cast<void>(can::TCU_GearCommand::unpack(f.payload(), m));
      v.has_gear = true;
      v.gear_hold = m.GearActuatorRequest == can::TCU_GearCommand::GearActuatorRequestValue::Hold;
    }
  }
  return v;
}

// A frame of the babbling node: foreign ids (outside the contract) with 8 bytes.
hal::CanFrame babble(std::uint32_t n) {
  std::array<std::uint8_t, 8> payload{};
  for (std::size_t k = 0; k < payload.size(); ++k)
    payload[k] = static_cast<std::uint8_t>(n * 31U + k);
  // Ids 0x600..0x6FF: none of flyshift.dbc's (which end at 0x410 and the HIL ids).
  return hal::CanFrame::classic(0x600U + (n & 0xFFU), payload);
}

class FaultMatrix : public ::testing::TestWithParam<FaultRow> {};

TEST_P(FaultMatrix, ReactsAsTheReadmeSays) {
  const FaultRow& row = GetParam();
  scenario::Scenario s = short_upshift(row.t_end_s);
  auto configuration = scenario::build_configuration(s);
  ASSERT_TRUE(configuration.ok());
  auto built = build_calibration(s, configuration.value(), false);
  ASSERT_TRUE(built.ok());
  firmware::Calibration<double> calibration = built.value();
  calibration.strategy = row.strategy;
  if (row.gap_filling) {
    calibration.upshift_fill_fraction = 1.0;
    calibration.engage_capacity_fraction = 0.9;
    calibration.upshift_torque_lead_s = 0.3;
  }
  const auto start_ns = static_cast<std::int64_t>(std::llround(row.start_s * 1e9));
  const auto end_ns = static_cast<std::int64_t>(std::llround(row.end_s * 1e9));
  const bool ends = row.end_s > 0.0;

  ClosedLoopHooks hooks;
  switch (row.injection) {
    case Injection::vehicle: {
      bool on = false;
      hooks.before_step = [&, on](std::int64_t now_ns, plant::VehicleCanAdapter& vehicle) mutable {
        const bool wanted = now_ns >= start_ns && !(ends && now_ns >= end_ns);
        if (wanted == on) return;
        plant::VehicleFaults faults{};
        if (wanted) row.apply(faults);
        vehicle.set_faults(faults);
        on = wanted;
      };
      break;
    }
    case Injection::bus_off:
      hooks.tcu_controller = [&](std::int64_t now_ns, std::vector<hal::CanFrame>& errors) {
        hal::CanFrame e{};
        e.length = 8;
        if (now_ns == start_ns) {
          e.id = hal::can_error::kBusOff;
          errors.push_back(e);
        } else if (ends && now_ns == end_ns) {
          e.id = hal::can_error::kRestarted;
          errors.push_back(e);
        }
      };
      break;
    case Injection::babbler: {
      // 100 % of 500 kbit/s: an 8-byte standard frame is at least 111 bits (without
      // stuffing), 4504 frames/s; the babbler sends 9 frames every 2 ms (4500/s).
      std::uint32_t n = 0;
      hooks.other_nodes = [&, n](std::int64_t now_ns, std::vector<hal::CanFrame>& frames) mutable {
        if (now_ns < start_ns) return;
        const int count = (now_ns / kNsPerMs) % 2 == 0 ? 5 : 4;
        for (int k = 0; k < count; ++k)
          frames.push_back(babble(n++));
      };
      break;
    }
    case Injection::reset:
      hooks.reset_tcu = [&](std::int64_t now_ns) { return now_ns == start_ns; };
      break;
    case Injection::calibration:
      // A corrupted block: a value that is no number, one out of its limits.
      calibration.lockup_slip_rpm = std::numeric_limits<double>::quiet_NaN();
      calibration.clutch_hold_capacity_nm = 5000.0;
      break;
  }

  std::int64_t reached_ns = -1;
  std::int64_t in_drive_ns = -1;  // after the fault: Drive in final_gear from then
  int worst_after = -1;
  bool flag_seen = row.flag == nullptr;
  std::vector<std::string> problems;
  std::int64_t last_request_check_ns = -1;
  std::ostringstream phases;
  int last_phase = -1;
  OperatingMode last_mode = OperatingMode::init;
  // After a reset: Hold until the car's state is known, then a first command that starts
  // from the clutch as it is (learned from its report), in the gear the box has.
  bool learned = false;
  double kept_capacity_nm = -1.0;  // the clutch command as LimpHome began (clutch_kept rows)
  hooks.sink = [&](const StepView& view) {
    if (row.clutch_kept && view.now_ns >= start_ns &&
        view.diagnostics.mode == OperatingMode::limp_home) {
      const SentView sent = decode(view.sent);
      if (sent.has_clutch && kept_capacity_nm < 0.0) kept_capacity_nm = sent.clutch_capacity_nm;
      if (sent.has_clutch && (sent.clutch_open || sent.clutch_capacity_nm < kept_capacity_nm) &&
          problems.size() < 5) {
        problems.push_back("the clutch command dropped to " +
                           std::to_string(sent.clutch_capacity_nm) + " N m (from " +
                           std::to_string(kept_capacity_nm) +
                           ") at t=" + std::to_string(static_cast<double>(view.now_ns) * 1e-9));
      }
    }
    if (row.injection == Injection::reset && view.now_ns >= start_ns && !learned) {
      const SentView sent = decode(view.sent);
      const model::PlantTruth& truth = view.output.truth;
      if (view.diagnostics.mode == OperatingMode::init) {
        if (sent.has_clutch && !sent.clutch_hold) problems.push_back("no Hold while in Init");
        if (sent.has_gear && !sent.gear_hold) problems.push_back("gear moved while in Init");
      } else if (sent.has_clutch) {
        learned = true;
        if (std::abs(sent.clutch_capacity_nm - truth.clutch_capacity_nm) > 20.0 ||
            view.diagnostics.signals.engaged_gear != truth.mechanical_gear) {
          problems.push_back(
              "first command after the reset: " + std::to_string(sent.clutch_capacity_nm) +
              " N m in gear " + std::to_string(view.diagnostics.signals.engaged_gear) +
              ", the car has " + std::to_string(truth.clutch_capacity_nm) + " N m in gear " +
              std::to_string(truth.mechanical_gear));
        }
        std::printf(
            "[ %s ] after the reset: Hold for %.0f ms, then %.1f N m (clutch at %.1f N m, "
            "gear %d)\n",
            row.name, static_cast<double>(view.now_ns - start_ns) * 1e-6, sent.clutch_capacity_nm,
            truth.clutch_capacity_nm, truth.mechanical_gear);
      }
    }
    const firmware::TcuDiagnostics<double>& d = view.diagnostics;
    if (row.in_drive_by_s > 0.0 && in_drive_ns < 0 &&
        d.sequencer.phase == firmware::ShiftPhase::drive &&
        view.output.truth.mechanical_gear == row.final_gear && view.now_ns > start_ns) {
      in_drive_ns = view.now_ns;
    }
    const int phase = static_cast<int>(d.sequencer.phase);
    if (phase != last_phase || d.mode != last_mode) {
      phases << " " << static_cast<double>(view.now_ns) * 1e-9 << "s:" << phase << "/"
             << firmware::operating_mode_name(d.mode);
      last_phase = phase;
      last_mode = d.mode;
    }
    const std::int64_t from_ns = row.injection == Injection::calibration ? 0 : start_ns;
    if (view.now_ns < from_ns) {
      // Before the fault the TCU is Normal once started.
      if (view.now_ns > 100 * kNsPerMs && d.mode != OperatingMode::normal && problems.size() < 5) {
        problems.push_back("not Normal before the fault at t=" +
                           std::to_string(static_cast<double>(view.now_ns) * 1e-9));
      }
      return;
    }
    worst_after = std::max(worst_after, severity(d.mode));
    if (reached_ns < 0 && row.mode != OperatingMode::normal &&
        severity(d.mode) >= severity(row.mode)) {
      reached_ns = view.now_ns;
    }
    if (row.flag != nullptr && d.faults.*row.flag) flag_seen = true;
    const SentView sent = decode(view.sent);
    const bool settled = reached_ns >= 0 && view.now_ns > reached_ns + 10 * kNsPerMs;
    if (settled && sent.has_engine_request && problems.size() < 5) {
      const bool quiet = d.mode == OperatingMode::limp_home || d.mode == OperatingMode::safe_state;
      if ((quiet || row.clutch_only) && sent.engine_request_active) {
        problems.push_back("engine request in " + std::string(operating_mode_name(d.mode)) +
                           " at t=" + std::to_string(static_cast<double>(view.now_ns) * 1e-9));
      }
      last_request_check_ns = view.now_ns;
    }
    if (d.mode == OperatingMode::safe_state && problems.size() < 5) {
      if ((sent.has_clutch && !sent.clutch_open) || (sent.has_gear && !sent.gear_hold) ||
          (sent.has_engine_request && sent.tcu_ready)) {
        problems.push_back("SafeState but not clutch Open / gear Hold / TcuReady 0 at t=" +
                           std::to_string(static_cast<double>(view.now_ns) * 1e-9));
      }
    }
  };

  const ClosedLoopResult r = run_closed_loop(s, configuration.value(), calibration, hooks);
  const std::string timeline = "phase/mode timeline:" + phases.str();
  EXPECT_EQ(r.safety.violations, 0U) << r.safety.format() << timeline;
  EXPECT_GT(r.safety.steps_checked, 1000U);
  for (const std::string& problem : problems)
    ADD_FAILURE() << problem << "\n" << timeline;
  if (row.mode == OperatingMode::normal) {
    EXPECT_EQ(worst_after, 0) << "a tolerated fault: Normal throughout\n" << timeline;
  } else {
    ASSERT_GE(reached_ns, 0) << "never reached " << operating_mode_name(row.mode) << "\n"
                             << timeline;
    const double took_ms =
        static_cast<double>(reached_ns - (row.injection == Injection::calibration ? 0 : start_ns)) *
        1e-6;
    EXPECT_LE(took_ms, row.deadline_ms)
        << operating_mode_name(row.mode) << " after " << took_ms << " ms\n"
        << timeline;
    RecordProperty("reaction_ms", std::to_string(took_ms));
    std::printf("[ %s ] %s after %.0f ms (deadline %.0f ms)\n", row.name,
                operating_mode_name(row.mode), took_ms, row.deadline_ms);
  }
  EXPECT_TRUE(flag_seen) << "its TCU_Faults flag never set\n" << timeline;
  if (row.injection == Injection::reset) {
    EXPECT_TRUE(learned) << "never left Init after the reset\n" << timeline;
  }
  EXPECT_EQ(r.final_diagnostics.mode, row.final_mode)
      << operating_mode_name(r.final_diagnostics.mode) << "\n"
      << timeline;
  if (row.final_gear >= 0) {
    EXPECT_EQ(r.summary.final_gear, row.final_gear) << timeline;
  }
  if (row.in_drive_by_s > 0.0) {
    const double in_drive_s = static_cast<double>(in_drive_ns) * 1e-9;
    EXPECT_TRUE(in_drive_ns >= 0 && in_drive_s <= row.in_drive_by_s)
        << "the shift not over by " << row.in_drive_by_s << " s (Drive in gear " << row.final_gear
        << (in_drive_ns >= 0 ? " from " + std::to_string(in_drive_s) + " s" : " never") << ")\n"
        << timeline;
    if (in_drive_ns >= 0) {
      std::printf("[ %s ] in Drive, gear %d, from %.3f s\n", row.name, row.final_gear, in_drive_s);
    }
  }
  if (row.injection == Injection::babbler) {
    EXPECT_GT(r.final_diagnostics.foreign_frames, 8000U) << "the babble reached the TCU";
  }
  static_cast<void>(last_request_check_ns);
}

// Message faults: the frames of one message dropped, late, frozen (alive counter stops),
// corrupted (bad CRC) or out of range, from 1.5 s (mid-shift: the clutch is open).
template <std::uint32_t kId>
void drop(plant::VehicleFaults& f) {
  f.messages[kId].drop = true;
}
template <std::uint32_t kId>
void freeze(plant::VehicleFaults& f) {
  f.messages[kId].freeze_alive_counter = true;
}
template <std::uint32_t kId>
void bad_crc(plant::VehicleFaults& f) {
  f.messages[kId].corrupt_crc = true;
}
template <std::uint32_t kId>
void out_of_range(plant::VehicleFaults& f) {
  f.messages[kId].out_of_range = true;
}
template <std::uint32_t kId, std::uint32_t kMs>
void late(plant::VehicleFaults& f) {
  f.messages[kId].delay_ms = kMs;
}

void ecu_ignores(plant::VehicleFaults& f) {
  f.ecu_ignores_torque_requests = true;
}
void clutch_stuck_silent(plant::VehicleFaults& f) {
  f.clutch_stuck = true;
  f.clutch_stuck_reported = false;
}
void clutch_stuck_reported(plant::VehicleFaults& f) {
  f.clutch_stuck = true;
}
void clutch_slow(plant::VehicleFaults& f) {
  f.clutch_slew_limit_nm_s = 300.0;  // a fifteenth of its data sheet's 4000 N m/s
}
void gear_stuck(plant::VehicleFaults& f) {
  f.gear_stuck = true;
}
void gear_no_engage(plant::VehicleFaults& f) {
  f.gear_fails_to_engage = true;
}
void gear_two(plant::VehicleFaults& f) {
  f.gear_reports_two_gears = true;
}
template <plant::SpeedSensor kSensor>
void sensor_stuck(plant::VehicleFaults& f) {
  f.speed_sensor(kSensor).stuck = true;
}
template <plant::SpeedSensor kSensor, int kRpm>
void sensor_noisy(plant::VehicleFaults& f) {
  f.speed_sensor(kSensor).noise_rpm = kRpm;
}
template <plant::SpeedSensor kSensor, int kPercent>
void sensor_scaled(plant::VehicleFaults& f) {
  f.speed_sensor(kSensor).gain = kPercent / 100.0;
}
template <int kSelector>
void selector(plant::VehicleFaults& f) {
  f.selector_override = kSelector;
}

constexpr OperatingMode kNormal = OperatingMode::normal;
constexpr OperatingMode kDegraded = OperatingMode::degraded;
constexpr OperatingMode kLimp = OperatingMode::limp_home;
constexpr OperatingMode kSafe = OperatingMode::safe_state;

// Three cycles of the message plus a step (the supervision's timeout; a fault may strike
// just after a frame).
constexpr double timeout_ms(std::uint32_t cycle_ms) {
  return 3.0 * cycle_ms + 1.0 + cycle_ms;
}

// clang-format off
const FaultRow kRows[] = {
    // --- Engine ECU -----------------------------------------------------------------------
    {.name = "ecu_status_lost", .apply = drop<can::ECU_EngineStatus::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::ecu_comms, .final_mode = kDegraded, .final_gear = 2, .clutch_only = true},
    {.name = "ecu_status_late_40ms", .end_s = 0.0, .apply = late<can::ECU_EngineStatus::kFrameId, 40>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2},
    {.name = "ecu_status_late_20ms_tolerated", .apply = late<can::ECU_EngineStatus::kFrameId, 20>, .mode = kNormal,
     .final_mode = kNormal, .final_gear = 2},
    {.name = "ecu_status_frozen_counter", .apply = freeze<can::ECU_EngineStatus::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::ecu_comms, .final_mode = kDegraded, .final_gear = 2, .clutch_only = true},
    {.name = "ecu_status_bad_crc", .apply = bad_crc<can::ECU_EngineStatus::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::ecu_comms, .final_mode = kDegraded, .final_gear = 2, .clutch_only = true},
    {.name = "ecu_status_out_of_range", .apply = out_of_range<can::ECU_EngineStatus::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::ecu_comms, .final_mode = kDegraded, .final_gear = 2, .clutch_only = true},
    {.name = "ecu_data_lost", .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::ecu_comms, .final_mode = kLimp},
    {.name = "ecu_data_frozen_counter", .apply = freeze<can::ECU_EngineData::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::ecu_comms, .final_mode = kLimp},
    {.name = "ecu_data_bad_crc", .apply = bad_crc<can::ECU_EngineData::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::ecu_comms, .final_mode = kLimp},
    // A short loss mid-shift (a late ECU after a stalled bus): LimpHome while stale, the shift
    // aborted, and once the frames are back it goes on into II - from the release, from
    // neutral, from the engagement - and is over by 3.2 s (3.03 s without the fault). Going
    // back to I would have repeated the shift only after min_time_between_shifts_s.
    {.name = "ecu_data_lost_30ms_in_release", .start_s = 1.05, .end_s = 1.08,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.2},
    {.name = "ecu_data_lost_30ms_in_neutral", .start_s = 1.2, .end_s = 1.23,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.2},
    {.name = "ecu_data_lost_30ms_in_engagement", .start_s = 1.6, .end_s = 1.63,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.05,
     .clutch_kept = true},
    {.name = "ecu_data_lost_200ms_in_engagement", .start_s = 1.6, .end_s = 1.8,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.4},
    {.name = "ecu_data_lost_30ms_in_torque_restore", .start_s = 2.85, .end_s = 2.88,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.05,
     .clutch_kept = true},
    // min_slip hands the engine torque back over the engagement (1.99 s to 2.90 s): the loss
    // ends that intervention, so the engagement aborts (no hold) and closes again; over at
    // 3.41 s (3.15 s without the fault).
    {.name = "ecu_data_lost_30ms_in_engagement_min_slip", .start_s = 2.4, .end_s = 2.43,
     .apply = drop<can::ECU_EngineData::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::ecu_comms, .final_mode = kNormal, .final_gear = 2, .t_end_s = 5.0,
     .in_drive_by_s = 3.6, .strategy = firmware::ShiftStrategy::min_slip},
    {.name = "clutch_status_lost_30ms_in_engagement", .start_s = 1.6, .end_s = 1.63,
     .apply = drop<can::CLU_ClutchStatus::kFrameId>, .mode = kLimp, .deadline_ms = timeout_ms(5),
     .flag = &FaultReport::clutch_comms, .final_mode = kNormal, .final_gear = 2, .in_drive_by_s = 3.05,
     .clutch_kept = true},
    // --- Clutch actuator ------------------------------------------------------------------
    {.name = "clutch_status_lost", .apply = drop<can::CLU_ClutchStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::clutch_comms, .final_mode = kLimp},
    {.name = "clutch_status_frozen_counter", .apply = freeze<can::CLU_ClutchStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::clutch_comms, .final_mode = kLimp},
    {.name = "clutch_status_bad_crc", .apply = bad_crc<can::CLU_ClutchStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::clutch_comms, .final_mode = kLimp},
    {.name = "clutch_status_out_of_range", .apply = out_of_range<can::CLU_ClutchStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::clutch_comms, .final_mode = kLimp},
    // --- Gear actuator --------------------------------------------------------------------
    {.name = "gear_status_lost", .apply = drop<can::GEA_GearStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::gear_comms, .final_mode = kLimp},
    {.name = "gear_status_frozen_counter", .apply = freeze<can::GEA_GearStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::gear_comms, .final_mode = kLimp},
    {.name = "gear_status_bad_crc", .apply = bad_crc<can::GEA_GearStatus::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::gear_comms, .final_mode = kLimp},
    // --- Speed sensors --------------------------------------------------------------------
    {.name = "output_speed_lost", .apply = drop<can::SPD_OutputSpeed::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::speed_sensors, .final_mode = kLimp},
    {.name = "output_speed_bad_crc", .apply = bad_crc<can::SPD_OutputSpeed::kFrameId>, .mode = kLimp,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::speed_sensors, .final_mode = kLimp},
    {.name = "primary_speed_lost", .apply = drop<can::SPD_PrimarySpeed::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "primary_speed_frozen_counter", .apply = freeze<can::SPD_PrimarySpeed::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "flywheel_speed_lost", .apply = drop<can::SPD_FlywheelSpeed::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "flywheel_speed_bad_crc", .apply = bad_crc<can::SPD_FlywheelSpeed::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    // --- Driver controls ------------------------------------------------------------------
    {.name = "driver_controls_lost", .apply = drop<can::DRV_DriverControls::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    {.name = "driver_controls_frozen_counter", .apply = freeze<can::DRV_DriverControls::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    {.name = "driver_controls_bad_crc", .apply = bad_crc<can::DRV_DriverControls::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    {.name = "driver_controls_out_of_range", .apply = out_of_range<can::DRV_DriverControls::kFrameId>, .mode = kDegraded,
     .deadline_ms = timeout_ms(10), .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    {.name = "ecu_ignores_torque_requests", .start_s = 0.0, .apply = ecu_ignores, .mode = kNormal,
     .final_mode = kNormal, .final_gear = 2},
    // Clutch actuator: stuck (silently: found by tracking) open in the shift's neutral phase,
    // closed in Drive before the shift; stuck and reporting it; slow.
    {.name = "clutch_stuck_open", .start_s = 1.2, .apply = clutch_stuck_silent, .mode = kLimp,
     .deadline_ms = 1200, .flag = &FaultReport::clutch_actuator, .final_mode = kLimp},
    {.name = "clutch_stuck_closed", .start_s = 0.5, .apply = clutch_stuck_silent, .mode = kLimp,
     .deadline_ms = 700, .flag = &FaultReport::clutch_actuator, .final_mode = kLimp, .final_gear = 1},
    {.name = "clutch_stuck_reported", .apply = clutch_stuck_reported, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::clutch_actuator, .final_mode = kLimp},
    {.name = "clutch_slow", .start_s = 0.5, .apply = clutch_slow, .mode = kLimp,
     .deadline_ms = 900, .flag = &FaultReport::clutch_actuator, .final_mode = kLimp},
    // Gear actuator: stuck in first (does not disengage), fails to engage second, reports a
    // gear and neutral at once.
    {.name = "gear_stuck_in_gear", .start_s = 0.5, .apply = gear_stuck, .mode = kLimp,
     .deadline_ms = 1100, .flag = &FaultReport::gear_actuator, .final_mode = kLimp, .final_gear = 1},
    {.name = "gear_fails_to_engage", .start_s = 0.5, .apply = gear_no_engage, .mode = kSafe,
     .deadline_ms = 2900, .flag = &FaultReport::gear_actuator, .final_mode = kSafe, .final_gear = 0, .t_end_s = 4.0},
    {.name = "gear_reports_two_gears", .start_s = 0.5, .apply = gear_two, .mode = kLimp,
     .deadline_ms = timeout_ms(5), .flag = &FaultReport::gear_comms, .final_mode = kLimp, .final_gear = 1},
    // Speed sensors: stuck, noisy, implausible (a wrong gain) against the others.
    {.name = "output_speed_stuck", .start_s = 0.2, .apply = sensor_stuck<plant::SpeedSensor::output>, .mode = kLimp,
     .deadline_ms = 900, .flag = &FaultReport::speed_sensors, .final_mode = kLimp},
    {.name = "output_speed_noisy_300rpm", .apply = sensor_noisy<plant::SpeedSensor::output, 300>, .mode = kLimp,
     .deadline_ms = 400, .flag = &FaultReport::speed_sensors, .final_mode = kLimp},
    {.name = "output_speed_noisy_2rpm_tolerated", .start_s = 0.0, .apply = sensor_noisy<plant::SpeedSensor::output, 2>, .mode = kNormal,
     .final_mode = kNormal, .final_gear = 2},
    {.name = "output_speed_implausible_130pct", .start_s = 0.5, .apply = sensor_scaled<plant::SpeedSensor::output, 130>, .mode = kLimp,
     .deadline_ms = 100, .flag = &FaultReport::speed_sensors, .final_mode = kLimp},
    {.name = "primary_speed_stuck", .start_s = 0.2, .apply = sensor_stuck<plant::SpeedSensor::primary>, .mode = kDegraded,
     .deadline_ms = 900, .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "primary_speed_noisy_300rpm", .apply = sensor_noisy<plant::SpeedSensor::primary, 300>, .mode = kDegraded,
     .deadline_ms = 400, .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "primary_speed_implausible_80pct", .start_s = 0.5, .apply = sensor_scaled<plant::SpeedSensor::primary, 80>, .mode = kDegraded,
     .deadline_ms = 100, .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    {.name = "flywheel_speed_implausible_130pct", .start_s = 0.5, .apply = sensor_scaled<plant::SpeedSensor::flywheel, 130>, .mode = kDegraded,
     .deadline_ms = 100, .flag = &FaultReport::speed_sensors, .final_mode = kDegraded, .final_gear = 2},
    // Driver selector: an undefined value; Reverse at speed. The last plausible one (D) stays.
    {.name = "selector_undefined", .apply = selector<6>, .mode = kDegraded,
     .deadline_ms = 11, .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    {.name = "selector_reverse_at_speed", .apply = selector<1>, .mode = kDegraded,
     .deadline_ms = 11, .flag = &FaultReport::driver_comms, .final_mode = kDegraded, .final_gear = 2},
    // The bus: the TCU's controller bus-off for 200 ms mid-shift, then restarted; a node
    // flooding foreign ids at 100 % bus load.
    {.name = "bus_off_and_recovery", .injection = Injection::bus_off, .end_s = 1.7, .mode = kLimp,
     .deadline_ms = 1, .flag = &FaultReport::clutch_comms, .final_mode = kNormal, .final_gear = 2, .t_end_s = 4.5},
    {.name = "babbling_node_100pct_load", .injection = Injection::babbler, .start_s = 0.5, .mode = kNormal,
     .final_mode = kNormal, .final_gear = 2},
    // The TCU itself: calibration corrupted at start-up; a reset mid-shift (the clutch
    // closing on second at 2.0 s).
    {.name = "calibration_corrupted", .injection = Injection::calibration, .start_s = 0.0, .mode = kSafe,
     .deadline_ms = 0, .flag = &FaultReport::calibration, .final_mode = kSafe},
    {.name = "tcu_reset_mid_shift", .injection = Injection::reset, .start_s = 2.0, .mode = kNormal,
     .final_mode = kNormal, .final_gear = 2, .t_end_s = 4.5},
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(Matrix, FaultMatrix, ::testing::ValuesIn(kRows),
                         [](const ::testing::TestParamInfo<FaultRow>& param) {
                           return std::string(param.param.name);
                         });

// The same faults with max_power's gap-filling calibration (its up shifts track the output
// torque with the engine): every reaction the same, but one. Its engagement intervenes, so
// a short loss of feedback there ends the intervention and aborts the engagement, which
// closes again (no hold: min_slip's row above), instead of riding it through; the shift is
// then over by 4.2 s. The min_slip rows stay min_slip.
std::vector<FaultRow> gap_filling_rows() {
  std::vector<FaultRow> rows(std::begin(kRows), std::end(kRows));
  for (FaultRow& row : rows) {
    row.gap_filling = true;
    if (row.clutch_kept) {
      row.clutch_kept = false;
      row.t_end_s = 5.0;
      row.in_drive_by_s = 4.2;
    }
  }
  return rows;
}

INSTANTIATE_TEST_SUITE_P(GapFilling, FaultMatrix, ::testing::ValuesIn(gap_filling_rows()),
                         [](const ::testing::TestParamInfo<FaultRow>& param) {
                           return std::string(param.param.name);
                         });

}  // namespace
}  // namespace flyshift::sim
