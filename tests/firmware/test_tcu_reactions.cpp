// Tcu as a unit, stepped with hand-built frames (tests/tcu/common/vehicle_frames.hpp): a
// reconfigured TCU is a fresh one, an E2E error is reported only while it can be the reason
// a message is missing, the LimpHome hold holds, a diverged observer and a late step are
// reported, and the speeds carried between their samples are rate-limited.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "../tcu/common/vehicle_frames.hpp"
#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/tcu.hpp"

namespace flyshift::firmware {
namespace {

namespace can = flyshift::can;
using tcu_test::VehicleFrames;

constexpr std::int64_t kMs = 1'000'000;

struct StepResult {
  std::vector<hal::CanFrame> sent;
  OperatingMode mode = OperatingMode::init;
  FaultReport faults{};
};

// A TCU (on the heap: it is large) and the car's frames, one 1-ms step at a time.
struct Bench {
  Bench() { EXPECT_TRUE(tcu->configure(Calibration<double>{}).ok()); }
  StepResult step(std::uint32_t k, std::int64_t now_ns) {
    std::vector<hal::CanFrame> frames;
    car.frames_at(k, frames);
    StepResult result;
    result.sent.resize(kMaxTxFramesPerStep);
    result.sent.resize(tcu->step(now_ns, frames, result.sent));
    result.mode = tcu->diagnostics().mode;
    result.faults = tcu->diagnostics().faults;
    return result;
  }
  StepResult step(std::uint32_t k) { return step(k, static_cast<std::int64_t>(k) * kMs); }
  // Steps from `from` to `to` (exclusive); the last step's result.
  StepResult run(std::uint32_t from, std::uint32_t to) {
    StepResult last;
    for (std::uint32_t k = from; k < to; ++k)
      last = step(k);
    return last;
  }

  std::unique_ptr<Tcu<double>> tcu = std::make_unique<Tcu<double>>();
  VehicleFrames car;
};

[[nodiscard]] const hal::CanFrame* find(const std::vector<hal::CanFrame>& frames,
                                        std::uint32_t id) {
  for (const hal::CanFrame& frame : frames)
    if (frame.id == id) return &frame;
  return nullptr;
}

// --- configure() restarts everything ----------------------------------------------------

// A TCU that has run (a lost message, an E2E error, LimpHome and back, alive counters far on)
// and is configured again behaves as a fresh one, frame for frame: configure() used to keep
// the receive supervisors' alive-counter references and counters, the sampled speeds, the
// actuator model and the paddle edges.
TEST(TcuReactions, ReconfiguredTcuIsAFreshOne) {
  Bench used;
  used.car.keep = [](std::uint32_t id, std::uint32_t k) {
    return !(id == can::ECU_EngineData::kFrameId && k >= 800 && k < 1100);
  };
  used.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id == can::CLU_ClutchStatus::kFrameId && k == 300) frame.data[0] ^= 0xFFU;
  };
  static_cast<void>(used.run(0, 1500));
  ASSERT_GT(used.tcu->diagnostics().rx[0].accepted, 100U);
  ASSERT_TRUE(used.tcu->configure(Calibration<double>{}).ok());

  Bench fresh;
  VehicleFrames car;  // a restarted car: alive counters from 0 again
  used.car = car;
  fresh.car = car;
  for (std::uint32_t k = 0; k < 1500; ++k) {
    const std::int64_t now_ns = 10'000 * kMs + static_cast<std::int64_t>(k) * kMs;
    const StepResult a = used.step(k, now_ns);
    const StepResult b = fresh.step(k, now_ns);
    ASSERT_EQ(a.sent.size(), b.sent.size()) << "step " << k;
    for (std::size_t i = 0; i < a.sent.size(); ++i) {
      ASSERT_TRUE(a.sent[i].same_content(b.sent[i])) << "step " << k << " frame " << i;
    }
    ASSERT_EQ(a.mode, b.mode) << "step " << k;
  }
  const TcuDiagnostics<double>& a = used.tcu->diagnostics();
  const TcuDiagnostics<double>& b = fresh.tcu->diagnostics();
  for (std::size_t m = 0; m < kRxMessageCount; ++m) {
    EXPECT_EQ(a.rx[m].accepted, b.rx[m].accepted) << "message " << m;
    EXPECT_EQ(a.rx[m].bad_crc, b.rx[m].bad_crc) << "message " << m;
    EXPECT_EQ(a.rx[m].wrong_sequence, b.rx[m].wrong_sequence) << "message " << m;
    EXPECT_EQ(a.rx[m].timeouts, b.rx[m].timeouts) << "message " << m;
  }
  EXPECT_EQ(a.mode, OperatingMode::normal);
  EXPECT_EQ(a.steps, b.steps);
}

