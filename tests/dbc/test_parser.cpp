// Parser: every construct of the DBC grammar we model, errors with line and column, and the
// difference between strict and tolerant mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

const Diagnostic* find_code(const ParseResult& result, const std::string& code) {
  const auto found = std::find_if(result.diagnostics.begin(), result.diagnostics.end(),
                                  [&](const Diagnostic& d) { return d.code == code; });
  return found == result.diagnostics.end() ? nullptr : &*found;
}

constexpr const char* kFullFile = R"dbc(VERSION "1.2"

NS_ :
	NS_DESC_
	CM_
	BA_DEF_
	SG_MUL_VAL_

BS_:

BU_: ECU TCU Other

VAL_TABLE_ Gears 2 "Second" 1 "First" 0 "Neutral" ;

BO_ 100 Intel: 8 ECU
 SG_ Speed : 0|16@1+ (0.25,0) [0|16383.75] "rpm" TCU,Other
 SG_ Torque : 16|12@1- (0.5,-10) [-1034|1013.5] "Nm" TCU
 SG_ Ratio : 32|32@1- (1,0) [0|0] "" TCU

BO_ 2147484672 Extended: 8 TCU
 SG_ Mux M : 7|8@0+ (1,0) [0|255] "" ECU
 SG_ A m1 : 15|16@0- (1,0) [0|0] "" ECU
 SG_ B m2 : 15|8@0+ (1,0) [0|0] "" ECU

BO_ 300 ExtMux: 8 ECU
 SG_ Top M : 0|4@1+ (1,0) [0|15] "" TCU
 SG_ Inner m1M : 4|4@1+ (1,0) [0|15] "" TCU
 SG_ Leaf m2 : 8|8@1+ (1,0) [0|255] "" TCU

BO_ 400 FdFrame: 64 ECU
 SG_ Last : 504|8@1+ (1,0) [0|255] "" TCU

BO_TX_BU_ 100 : ECU,Other;

EV_ EnvVar: 0 [0|100] "" 0 1 DUMMY_NODE_VECTOR0 Vector__XXX;
ENVVAR_DATA_ EnvVar: 4;
SGTYPE_ MyType : 8@1+ (1,0) [0|1] "" 0 Gears;

CM_ "Network
comment over two lines";
CM_ BU_ ECU "The engine.";
CM_ BO_ 100 "Intel message";
CM_ SG_ 100 Speed "Engine speed";
CM_ EV_ EnvVar "an env var";
BA_DEF_ "BusType" STRING ;
BA_DEF_ BU_ "NodeLayer" INT 0 10;
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 10000;
BA_DEF_ BO_ "VFrameFormat" ENUM "StandardCAN","ExtendedCAN","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";
BA_DEF_ SG_ "GenSigStartValue" FLOAT -1e6 1e6;
BA_DEF_ BO_ "Mask" HEX 0 255;
BA_DEF_REL_ BU_BO_REL_ "RelCycle" INT 0 100;
BA_DEF_DEF_ "BusType" "CAN";
BA_DEF_DEF_ "NodeLayer" 0;
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_DEF_DEF_ "VFrameFormat" "StandardCAN";
BA_DEF_DEF_ "GenSigStartValue" 0;
BA_DEF_DEF_ "Mask" 0;
BA_DEF_DEF_REL_ "RelCycle" 5;
BA_ "BusType" "CAN FD";
BA_ "NodeLayer" BU_ ECU 3;
BA_ "GenMsgCycleTime" BO_ 100 10;
BA_ "VFrameFormat" BO_ 400 14;
BA_ "GenSigStartValue" SG_ 100 Speed 3200.5;
BA_REL_ "RelCycle" BU_BO_REL_ TCU 100 20;
VAL_ 100 Ratio 1 "One" 0 "Zero" ;
VAL_ 2147484672 Mux 2 "Two" 1 "One" ;
SIG_VALTYPE_ 100 Ratio : 1;
SIG_GROUP_ 100 Group1 1 : Speed Torque;
SG_MUL_VAL_ 300 Inner Top 1-1;
SG_MUL_VAL_ 300 Leaf Inner 2-2, 5-7;
)dbc";

