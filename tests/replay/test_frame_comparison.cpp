// FrameComparator against the contract's DBC: bit for bit; per signal within N LSB of the
// signal's factor; CRC8 ignored and alive counters exact per signal; the first differing
// value signal named, not the checksum it changes.
#include <gtest/gtest.h>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/dbc/parser.hpp"
#include "flyshift/replay/frame_comparison.hpp"

namespace flyshift::replay {
namespace {

namespace can = flyshift::can;

class FrameComparison : public ::testing::Test {
 protected:
  void SetUp() override {
    parsed_ = dbc::parse_dbc_file(FLYSHIFT_CONTRACT_DBC, dbc::ParseMode::strict);
    ASSERT_TRUE(parsed_.ok);
    message_ = parsed_.database.find_message("TCU_ClutchCommand");
    ASSERT_NE(message_, nullptr);
  }
  // A protected TCU_ClutchCommand with the capacity target in raw LSB (0.2 Nm).
  static hal::CanFrame clutch_command(std::uint16_t capacity_lsb, std::uint8_t counter,
                                      bool protect = true) {
    can::TCU_ClutchCommand::Raw raw{};
    raw.ClutchControlMode = 2;
    raw.ClutchCapacityTarget_Nm = capacity_lsb;
    raw.AliveCounter = counter;
    hal::CanFrame frame;
    frame.id = can::TCU_ClutchCommand::kFrameId;
    frame.length = can::TCU_ClutchCommand::kLengthBytes;
    EXPECT_TRUE(can::TCU_ClutchCommand::pack(raw, frame.payload()).ok());
    if (protect) static_cast<void>(can::TCU_ClutchCommand::e2e_protect(frame.payload(), counter));
    return frame;
  }
  dbc::ParseResult parsed_;
  const dbc::Message* message_ = nullptr;
};

TEST_F(FrameComparison, BitsModeNamesTheValueSignalNotTheChecksum) {
  const FrameComparator bits(CompareMode::kBits, 1.0);
  FrameDifference difference;
  EXPECT_TRUE(
      bits.matches(*message_, clutch_command(1000, 3), clutch_command(1000, 3), difference));
  ASSERT_FALSE(
      bits.matches(*message_, clutch_command(1000, 3), clutch_command(1001, 3), difference));
  EXPECT_EQ(difference.signal, "ClutchCapacityTarget_Nm");
  EXPECT_EQ(difference.expected, "200.0 Nm");
  EXPECT_EQ(difference.got, "200.2 Nm");
  // Only the CRC differs: then it is named.
  hal::CanFrame stale = clutch_command(1000, 3);
  stale.data[0] = static_cast<std::uint8_t>(stale.data[0] ^ 0x01U);
  ASSERT_FALSE(bits.matches(*message_, clutch_command(1000, 3), stale, difference));
  EXPECT_EQ(difference.signal, "CRC8");
}

TEST_F(FrameComparison, SignalsModeAllowsTheToleranceInLsbAndNoMore) {
  FrameDifference difference;
  const FrameComparator one(CompareMode::kSignals, 1.0);
  EXPECT_TRUE(one.matches(*message_, clutch_command(1000, 3), clutch_command(1001, 3), difference));
  EXPECT_TRUE(one.matches(*message_, clutch_command(1000, 3), clutch_command(999, 3), difference));
  EXPECT_FALSE(
      one.matches(*message_, clutch_command(1000, 3), clutch_command(1002, 3), difference));
  EXPECT_EQ(difference.signal, "ClutchCapacityTarget_Nm");
  const FrameComparator exact(CompareMode::kSignals, 0.0);
  EXPECT_FALSE(
      exact.matches(*message_, clutch_command(1000, 3), clutch_command(1001, 3), difference));
  const FrameComparator wide(CompareMode::kSignals, 10.0);
  EXPECT_TRUE(
      wide.matches(*message_, clutch_command(1000, 3), clutch_command(1010, 3), difference));
  EXPECT_FALSE(
      wide.matches(*message_, clutch_command(1000, 3), clutch_command(1011, 3), difference));
}

TEST_F(FrameComparison, SignalsModeSkipsTheCrcButNotTheAliveCounter) {
  FrameDifference difference;
  const FrameComparator wide(CompareMode::kSignals, 100.0);
  ASSERT_FALSE(
      wide.matches(*message_, clutch_command(1000, 3), clutch_command(1000, 4), difference));
  EXPECT_EQ(difference.signal, "AliveCounter");
  EXPECT_TRUE(wide.matches(*message_, clutch_command(1000, 3, true), clutch_command(1000, 3, false),
                           difference));  // the CRC alone differs
}

TEST_F(FrameComparison, ADifferentLengthIsADifference) {
  FrameDifference difference;
  hal::CanFrame shorter = clutch_command(1000, 3);
  shorter.length = 4;
  const FrameComparator signals(CompareMode::kSignals, 1.0);
  ASSERT_FALSE(signals.matches(*message_, clutch_command(1000, 3), shorter, difference));
  EXPECT_EQ(difference.signal, "");
  EXPECT_NE(difference.got.find("4 bytes"), std::string::npos);
}

}  // namespace
}  // namespace flyshift::replay