// --- E2E errors: recent, not for ever ---------------------------------------------------

// One corrupted ECU_EngineData long before the message is lost is not reported as an E2E
// fault with the loss: the lifetime counters made it so for ever.
TEST(TcuReactions, AnOldE2eErrorIsNotReportedWithALaterLoss) {
  const auto lost_from_3000 = [](std::uint32_t id, std::uint32_t k) {
    return !(id == can::ECU_EngineData::kFrameId && k >= 3000);
  };
  Bench clean;
  clean.car.keep = lost_from_3000;
  const StepResult reference = clean.run(0, 3100);
  ASSERT_EQ(reference.mode, OperatingMode::limp_home);

  Bench once;
  once.car.keep = lost_from_3000;
  once.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id == can::ECU_EngineData::kFrameId && k == 500) frame.data[0] ^= 0xFFU;
  };
  const StepResult late = once.run(0, 3100);
  ASSERT_EQ(once.tcu->diagnostics().rx[0].bad_crc, 1U);
  EXPECT_EQ(late.mode, OperatingMode::limp_home);
  EXPECT_EQ(late.faults.count, reference.faults.count);
  EXPECT_EQ(late.faults.active_code, reference.faults.active_code);
}

// Every ECU_EngineData corrupted: the E2E fault is reported with the loss (one entry more).
TEST(TcuReactions, ARecentE2eErrorIsReportedWithTheLoss) {
  Bench clean;
  clean.car.keep = [](std::uint32_t id, std::uint32_t k) {
    return !(id == can::ECU_EngineData::kFrameId && k >= 3000);
  };
  const StepResult reference = clean.run(0, 3100);

  Bench corrupted;
  corrupted.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id == can::ECU_EngineData::kFrameId && k >= 3000) frame.data[0] ^= 0xFFU;
  };
  const StepResult result = corrupted.run(0, 3100);
  EXPECT_EQ(result.mode, OperatingMode::limp_home);
  EXPECT_EQ(result.faults.count, reference.faults.count + 1U);
  EXPECT_TRUE(result.faults.ecu_comms);
}

// --- LimpHome in Drive holds the clutch command -----------------------------------------

// The clutch command's capacity in `frames`, if one is among them.
[[nodiscard]] bool clutch_target(const std::vector<hal::CanFrame>& frames, double& target_nm) {
  const hal::CanFrame* f = find(frames, can::TCU_ClutchCommand::kFrameId);
  if (f == nullptr) return false;
  can::TCU_ClutchCommand::Physical<double> m{};
  EXPECT_TRUE(can::TCU_ClutchCommand::unpack(f->payload(), m).ok());
  target_nm = m.ClutchCapacityTarget_Nm;
  return true;
}

