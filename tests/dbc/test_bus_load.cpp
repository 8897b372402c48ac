// Worst-case frame lengths against the hand computation, and our contract's bus load.
#include <gtest/gtest.h>

#include <string>

#include "flyshift/dbc/bus_load.hpp"
#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

// Hand computation, classic CAN, standard id, n data bytes:
//   stuffable g = SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + CRC 15 = 34, plus 8n;
//   worst-case stuff bits floor((g + 8n - 1) / 4); never stuffed: CRC delimiter 1, ACK 2,
//   EOF 7, IFS 3 = 13.  n = 8: 98 + 24 + 13 = 135.  n = 0: 34 + 8 + 13 = 55.
// Extended: g = 34 + SRR 1 + IDE... = 54 (11 + 18 id bits, SRR, IDE, RTR, r1, r0).
//   n = 8: 118 + 29 + 13 = 160.  n = 4: 86 + 21 + 13 = 120.
TEST(DbcBusLoad, ClassicFrameBitsMatchTheHandComputation) {
  EXPECT_EQ(classic_frame_worst_case_bits(false, 8), 135U);
  EXPECT_EQ(classic_frame_worst_case_bits(false, 0), 55U);
  EXPECT_EQ(classic_frame_worst_case_bits(false, 4), 95U);
  EXPECT_EQ(classic_frame_worst_case_bits(false, 5), 105U);
  EXPECT_EQ(classic_frame_worst_case_bits(true, 8), 160U);
  EXPECT_EQ(classic_frame_worst_case_bits(true, 4), 120U);
  EXPECT_EQ(classic_frame_worst_case_bits(true, 0), 80U);
}

// FD, one bit rate, standard id, 64 bytes: dynamic 22 + 512 = 534, stuff floor(533/4) =
// 133; stuff count 4 + CRC-21 21 + fixed stuff 1 + floor(25/4) = 7; trailer 13.
TEST(DbcBusLoad, FdFrameBitsMatchTheHandComputation) {
  EXPECT_EQ(fd_frame_worst_case_bits(false, 64), 534U + 133U + 4U + 21U + 7U + 13U);
  // 8 bytes: dynamic 86, stuff 21, count 4, CRC-17 17, fixed 1 + 5 = 6, trailer 13.
  EXPECT_EQ(fd_frame_worst_case_bits(false, 8), 86U + 21U + 4U + 17U + 6U + 13U);
}

TEST(DbcBusLoad, SumsCyclicMessagesOnly) {
  const ParseResult parsed = parse_dbc(
      "BU_: A\nBO_ 1 Fast: 8 A\nBO_ 2 Slow: 4 A\nBO_ 3 Event: 8 A\nBA_DEF_ BO_ "
      "\"GenMsgCycleTime\" INT 0 10000;\nBA_DEF_DEF_ \"GenMsgCycleTime\" 0;\nBA_ "
      "\"GenMsgCycleTime\" BO_ 1 10;\nBA_ \"GenMsgCycleTime\" BO_ 2 100;\n",
      ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  const BusLoad load = compute_bus_load(parsed.database, 500000.0);
  // 135 bits every 10 ms = 13500 bit/s; 95 bits every 100 ms = 950 bit/s.
  EXPECT_DOUBLE_EQ(load.total_bits_per_second, 14450.0);
  EXPECT_DOUBLE_EQ(load.total_percent, 2.89);
  EXPECT_EQ(load.messages_without_cycle_time, 1U);
}

// Our contract, by hand from can_dbc/README.md's table: 2 ms x 105 bits (52500 bit/s), five
// 5-ms messages of 115, 125, 95, 95, 115 bits (109000), five 10-ms messages of 95, 105, 95, 95,
// 95 bits (48500), TCU_Status 135 / 20 ms (6750), two estimates 135 / 50 ms (5400),
// TCU_Faults 135 / 100 ms (1350): 223500 bit/s = 44.7 % of 500 kbit/s.
TEST(DbcBusLoad, OurContractStaysUnderHalfTheBus) {
  const ParseResult parsed =
      parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + "/flyshift.dbc", ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  const BusLoad load = compute_bus_load(parsed.database, 500000.0);
  EXPECT_EQ(load.messages_without_cycle_time, 0U);
  EXPECT_DOUBLE_EQ(load.total_bits_per_second, 223500.0);
  EXPECT_LT(load.total_percent, 50.0);
}

}  // namespace
}  // namespace flyshift::dbc