TEST(DbcParser, ParsesEveryModelledConstruct) {
  const ParseResult result = parse_dbc(kFullFile, ParseMode::strict);
  for (const auto& d : result.diagnostics)
    ADD_FAILURE() << format_diagnostic("full", d);
  ASSERT_TRUE(result.ok);
  const Database& db = result.database;
  EXPECT_EQ(db.version, "1.2");
  EXPECT_EQ(db.new_symbols.size(), 4U);
  ASSERT_EQ(db.nodes.size(), 3U);
  EXPECT_EQ(db.nodes[0].comment, "The engine.");
  EXPECT_EQ(std::get<std::int64_t>(db.nodes[0].attributes.at("NodeLayer")), 3);
  ASSERT_EQ(db.value_tables.size(), 1U);
  EXPECT_EQ(db.value_tables[0].value_descriptions.size(), 3U);
  EXPECT_EQ(db.comment, "Network\ncomment over two lines");
  ASSERT_EQ(db.messages.size(), 4U);

  const Message& intel = db.messages[0];
  EXPECT_EQ(intel.id, 100U);
  EXPECT_FALSE(intel.is_extended);
  EXPECT_EQ(intel.comment, "Intel message");
  EXPECT_EQ(intel.additional_transmitters, (std::vector<std::string>{"ECU", "Other"}));
  ASSERT_EQ(intel.signals.size(), 3U);
  const Signal& speed = intel.signals[0];
  EXPECT_EQ(speed.byte_order, ByteOrder::little_endian);
  EXPECT_FALSE(speed.is_signed);
  EXPECT_DOUBLE_EQ(speed.factor, 0.25);
  EXPECT_DOUBLE_EQ(speed.maximum, 16383.75);
  EXPECT_EQ(speed.unit, "rpm");
  EXPECT_EQ(speed.receivers, (std::vector<std::string>{"TCU", "Other"}));
  EXPECT_EQ(speed.comment, "Engine speed");
  EXPECT_DOUBLE_EQ(std::get<double>(speed.attributes.at("GenSigStartValue")), 3200.5);
  const Signal& torque = intel.signals[1];
  EXPECT_TRUE(torque.is_signed);
  EXPECT_DOUBLE_EQ(torque.offset, -10.0);
  EXPECT_DOUBLE_EQ(torque.minimum, -1034.0);
  EXPECT_EQ(intel.signals[2].value_type, ValueType::ieee_float);
  EXPECT_EQ(intel.signals[2].value_descriptions.size(), 2U);
  ASSERT_EQ(intel.signal_groups.size(), 1U);
  EXPECT_EQ(intel.signal_groups[0].signal_names, (std::vector<std::string>{"Speed", "Torque"}));
  EXPECT_EQ(db.message_attribute_number(intel, "GenMsgCycleTime"), 10.0);

  const Message& extended = db.messages[1];
  EXPECT_TRUE(extended.is_extended);
  EXPECT_EQ(extended.id, 1024U);
  EXPECT_EQ(extended.file_id, 2147484672U);
  EXPECT_EQ(extended.signals[0].multiplex_role, MultiplexRole::multiplexor);
  EXPECT_EQ(extended.signals[0].byte_order, ByteOrder::big_endian);
  EXPECT_EQ(extended.signals[1].multiplex_role, MultiplexRole::multiplexed);
  EXPECT_EQ(extended.signals[1].multiplex_value, 1U);
  EXPECT_EQ(extended.signals[2].multiplex_value, 2U);
  EXPECT_EQ(extended.signals[0].value_descriptions.size(), 2U);
  EXPECT_EQ(db.message_attribute_number(extended, "GenMsgCycleTime"), 0.0);  // the default

  const Message& ext_mux = db.messages[2];
  EXPECT_EQ(ext_mux.signals[1].multiplex_role, MultiplexRole::multiplexed_multiplexor);
  ASSERT_EQ(ext_mux.signals[2].extended_multiplexing.size(), 1U);
  const auto& leaf_mux = ext_mux.signals[2].extended_multiplexing[0];
  EXPECT_EQ(leaf_mux.multiplexor, "Inner");
  ASSERT_EQ(leaf_mux.ranges.size(), 2U);
  EXPECT_EQ(leaf_mux.ranges[1].low, 5U);
  EXPECT_EQ(leaf_mux.ranges[1].high, 7U);

  const Message& fd = db.messages[3];
  EXPECT_EQ(fd.length_bytes, 64U);
  EXPECT_TRUE(db.is_fd(fd));
  EXPECT_EQ(db.message_attribute_text(fd, "VFrameFormat"), "StandardCAN_FD");
  EXPECT_FALSE(db.is_fd(intel));

  ASSERT_EQ(db.relation_attributes.size(), 1U);
  EXPECT_EQ(db.relation_attributes[0].node, "TCU");
  EXPECT_EQ(std::get<std::string>(db.network_attributes.at("BusType")), "CAN FD");
  EXPECT_EQ(db.environment_variables, (std::vector<std::string>{"EnvVar"}));
  const auto* rel = db.find_attribute_definition("RelCycle");
  ASSERT_NE(rel, nullptr);
  EXPECT_EQ(rel->object_type, AttributeObjectType::node_message_relation);
  EXPECT_EQ(std::get<std::int64_t>(*rel->default_value), 5);
  EXPECT_EQ(db.find_attribute_definition("Mask")->value_type, AttributeValueType::hex);
}