// Launching in first (the clutch slipping, its capacity following the engine speed: the
// launch logic), the gear status is lost: LimpHome holds the clutch command it had. It used
// to re-read the launch logic's output every step, which kept following the engine speed a
// step late.
TEST(TcuReactions, LimpHomeInDriveHoldsTheClutchCommandItHad) {
  Bench bench;
  bench.car.gear = 1;
  bench.car.engine_rpm = 1400.0;
  bench.car.output_rpm = 200.0;
  bench.car.primary_rpm = 3.9 * 200.0;
  bench.car.clutch_capacity_nm = 0.0;  // open at start-up: Drive, not locked
  bench.car.keep = [](std::uint32_t id, std::uint32_t k) {
    return !(id == can::GEA_GearStatus::kFrameId && k >= 2000);
  };
  double before_nm = -1.0;
  for (std::uint32_t k = 0; k < 2000; ++k) {
    const StepResult r = bench.step(k);
    // The actuator: the capacity reported is the one commanded.
    if (clutch_target(r.sent, before_nm)) bench.car.clutch_capacity_nm = before_nm;
  }
  ASSERT_EQ(bench.tcu->diagnostics().mode, OperatingMode::normal);
  // The launch logic: 0.3 N m/rpm x (1400 - 1000) rpm.
  ASSERT_NEAR(before_nm, 120.0, 1.0);
  // The engine speeds up (the launch logic's capacity would rise 0.6 N m a step); the gear
  // status is lost from 2000 ms, LimpHome three cycles later.
  int limp_commands = 0;
  double last_normal_nm = before_nm;
  double held_nm = -1.0;
  for (std::uint32_t k = 2000; k < 2300; ++k) {
    bench.car.engine_rpm = 1400.0 + 2.0 * (k - 2000);
    const StepResult r = bench.step(k);
    double target_nm = 0.0;
    if (!clutch_target(r.sent, target_nm)) continue;
    bench.car.clutch_capacity_nm = target_nm;
    if (r.mode != OperatingMode::limp_home) {
      last_normal_nm = target_nm;
      continue;
    }
    if (limp_commands++ == 0) held_nm = target_nm;
    ASSERT_EQ(target_nm, held_nm) << "step " << k;
  }
  EXPECT_GT(limp_commands, 50);
  // What it had: the command of the step before LimpHome (commands go out every few steps).
  EXPECT_GE(held_nm, last_normal_nm);
  EXPECT_LT(held_nm, last_normal_nm + 0.6 * can::TCU_ClutchCommand::kCycleTime_ms + 0.1);
}

// --- Reported, not reacted to -----------------------------------------------------------

// A step late by more than half a period is reported on TCU_Faults (StepTiming) for a
// second, and the mode stays Normal: it used to be counted in the diagnostics only.
TEST(TcuReactions, ALateStepIsReportedAsStepTiming) {
  Bench bench;
  StepResult r = bench.run(0, 1000);
  ASSERT_EQ(r.mode, OperatingMode::normal);
  EXPECT_FALSE(r.faults.step_timing);
  r = bench.step(1000, 1002 * kMs);  // 2 ms after the last: late
  EXPECT_TRUE(r.faults.step_timing);
  EXPECT_EQ(r.mode, OperatingMode::normal);
  EXPECT_EQ(r.faults.active_code,
            static_cast<std::uint16_t>(can::TCU_Faults::ActiveFaultCodeValue::StepTiming));
  for (std::uint32_t k = 1001; k < 2001; ++k)
    r = bench.step(k, (k + 2) * kMs);
  EXPECT_FALSE(r.faults.step_timing);  // a second later, gone
  EXPECT_EQ(bench.tcu->diagnostics().timing_faults, 1U);
}

// An observer estimate beyond what the car can be (here: an engine torque bias beyond the
// engine's range, from an ECU reporting torque the speeds deny) is reported as
// ObserverDivergence; MonitorInputs::observer_fault was never set before.
TEST(TcuReactions, ADivergedObserverIsReported) {
  Bench bench;
  bench.car.gear = 0;  // neutral: the engine row learns the bias
  bench.car.clutch_capacity_nm = 0.0;
  // The ECU claims 60 N m on a free engine that does not accelerate: a bias of -60 N m is
  // plausible and not a fault.
  StepResult r = bench.run(0, 3000);
  EXPECT_FALSE(r.faults.observer);
  // Now it claims 500 N m while the speed stays: a bias of about -500 N m, beyond the
  // engine's whole range (engine_request_max_nm, 180 N m).
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t /*k*/) {
    if (frame.id != can::ECU_EngineData::kFrameId) return;
    can::ECU_EngineData::Physical<double> m{};
    static_cast<void>(can::ECU_EngineData::unpack(frame.payload(), m));
    m.EngineTorqueActual_Nm = 500.0;
    const std::uint8_t counter = frame.data[1] & 0x0FU;
    std::uint8_t next = counter;
    static_cast<void>(can::ECU_EngineData::pack(m, frame.payload()));
    static_cast<void>(can::ECU_EngineData::e2e_protect(frame.payload(), next));
  };
  r = bench.run(3000, 6000);
  EXPECT_TRUE(r.faults.observer);
  EXPECT_NE(r.mode, OperatingMode::safe_state);
}

// --- Speeds between their samples -------------------------------------------------------

