// Linter findings on small hand-made files, and a clean bill for our contract.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "flyshift/dbc/lint.hpp"
#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

std::vector<Diagnostic> lint_text(const std::string& text) {
  const ParseResult parsed = parse_dbc(text, ParseMode::tolerant);
  return lint_database(parsed.database);
}

std::size_t count_code(const std::vector<Diagnostic>& findings, const std::string& code) {
  return static_cast<std::size_t>(std::count_if(
      findings.begin(), findings.end(), [&](const Diagnostic& d) { return d.code == code; }));
}

constexpr const char* kCycleTimeDefinition =
    "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 10000;\nBA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n";

TEST(DbcLint, FindsOverlappingSignals) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ X : 0|8@1+ (1,0) [0|255] \"u\" A\n SG_ Y : 4|8@1+ (1,0) "
      "[0|255] \"u\" A\n SG_ Z : 7|8@0+ (1,0) [0|255] \"u\" A\n");
  // Y overlaps X (bits 4..7); Z (Motorola, byte 0) overlaps X and Y.
  EXPECT_EQ(count_code(findings, "signal-overlap"), 3U);
}

TEST(DbcLint, MultiplexedSignalsWithDifferentValuesMayShareBits) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ Sel M : 0|8@1+ (1,0) [0|255] \"u\" A\n SG_ P m1 : 8|8@1+ "
      "(1,0) [0|255] \"u\" A\n SG_ Q m2 : 8|8@1+ (1,0) [0|255] \"u\" A\n SG_ R m2 : 12|8@1+ (1,0) "
      "[0|255] \"u\" A\n");
  EXPECT_EQ(count_code(findings, "signal-overlap"), 1U);  // Q and R, both m2
}

TEST(DbcLint, FindsSignalsBeyondTheMessage) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 2 A\n SG_ X : 8|9@1+ (1,0) [0|1] \"u\" A\n SG_ Y : 23|4@0+ (1,0) [0|1] "
      "\"u\" A\n");
  EXPECT_EQ(count_code(findings, "signal-beyond-length"), 2U);
}

TEST(DbcLint, FindsMissingCycleTimes) {
  const std::string text = std::string("BU_: A\nBO_ 1 M: 1 A\nBO_ 2 N: 1 A\n") +
                           kCycleTimeDefinition + "BA_ \"GenMsgCycleTime\" BO_ 2 10;\n";
  const auto findings = lint_text(text);
  ASSERT_EQ(count_code(findings, "missing-cycle-time"), 1U);
  const auto found = std::find_if(findings.begin(), findings.end(), [](const Diagnostic& d) {
    return d.code == "missing-cycle-time";
  });
  EXPECT_EQ(found->location.line, 2U);
}

TEST(DbcLint, FindsRangesTheRawBitsCannotExpress) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ X : 0|8@1+ (0.5,0) [0|200] \"u\" A\n SG_ Y : 8|8@1- (1,0) "
      "[-128|127] \"u\" A\n SG_ Z : 16|8@1- (1,0) [-200|0] \"u\" A\n");
  EXPECT_EQ(count_code(findings, "range-beyond-raw"), 2U);  // X (max 127.5) and Z
}

TEST(DbcLint, FindsEnumsWithoutValueTablesAndValuesBeyondTheBits) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ Mode : 0|3@1+ (1,0) [0|7] \"\" A\n SG_ State : 3|2@1+ (1,0) "
      "[0|3] \"\" A\nVAL_ 1 State 4 \"TooBig\" 1 \"On\" 0 \"Off\" ;\n");
  EXPECT_EQ(count_code(findings, "enum-without-values"), 1U);
  EXPECT_EQ(count_code(findings, "value-outside-raw"), 1U);
}

TEST(DbcLint, FindsBadFloatLengthsAndFrameLengths) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 13 A\n SG_ F : 0|16@1- (1,0) [0|0] \"u\" A\nSIG_VALTYPE_ 1 F : 1;\n");
  EXPECT_EQ(count_code(findings, "float-length"), 1U);
  EXPECT_EQ(count_code(findings, "fd-length"), 1U);
}

TEST(DbcLint, E2eMessagesNeedCounterAndCrc) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ X : 0|8@1+ (1,0) [0|255] \"u\" A\nBA_DEF_ BO_ \"E2EProfile\" "
      "ENUM \"None\",\"Profile1\";\nBA_DEF_DEF_ \"E2EProfile\" \"None\";\nBA_ \"E2EProfile\" BO_ "
      "1 1;\n");
  EXPECT_EQ(count_code(findings, "e2e-signals"), 1U);
}

TEST(DbcLint, OurContractIsClean) {
  for (const char* name : {"/flyshift.dbc", "/flyshift_hil.dbc"}) {
    const ParseResult parsed =
        parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + name, ParseMode::strict);
    ASSERT_TRUE(parsed.ok);
    for (const auto& d : lint_database(parsed.database)) {
      ADD_FAILURE() << format_diagnostic(name, d);
    }
  }
}

}  // namespace
}  // namespace flyshift::dbc