TEST(DbcParser, ErrorNamesLineColumnAndReason) {
  const std::string text =
      "VERSION \"\"\nBU_: ECU\nBO_ 100 Foo: 8 ECU\n SG_ Bar : 0|8@2+ (1,0) [0|1] \"\" ECU\n";
  const ParseResult result = parse_dbc(text, ParseMode::strict);
  EXPECT_FALSE(result.ok);
  ASSERT_FALSE(result.diagnostics.empty());
  const Diagnostic& d = result.diagnostics[0];
  EXPECT_EQ(d.severity, Severity::error);
  EXPECT_EQ(d.location.line, 4U);
  EXPECT_EQ(d.location.column, 16U);
  EXPECT_EQ(format_diagnostic("x.dbc", d),
            "x.dbc:4:16: error: expected a byte order (0 or 1), found '2' [syntax]");
}

TEST(DbcParser, MissingColonReportsWhatWasExpected) {
  const ParseResult result = parse_dbc("BU_: A\nBO_ 1 Foo 8 A\n", ParseMode::strict);
  ASSERT_FALSE(result.diagnostics.empty());
  EXPECT_EQ(result.diagnostics[0].location.line, 2U);
  EXPECT_EQ(result.diagnostics[0].location.column, 11U);
  EXPECT_NE(result.diagnostics[0].message.find("expected ':'"), std::string::npos);
}

// Integers written as decimals ("3.0") are accepted when exact; a magnitude beyond int64,
// or inf and nan (which std::from_chars reads), is a located error, not a cast (fuzz find:
// "1e308" as a message id was undefined behaviour).
TEST(DbcParser, IntegerBeyondSixtyFourBitsIsAnErrorNotACast) {
  for (const char* id : {"1e308", "9223372036854775808.0", "-1e19", "inf", "nan"}) {
    const ParseResult result =
        parse_dbc(std::string("BU_: A\nBO_ ") + id + " Foo: 8 A\n", ParseMode::strict);
    EXPECT_FALSE(result.ok) << id;
    ASSERT_FALSE(result.diagnostics.empty()) << id;
    EXPECT_EQ(result.diagnostics[0].location.line, 2U) << id;
    EXPECT_EQ(result.diagnostics[0].location.column, 5U) << id;
  }
  const ParseResult exact = parse_dbc("BU_: A\nBO_ 3.0 Foo: 8 A\n", ParseMode::strict);
  EXPECT_TRUE(exact.ok);
  ASSERT_EQ(exact.database.messages.size(), 1U);
  EXPECT_EQ(exact.database.messages[0].id, 3U);
}

TEST(DbcParser, UnterminatedStringIsLocated) {
  const ParseResult result = parse_dbc("VERSION \"abc\nBU_: A\n", ParseMode::strict);
  EXPECT_FALSE(result.ok);
  const Diagnostic* d = find_code(result, "lexical");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->location.line, 1U);
  EXPECT_EQ(d->location.column, 9U);
}

constexpr const char* kWithUnknownStatement = R"dbc(BU_: ECU
FOO_ 1 2 3 ;
BO_ 1 First: 1 ECU
 SG_ S : 0|8@1+ (1,0) [0|255] "" Vector__XXX
BA_ "NotDefined" BO_ 1 3;
BO_ 2 Second: 1 ECU
 SG_ S : 0|8@1+ (1,0) [0|255] "" Nobody
)dbc";

TEST(DbcParser, StrictRejectsWhatTolerantWarnsAbout) {
  const ParseResult strict = parse_dbc(kWithUnknownStatement, ParseMode::strict);
  EXPECT_FALSE(strict.ok);
  EXPECT_NE(find_code(strict, "unknown-keyword"), nullptr);
  EXPECT_NE(find_code(strict, "undefined-attribute"), nullptr);
  EXPECT_NE(find_code(strict, "unknown-node"), nullptr);
  EXPECT_EQ(find_code(strict, "unknown-keyword")->severity, Severity::error);

  const ParseResult tolerant = parse_dbc(kWithUnknownStatement, ParseMode::tolerant);
  EXPECT_TRUE(tolerant.ok);
  ASSERT_NE(find_code(tolerant, "unknown-keyword"), nullptr);
  EXPECT_EQ(find_code(tolerant, "unknown-keyword")->severity, Severity::warning);
  EXPECT_EQ(find_code(tolerant, "unknown-keyword")->location.line, 2U);
  // Parsing went on after the bad statement.
  ASSERT_EQ(tolerant.database.messages.size(), 2U);
  EXPECT_EQ(tolerant.database.messages[1].name, "Second");
}

