// The naive bit-by-bit reference decoder (reference_decoder.hpp) against the library's
// signal codec and the contract's generated codecs, on random frames.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/dbc/parser.hpp"
#include "flyshift/dbc/signal_codec.hpp"
#include "reference_decoder.hpp"

namespace flyshift::dbc {
namespace {

std::uint64_t reference_raw(const std::vector<std::uint8_t>& payload, const Signal& signal) {
  return reference::raw_bits(payload, signal);
}

Signal random_signal(std::mt19937_64& random, std::uint32_t length_bytes) {
  Signal signal;
  signal.byte_order = (random() & 1U) != 0 ? ByteOrder::little_endian : ByteOrder::big_endian;
  signal.is_signed = (random() & 1U) != 0;
  const std::uint32_t total_bits = length_bytes * 8;
  signal.bit_length = 1 + static_cast<std::uint32_t>(random() % 64);
  if (signal.bit_length > total_bits) signal.bit_length = total_bits;
  // Pick a start bit that keeps the signal inside the frame.
  for (;;) {
    signal.start_bit = static_cast<std::uint32_t>(random() % total_bits);
    if (signal_required_bytes(signal) <= length_bytes) {
      if (signal.byte_order == ByteOrder::little_endian) break;
      // Motorola must not run past the last byte's LSB either.
      const std::uint32_t first = 8 * (signal.start_bit / 8) + 7 - signal.start_bit % 8;
      if (first + signal.bit_length <= total_bits) break;
    }
  }
  return signal;
}

TEST(DbcReferenceDecoder, LibraryCodecAgreesOnRandomSignalsAndFrames) {
  std::mt19937_64 random(20261212);
  for (int trial = 0; trial < 20000; ++trial) {
    const std::uint32_t length =
        (trial % 3 == 0) ? 64U : 1U + static_cast<std::uint32_t>(random() % 8);
    const Signal signal = random_signal(random, length);
    std::vector<std::uint8_t> payload(length);
    for (auto& byte : payload)
      byte = static_cast<std::uint8_t>(random());
    const std::uint64_t expected = reference_raw(payload, signal);
    ASSERT_EQ(extract_raw_bits(payload, signal), expected)
        << "start " << signal.start_bit << " length " << signal.bit_length << " order "
        << static_cast<int>(signal.byte_order);
    // Insert a new random value: it reads back, and no other bit changes.
    const std::uint64_t mask =
        signal.bit_length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << signal.bit_length) - 1;
    const std::uint64_t inserted = random() & mask;
    std::vector<std::uint8_t> modified = payload;
    insert_raw_bits(modified, signal, inserted);
    ASSERT_EQ(reference_raw(modified, signal), inserted);
    std::vector<std::uint8_t> restored = modified;
    insert_raw_bits(restored, signal, expected);
    ASSERT_EQ(restored, payload);
    const auto positions = signal_bit_positions(signal);
    ASSERT_EQ(positions.size(), signal.bit_length);
  }
}

TEST(DbcReferenceDecoder, SignExtension) {
  Signal signal;
  signal.start_bit = 0;
  signal.bit_length = 12;
  signal.is_signed = true;
  EXPECT_EQ(raw_bits_to_integer(signal, 0xFFFU), -1);
  EXPECT_EQ(raw_bits_to_integer(signal, 0x800U), -2048);
  EXPECT_EQ(raw_bits_to_integer(signal, 0x7FFU), 2047);
  signal.factor = 0.25;
  signal.offset = 10.0;
  EXPECT_DOUBLE_EQ(raw_bits_to_physical(signal, 0xFFCU), 9.0);
}

// The generated unpack, per signal, against the reference decoder on the parsed contract.
template <typename Message>
void check_generated_against_reference(const Database& database, std::mt19937_64& random) {
  const dbc::Message* message = database.find_message(std::string(Message::kName));
  ASSERT_NE(message, nullptr);
  for (int trial = 0; trial < 500; ++trial) {
    std::array<std::uint8_t, Message::kLengthBytes> payload{};
    for (auto& byte : payload)
      byte = static_cast<std::uint8_t>(random());
    typename Message::Raw raw;
    ASSERT_TRUE(Message::unpack(payload, raw).frame_done());
    std::array<std::uint8_t, Message::kLengthBytes> repacked{};
    ASSERT_TRUE(Message::pack(raw, repacked).frame_done());
    const std::vector<std::uint8_t> bytes(payload.begin(), payload.end());
    const std::vector<std::uint8_t> bytes_repacked(repacked.begin(), repacked.end());
    for (const Signal& signal : message->signals) {
      // Repacking keeps every signal's bits (unused bits become 0).
      EXPECT_EQ(reference_raw(bytes_repacked, signal), reference_raw(bytes, signal))
          << Message::kName << "." << signal.name;
    }
  }
}

TEST(DbcReferenceDecoder, GeneratedCodecsAgreeOnRandomFrames) {
  const ParseResult parsed =
      parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + "/flyshift.dbc", ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  std::mt19937_64 random(7);
  // Direct member checks for a few signals of different shapes...
  for (int trial = 0; trial < 2000; ++trial) {
    std::array<std::uint8_t, can::ECU_EngineData::kLengthBytes> payload{};
    for (auto& byte : payload)
      byte = static_cast<std::uint8_t>(random());
    const std::vector<std::uint8_t> bytes(payload.begin(), payload.end());
    can::ECU_EngineData::Raw raw;
    ASSERT_TRUE(can::ECU_EngineData::unpack(payload, raw).frame_done());
    const Message* message = parsed.database.find_message("ECU_EngineData");
    ASSERT_NE(message, nullptr);
    const auto reference = [&](const char* name) {
      const Signal* signal = message->find_signal(name);
      return raw_bits_to_integer(*signal, reference_raw(bytes, *signal));
    };
    EXPECT_EQ(static_cast<std::int64_t>(raw.EngineSpeed_rpm), reference("EngineSpeed_rpm"));
    EXPECT_EQ(static_cast<std::int64_t>(raw.EngineTorqueActual_Nm),
              reference("EngineTorqueActual_Nm"));
    EXPECT_EQ(static_cast<std::int64_t>(raw.EngineTorqueDriverDemand_Nm),
              reference("EngineTorqueDriverDemand_Nm"));
    EXPECT_EQ(static_cast<std::int64_t>(raw.AliveCounter), reference("AliveCounter"));
    EXPECT_EQ(static_cast<std::int64_t>(raw.EngineTorqueValid), reference("EngineTorqueValid"));
  }
  // ...and a pack/unpack bit-preservation check for every message.
  check_generated_against_reference<can::TCU_ClutchCommand>(parsed.database, random);
  check_generated_against_reference<can::CLU_ClutchStatus>(parsed.database, random);
  check_generated_against_reference<can::ECU_EngineData>(parsed.database, random);
  check_generated_against_reference<can::SPD_PrimarySpeed>(parsed.database, random);
  check_generated_against_reference<can::TCU_GearCommand>(parsed.database, random);
  check_generated_against_reference<can::GEA_GearStatus>(parsed.database, random);
  check_generated_against_reference<can::TCU_EngineRequest>(parsed.database, random);
  check_generated_against_reference<can::ECU_EngineStatus>(parsed.database, random);
  check_generated_against_reference<can::SPD_OutputSpeed>(parsed.database, random);
  check_generated_against_reference<can::SPD_FlywheelSpeed>(parsed.database, random);
  check_generated_against_reference<can::DRV_DriverControls>(parsed.database, random);
  check_generated_against_reference<can::TCU_Status>(parsed.database, random);
  check_generated_against_reference<can::TCU_Estimates1>(parsed.database, random);
  check_generated_against_reference<can::TCU_Estimates2>(parsed.database, random);
  check_generated_against_reference<can::TCU_Faults>(parsed.database, random);
}

}  // namespace
}  // namespace flyshift::dbc