// A glitched engine-speed sample (+3000 rpm for one 5-ms frame) is carried between samples
// with a rate limited to speed_rate_limit_rad_s2: the slip the controller sees a step later
// is bounded by that rate, not thrown by the glitch's 63 000 rad/s^2.
TEST(TcuReactions, SpeedCarriedBetweenSamplesIsRateLimited) {
  Bench bench;
  StepResult r = bench.run(0, 2000);
  ASSERT_EQ(r.mode, OperatingMode::normal);
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::ECU_EngineData::kFrameId || k != 2000) return;
    can::ECU_EngineData::Physical<double> m{};
    static_cast<void>(can::ECU_EngineData::unpack(frame.payload(), m));
    m.EngineSpeed_rpm += 3000.0;
    std::uint8_t counter = frame.data[1] & 0x0FU;
    static_cast<void>(can::ECU_EngineData::pack(m, frame.payload()));
    static_cast<void>(can::ECU_EngineData::e2e_protect(frame.payload(), counter));
  };
  r = bench.step(2000);
  r = bench.step(2001);
  // One millisecond after the glitched sample: at most the sample plus 1000 rad/s^2 x 1 ms.
  const double w_e = bench.tcu->diagnostics().signals.w_e_rad_s;
  const double carried_limit = w_e + 1000.0 * 1e-3;
  // The slip the TCU reports on TCU_Status is the signal's (not carried); the carried value
  // is what the observer saw: its flywheel speed (eq. 6) is alpha_p w_e - alpha_s w_l.
  const double w_l = bench.tcu->diagnostics().signals.w_l_rad_s;
  const double w_f = bench.tcu->diagnostics().estimates.w_f_rad_s;
  const double carried_w_e = (w_f + 2.0 * w_l) / (4.0 / 3.5);
  EXPECT_LE(carried_w_e, carried_limit + 1e-6);
  EXPECT_GE(carried_w_e, w_e - 1e-6);
}

// --- Frames and times the TCU is handed --------------------------------------------------

// Re-packs a frame of Message with one signal changed, its alive counter kept and its CRC
// made good again (a sender that means it).
template <typename Message, typename Edit>
void repack(hal::CanFrame& frame, Edit edit) {
  typename Message::template Physical<double> m{};
  static_cast<void>(Message::unpack(frame.payload(), m));
  edit(m);
  auto counter = static_cast<std::uint8_t>(frame.data[1] & 0x0FU);
  static_cast<void>(Message::pack(m, frame.payload()));
  static_cast<void>(Message::e2e_protect(frame.payload(), counter));
}

// Frames that are not the contract's are counted and not read: an extended frame with a
// contract id, an unknown id (our own echo, other nodes).
TEST(TcuReactions, FramesOutsideTheContractAreCountedNotRead) {
  Bench bench;
  static_cast<void>(bench.run(0, 500));
  std::vector<hal::CanFrame> frames;
  bench.car.frames_at(500, frames);
  hal::CanFrame extended = frames.front();
  extended.set(hal::CanFlag::kExtended);
  hal::CanFrame unknown = frames.front();
  unknown.id = 0x7FF;
  frames.push_back(extended);
  frames.push_back(unknown);
  std::vector<hal::CanFrame> out(kMaxTxFramesPerStep);
  const std::uint32_t before = bench.tcu->diagnostics().foreign_frames;
  static_cast<void>(bench.tcu->step(500 * kMs, frames, out));
  EXPECT_EQ(bench.tcu->diagnostics().foreign_frames, before + 2U);
  EXPECT_EQ(bench.tcu->diagnostics().mode, OperatingMode::normal);
}

// The controller's bus-off error frame: every message counts as lost at once (LimpHome in
// that step), until the controller reports its restart.
TEST(TcuReactions, BusOffIsLimpHomeAtOnceUntilTheRestart) {
  Bench bench;
  static_cast<void>(bench.run(0, 500));
  const auto error_frame = [](std::uint32_t error_class) {
    hal::CanFrame error{};
    error.set(hal::CanFlag::kError);
    error.id = error_class;
    error.length = 8;
    return error;
  };
  std::vector<hal::CanFrame> frames;
  bench.car.frames_at(500, frames);
  frames.push_back(error_frame(hal::can_error::kBusOff));
  std::vector<hal::CanFrame> out(kMaxTxFramesPerStep);
  static_cast<void>(bench.tcu->step(500 * kMs, frames, out));
  EXPECT_EQ(bench.tcu->diagnostics().mode, OperatingMode::limp_home);
  EXPECT_EQ(bench.tcu->diagnostics().bus_state, hal::BusState::kBusOff);
  StepResult r = bench.run(501, 520);
  EXPECT_EQ(r.mode, OperatingMode::limp_home);
  frames.clear();
  bench.car.frames_at(520, frames);
  frames.push_back(error_frame(hal::can_error::kRestarted));
  static_cast<void>(bench.tcu->step(520 * kMs, frames, out));
  r = bench.run(521, 600);
  EXPECT_EQ(r.mode, OperatingMode::normal);
}

