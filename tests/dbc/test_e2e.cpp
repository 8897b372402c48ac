// CRC-8 SAE J1850 and the E2E helpers against published check values.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "flyshift/can/codec_support.hpp"

namespace flyshift::can {
namespace {

std::vector<std::uint8_t> bytes(std::string_view text) {
  return {text.begin(), text.end()};
}

TEST(DbcE2e, Crc8SaeJ1850CheckValues) {
  const auto check = bytes("123456789");
  // CRC-8/SAE-J1850 (init 0xFF, xorout 0xFF): check value 0x4B.
  EXPECT_EQ(crc8_sae_j1850(check), 0x4BU);
  // Same polynomial, init 0x00, no final XOR: 0x37.
  EXPECT_EQ(crc8_sae_j1850(check, 0x00U, 0x00U), 0x37U);
}

// The example table of AUTOSAR's CRC library specification for Crc_CalculateCRC8.
TEST(DbcE2e, Crc8MatchesTheAutosarExamples) {
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0x00, 0x00, 0x00, 0x00}), 0x59U);
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0xF2, 0x01, 0x83}), 0x37U);
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0x0F, 0xAA, 0x00, 0x55}), 0x79U);
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0x00, 0xFF, 0x55, 0x11}), 0xB8U);
  EXPECT_EQ(crc8_sae_j1850(
                std::vector<std::uint8_t>{0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}),
            0xCBU);
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0x92, 0x6B, 0x55}), 0x8CU);
  EXPECT_EQ(crc8_sae_j1850(std::vector<std::uint8_t>{0xFF, 0xFF, 0xFF, 0xFF}), 0x74U);
}

TEST(DbcE2e, Profile1CrcCoversDataIdThenPayloadWithoutTheCrcByte) {
  const std::array<std::uint8_t, 4> payload{0xAA, 0x01, 0x02, 0x03};  // byte 0: CRC slot
  const std::vector<std::uint8_t> covered{0x34, 0x12, 0x01, 0x02, 0x03};
  EXPECT_EQ(e2e_profile1_crc(0x1234U, payload, 0), crc8_sae_j1850(covered));
  // The CRC byte's own content does not matter.
  std::array<std::uint8_t, 4> other = payload;
  other[0] = 0x00;
  EXPECT_EQ(e2e_profile1_crc(0x1234U, payload, 0), e2e_profile1_crc(0x1234U, other, 0));
  // The data ID does.
  EXPECT_NE(e2e_profile1_crc(0x1234U, payload, 0), e2e_profile1_crc(0x1235U, payload, 0));
}

TEST(DbcE2e, AliveCounterWrapsAtSixteen) {
  EXPECT_EQ(next_alive_counter(0), 1U);
  EXPECT_EQ(next_alive_counter(14), 15U);
  EXPECT_EQ(next_alive_counter(15), 0U);
  EXPECT_EQ(alive_counter_delta(15, 0), 1U);
  EXPECT_EQ(alive_counter_delta(3, 3), 0U);
  EXPECT_EQ(alive_counter_delta(14, 2), 4U);
}

static_assert(crc8_sae_j1850_update(0xFFU, 0x00U) != 0U, "usable in constant expressions");

}  // namespace
}  // namespace flyshift::can
