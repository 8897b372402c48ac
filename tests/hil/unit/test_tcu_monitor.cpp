// The plant's reading of the TCU's frames: TCU_Status and TCU_Faults decoded with their
// E2E checked, modes and fault flags with the time they were first seen, and the messages a
// lockstep timeout names.
#include <gtest/gtest.h>

#include <string>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/plant/hil/tcu_monitor.hpp"

namespace flyshift::plant::hil {
namespace {

constexpr std::int64_t kMs = 1'000'000;

template <typename Message>
hal::CanFrame frame_of(const typename Message::template Physical<double>& m,
                       std::uint8_t counter = 0) {
  hal::CanFrame frame{};
  frame.id = Message::kFrameId;
  frame.length = static_cast<std::uint8_t>(Message::kLengthBytes);
  EXPECT_TRUE(Message::pack(m, frame.payload()).frame_done());
  if constexpr (requires { Message::e2e_protect(frame.payload(), counter); }) {
    EXPECT_TRUE(Message::e2e_protect(frame.payload(), counter).frame_done());
  }
  return frame;
}

hal::CanFrame status(can::TCU_Status::TcuOperatingModeValue mode, int gear,
                     can::TCU_Status::ShiftPhaseValue phase) {
  can::TCU_Status::Physical<double> m{};
  m.TcuOperatingMode = mode;
  m.GearCurrent = static_cast<can::TCU_Status::GearCurrentValue>(gear);
  m.GearTarget = static_cast<can::TCU_Status::GearTargetValue>(gear + 1);
  m.ShiftPhase = phase;
  m.VehicleSpeed_kph = 42.5;
  return frame_of<can::TCU_Status>(m);
}

using Mode = can::TCU_Status::TcuOperatingModeValue;
using Phase = can::TCU_Status::ShiftPhaseValue;

TEST(TcuMonitor, DecodesStatusAndFaults) {
  TcuMonitor monitor;
  EXPECT_TRUE(monitor.observe(20 * kMs, status(Mode::Normal, 2, Phase::RatioChange)));
  EXPECT_EQ(monitor.state().mode, 1);
  EXPECT_EQ(monitor.state().gear_current, 2);
  EXPECT_EQ(monitor.state().gear_target, 3);
  EXPECT_EQ(phase_name(monitor.state().phase), "RatioChange");
  EXPECT_NEAR(monitor.state().vehicle_speed_kph, 42.5, 0.005);

  can::TCU_Faults::Physical<double> faults{};
  faults.FaultEcuComms = true;
  faults.FaultShiftTimeout = true;
  faults.ActiveFaultCode = can::TCU_Faults::ActiveFaultCodeValue::EcuMessageLost;
  faults.ActiveFaultCount = 2;
  EXPECT_FALSE(monitor.observe(100 * kMs, frame_of<can::TCU_Faults>(faults)));
  EXPECT_EQ(monitor.state().fault_flags, (1U << 0U) | (1U << 7U));
  EXPECT_EQ(monitor.fault_flag_first_ns()[0], 100 * kMs);
  EXPECT_EQ(monitor.fault_flag_first_ns()[1], -1);
  EXPECT_EQ(monitor.fault_codes_seen(), std::vector<int>{257});
  EXPECT_EQ(fault_code_name(257), "EcuMessageLost");

  EXPECT_TRUE(monitor.observe(120 * kMs, status(Mode::LimpHome, 2, Phase::Abort)));
  EXPECT_EQ(monitor.worst_mode(), 3);
  ASSERT_EQ(monitor.mode_changes().size(), 2U);
  EXPECT_EQ(monitor.mode_changes()[1].at_ns, 120 * kMs);
  const std::string report = monitor.format_report();
  EXPECT_NE(report.find("final mode LimpHome"), std::string::npos) << report;
  EXPECT_NE(report.find("FaultEcuComms from 0.100 s"), std::string::npos) << report;
  EXPECT_NE(report.find("EcuMessageLost (257)"), std::string::npos) << report;
}

TEST(TcuMonitor, ABadCrcIsCountedNotUsed) {
  TcuMonitor monitor;
  hal::CanFrame frame = status(Mode::SafeState, 1, Phase::Drive);
  frame.data[0] ^= 0xFFU;
  EXPECT_FALSE(monitor.observe(0, frame));
  EXPECT_FALSE(monitor.state().status_seen);
  EXPECT_EQ(monitor.e2e_failures(), 1U);
  EXPECT_EQ(monitor.frames(), 1U);
}

TEST(TcuMonitor, OtherFramesAreNotTheTcus) {
  TcuMonitor monitor;
  hal::CanFrame frame{};
  frame.id = can::ECU_EngineData::kFrameId;
  frame.length = 7;
  EXPECT_FALSE(TcuMonitor::is_tcu_frame(frame));
  EXPECT_FALSE(monitor.observe(0, frame));
  EXPECT_EQ(monitor.frames(), 0U);
}

TEST(TcuMonitor, OverdueNamesWhatWasDueAndDidNotCome) {
  TcuMonitor monitor;
  can::TCU_ClutchCommand::Physical<double> clutch{};
  monitor.observe(10 * kMs, frame_of<can::TCU_ClutchCommand>(clutch));
  monitor.observe(10 * kMs, status(Mode::Normal, 1, Phase::Drive));
  // At 12 ms the 2-ms clutch command is due again, the 20-ms status is not.
  const std::vector<std::string> missing = monitor.overdue(12 * kMs, 12 * kMs);
  std::string all;
  for (const std::string& m : missing)
    all += m + "\n";
  EXPECT_NE(all.find("TCU_ClutchCommand (every 2 ms, last at 0.010 s)"), std::string::npos) << all;
  EXPECT_EQ(all.find("TCU_Status"), std::string::npos) << all;
  EXPECT_NE(all.find("TCU_GearCommand (every 5 ms, never seen)"), std::string::npos) << all;
}

}  // namespace
}  // namespace flyshift::plant::hil