// A frame of the wrong length is refused (counted) and, when they all are, the message is
// lost: LimpHome for the engine data.
TEST(TcuReactions, WrongLengthFramesAreRefused) {
  Bench bench;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id == can::ECU_EngineData::kFrameId && k >= 1000) frame.length = 6;  // of 7
  };
  const StepResult r = bench.run(0, 1100);
  EXPECT_GT(bench.tcu->diagnostics().rx[0].wrong_length, 10U);
  EXPECT_EQ(r.mode, OperatingMode::limp_home);
  EXPECT_TRUE(r.faults.ecu_comms);
}

// The engine speed marked invalid by the ECU: as if the message were lost.
TEST(TcuReactions, EngineSpeedMarkedInvalidIsLimpHome) {
  Bench bench;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::ECU_EngineData::kFrameId || k < 1000) return;
    repack<can::ECU_EngineData>(frame, [](auto& m) { m.EngineSpeedValid = false; });
  };
  EXPECT_EQ(bench.run(0, 1000).mode, OperatingMode::normal);
  EXPECT_EQ(bench.step(1000).mode, OperatingMode::limp_home);
}

// A gear report with a gear and neutral at once is invalid: LimpHome, the last valid gear
// kept (not the reported one, not neutral).
TEST(TcuReactions, AnInvalidGearReportKeepsTheLastValidGear) {
  Bench bench;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::GEA_GearStatus::kFrameId || k < 1000) return;
    repack<can::GEA_GearStatus>(frame, [](auto& m) {
      m.GearEngaged = can::GEA_GearStatus::GearEngagedValue::Gear3;
      m.GearNeutral = true;
    });
  };
  static_cast<void>(bench.run(0, 1000));
  const StepResult r = bench.run(1000, 1100);
  EXPECT_EQ(r.mode, OperatingMode::limp_home);
  EXPECT_TRUE(r.faults.gear_comms);
  EXPECT_EQ(bench.tcu->diagnostics().signals.engaged_gear, 2);
}

// The selector the driver-controls frames carry (a tamper function cannot capture).
can::DRV_DriverControls::SelectorPositionValue g_selector{};

// Reverse selected at speed, or an undefined selector: not obeyed (Degraded, the last
// plausible selector kept: still in Drive).
TEST(TcuReactions, AnImplausibleSelectorIsNotObeyed) {
  for (const auto selector : {can::DRV_DriverControls::SelectorPositionValue::Reverse,
                              can::DRV_DriverControls::SelectorPositionValue::Park,
                              static_cast<can::DRV_DriverControls::SelectorPositionValue>(6)}) {
    Bench bench;
    static_cast<void>(bench.run(0, 1000));
    g_selector = selector;
    bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t /*k*/) {
      if (frame.id != can::DRV_DriverControls::kFrameId) return;
      repack<can::DRV_DriverControls>(frame, [](auto& m) { m.SelectorPosition = g_selector; });
    };
    const StepResult r = bench.run(1000, 1200);
    EXPECT_EQ(r.mode, OperatingMode::degraded) << static_cast<int>(selector);
    EXPECT_TRUE(r.faults.driver_comms);
    EXPECT_FALSE(bench.tcu->diagnostics().selector_plausible);
    EXPECT_EQ(bench.tcu->diagnostics().sequencer.phase, ShiftPhase::drive);
  }
}

// Manual mode: a paddle's rising edge asks for the next gear (2000 rpm in II: III at 1270
// rpm does not lug); holding the paddle does not ask again.
TEST(TcuReactions, ManualPaddleEdgeAsksForTheNextGear) {
  Bench bench;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::DRV_DriverControls::kFrameId) return;
    repack<can::DRV_DriverControls>(frame, [k](auto& m) {
      m.SelectorPosition = can::DRV_DriverControls::SelectorPositionValue::Manual;
      m.PaddleUp = k >= 1000;
    });
  };
  static_cast<void>(bench.run(0, 1000));
  EXPECT_EQ(bench.tcu->diagnostics().scheduler_target, 2);
  static_cast<void>(bench.run(1000, 1001));
  EXPECT_EQ(bench.tcu->diagnostics().scheduler_target, 3);
  static_cast<void>(bench.run(1001, 1030));  // held: the edge is gone
  EXPECT_EQ(bench.tcu->diagnostics().scheduler_target, 2);
}

