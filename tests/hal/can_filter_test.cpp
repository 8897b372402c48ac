#include "flyshift/hal/can_filter.hpp"

#include <gtest/gtest.h>

#include <array>

namespace flyshift::hal {
namespace {

TEST(CanFilter, ExactMatchesOneIdOfOneFormat) {
  const CanFilter filter = CanFilter::exact(0x123);
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x123, {})));
  EXPECT_FALSE(filter.matches(CanFrame::classic(0x124, {})));
  EXPECT_FALSE(filter.matches(CanFrame::classic(0x123, {}, true)));
  EXPECT_TRUE(filter.matches(CanFrame::remote(0x123, 0)));
}

TEST(CanFilter, MaskSelectsARangeOfIds) {
  const CanFilter filter{0x100, 0x700, FrameFormat::kStandard, false};
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x100, {})));
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x1FF, {})));
  EXPECT_FALSE(filter.matches(CanFrame::classic(0x200, {})));
}

TEST(CanFilter, InvertedMatchesTheComplement) {
  const CanFilter filter{0x123, kStandardIdMask, FrameFormat::kStandard, true};
  EXPECT_FALSE(filter.matches(CanFrame::classic(0x123, {})));
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x124, {})));
}

TEST(CanFilter, AnyFormatComparesOnlyTheMaskedBits) {
  const CanFilter filter{0x123, kStandardIdMask, FrameFormat::kAny, false};
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x123, {})));
  EXPECT_TRUE(filter.matches(CanFrame::classic(0x1F00123, {}, true)));
}

TEST(CanFilter, ListPassesOnAnyMatchAndAlwaysPassesErrorFrames) {
  const std::array<CanFilter, 2> filters{CanFilter::exact(0x10), CanFilter::exact(0x20)};
  EXPECT_TRUE(passes_filters(filters, CanFrame::classic(0x20, {})));
  EXPECT_FALSE(passes_filters(filters, CanFrame::classic(0x30, {})));
  EXPECT_FALSE(passes_filters({}, CanFrame::classic(0x30, {})));
  CanFrame error;
  error.set(CanFlag::kError);
  error.id = can_error::kBusOff;
  EXPECT_TRUE(passes_filters({}, error));
}

}  // namespace
}  // namespace flyshift::hal
