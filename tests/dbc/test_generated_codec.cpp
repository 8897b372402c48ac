// The codecs generated from can_dbc/flyshift.dbc: round trips, rounding to nearest,
// saturation with report, length checks, decode flags and E2E.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/can/flyshift_hil.hpp"

namespace flyshift::can {
namespace {

TEST(DbcGeneratedCodec, ConstantsComeFromTheDbc) {
  static_assert(TCU_ClutchCommand::kFrameId == 0x080U);
  static_assert(TCU_ClutchCommand::kLengthBytes == 5U);
  static_assert(TCU_ClutchCommand::kCycleTime_ms == 2U);
  static_assert(TCU_ClutchCommand::kE2eDataId == 0x0101U);
  static_assert(TCU_EngineRequest::kCycleTime_ms == 10U);
  static_assert(TCU_Estimates1::kCycleTime_ms == 50U);
  static_assert(!TCU_Estimates1::kIsExtended);
  static_assert(hil::HIL_Tick::kFrameId == 0x010U);
  static_assert(kMessages.size() == 15U);
  static_assert(hil::kMessages.size() == 4U);
  // The type list names the same messages, in the same order.
  static_assert(MessageTypes::kSize == kMessages.size());
  static_assert(hil::MessageTypes::kSize == hil::kMessages.size());
  constexpr auto ids = []<typename... M>(MessageList<M...>) {
    return std::array<std::uint32_t, sizeof...(M)>{M::kFrameId...};
  }(MessageTypes{});
  for (std::size_t k = 0; k < ids.size(); ++k)
    EXPECT_EQ(ids[k], kMessages[k].frame_id) << k;
  EXPECT_EQ(ECU_EngineData::kName, "ECU_EngineData");
}

TEST(DbcGeneratedCodec, PhysicalRoundTripWithinHalfAResolutionStep) {
  ECU_EngineData::Physical<double> sent;
  sent.EngineRunning = true;
  sent.EngineSpeedValid = true;
  sent.EngineSpeed_rpm = 2345.6;
  sent.EngineTorqueActual_Nm = -37.3;
  sent.EngineTorqueDriverDemand_Nm = 150.1;
  std::array<std::uint8_t, ECU_EngineData::kLengthBytes> payload{};
  ASSERT_TRUE(ECU_EngineData::pack(sent, payload).ok());
  ECU_EngineData::Physical<double> received;
  ASSERT_TRUE(ECU_EngineData::unpack(payload, received).ok());
  EXPECT_TRUE(received.EngineRunning);
  EXPECT_TRUE(received.EngineSpeedValid);
  EXPECT_FALSE(received.EngineTorqueValid);
  EXPECT_NEAR(received.EngineSpeed_rpm, 2345.6, 0.125);
  EXPECT_NEAR(received.EngineTorqueActual_Nm, -37.3, 0.125);
  EXPECT_NEAR(received.EngineTorqueDriverDemand_Nm, 150.1, 0.125);
}

TEST(DbcGeneratedCodec, EncodeRoundsToNearestNotTowardZero) {
  ECU_EngineData::Physical<double> physical;
  ECU_EngineData::Raw raw;
  physical.EngineSpeed_rpm = 800.20;             // 3200.8 steps -> 3201 (truncation: 3200)
  physical.EngineTorqueActual_Nm = -10.20;       // -40.8 -> -41 (truncation: -40)
  physical.EngineTorqueDriverDemand_Nm = 0.125;  // exactly half a step -> away from zero: 1
  ASSERT_TRUE(ECU_EngineData::encode(physical, raw).ok());
  EXPECT_EQ(raw.EngineSpeed_rpm, 3201U);
  EXPECT_EQ(raw.EngineTorqueActual_Nm, -41);
  EXPECT_EQ(raw.EngineTorqueDriverDemand_Nm, 1);
  physical.EngineSpeed_rpm = 800.12;  // 3200.48 -> 3200
  ASSERT_TRUE(ECU_EngineData::encode(physical, raw).ok());
  EXPECT_EQ(raw.EngineSpeed_rpm, 3200U);
}

TEST(DbcGeneratedCodec, FloatScalarRoundsTheSameWay) {
  SPD_OutputSpeed::Physical<float> physical;
  SPD_OutputSpeed::Raw raw;
  physical.OutputShaftSpeed_rpm = -1000.13F;  // -4000.52 -> -4001
  ASSERT_TRUE(SPD_OutputSpeed::encode(physical, raw).ok());
  EXPECT_EQ(raw.OutputShaftSpeed_rpm, -4001);
  SPD_OutputSpeed::Physical<float> back;
  ASSERT_TRUE(SPD_OutputSpeed::decode(raw, back).ok());
  EXPECT_FLOAT_EQ(back.OutputShaftSpeed_rpm, -1000.25F);
}

TEST(DbcGeneratedCodec, OutOfRangeValuesSaturateAndAreReported) {
  TCU_ClutchCommand::Physical<double> physical;
  physical.ClutchCapacityTarget_Nm = 950.0;  // max 800
  physical.ClutchPositionTarget_pct = -3.0;  // min 0
  TCU_ClutchCommand::Raw raw;
  const CodecResult result = TCU_ClutchCommand::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::saturated);
  EXPECT_EQ(
      result.signal_mask,
      TCU_ClutchCommand::signal_bit(TCU_ClutchCommand::SignalIndex::ClutchCapacityTarget_Nm) |
          TCU_ClutchCommand::signal_bit(TCU_ClutchCommand::SignalIndex::ClutchPositionTarget_pct));
  EXPECT_EQ(raw.ClutchCapacityTarget_Nm, 4000U);  // 800 N.m
  EXPECT_EQ(raw.ClutchPositionTarget_pct, 0U);
  // The frame is still produced (saturated values), so a caller can send a safe frame.
  std::array<std::uint8_t, TCU_ClutchCommand::kLengthBytes> payload{};
  const CodecResult packed = TCU_ClutchCommand::pack(physical, payload);
  EXPECT_TRUE(packed.frame_done());
  EXPECT_EQ(packed.status, CodecStatus::saturated);
}

// The raw limits decode to values a rounding beyond the DBC's [min, max] (32767 x 0.1 is
// 3276.7000000000003): in range for decode, and so no saturation when encoded back. Half a
// raw step further is saturation (fuzz find, codec_unpack).
TEST(DbcGeneratedCodec, RawLimitsDecodeAndEncodeBackWithoutSaturation) {
  for (const std::uint8_t high : {std::uint8_t{0x7F}, std::uint8_t{0x80}}) {
    const std::array<std::uint8_t, TCU_Estimates2::kLengthBytes> payload{
        high == 0x7F ? std::uint8_t{0xFF} : std::uint8_t{0x00}, high, 0, 0, 0, 0, 0, 0};
    TCU_Estimates2::Physical<double> physical;
    ASSERT_TRUE(TCU_Estimates2::unpack(payload, physical).ok());
    std::array<std::uint8_t, TCU_Estimates2::kLengthBytes> encoded{};
    EXPECT_EQ(TCU_Estimates2::pack(physical, encoded).status, CodecStatus::ok);
    EXPECT_EQ(encoded, payload);
  }
  TCU_Estimates2::Physical<double> beyond;
  beyond.ClutchTorqueEstimate_Nm = 3276.7 + 0.051;
  TCU_Estimates2::Raw raw;
  EXPECT_EQ(TCU_Estimates2::encode(beyond, raw).status, CodecStatus::saturated);
  EXPECT_EQ(raw.ClutchTorqueEstimate_Nm, 32767);
}

TEST(DbcGeneratedCodec, IntegerSignalsSaturateToTheirDbcRange) {
  TCU_GearCommand::Physical<double> physical;
  physical.SynchroForceLimit_pct = 120U;  // 7 bits hold 127, the DBC says max 100
  physical.AliveCounter = 20U;            // 4 bits
  TCU_GearCommand::Raw raw;
  const CodecResult result = TCU_GearCommand::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::saturated);
  EXPECT_EQ(raw.SynchroForceLimit_pct, 100U);
  EXPECT_EQ(raw.AliveCounter, 15U);
}