// Reverse at a standstill is plausible: obeyed (not Drive: the clutch opens).
TEST(TcuReactions, ReverseAtAStandstillIsObeyed) {
  Bench bench;
  bench.car.gear = 1;
  bench.car.engine_rpm = 800.0;
  bench.car.output_rpm = 0.0;
  bench.car.primary_rpm = 0.0;
  bench.car.clutch_capacity_nm = 0.0;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::DRV_DriverControls::kFrameId || k < 1000) return;
    repack<can::DRV_DriverControls>(frame, [](auto& m) {
      m.SelectorPosition = can::DRV_DriverControls::SelectorPositionValue::Reverse;
    });
  };
  static_cast<void>(bench.run(0, 1100));
  EXPECT_TRUE(bench.tcu->diagnostics().selector_plausible);
  EXPECT_EQ(bench.tcu->diagnostics().mode, OperatingMode::normal);
}

// Manual mode, paddle down: the lower gear when the engine would not over-rev in it (2000 rpm
// in II is 3545 rpm in I).
TEST(TcuReactions, ManualPaddleDownEdgeAsksForTheLowerGear) {
  Bench bench;
  bench.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::DRV_DriverControls::kFrameId) return;
    repack<can::DRV_DriverControls>(frame, [k](auto& m) {
      m.SelectorPosition = can::DRV_DriverControls::SelectorPositionValue::Manual;
      m.PaddleDown = k >= 1000;
    });
  };
  static_cast<void>(bench.run(0, 1001));
  EXPECT_EQ(bench.tcu->diagnostics().scheduler_target, 1);
}

// An actuator that reports its own fault: LimpHome, its flag on TCU_Faults.
TEST(TcuReactions, ActuatorsReportingAFaultAreLimpHome) {
  Bench clutch;
  clutch.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::CLU_ClutchStatus::kFrameId || k < 1000) return;
    repack<can::CLU_ClutchStatus>(frame, [](auto& m) { m.ClutchFaultActive = true; });
  };
  StepResult r = clutch.run(0, 1100);
  EXPECT_EQ(r.mode, OperatingMode::limp_home);
  EXPECT_TRUE(r.faults.clutch_actuator);
  Bench gear;
  gear.car.tamper = [](hal::CanFrame& frame, std::uint32_t k) {
    if (frame.id != can::GEA_GearStatus::kFrameId || k < 1000) return;
    repack<can::GEA_GearStatus>(frame, [](auto& m) { m.GearFaultActive = true; });
  };
  r = gear.run(0, 1100);
  EXPECT_EQ(r.mode, OperatingMode::limp_home);
  EXPECT_TRUE(r.faults.gear_actuator);
}

// Time that runs backwards is not followed (the step keeps its last time) and counts as a
// timing fault; so does a step early by more than half a period.
TEST(TcuReactions, TimeRunningBackwardsOrEarlyStepsAreTimingFaults) {
  Bench bench;
  static_cast<void>(bench.run(0, 1000));
  static_cast<void>(bench.step(1000, 990 * kMs));  // backwards
  EXPECT_EQ(bench.tcu->diagnostics().timing_faults, 1U);
  static_cast<void>(bench.step(1001, 999 * kMs + kMs / 4));  // 0.25 ms after: early
  EXPECT_EQ(bench.tcu->diagnostics().timing_faults, 2U);
  EXPECT_TRUE(bench.tcu->diagnostics().faults.step_timing);
}

// A caller's buffer too small for the step's frames: what does not fit is counted, never
// written beyond the buffer.
TEST(TcuReactions, FramesThatDoNotFitTheBufferAreCounted) {
  Bench bench;
  std::vector<hal::CanFrame> frames;
  std::array<hal::CanFrame, 1> one{};
  for (std::uint32_t k = 0; k < 200; ++k) {
    frames.clear();
    bench.car.frames_at(k, frames);
    ASSERT_LE(bench.tcu->step(static_cast<std::int64_t>(k) * kMs, frames, one), 1U);
  }
  EXPECT_GT(bench.tcu->diagnostics().tx_overflows, 0U);
}

