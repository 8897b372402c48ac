// Generator behaviour that the contract does not exercise: names that are not valid C++,
// multiplexing, and what it refuses.
#include <gtest/gtest.h>

#include <string>

#include "flyshift/dbc/cpp_generator.hpp"
#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

GeneratedHeader generate(const std::string& text) {
  const ParseResult parsed = parse_dbc(text, ParseMode::tolerant);
  return generate_cpp_header(parsed.database, GeneratorOptions{"test::ns", "test.dbc"});
}

TEST(DbcGenerator, SanitisesNamesAndLabels) {
  const auto header = generate(
      "BU_: A\nBO_ 1 class: 1 A\n SG_ delete : 0|2@1+ (1,0) [0|3] \"\" A\nVAL_ 1 delete 0 \"not "
      "ready\" 1 \"2nd\" 2 \"default\" 3 \"not ready\";\n");
  ASSERT_TRUE(header.ok);
  EXPECT_NE(header.text.find("struct class_ {"), std::string::npos);
  EXPECT_NE(header.text.find("enum class delete_Value"), std::string::npos);
  EXPECT_NE(header.text.find("not_ready = 0,"), std::string::npos);
  EXPECT_NE(header.text.find("v_2nd = 1,"), std::string::npos);
  EXPECT_NE(header.text.find("default_ = 2,"), std::string::npos);
  EXPECT_NE(header.text.find("not_ready_ = 3,"), std::string::npos);
  EXPECT_NE(header.text.find("namespace test::ns {"), std::string::npos);
}

TEST(DbcGenerator, SimpleMultiplexingPacksOnlyTheSelectedSignals) {
  const auto header = generate(
      "BU_: A\nBO_ 1 M: 2 A\n SG_ Sel M : 0|8@1+ (1,0) [0|255] \"\" A\n SG_ P m1 : 8|8@1+ "
      "(1,0) [0|255] \"\" A\n SG_ Q m2 : 8|8@1+ (1,0) [0|255] \"\" A\n");
  ASSERT_TRUE(header.ok);
  EXPECT_NE(header.text.find("if (static_cast<std::uint64_t>(raw.Sel) == 1U)"), std::string::npos);
  EXPECT_NE(header.text.find("if (static_cast<std::uint64_t>(raw.Sel) == 2U)"), std::string::npos);
}

TEST(DbcGenerator, RefusesExtendedMultiplexingAndSignalsBeyondTheMessage) {
  const auto extended = generate(
      "BU_: A\nBO_ 1 M: 2 A\n SG_ Sel M : 0|4@1+ (1,0) [0|15] \"\" A\n SG_ Inner m1M : 4|4@1+ "
      "(1,0) [0|15] \"\" A\n");
  EXPECT_FALSE(extended.ok);
  ASSERT_FALSE(extended.diagnostics.empty());
  EXPECT_NE(extended.diagnostics[0].message.find("extended multiplexing"), std::string::npos);
  const auto too_long = generate("BU_: A\nBO_ 1 M: 1 A\n SG_ S : 4|8@1+ (1,0) [0|255] \"\" A\n");
  EXPECT_FALSE(too_long.ok);
  EXPECT_EQ(too_long.diagnostics[0].location.line, 3U);
}

// A [min|max] beyond int64 bounds nothing an integer signal holds: the raw range stays
// (fuzz find: casting max 4.3e29 to int64 was undefined behaviour).
TEST(DbcGenerator, IntegerRangeBeyondSixtyFourBitsKeepsTheRawRange) {
  const auto header =
      generate("BU_: A\nBO_ 1 M: 2 A\n SG_ Big : 0|16@1+ (1,0) [-1e30|4.3e29] \"\" A\n");
  ASSERT_TRUE(header.ok);
  EXPECT_NE(header.text.find("IntegerSignal kLimits{0LL, 65535LL}"), std::string::npos)
      << header.text;
}

TEST(DbcGenerator, E2eNeedsAByteAlignedCrc) {
  const auto header = generate(
      "BU_: A\nBO_ 1 M: 2 A\n SG_ C : 4|8@1+ (1,0) [0|255] \"\" A\n SG_ N : 0|4@1+ (1,0) [0|15] "
      "\"\" A\nBA_DEF_ BO_ \"E2EProfile\" ENUM \"None\",\"Profile1\";\nBA_DEF_ BO_ \"E2EDataID\" "
      "INT 0 65535;\nBA_DEF_ SG_ \"E2ESignalRole\" ENUM \"None\",\"AliveCounter\",\"CRC\";\nBA_ "
      "\"E2EProfile\" BO_ 1 1;\nBA_ \"E2EDataID\" BO_ 1 5;\nBA_ \"E2ESignalRole\" SG_ 1 C 2;\nBA_ "
      "\"E2ESignalRole\" SG_ 1 N 1;\n");
  EXPECT_FALSE(header.ok);
}

}  // namespace
}  // namespace flyshift::dbc