TEST(DbcGeneratedCodec, NotFiniteValuesSendTheStartValue) {
  ECU_EngineData::Physical<double> physical;
  physical.EngineSpeed_rpm = std::numeric_limits<double>::quiet_NaN();
  physical.EngineTorqueActual_Nm = std::numeric_limits<double>::infinity();
  ECU_EngineData::Raw raw;
  raw.EngineSpeed_rpm = 1234U;
  const CodecResult result = ECU_EngineData::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::not_finite);
  EXPECT_EQ(raw.EngineSpeed_rpm, 0U);
  EXPECT_EQ(raw.EngineTorqueActual_Nm, 0);
}

TEST(DbcGeneratedCodec, WrongLengthIsRejectedAndNothingIsTouched) {
  std::array<std::uint8_t, 8> too_long{};
  too_long.fill(0xA5U);
  const ECU_EngineData::Physical<double> physical;
  const CodecResult packed = ECU_EngineData::pack(physical, too_long);
  EXPECT_EQ(packed.status, CodecStatus::wrong_length);
  EXPECT_FALSE(packed.frame_done());
  for (const auto byte : too_long)
    EXPECT_EQ(byte, 0xA5U);
  ECU_EngineData::Physical<double> received;
  received.EngineSpeed_rpm = 42.0;
  const std::array<std::uint8_t, 6> too_short{};
  EXPECT_EQ(ECU_EngineData::unpack(too_short, received).status, CodecStatus::wrong_length);
  EXPECT_EQ(received.EngineSpeed_rpm, 42.0);
}