// What the senders say of their own data: a speed Degraded is still used, Invalid is a loss
// (output: LimpHome; primary and flywheel: Degraded); an ECU reporting Degraded or worse is
// Degraded (shifts clutch-only), NotAvailable is not.
struct QualityCase {
  const char* what;
  void (*tamper)(hal::CanFrame& frame, std::uint32_t k);
  OperatingMode mode;
};
void output_degraded(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::SPD_OutputSpeed::kFrameId || k < 1000) return;
  repack<can::SPD_OutputSpeed>(f, [](auto& m) {
    m.OutputSpeedQuality = can::SPD_OutputSpeed::OutputSpeedQualityValue::Degraded;
  });
}
void output_invalid(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::SPD_OutputSpeed::kFrameId || k < 1000) return;
  repack<can::SPD_OutputSpeed>(f, [](auto& m) {
    m.OutputSpeedQuality = can::SPD_OutputSpeed::OutputSpeedQualityValue::Invalid;
  });
}
void primary_invalid(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::SPD_PrimarySpeed::kFrameId || k < 1000) return;
  repack<can::SPD_PrimarySpeed>(f, [](auto& m) {
    m.PrimarySpeedQuality = can::SPD_PrimarySpeed::PrimarySpeedQualityValue::Invalid;
  });
}
void flywheel_invalid(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::SPD_FlywheelSpeed::kFrameId || k < 1000) return;
  repack<can::SPD_FlywheelSpeed>(f, [](auto& m) {
    m.FlywheelSpeedQuality = can::SPD_FlywheelSpeed::FlywheelSpeedQualityValue::Invalid;
  });
}
void ecu_degraded(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::ECU_EngineStatus::kFrameId || k < 1000) return;
  repack<can::ECU_EngineStatus>(f, [](auto& m) {
    m.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::Degraded;
  });
}
void ecu_state_not_available(hal::CanFrame& f, std::uint32_t k) {
  if (f.id != can::ECU_EngineStatus::kFrameId || k < 1000) return;
  repack<can::ECU_EngineStatus>(f, [](auto& m) {
    m.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::NotAvailable;
  });
}

TEST(TcuReactions, SendersQualityFlagsDecideWhatIsUsable) {
  const QualityCase cases[] = {
      {"output speed Degraded", output_degraded, OperatingMode::normal},
      {"output speed Invalid", output_invalid, OperatingMode::limp_home},
      {"primary speed Invalid", primary_invalid, OperatingMode::degraded},
      {"flywheel speed Invalid", flywheel_invalid, OperatingMode::degraded},
      {"ECU Degraded", ecu_degraded, OperatingMode::degraded},
      {"ECU fault state not available", ecu_state_not_available, OperatingMode::normal},
  };
  for (const QualityCase& c : cases) {
    Bench bench;
    bench.car.tamper = c.tamper;
    ASSERT_EQ(bench.run(0, 1000).mode, OperatingMode::normal) << c.what;
    EXPECT_EQ(bench.run(1000, 1100).mode, c.mode) << c.what;
  }
}

// Without the planetary (the AMT baseline's calibration) the flywheel speed is not needed.
TEST(TcuReactions, WithoutThePlanetaryTheFlywheelSpeedIsNotNeeded) {
  Bench bench;
  Calibration<double> amt{};
  amt.has_planetary = false;
  ASSERT_TRUE(bench.tcu->configure(amt).ok());
  bench.car.keep = [](std::uint32_t id, std::uint32_t /*k*/) {
    return id != can::SPD_FlywheelSpeed::kFrameId;
  };
  EXPECT_EQ(bench.run(0, 1000).mode, OperatingMode::normal);
}

// Before the first step the diagnostics are configure()'s: Init, no steps, the calibration
// check.
TEST(TcuReactions, DiagnosticsBeforeTheFirstStepAreConfiguresOwn) {
  Bench bench;
  EXPECT_EQ(bench.tcu->diagnostics().steps, 0U);
  EXPECT_EQ(bench.tcu->diagnostics().mode, OperatingMode::init);
  EXPECT_TRUE(bench.tcu->diagnostics().calibration.ok());
}

}  // namespace
}  // namespace flyshift::firmware
