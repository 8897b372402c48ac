#include "flyshift/hal/can_frame.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

namespace flyshift::hal {
namespace {

TEST(CanFrame, FdDlcToLengthCoversTheWholeTable) {
  constexpr std::array<std::uint8_t, 16> kExpected{0, 1,  2,  3,  4,  5,  6,  7,
                                                   8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(fd_dlc_to_length(dlc), kExpected[dlc]) << "dlc " << int{dlc};
    EXPECT_EQ(fd_length_to_dlc(kExpected[dlc]), dlc);
  }
  EXPECT_EQ(fd_dlc_to_length(200), 64);  // four-bit field: clamped
}

TEST(CanFrame, LengthToDlcRoundsUpToTheNextFdLength) {
  EXPECT_EQ(fd_length_to_dlc(9), 9);    // 12 bytes
  EXPECT_EQ(fd_length_to_dlc(13), 10);  // 16 bytes
  EXPECT_EQ(fd_length_to_dlc(33), 14);  // 48 bytes
  EXPECT_EQ(fd_length_to_dlc(65), 15);
  EXPECT_FALSE(is_valid_fd_length(13));
  EXPECT_TRUE(is_valid_fd_length(48));
  EXPECT_FALSE(is_valid_fd_length(65));
}

TEST(CanFrame, FlagsSetAndClearIndependently) {
  CanFrame frame;
  frame.set(CanFlag::kFd);
  frame.set(CanFlag::kBrs);
  frame.set(CanFlag::kExtended);
  EXPECT_TRUE(frame.is_fd());
  EXPECT_TRUE(frame.is_extended());
  EXPECT_TRUE(frame.has(CanFlag::kBrs));
  frame.set(CanFlag::kBrs, false);
  EXPECT_FALSE(frame.has(CanFlag::kBrs));
  EXPECT_TRUE(frame.is_fd());
}

TEST(CanFrame, CheckRejectsWhatNoBusCarries) {
  constexpr std::array<std::uint8_t, 8> kBytes{1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(CanFrame::classic(0x7FF, kBytes).check(), CanFrameError::kOk);
  EXPECT_EQ(CanFrame::classic(0x800, kBytes).check(), CanFrameError::kIdTooLarge);
  EXPECT_EQ(CanFrame::classic(0x1FFFFFFF, kBytes, true).check(), CanFrameError::kOk);
  EXPECT_EQ(CanFrame::classic(0x20000000, kBytes, true).check(), CanFrameError::kIdTooLarge);

  CanFrame too_long = CanFrame::classic(0x100, kBytes);
  too_long.length = 9;
  EXPECT_EQ(too_long.check(), CanFrameError::kLengthTooLarge);

  CanFrame fd13 = CanFrame::fd(0x100, {});
  fd13.length = 13;
  EXPECT_EQ(fd13.check(), CanFrameError::kInvalidFdLength);

  CanFrame fd_rtr = CanFrame::fd(0x100, {});
  fd_rtr.set(CanFlag::kRtr);
  EXPECT_EQ(fd_rtr.check(), CanFrameError::kRtrWithFd);

  CanFrame brs_classic = CanFrame::classic(0x100, {});
  brs_classic.set(CanFlag::kBrs);
  EXPECT_EQ(brs_classic.check(), CanFrameError::kFdFlagsOnClassic);

  EXPECT_EQ(CanFrame::remote(0x100, 8).check(), CanFrameError::kOk);
  EXPECT_EQ(CanFrame::remote(0x100, 9).check(), CanFrameError::kLengthTooLarge);
}

TEST(CanFrame, SetPayloadRefusesWhatDoesNotFit) {
  std::array<std::uint8_t, 64> bytes{};
  CanFrame classic = CanFrame::classic(0x100, {});
  EXPECT_FALSE(classic.set_payload(std::span(bytes).first(9)));
  EXPECT_EQ(classic.length, 0);
  EXPECT_TRUE(classic.set_payload(std::span(bytes).first(8)));
  CanFrame fd = CanFrame::fd(0x100, {});
  EXPECT_TRUE(fd.set_payload(bytes));
  EXPECT_EQ(fd.length, 64);
}

TEST(CanFrame, RemoteFrameHasNoPayloadButKeepsItsDlc) {
  const CanFrame remote = CanFrame::remote(0x123, 5);
  EXPECT_TRUE(remote.is_rtr());
  EXPECT_EQ(remote.length, 5);
  EXPECT_TRUE(remote.payload().empty());
}

TEST(CanFrame, SameContentIgnoresTimestampAndBytesBeyondLength) {
  constexpr std::array<std::uint8_t, 2> kBytes{0xAA, 0xBB};
  CanFrame a = CanFrame::classic(0x10, kBytes);
  CanFrame b = a;
  b.timestamp_ns = 42;
  b.data[5] = 0xFF;
  EXPECT_TRUE(a.same_content(b));
  EXPECT_FALSE(a == b);
  b.timestamp_ns = a.timestamp_ns;
  EXPECT_TRUE(a == b);
  b.data[1] = 0;
  EXPECT_FALSE(a.same_content(b));
}

TEST(CanFrame, HelpersAreUsableAtCompileTime) {
  constexpr std::array<std::uint8_t, 3> kBytes{1, 2, 3};
  static_assert(CanFrame::classic(0x123, kBytes).check() == CanFrameError::kOk);
  static_assert(fd_length_to_dlc(20) == 11);
  SUCCEED();
}

}  // namespace
}  // namespace flyshift::hal
