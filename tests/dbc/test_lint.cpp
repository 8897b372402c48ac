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

// cantools' multiplex_2.dbc "Extended": S5 (S0 = 1) shares bits with S2, S3, S4, which hang
// off S1, which is present only when S0 = 0. Exclusive along the cascade, so no finding; a
// signal on the same branch that shares bits still is one.
TEST(DbcLint, CascadedMultiplexingSeparatesBranchesButNotOneBranch) {
  const std::string message =
      "BU_: A\nBO_ 2348875518 Extended: 8 A\n"
      " SG_ S8 m2 : 40|8@1- (1,0) [0|0] \"\" A\n"
      " SG_ S7 m1 : 40|24@1- (1,0) [0|0] \"\" A\n"
      " SG_ S6 M : 32|8@1- (1,0) [0|0] \"\" A\n"
      " SG_ S5 m1 : 4|28@1- (1,0) [0|0] \"\" A\n"
      " SG_ S4 m2 : 8|24@1- (1,0) [0|0] \"\" A\n"
      " SG_ S3 m0 : 16|16@1- (1,0) [0|0] \"\" A\n"
      " SG_ S2 m0 : 8|8@1- (1,0) [0|0] \"\" A\n"
      " SG_ S1 m0M : 4|4@1- (1,0) [0|0] \"\" A\n"
      " SG_ S0 M : 0|4@1- (1,0) [0|0] \"\" A\n";
  const std::string mux_values =
      "SG_MUL_VAL_ 2348875518 S8 S6 2-2;\nSG_MUL_VAL_ 2348875518 S7 S6 1-1;\n"
      "SG_MUL_VAL_ 2348875518 S5 S0 1-1;\nSG_MUL_VAL_ 2348875518 S4 S1 2-2;\n"
      "SG_MUL_VAL_ 2348875518 S3 S1 0-0;\nSG_MUL_VAL_ 2348875518 S2 S1 0-0;\n"
      "SG_MUL_VAL_ 2348875518 S1 S0 0-0;\n";
  EXPECT_EQ(count_code(lint_text(message + mux_values), "signal-overlap"), 0U);
  // S9 under S1 = 2 (so S0 = 0) on S4's bits: the same branch, a real overlap.
  const std::string same_branch = message + " SG_ S9 m2 : 24|8@1+ (1,0) [0|0] \"\" A\n" +
                                  mux_values + "SG_MUL_VAL_ 2348875518 S9 S1 2-2;\n";
  const auto findings = lint_text(same_branch);
  ASSERT_EQ(count_code(findings, "signal-overlap"), 1U);
  const auto found = std::find_if(findings.begin(), findings.end(),
                                  [](const Diagnostic& d) { return d.code == "signal-overlap"; });
  EXPECT_NE(found->message.find("S9"), std::string::npos) << found->message;
  EXPECT_NE(found->message.find("S4"), std::string::npos) << found->message;
}

// A multiplexor cycle (someone else's broken file) ends the cascade instead of looping.
TEST(DbcLint, MultiplexorCycleTerminates) {
  const auto findings = lint_text(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ X m1M : 0|8@1+ (1,0) [0|255] \"u\" A\n SG_ Y m1M : 8|8@1+ "
      "(1,0) [0|255] \"u\" A\n SG_ Z m2 : 0|16@1+ (1,0) [0|65535] \"u\" A\n"
      "SG_MUL_VAL_ 1 X Y 1-1;\nSG_MUL_VAL_ 1 Y X 1-1;\nSG_MUL_VAL_ 1 Z X 2-2;\n");
  // Following the cycle once, X's cascade holds X = 1 (through Y) and Z's holds X = 1 and
  // X = 2: Z can never be present, so it overlaps nothing; X and Y share no bit.
  EXPECT_EQ(count_code(findings, "signal-overlap"), 0U);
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
