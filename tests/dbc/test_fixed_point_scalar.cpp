// The generated codecs with a fixed-point physical scalar: a minimal Q47.16 type plugged in
// through ScalarTraits, as the firmware's Q-format type will be.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "flyshift/can/flyshift.hpp"

namespace {

// value = raw / 2^16. Only what the generated code needs: + - * /, comparisons.
struct Q16 {
  std::int64_t raw = 0;
  static constexpr std::int64_t kOne = std::int64_t{1} << 16;
  friend constexpr Q16 operator+(Q16 a, Q16 b) { return {a.raw + b.raw}; }
  friend constexpr Q16 operator-(Q16 a, Q16 b) { return {a.raw - b.raw}; }
  friend constexpr Q16 operator*(Q16 a, Q16 b) { return {a.raw * b.raw / kOne}; }
  friend constexpr Q16 operator/(Q16 a, Q16 b) { return {a.raw * kOne / b.raw}; }
  friend constexpr bool operator<(Q16 a, Q16 b) { return a.raw < b.raw; }
  friend constexpr bool operator>(Q16 a, Q16 b) { return a.raw > b.raw; }
  friend constexpr bool operator==(Q16 a, Q16 b) { return a.raw == b.raw; }
};

}  // namespace

template <>
struct flyshift::can::ScalarTraits<Q16> {
  static constexpr Q16 from_double(double value) {
    const double scaled = value * static_cast<double>(Q16::kOne);
    return {static_cast<std::int64_t>(scaled >= 0.0 ? scaled + 0.5 : scaled - 0.5)};
  }
  static constexpr Q16 from_int64(std::int64_t value) { return {value * Q16::kOne}; }
  static constexpr std::int64_t round_to_int64(Q16 value) {
    const std::int64_t half = Q16::kOne / 2;
    return value.raw >= 0 ? (value.raw + half) / Q16::kOne : -((-value.raw + half) / Q16::kOne);
  }
  static constexpr bool is_finite(Q16 /*value*/) { return true; }
};

namespace flyshift::can {
namespace {

TEST(DbcFixedPointScalar, RoundTripsThroughTheGeneratedCodec) {
  ECU_EngineData::Physical<Q16> sent;
  sent.EngineSpeed_rpm = ScalarTraits<Q16>::from_double(2345.5);
  sent.EngineTorqueActual_Nm = ScalarTraits<Q16>::from_double(-37.25);
  std::array<std::uint8_t, ECU_EngineData::kLengthBytes> payload{};
  ASSERT_TRUE(ECU_EngineData::pack(sent, payload).ok());
  ECU_EngineData::Physical<Q16> received;
  ASSERT_TRUE(ECU_EngineData::unpack(payload, received).ok());
  EXPECT_EQ(received.EngineSpeed_rpm, ScalarTraits<Q16>::from_double(2345.5));
  EXPECT_EQ(received.EngineTorqueActual_Nm, ScalarTraits<Q16>::from_double(-37.25));
}

TEST(DbcFixedPointScalar, RoundsAndSaturatesLikeFloatingPoint) {
  TCU_Estimates1::Physical<Q16> physical;
  physical.RoadLoadTorque_Nm = ScalarTraits<Q16>::from_double(123.4);  // 0.1 N.m steps
  physical.RoadGrade_pct = ScalarTraits<Q16>::from_double(500.0);      // max 327.67
  TCU_Estimates1::Raw raw;
  const CodecResult result = TCU_Estimates1::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::saturated);
  EXPECT_EQ(raw.RoadLoadTorque_Nm, 1234);
  EXPECT_EQ(raw.RoadGrade_pct, 32767);
}

}  // namespace
}  // namespace flyshift::can
