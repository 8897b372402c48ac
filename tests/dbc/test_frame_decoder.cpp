// FrameDecoder: id lookup, simple and extended multiplexing, short frames, value labels.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "flyshift/dbc/frame_decoder.hpp"
#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

constexpr const char* kMultiplexed = R"dbc(BU_: A
BO_ 100 Simple: 4 A
 SG_ Sel M : 0|8@1+ (1,0) [0|255] "" A
 SG_ Always : 24|8@1+ (1,0) [0|255] "" A
 SG_ One m1 : 8|16@1+ (0.5,0) [0|0] "" A
 SG_ Two m2 : 8|8@1- (1,0) [0|0] "" A
BO_ 2147483848 Extended: 3 A
 SG_ Top M : 0|4@1+ (1,0) [0|15] "" A
 SG_ Inner m1M : 4|4@1+ (1,0) [0|15] "" A
 SG_ Leaf m2 : 8|8@1+ (1,0) [0|255] "" A
 SG_ Other m3 : 16|8@1+ (1,0) [0|255] "" A
VAL_ 100 Sel 2 "Second" 1 "First" ;
SG_MUL_VAL_ 2147483848 Inner Top 1-1;
SG_MUL_VAL_ 2147483848 Leaf Inner 2-2, 5-7;
SG_MUL_VAL_ 2147483848 Other Top 3-4;
)dbc";

std::vector<std::string> names(const std::vector<DecodedSignal>& signals) {
  std::vector<std::string> out;
  out.reserve(signals.size());
  for (const auto& s : signals) {
    out.push_back(s.signal->name);
  }
  return out;
}

TEST(DbcFrameDecoder, SimpleMultiplexing) {
  const ParseResult parsed = parse_dbc(kMultiplexed, ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  const FrameDecoder decoder(parsed.database);
  const Message* message = decoder.find(100, false);
  ASSERT_NE(message, nullptr);
  EXPECT_EQ(decoder.find(100, true), nullptr);
  std::vector<DecodedSignal> out;
  const std::vector<std::uint8_t> one{1, 0x10, 0x00, 9};
  EXPECT_EQ(decoder.decode(*message, one, out), 0U);
  EXPECT_EQ(names(out), (std::vector<std::string>{"Sel", "Always", "One"}));
  EXPECT_EQ(out[0].label, "First");
  EXPECT_DOUBLE_EQ(out[2].physical, 8.0);
  const std::vector<std::uint8_t> two{2, 0xFE, 0x00, 9};
  decoder.decode(*message, two, out);
  EXPECT_EQ(names(out), (std::vector<std::string>{"Sel", "Always", "Two"}));
  EXPECT_DOUBLE_EQ(out[2].physical, -2.0);
  const std::vector<std::uint8_t> short_frame{1, 0x10};
  EXPECT_EQ(decoder.decode(*message, short_frame, out), 2U);  // Always and One do not fit
  EXPECT_EQ(names(out), (std::vector<std::string>{"Sel"}));
}

TEST(DbcFrameDecoder, ExtendedMultiplexingFollowsTheCascade) {
  const ParseResult parsed = parse_dbc(kMultiplexed, ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  const FrameDecoder decoder(parsed.database);
  const Message* message = decoder.find(200, true);
  ASSERT_NE(message, nullptr);
  std::vector<DecodedSignal> out;
  decoder.decode(*message, std::vector<std::uint8_t>{0x61, 7, 8}, out);  // Top 1, Inner 6
  EXPECT_EQ(names(out), (std::vector<std::string>{"Top", "Inner", "Leaf"}));
  decoder.decode(*message, std::vector<std::uint8_t>{0x31, 7, 8}, out);  // Inner 3: no Leaf
  EXPECT_EQ(names(out), (std::vector<std::string>{"Top", "Inner"}));
  decoder.decode(*message, std::vector<std::uint8_t>{0x64, 7, 8}, out);  // Top 4: Inner off
  EXPECT_EQ(names(out), (std::vector<std::string>{"Top", "Other"}));
}

// Someone else's broken file: X is multiplexed by Y and Y by X. The cycle makes both
// absent (and Z under X too); the plain signal still decodes, and nothing recurses for ever.
TEST(DbcFrameDecoder, MultiplexorCycleMakesItsSignalsAbsent) {
  const ParseResult parsed = parse_dbc(R"dbc(BU_: A
BO_ 1 Cycle: 8 A
 SG_ X m1M : 0|8@1+ (1,0) [0|255] "" A
 SG_ Y m1M : 8|8@1+ (1,0) [0|255] "" A
 SG_ Z m2 : 16|8@1+ (1,0) [0|255] "" A
 SG_ Plain : 24|8@1+ (1,0) [0|255] "" A
SG_MUL_VAL_ 1 X Y 1-1;
SG_MUL_VAL_ 1 Y X 1-1;
SG_MUL_VAL_ 1 Z X 2-2;
)dbc",
                                       ParseMode::tolerant);
  const FrameDecoder decoder(parsed.database);
  const Message* message = decoder.find(1, false);
  ASSERT_NE(message, nullptr);
  std::vector<DecodedSignal> out;
  EXPECT_EQ(decoder.decode(*message, std::vector<std::uint8_t>{1, 1, 2, 9, 0, 0, 0, 0}, out), 0U);
  EXPECT_EQ(names(out), (std::vector<std::string>{"Plain"}));
}

}  // namespace
}  // namespace flyshift::dbc