TEST(DbcParser, TolerantModeSkipsABrokenSignalAndKeepsTheRest) {
  const ParseResult result = parse_dbc(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ Bad : x|8@1+ (1,0) [0|1] \"\" A\n SG_ Good : 8|8@1+ (1,0) "
      "[0|1] \"\" A\n",
      ParseMode::tolerant);
  EXPECT_TRUE(result.ok);
  ASSERT_EQ(result.database.messages.size(), 1U);
  ASSERT_EQ(result.database.messages[0].signals.size(), 1U);
  EXPECT_EQ(result.database.messages[0].signals[0].name, "Good");
}

TEST(DbcParser, DuplicatesAndReferencesToNothingAreFindings) {
  const ParseResult result = parse_dbc(
      "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|1] \"\" A\n SG_ S : 8|8@1+ (1,0) [0|1] "
      "\"\" A\nBO_ 1 N: 8 A\nCM_ SG_ 1 Missing \"x\";\nVAL_ 7 S 1 \"a\";\n",
      ParseMode::strict);
  EXPECT_NE(find_code(result, "duplicate-signal"), nullptr);
  EXPECT_NE(find_code(result, "duplicate-message"), nullptr);
  EXPECT_NE(find_code(result, "unknown-signal"), nullptr);
  EXPECT_NE(find_code(result, "unknown-message"), nullptr);
}

TEST(DbcParser, SignalLengthMustBeOneToSixtyFour) {
  const ParseResult result =
      parse_dbc("BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|65@1+ (1,0) [0|1] \"\" A\n", ParseMode::strict);
  const Diagnostic* d = find_code(result, "signal-length");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->location.line, 3U);
  EXPECT_EQ(d->location.column, 12U);
}

TEST(DbcParser, Cp1252InputIsConvertedAndStrictModeSaysSo) {
  const std::string text =
      "BU_: A\nBO_ 1 M: 8 A\nCM_ BO_ 1 \"Temperatur \xB0"
      "C f\xFCr \x80\";\n";
  const ParseResult tolerant = parse_dbc(text, ParseMode::tolerant);
  EXPECT_TRUE(tolerant.ok);
  EXPECT_EQ(tolerant.encoding, SourceEncoding::cp1252);
  ASSERT_EQ(tolerant.database.messages.size(), 1U);
  EXPECT_EQ(tolerant.database.messages[0].comment,
            "Temperatur \xC2\xB0"
            "C f\xC3\xBCr \xE2\x82\xAC");
  const ParseResult strict = parse_dbc(text, ParseMode::strict);
  EXPECT_FALSE(strict.ok);
  EXPECT_NE(find_code(strict, "encoding"), nullptr);
}

TEST(DbcParser, MissingFileIsOneClearError) {
  const ParseResult result = parse_dbc_file("/nonexistent/file.dbc", ParseMode::tolerant);
  EXPECT_FALSE(result.ok);
  ASSERT_EQ(result.diagnostics.size(), 1U);
  EXPECT_EQ(result.diagnostics[0].code, "io");
}

TEST(DbcParser, GarbageDoesNotCrashAndIsReported) {
  const std::string garbage = "\x01\x02 {{{ ]]] @@@ \"\n\xff\xfe 12 34 ;;;";
  const ParseResult strict = parse_dbc(garbage, ParseMode::strict);
  EXPECT_FALSE(strict.ok);
  const ParseResult tolerant = parse_dbc(garbage, ParseMode::tolerant);
  EXPECT_TRUE(tolerant.database.messages.empty());
  EXPECT_FALSE(tolerant.diagnostics.empty());
}

TEST(DbcParser, OurContractParsesStrictly) {
  for (const char* name : {"/flyshift.dbc", "/flyshift_hil.dbc"}) {
    const ParseResult result =
        parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + name, ParseMode::strict);
    for (const auto& d : result.diagnostics)
      ADD_FAILURE() << format_diagnostic(name, d);
    EXPECT_TRUE(result.ok) << name;
    EXPECT_FALSE(result.database.messages.empty());
  }
}

}  // namespace
}  // namespace flyshift::dbc
