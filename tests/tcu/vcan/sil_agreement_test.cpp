// Lockstep HIL against SIL: the paper's up-shift manoeuvre (closed_loop/upshift.toml) run
// once in-process by tools/sim's run_closed_loop, once with flyshift-tcu --lockstep on vcan
// and this test as the plant (tools/sim's VehicleSide: plant model, vehicle CAN adapter,
// driver) sending its frames and HIL_Tick(k). The TCU's frames must be the same, step by
// step and bit for bit, and so must the car's trajectory. The calibration is SIL's
// (build_calibration), handed to the process as a file written by format_calibration.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "flyshift/sim/vehicle_side.hpp"
#include "flyshift/tcu_linux/calibration_file.hpp"
#include "tcu_process.hpp"
#include "vcan_environment.hpp"

namespace flyshift::tcu_test {
namespace {

namespace hil = can::hil;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(SilAgreement, LockstepHilGivesSilsFramesBitForBitOnThePapersUpShifts) {
  auto loaded = scenario::load_scenario(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  scenario::Scenario s = loaded.value();
  s.t_end_s = 16.0;  // I -> II at ~5.5 s, II -> III at ~13 s
  auto configuration = scenario::build_configuration(s);
  ASSERT_TRUE(configuration.ok()) << configuration.error().message();
  auto calibration = sim::build_calibration(s, configuration.value(), false);
  ASSERT_TRUE(calibration.ok()) << calibration.error().message();

  // SIL: the TCU's frames of every step, and the car's speed.
  std::vector<std::vector<hal::CanFrame>> sil_frames;
  std::vector<double> sil_speed;
  sim::ClosedLoopHooks hooks;
  hooks.sink = [&](const sim::StepView& view) {
    sil_frames.emplace_back(view.sent.begin(), view.sent.end());
    sil_speed.push_back(view.output.truth.v_m_s);
  };
  const sim::ClosedLoopResult sil =
      sim::run_closed_loop(s, configuration.value(), calibration.value(), hooks);
  ASSERT_GE(sil.summary.shifts.size(), 2U) << "the manoeuvre should shift I -> II -> III";

  const std::string calibration_file =
      (std::filesystem::temp_directory_path() /
       ("flyshift-tcu-sil-" + std::to_string(::getpid()) + ".toml"))
          .string();
  std::ofstream(calibration_file) << tcu_linux::format_calibration(calibration.value());

  hal::SocketCanBus plant;
  ASSERT_EQ(plant.open(vcan_test::vcan0()), hal::OpenStatus::kOk) << plant.last_error();
  TcuProcess tcu({"--can", vcan_test::vcan0(), "--lockstep", "--lockstep-timeout", "1",
                  "--calibration", calibration_file, "--quiet"});
  ASSERT_TRUE(tcu.wait_ready()) << tcu.output();

  // HIL: the same vehicle, its frames over vcan, one tick per step.
  sim::VehicleSide vehicle(s, configuration.value(), calibration.value().step_s);
  std::vector<hal::CanFrame> frames;
  std::size_t steps = 0;
  std::size_t compared_frames = 0;
  for (long long k = 0; k < vehicle.step_count(); ++k) {
    const std::int64_t now_ns = k * vehicle.step_ns();
    frames.clear();
    vehicle.transmit(now_ns, frames);
    for (const hal::CanFrame& frame : frames)
      ASSERT_EQ(plant.send(frame), hal::SendStatus::kSent) << plant.last_error();
    ASSERT_EQ(plant.send(tick_frame(static_cast<std::uint32_t>(k))), hal::SendStatus::kSent);

    ASSERT_LT(static_cast<std::size_t>(k), sil_frames.size()) << "HIL runs longer than SIL";
    const std::vector<hal::CanFrame>& expected = sil_frames[static_cast<std::size_t>(k)];
    for (std::size_t i = 0;; ++i) {
      hal::CanFrame got{};
      ASSERT_TRUE(receive_within(plant, got, 5'000))
          << "step " << k << ": frame " << i << " did not come\n"
          << tcu.output();
      if (got.id == hil::HIL_TickAck::kFrameId) {
        ASSERT_EQ(i, expected.size()) << "step " << k << ": SIL sent " << expected.size();
        break;
      }
      ASSERT_LT(i, expected.size()) << "step " << k << ": more frames than SIL";
      ASSERT_TRUE(same_frame(got, expected[i]))
          << "step " << k << " frame " << i << " (id 0x" << std::hex << got.id << "): not SIL's";
      ++compared_frames;
      vehicle.receive(now_ns, got);
    }
    ++steps;
    const bool go_on = vehicle.advance(now_ns);
    ASSERT_EQ(vehicle.output().truth.v_m_s, sil_speed[static_cast<std::size_t>(k)]) << "step " << k;
    if (!go_on) break;
  }
  EXPECT_EQ(steps, sil_frames.size());
  EXPECT_EQ(vehicle.summary().shifts.size(), sil.summary.shifts.size());

  EXPECT_EQ(tcu.finish(), 0) << tcu.output();
  std::filesystem::remove(calibration_file);
  std::cout << "HIL = SIL over " << steps << " steps, " << compared_frames << " TCU frames, "
            << sil.summary.shifts.size() << " shifts\n"
            << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "heap allocations      : 0 while stepping")) << tcu.output();
  EXPECT_TRUE(contains(tcu.output(), "0 gaps")) << tcu.output();
}

}  // namespace
}  // namespace flyshift::tcu_test