TEST(DbcGeneratedCodec, DecodeFlagsReceivedValuesOutsideTheRange) {
  std::array<std::uint8_t, CLU_ClutchStatus::kLengthBytes> payload{};
  payload[3] = 0xF0U;  // capacity bits 28..39 all ones: raw 4095 = 819 N.m > 800
  payload[4] = 0xFFU;
  CLU_ClutchStatus::Physical<double> received;
  const CodecResult result = CLU_ClutchStatus::unpack(payload, received);
  EXPECT_EQ(result.status, CodecStatus::out_of_range);
  EXPECT_NE(result.signal_mask & CLU_ClutchStatus::signal_bit(
                                     CLU_ClutchStatus::SignalIndex::ClutchCapacityMeasured_Nm),
            0U);
  EXPECT_DOUBLE_EQ(received.ClutchCapacityMeasured_Nm, 819.0);  // delivered unchanged
}

TEST(DbcGeneratedCodec, EnumsAndStartValues) {
  const GEA_GearStatus::Physical<double> defaults;
  EXPECT_EQ(defaults.GearEngaged, GEA_GearStatus::GearEngagedValue::NotAvailable);
  EXPECT_EQ(defaults.GearActuatorState, GEA_GearStatus::GearActuatorStateValue::NotAvailable);
  const GEA_GearStatus::Raw raw_defaults;
  EXPECT_EQ(raw_defaults.GearEngaged, 15U);
  GEA_GearStatus::Physical<double> sent;
  sent.GearEngaged = GEA_GearStatus::GearEngagedValue::Gear3;
  sent.GearSynchronising = true;
  sent.SelectorForkPosition_mm = -7.25;
  std::array<std::uint8_t, GEA_GearStatus::kLengthBytes> payload{};
  ASSERT_TRUE(GEA_GearStatus::pack(sent, payload).ok());
  EXPECT_EQ(payload[2] & 0x0FU, 3U);
  GEA_GearStatus::Physical<double> received;
  ASSERT_TRUE(GEA_GearStatus::unpack(payload, received).ok());
  EXPECT_EQ(received.GearEngaged, GEA_GearStatus::GearEngagedValue::Gear3);
  EXPECT_TRUE(received.GearSynchronising);
  EXPECT_DOUBLE_EQ(received.SelectorForkPosition_mm, -7.25);
  EXPECT_EQ(hil::HIL_Tick::Raw{}.HilStepPeriod_us, 1000U);
}

TEST(DbcGeneratedCodec, E2eProtectAndCheck) {
  TCU_EngineRequest::Physical<double> request;
  request.TorqueInterventionMode = TCU_EngineRequest::TorqueInterventionModeValue::Limit;
  request.TorqueInterventionRequest_Nm = 55.5;
  request.TcuReady = true;
  std::array<std::uint8_t, TCU_EngineRequest::kLengthBytes> payload{};
  ASSERT_TRUE(TCU_EngineRequest::pack(request, payload).ok());
  ASSERT_TRUE(TCU_EngineRequest::e2e_protect(payload, 9U).ok());
  EXPECT_EQ(payload[1] & 0x0FU, 9U);
  // Independently: CRC-8 SAE J1850 over data ID 0x0107 (low, high) and bytes 1..3.
  const std::array<std::uint8_t, 5> covered{0x07, 0x01, payload[1], payload[2], payload[3]};
  EXPECT_EQ(payload[0], crc8_sae_j1850(covered));
  EXPECT_TRUE(TCU_EngineRequest::e2e_crc_ok(payload));
  TCU_EngineRequest::Physical<double> received;
  ASSERT_TRUE(TCU_EngineRequest::unpack(payload, received).ok());
  EXPECT_EQ(received.AliveCounter, 9U);
  EXPECT_EQ(received.CRC8, payload[0]);
  for (std::size_t bit = 0; bit < payload.size() * 8; ++bit) {
    auto corrupted = payload;
    corrupted[bit / 8] = static_cast<std::uint8_t>(corrupted[bit / 8] ^ (1U << (bit % 8)));
    EXPECT_FALSE(TCU_EngineRequest::e2e_crc_ok(corrupted)) << "bit " << bit;
  }
  const std::array<std::uint8_t, 3> short_payload{};
  EXPECT_FALSE(TCU_EngineRequest::e2e_crc_ok(short_payload));
}

TEST(DbcGeneratedCodec, MultiplexFreeMessagesWriteEveryByte) {
  std::array<std::uint8_t, TCU_Faults::kLengthBytes> payload{};
  payload.fill(0xFFU);
  const TCU_Faults::Raw raw;
  ASSERT_TRUE(TCU_Faults::pack(raw, payload).ok());
  for (const auto byte : payload)
    EXPECT_EQ(byte, 0U);
}

}  // namespace
}  // namespace flyshift::can
